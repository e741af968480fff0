title: Integrator with hysteresis relay feedback, x' = -u
source: "analytic test patch (not from ER-1193): a triangle wave between -h and +h at 1 MU/s, period 4h"
machine: { preset: er1193 }
elements:
  - { id: C, kind: comparator, hysteresis: 0.25, inputs: [{ from: X }] }
  - { id: X, kind: integrator, inputs: [{ from: C }] }
recorder:
  channels:
    - { signal: X, label: x }
    - { signal: C, label: u }
run:
  method: rk4
  dt: 0.01
  sample: 0.001
  modes: [{ mode: OP, duration: 5 }]
