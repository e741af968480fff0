title: bad input case
machine: { preset: er1193 }
elements:
  - { id: A1, kind: integrator, ic: 0.5 }
recorder:
  channels: [{ signal: A1 }]
