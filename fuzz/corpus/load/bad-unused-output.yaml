title: bad input case
machine: { preset: er1193 }
elements:
  - { id: R, kind: reference, value: 1 }
  - { id: A1, kind: integrator, inputs: [{ from: R }] }
  - { id: A2, kind: summer, inputs: [{ from: A1 }] }
recorder:
  channels: [{ signal: A1 }]
