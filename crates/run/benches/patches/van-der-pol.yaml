# Van der Pol, mu = 1, scaled x = 3X, v = 3V: X' = V, V' = V - 9 X^2 V - X.
# A bench patch for the nonlinear stage-wise path (docs/performance.md).
title: Van der Pol oscillator (mu = 1)
machine: { preset: er1193 }
elements:
  - { id: X, kind: integrator, ic: 0.3, inputs: [{ from: NV }] }
  - { id: V, kind: integrator, inputs: [{ from: NV }, { from: P9, gain: 10 }, { from: X }] }
  - { id: NV, kind: inverter, inputs: [{ from: V }] }
  - { id: M1, kind: multiplier, inputs: [{ from: X }, { from: X }] }
  - { id: M2, kind: multiplier, inputs: [{ from: M1 }, { from: V }] }
  - { id: P9, kind: pot, setting: 0.9, input: M2 }
recorder:
  channels: [{ signal: X }, { signal: V }]
run: { method: rk4, dt: 0.001, sample: 0.01, modes: [{ mode: ic, duration: 0 }, { mode: op, duration: 10 }] }
