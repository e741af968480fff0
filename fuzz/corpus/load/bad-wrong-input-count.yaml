title: bad input case
machine: { preset: er1193 }
elements:
  - { id: R, kind: reference, value: 1 }
  - { id: M, kind: multiplier, inputs: [{ from: R }] }
