title: A comparator whose hysteresis band is negative
machine: { preset: er1193 }
elements:
  - { id: R, kind: reference, value: 1 }
  - { id: X, kind: integrator, inputs: [{ from: C }] }
  - id: C
    kind: comparator
    hysteresis: -0.1
    inputs: [{ from: X }, { from: R, gain: 3 }]
recorder:
  channels: [{ signal: X }]
