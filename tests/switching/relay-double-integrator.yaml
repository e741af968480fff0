title: Relay oscillator, x'' = -sign(x)
source: "analytic test patch (not from ER-1193): from (A, 0) each quarter swing takes sqrt(2A), period 4 sqrt(2A)"
machine: { preset: er1193 }
elements:
  - { id: C, kind: comparator, inputs: [{ from: X }] }
  - { id: V, kind: integrator, inputs: [{ from: C }] }
  - { id: N, kind: inverter, inputs: [{ from: V }] }
  - { id: X, kind: integrator, ic: 0.5, inputs: [{ from: N }] }
recorder:
  channels:
    - { signal: X, label: x }
    - { signal: V, label: v }
    - { signal: C, label: u }
run:
  method: dopri5
  rtol: 1.0e-10
  atol: 1.0e-12
  sample: 0.01
  modes: [{ mode: OP, duration: 12 }]
