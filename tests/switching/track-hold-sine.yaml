title: A track-and-hold sampling sin t when cos 2t falls
source: "analytic test patch (not from ER-1193): cos 2t falls through 0 at pi/4 + k pi, rises at 3pi/4 + k pi; the unit holds sin(pi/4 + k pi) = ±sqrt(2)/2 between"
machine: { preset: er1193 }
elements:
  # sin t and cos t
  - { id: C1, kind: integrator, ic: 1, inputs: [{ from: S1 }] }
  - { id: S1, kind: integrator, inputs: [{ from: N1 }] }
  - { id: N1, kind: inverter, inputs: [{ from: C1 }] }
  # cos 2t and sin 2t: gain 4 through pots of 0.5
  - { id: C2, kind: integrator, ic: 1, inputs: [{ from: P2, gain: 4 }] }
  - { id: P2, kind: pot, setting: 0.5, input: S2 }
  - { id: S2, kind: integrator, inputs: [{ from: P3, gain: 4 }] }
  - { id: P3, kind: pot, setting: 0.5, input: N2 }
  - { id: N2, kind: inverter, inputs: [{ from: C2 }] }
  - { id: K, kind: comparator, inputs: [{ from: C2 }] }
  - { id: H, kind: track_hold, input: S1, control: K }
recorder:
  channels:
    - { signal: S1, label: sin t }
    - { signal: C2, label: cos 2t }
    - { signal: H, label: held }
run:
  method: dopri5
  rtol: 1.0e-10
  atol: 1.0e-12
  sample: 0.01
  modes: [{ mode: OP, duration: 7 }]
