title: bad input case
machine: { preset: er1193 }
elements:
  - { id: R, kind: reference, value: 1 }
  - id: P4
    kind: pot
    number: 4
    setting: 1.443
    input: R
  - { id: A1, kind: integrator, inputs: [{ from: P4 }] }
