title: Where a comparator switches, read off a time base
source: "analytic test patch (not from ER-1193): the comparator on cos t falls at pi/2; a track-and-hold of the time base 0.1 t holds 0.1 pi/2 from then on"
machine: { preset: er1193 }
elements:
  - { id: C1, kind: integrator, ic: 1, inputs: [{ from: S1 }] }
  - { id: S1, kind: integrator, inputs: [{ from: N1 }] }
  - { id: N1, kind: inverter, inputs: [{ from: C1 }] }
  - { id: T, kind: timebase, rate: 0.1 }
  - { id: K, kind: comparator, inputs: [{ from: C1 }] }
  - { id: H, kind: track_hold, input: T, control: K }
recorder:
  channels:
    - { signal: C1, label: cos t }
    - { signal: H, label: switch time / 10 }
run:
  method: dopri5
  rtol: 1.0e-10
  atol: 1.0e-12
  sample: 0.1
  modes: [{ mode: OP, duration: 4 }]
