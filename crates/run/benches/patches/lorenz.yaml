# Lorenz (sigma 10, rho 28, beta 8/3), scaled x = 30X, y = 30Y, z = 60Z and
# slowed ten times in machine time: X' = Y - X, Y' = 2.8X - 6XZ - 0.1Y,
# Z' = 1.5XY - 0.26667Z. A bench patch for the nonlinear stage-wise path
# (docs/performance.md).
title: Lorenz attractor, time-scaled
machine: { preset: er1193 }
elements:
  - { id: X, kind: integrator, ic: 0.0333, inputs: [{ from: NY }, { from: X }] }
  - { id: Y, kind: integrator, ic: 0.0333, inputs: [{ from: P28, gain: 10 }, { from: P6, gain: 10 }, { from: P1 }] }
  - { id: Z, kind: integrator, ic: 0.0167, inputs: [{ from: P15, gain: 10 }, { from: P26 }] }
  - { id: NX, kind: inverter, inputs: [{ from: X }] }
  - { id: NY, kind: inverter, inputs: [{ from: Y }] }
  - { id: MXZ, kind: multiplier, inputs: [{ from: X }, { from: Z }] }
  - { id: MNXY, kind: multiplier, inputs: [{ from: NX }, { from: Y }] }
  - { id: P28, kind: pot, setting: 0.28, input: NX }
  - { id: P6, kind: pot, setting: 0.6, input: MXZ }
  - { id: P1, kind: pot, setting: 0.1, input: Y }
  - { id: P15, kind: pot, setting: 0.15, input: MNXY }
  - { id: P26, kind: pot, setting: 0.26667, input: Z }
recorder:
  channels: [{ signal: X }, { signal: Z }]
run: { method: rk4, dt: 0.001, sample: 0.01, modes: [{ mode: ic, duration: 0 }, { mode: op, duration: 10 }] }
