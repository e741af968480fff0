title: bad input case
machine: { preset: er1193 }
elements:
  - { id: R, kind: reference, value: -1 }
  - { id: X, kind: integrator, inputs: [{ from: R }] }
  - { id: N, kind: inverter, inputs: [{ from: X }] }
recorder:
  channels: [{ signal: X }]
  plotters:
    - { x: X, y: Nn }
    - { x: X, y: N, name: "../phase" }
