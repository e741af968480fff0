title: A switch driven by an integrator instead of a comparator
machine: { preset: er1193 }
elements:
  - { id: R, kind: reference, value: 1 }
  - { id: X, kind: integrator, inputs: [{ from: R }] }
  - { id: N, kind: inverter, inputs: [{ from: X }] }
  - id: S
    kind: switch
    control: X
    inputs: [{ from: X }, { from: N }]
recorder:
  channels: [{ signal: S }]
