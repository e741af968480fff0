title: A relay alone in a first-order loop driven by white noise, x' = -0.4 sgn x + u
source: "analytic test patch (not from ER-1193): the stationary density is (k/q) exp(-2k|x|/q), so E[x^2] = q^2/(2k^2) = 0.125 (Fokker-Planck); statistical linearization gives pi q^2/(8k^2) = 0.0982, low by the factor pi/4"
machine: { preset: er1193 }
elements:
  - { id: U, kind: noise, intensity: 0.2, seed: 1 }
  - { id: X, kind: integrator, inputs: [{ from: PK }, { from: PU }] }
  - { id: C, kind: comparator, inputs: [{ from: X }] }
  - { id: PK, kind: pot, setting: 0.4, input: C }
  - { id: PU, kind: pot, setting: 1.0, input: U }
recorder:
  channels:
    - { signal: X, label: x }
run:
  method: rk4
  dt: 0.01
  modes: [{ mode: OP, duration: 8 }]
