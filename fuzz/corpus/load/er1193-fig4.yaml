# patchboards/er1193-fig4.yaml: the report's Figure 4, the weighting
# filter's response to a unit impulse for L = 304 m and L = 1000 m, as one
# patchboard carrying both filters (generated from the two filter patches;
# see docs/er1193.md). Run: anacomp run patchboards/er1193-fig4.yaml
title: 'ER-1193 Figure 4: weighting filter response to a unit impulse, L = 304 m and L = 1000 m'
source: ER-1193 (Hayes International, 29 Nov 1965), Figure 4 (lost), rebuilt from the two filter patches
notes: 'Both weighting filters of patchboards/press-filter-L304.yaml and press-filter-L1000.yaml patched
  side by side on one board (element ids suffixed _304 and _1000; their pot numbers are dropped since
  the two copies would clash), driven by the same 10 x unit impulse (the ICs of the int V* integrators
  and of V_w). The recorder channels read V_w per unit impulse: max = V_wm / 10 = 10 m/s per machine unit,
  so the traces are the weighting functions of Figure 4.'
machine:
  preset: er1193
elements:
- id: I_304
  kind: noise
  intensity: 0
  seed: 1
  variable: Vstar
  max: 1.0
  units: V*
  definition: white-noise input i(t) of the weighting filter (V* of eq (10))
  equation: Appendix A (10)
  note: 'intensity 0: the recorded runs use the impulse as ICs. For statistics give the intensity (the
    report''s convention, one-sided unit density, is q = π: anacomp stats --intensity 3.141592653589793);
    docs/spectra.md'
- id: P56_304
  kind: pot
  input: I_304
  setting: 0.05
  definition: V*_m / ∫V* max
  equation: Appendix A (10)
  note: 'not in the report''s table: the white noise into the ∫V* integrator (1/20)'
- id: P57_304
  kind: pot
  input: I_304
  setting: 0.018158415959529096
  definition: C4 (V*_m / V_wm)
  equation: Appendix A (10)
  note: 'not in the report''s table: the white noise''s direct path √3K/τ into V_w (C4/100); an impulse
    of area A through it is the IC of Vw_n'
- id: intI_n_304
  kind: integrator
  inputs:
  - from: P56_304
    gain: 1
  ic: -0.5
  variable: intVstar
  max: 20.0
  units: V*·s
  definition: −∫V* dt / 20
  equation: Appendix A (10)
  note: 'IC −0.5 MU = −10: the 10 x unit impulse integrated. Printed max 1.90 would need IC 5.26 MU.'
- id: Vwd_304
  kind: summer
  inputs:
  - from: P52_304
    gain: 10
  - from: P53_304
    gain: 1
  - from: P54_304
    gain: 1
  variable: Vwd
  max: 50.0
  units: m/s^2
  definition: +dV_w/dt / 50
  equation: Appendix A (10)
  note: −(C1' V_w + C2' ∫V_w − C3' ∫V*); the C4 V* term is the IC of Vw_n. Printed max 5.25 m/s² would
    overload 8.5 × at t = 0+.
- id: Vw_n_304
  kind: integrator
  inputs:
  - from: P55_304
    gain: 1
  - from: P57_304
    gain: 1
  ic: -0.18158415959529095
  variable: Vw
  max: 100.0
  units: m/s
  definition: −V_w / 100
  equation: Appendix A (10)
  note: 'IC = −C4 × 10 / V_wm = −18.158 m/s: the δ''s direct path through C4.'
- id: Vw_304
  kind: inverter
  inputs:
  - from: Vw_n_304
  variable: Vw
  max: 100.0
  units: m/s
  definition: +V_w / 100
  equation: Appendix A (10)
- id: intVw_304
  kind: integrator
  inputs:
  - from: Vw_n_304
    gain: 10
  variable: intVw
  max: 10.0
  units: m
  definition: +∫V_w dt / 10
  equation: Appendix A (10)
  note: 'time scale V_wm/∫V_wm = 100/10 = 10: one ×10 input, no pot. Printed max 190 m would peak at 3.4
    %.'
- id: P52_304
  kind: pot
  input: Vw_304
  setting: 0.6907894736842105
  definition: C1 (V_wm / V̇_wm) = (2/τ)(100/50)
  equation: Appendix A (10)
  note: not in the report's table. 6.9079 = 0.69079 × 10. With the printed max values it would be 65.8.
- id: P53_304
  kind: pot
  input: intVw_304
  setting: 0.5964876211911357
  definition: C2 (∫V_w max / V̇_wm) = (1/τ²)(10/50)
  equation: Appendix A (10)
  note: not in the report's table. With the printed max values it would be 107.9.
- id: P54_304
  kind: pot
  input: intI_n_304
  setting: 0.7242075433819661
  definition: C3 (∫V* max / V̇_wm) = (K/τ²)(20/50)
  equation: Appendix A (10)
  note: not in the report's table
- id: P55_304
  kind: pot
  input: Vwd_304
  setting: 0.5
  definition: V̇_wm / V_wm = 50/100
  equation: Appendix A (10)
  note: not in the report's table; time-scale pot of the dV_w/dt → V_w integrator
- id: I_1000
  kind: noise
  intensity: 0
  seed: 1
  variable: Vstar
  max: 1.0
  units: V*
  definition: white-noise input i(t) of the weighting filter (V* of eq (10))
  equation: Appendix A (10)
  note: 'intensity 0: the recorded runs use the impulse as ICs. For statistics give the intensity (the
    report''s convention, one-sided unit density, is q = π: anacomp stats --intensity 3.141592653589793);
    docs/spectra.md'
- id: P56_1000
  kind: pot
  input: I_1000
  setting: 0.05
  definition: V*_m / ∫V* max
  equation: Appendix A (10)
  note: 'not in the report''s table: the white noise into the ∫V* integrator (1/20)'
- id: P57_1000
  kind: pot
  input: I_1000
  setting: 0.017701307697799307
  definition: C4 (V*_m / V_wm)
  equation: Appendix A (10)
  note: 'not in the report''s table: the white noise''s direct path √3K/τ into V_w (C4/100); an impulse
    of area A through it is the IC of Vw_n'
- id: intI_n_1000
  kind: integrator
  inputs:
  - from: P56_1000
    gain: 1
  ic: -0.5
  variable: intVstar
  max: 20.0
  units: V*·s
  definition: −∫V* dt / 20
  equation: Appendix A (10)
  note: 'IC −0.5 MU = −10: the 10 x unit impulse integrated. Printed max 1.90 would need IC 5.26 MU.'
- id: Vwd_1000
  kind: summer
  inputs:
  - from: P52_1000
    gain: 10
  - from: P53_1000
    gain: 1
  - from: P54_1000
    gain: 1
  variable: Vwd
  max: 20.0
  units: m/s^2
  definition: +dV_w/dt / 20
  equation: Appendix A (10)
  note: −(C1' V_w + C2' ∫V_w − C3' ∫V*); the C4 V* term is the IC of Vw_n. Printed max 5.25 m/s² would
    overload 2.5 × at t = 0+.
- id: Vw_n_1000
  kind: integrator
  inputs:
  - from: P55_1000
    gain: 1
  - from: P57_1000
    gain: 1
  ic: -0.17701307697799307
  variable: Vw
  max: 100.0
  units: m/s
  definition: −V_w / 100
  equation: Appendix A (10)
  note: 'IC = −C4 × 10 / V_wm = −17.701 m/s: the δ''s direct path through C4.'
- id: Vw_1000
  kind: inverter
  inputs:
  - from: Vw_n_1000
  variable: Vw
  max: 100.0
  units: m/s
  definition: +V_w / 100
  equation: Appendix A (10)
- id: intVw_1000
  kind: integrator
  inputs:
  - from: Vw_n_1000
    gain: 4
  variable: intVw
  max: 25.0
  units: m
  definition: +∫V_w dt / 25
  equation: Appendix A (10)
  note: 'time scale V_wm/∫V_wm = 100/25 = 4: one ×4 input, no pot. Printed max 190 m would peak at 11
    %.'
- id: P52_1000
  kind: pot
  input: Vw_1000
  setting: 0.525
  definition: C1 (V_wm / V̇_wm) = (2/τ)(100/20)
  equation: Appendix A (10)
  note: not in the report's table. 5.25 = 0.525 × 10. With the printed max values it would be 20.0.
- id: P53_1000
  kind: pot
  input: intVw_1000
  setting: 0.34453125
  definition: C2 (∫V_w max / V̇_wm) = (1/τ²)(25/20)
  equation: Appendix A (10)
  note: not in the report's table. With the printed max values it would be 9.97.
- id: P54_1000
  kind: pot
  input: intI_n_1000
  setting: 0.5365423751274733
  definition: C3 (∫V* max / V̇_wm) = (K/τ²)(20/20)
  equation: Appendix A (10)
  note: not in the report's table
- id: P55_1000
  kind: pot
  input: Vwd_1000
  setting: 0.2
  definition: V̇_wm / V_wm = 20/100
  equation: Appendix A (10)
  note: not in the report's table; time-scale pot of the dV_w/dt → V_w integrator
recorder:
  channels:
  - signal: Vw_304
    label: V_w, L = 304 m, sigma = 1.414 m/s
    units: m/s per unit impulse
    max: 10.0
    per_division: 0.4
  - signal: Vw_1000
    label: V_w, L = 1000 m, sigma = 2.5 m/s
    units: m/s per unit impulse
    max: 10.0
    per_division: 0.4
run:
  method: dopri5
  rtol: 1.0e-10
  atol: 1.0e-12
  sample: 0.01
  modes:
  - mode: ic
    duration: 0
  - mode: op
    duration: 10
