title: bad input case
machine: { preset: er1193 }
elements:
  - { id: R, kind: reference, value: 1 }
  - { id: A1, kind: summer, inputs: [{ from: R }, { from: A2 }] }
  - { id: A2, kind: inverter, inputs: [{ from: A1 }] }
recorder:
  channels: [{ signal: A1 }]
