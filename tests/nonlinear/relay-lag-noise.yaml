title: A relay on a lagged signal in a noise-driven loop, x' = -x - 0.2 sgn z + u, z' = x - z
source: "analytic test patch (not from ER-1193): the relay reads z, a first-order lag of x, so its own output never holds its input at zero (no sliding mode); statistical linearization takes z Gaussian, with the relay's gain sqrt(2/pi)/sigma_z"
machine: { preset: er1193 }
elements:
  - { id: U, kind: noise, intensity: 0.2, seed: 1 }
  - { id: X, kind: integrator, inputs: [{ from: PA }, { from: PK }, { from: PU }] }
  - { id: PA, kind: pot, setting: 1.0, input: X }
  - { id: NX, kind: inverter, inputs: [{ from: X }] }
  - { id: Z, kind: integrator, inputs: [{ from: PZ }, { from: NX }] }
  - { id: PZ, kind: pot, setting: 1.0, input: Z }
  - { id: C, kind: comparator, inputs: [{ from: Z }] }
  - { id: PK, kind: pot, setting: 0.2, input: C }
  - { id: PU, kind: pot, setting: 1.0, input: U }
recorder:
  channels:
    - { signal: X, label: x }
    - { signal: Z, label: z }
run:
  method: rk4
  dt: 0.01
  modes: [{ mode: OP, duration: 8 }]
