title: bad input case
machine: { preset: er1193 }
elements:
  - id: A1
    kind: integrator
    inputs: [{ from: P1, gain: 4 }
  - id: P1
