title: bad input case
machine: { preset: er1193 }
elements:
  - id: R
    kind: reference
    value: 1
    value: -1
