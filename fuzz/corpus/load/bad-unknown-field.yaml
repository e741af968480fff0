title: bad input case
machine: { preset: er1193 }
elements:
  - id: R
    kind: reference
    value: 1
  - id: P1
    kind: pot
    setting: 0.5
    imput: R
