title: A limiter clamping a ramp
source: "analytic test patch (not from ER-1193): out = clamp(-(-1 + 0.5 t), -0.5, 0.3), corners at t = 1.4 and t = 3"
machine: { preset: er1193 }
elements:
  - { id: T, kind: timebase, start: -1, rate: 0.5 }
  - { id: L, kind: limiter, bounds: [-0.5, 0.3], inputs: [{ from: T }] }
recorder:
  channels:
    - { signal: T, label: ramp }
    - { signal: L, label: limited }
run:
  method: dopri5
  sample: 0.01
  modes: [{ mode: OP, duration: 4 }]
