# Raw white noise of unit intensity into a summer at a 1 ms clock:
# sigma = 0.05 * sqrt(1/0.001) = 1.58 MU per held value; the integrator is fine.
title: bad input case
machine: { preset: er1193 }
elements:
  - { id: N, kind: noise, intensity: 1.0, seed: 7 }
  - { id: P1, kind: pot, input: N, setting: 0.05 }
  - { id: S, kind: summer, inputs: [{ from: P1 }] }
  - { id: I, kind: integrator, inputs: [{ from: N }] }
recorder:
  channels: [{ signal: S }, { signal: I }]
run: { method: rk4, dt: 0.001 }
