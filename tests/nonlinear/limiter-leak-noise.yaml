title: A limiter and a leak in a first-order loop driven by white noise, x' = -0.5 x - sat(x) + u
source: "analytic test patch (not from ER-1193): sat clamps to +-0.2 (a limiter, which inverts, reading -x); the stationary density is exp(-2V/q) with V = 0.25 x^2 + the integral of sat (Fokker-Planck); statistical linearization gives sigma^2 = q / (2 (0.5 + erf(0.2/(sigma sqrt 2))))"
machine: { preset: er1193 }
elements:
  - { id: U, kind: noise, intensity: 0.2, seed: 1 }
  - { id: X, kind: integrator, inputs: [{ from: PA }, { from: L }, { from: PU }] }
  - { id: PA, kind: pot, setting: 0.5, input: X }
  - { id: NX, kind: inverter, inputs: [{ from: X }] }
  - { id: L, kind: limiter, inputs: [{ from: NX }], bounds: [-0.2, 0.2] }
  - { id: PU, kind: pot, setting: 1.0, input: U }
recorder:
  channels:
    - { signal: X, label: x }
run:
  method: rk4
  dt: 0.01
  modes: [{ mode: OP, duration: 8 }]
