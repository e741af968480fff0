# patchboards/press-filter-L304.yaml: the Press weighting filter of ER-1193
# (Hayes International, 1965) for L = 304 m, sigma = 1.414 m/s, V = 525 m/s,
# as patched for its impulse response (the report's Figure 4 curve; the same
# circuit is the input stage of patchboards/er1193-fig16.yaml and
# er1193-fig1.yaml). How it was derived and scaled: docs/er1193.md, section
# "The weighting filter". Checked by tests/er1193.rs.
#
# Filter (main text): V_w/I = K (1 + sqrt3 tau s)/(1 + tau s)^2,
#   tau = L/V = 0.579048 s, K = sigma sqrt(L/(pi V)) = 0.607060 m/s^0.5.
# Integrated once (Appendix A eq (10)):
#   dV_w/dt = -C1 V_w - C2 int V_w + C3 int i + C4 i,
#   C1 = 2/tau = 3.45395, C2 = 1/tau^2 = 2.98244, C3 = K/tau^2 = 1.81052,
#   C4 = sqrt3 K/tau = 1.81584.
# The impulse i = 10 delta(t) is two initial conditions (the report's rule
# "the impulse input may be simulated by initial conditions on the proper
# integrators"): int i starts at 10, and the delta's direct path through C4
# makes V_w start at 10 C4 = 18.158 m/s.
#
# The report's own filter max values cannot be used: with Vwd_m = 5.25 the
# C1 term needs a gain of 65.8 and the C2 term 107.9, and the 10x impulse
# drives the Vwd summer to 8.5 MU and the int V* integrator to an IC of
# 5.26 MU. Rescaled here (docs/er1193.md has the arithmetic); the pot
# settings carry every digit so that the patch reproduces the analytic
# impulse response to 1e-6 (an operator would dial the first four).
title: "ER-1193 Press weighting filter, L = 304 m, sigma = 1.414 m/s (response to 10 x unit impulse)"
source: "ER-1193 (Hayes International, 29 Nov 1965), main text 'Definition of the wind input spectra', Appendix A eq (10), Figure 4"
notes: |
  Max values (physical value of 1 MU), chosen for the 10 x unit impulse:
    V_w 100 m/s (as printed; peak 18.2 %), dV_w/dt 50 m/s^2 (printed 5.25;
    peak 89 %), int V_w 10 m (printed 190; peak 65 %), int V* 20 (printed
    1.90; IC 50 %). Time scale 1 (machine seconds = problem seconds), as in
    the report's 10 s runs.
  Reading of "10 x unit impulse": the impulse area is 10 (in units of the
  unit-intensity white-noise input) for machine resolution; every trace divided
  by 10 is the weighting function h(t) = (K/tau) e^(-t/tau) [sqrt3 + (1 - sqrt3) t/tau].
  pi * integral of h^2 = sigma^2 (= 1.999 m^2/s^2).
  The int V* integrator has no input: after the impulse the white-noise input
  is zero, so validation warns "integrator-no-input"; that is intended.
machine:
  preset: er1193
elements:
  - id: I
    kind: noise
    intensity: 0
    seed: 1
    variable: Vstar
    max: 1.0
    units: "V*"
    definition: "white-noise input i(t) of the weighting filter (V* of eq (10))"
    equation: "Appendix A (10)"
    note: "intensity 0: the recorded runs use the impulse as ICs. For statistics give the intensity (the report's convention, one-sided unit density, is q = π: anacomp stats --intensity 3.141592653589793); docs/spectra.md"
  - id: P56
    kind: pot
    number: 56
    input: I
    setting: 0.05
    definition: "V*_m / ∫V* max"
    equation: "Appendix A (10)"
    note: "not in the report's table: the white noise into the ∫V* integrator (1/20)"
  - id: P57
    kind: pot
    number: 57
    input: I
    setting: 0.018158415959529096
    definition: "C4 (V*_m / V_wm)"
    equation: "Appendix A (10)"
    note: "not in the report's table: the white noise's direct path √3K/τ into V_w (C4/100); an impulse of area A through it is the IC of Vw_n"
  # ---- int V*: the impulse area as an IC -----------------------------------
  - id: intI_n
    kind: integrator
    inputs:
      - { from: P56, gain: 1 }
    ic: -0.5
    variable: intVstar
    max: 20.0
    units: "V*·s"
    definition: "−∫V* dt / 20"
    equation: "Appendix A (10)"
    note: "IC −0.5 MU = −10: the 10 x unit impulse integrated. Printed max 1.90 would need IC 5.26 MU."
  # ---- dV_w/dt summer ---------------------------------------------------------
  - id: Vwd
    kind: summer
    inputs:
      - { from: P52, gain: 10 }
      - { from: P53, gain: 1 }
      - { from: P54, gain: 1 }
    variable: Vwd
    max: 50.0
    units: "m/s^2"
    definition: "+dV_w/dt / 50"
    equation: "Appendix A (10)"
    note: "−(C1' V_w + C2' ∫V_w − C3' ∫V*); the C4 V* term is the IC of Vw_n. Printed max 5.25 m/s² would overload 8.5 × at t = 0+."
  # ---- V_w integrator (its output is −V_w) ------------------------------------
  - id: Vw_n
    kind: integrator
    inputs:
      - { from: P55, gain: 1 }
      - { from: P57, gain: 1 }
    ic: -0.18158415959529095
    variable: Vw
    max: 100.0
    units: "m/s"
    definition: "−V_w / 100"
    equation: "Appendix A (10)"
    note: "IC = −C4 × 10 / V_wm = −18.158 m/s: the δ's direct path through C4."
  - id: Vw
    kind: inverter
    inputs: [{ from: Vw_n }]
    variable: Vw
    max: 100.0
    units: "m/s"
    definition: "+V_w / 100"
    equation: "Appendix A (10)"
  # ---- int V_w integrator -----------------------------------------------------
  - id: intVw
    kind: integrator
    inputs:
      - { from: Vw_n, gain: 10 }
    variable: intVw
    max: 10.0
    units: "m"
    definition: "+∫V_w dt / 10"
    equation: "Appendix A (10)"
    note: "time scale V_wm/∫V_wm = 100/10 = 10: one ×10 input, no pot. Printed max 190 m would peak at 3.4 %."
  # ---- pots (not in the report's table: eq (10) has no printed pots) ----------
  - id: P52
    kind: pot
    number: 52
    input: Vw
    setting: 0.6907894736842105
    definition: "C1 (V_wm / V̇_wm) = (2/τ)(100/50)"
    equation: "Appendix A (10)"
    note: "not in the report's table. 6.9079 = 0.69079 × 10. With the printed max values it would be 65.8."
  - id: P53
    kind: pot
    number: 53
    input: intVw
    setting: 0.5964876211911357
    definition: "C2 (∫V_w max / V̇_wm) = (1/τ²)(10/50)"
    equation: "Appendix A (10)"
    note: "not in the report's table. With the printed max values it would be 107.9."
  - id: P54
    kind: pot
    number: 54
    input: intI_n
    setting: 0.7242075433819661
    definition: "C3 (∫V* max / V̇_wm) = (K/τ²)(20/50)"
    equation: "Appendix A (10)"
    note: "not in the report's table"
  - id: P55
    kind: pot
    number: 55
    input: Vwd
    setting: 0.5
    definition: "V̇_wm / V_wm = 50/100"
    equation: "Appendix A (10)"
    note: "not in the report's table; time-scale pot of the dV_w/dt → V_w integrator"
recorder:
  channels:
    - { signal: Vw, label: "V_w" }
    - { signal: Vwd, label: "dV_w/dt" }
    - { signal: intVw, label: "int V_w" }
run:
  method: dopri5
  rtol: 1.0e-10
  atol: 1.0e-12
  sample: 0.01
  modes:
    - { mode: ic, duration: 0 }
    - { mode: op, duration: 10 }
