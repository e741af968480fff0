title: bad input case
machine: { preset: er1193 }
elements:
  - { id: R, kind: reference, value: 1 }
  - { id: A1, kind: summer, inputs: [{ from: R }] }
  - { id: A1, kind: inverter, inputs: [{ from: R }] }
