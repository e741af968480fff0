title: bad input case
machine: { preset: er1193 }
elements:
  - { id: R, kind: reference, value: 1 }
  - { id: P12, kind: pot, setting: 0.3, input: R }
  - { id: A1, kind: integrator, inputs: [{ from: P21, gain: 4 }] }
