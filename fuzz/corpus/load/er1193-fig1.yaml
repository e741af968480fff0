# patchboards/er1193-fig1.yaml: ER-1193 (Hayes International, 1965)
# Figure 1, "Direct analog diagram": the simplified rigid vehicle of the main
# text's adjoint example, equations 1-7 (the figure itself is lost):
#   1. P' = -(F_s X_E/I) beta - (Q F_1/I) alpha     2. q' = P   (q = phi)
#   3. V' = ((F-X)/m) q + (F_s/m) beta + (Q F_0/m) alpha   (V = Yd)
#   4. beta = a0 q + a1 P + g2 A1      5. alpha = q - V/V_0 + V_w/V_0
#   6. A1 = V' - g q                   7. BM = M'_beta beta + M'_alpha alpha
# at the t = 80 s coefficients of Appendix A, scaled with the same max values
# as patchboards/er1193-fig16.yaml wherever the variables coincide (except
# phidd_m = 0.02 rad/s^2 and Ydd_m = 0.5 m/s^2: without the gimbal's and the
# accelerometer's lag the loop's factor 3.23 reaches them at t = 0+), and driven
# by the same L = 304 Press filter stage (10 x unit impulse).
#
# Equations 4 and 6 close an algebraic loop beta -> V' -> A1 -> beta (no
# integrator in it). It is patched as the loop, the way Figure 1 draws the
# equations and the machine would settle it; anacomp solves it exactly and
# warns `algebraic-loop`. The report's a_ij resolve the same loop by hand with
# the factor 1/(1 - F_s g2/m); tests/er1193.rs checks the patch against them.
#
# Signs follow docs/er1193-readings.md, as in Figure 16: the aerodynamic
# moment enters +|QF_1/I| alpha (unstable vehicle) and the accelerometer
# feedback is positive, beta = a0 q + a1 P + g2 A1, the sign the main text
# prints here (eq 3) and in its a_ij, and the one the joint search of the
# readings (section 10) chooses for Figure 16. The loop then has the gain
# +F_s g2/m = 0.690 and the report's factor 1/(1 - F_s g2/m) is 3.23, as the
# a_ij print it. docs/er1193.md has the tables; an id ending in _n carries
# minus its variable.
title: "ER-1193 Figure 1: direct analog of the simplified rigid vehicle (main-text eqs 1-7), t = 80 s, L = 304 filtered 10 x unit impulse"
source: "ER-1193 (Hayes International, 29 Nov 1965), main text 'Determination of the system weighting function by the adjoint-analog method', equations 1-7 and the a_ij; Figure 1 (lost); coefficients from Appendix A"
notes: |
  Pots numbered as in Appendix A where the term and its max values are the same
  (1, 4, 5, 6, 9, 10, 11, 12, 21, 22, 31, 32, and 51-55 as in Figure 16); the
  algebraic beta and A1 of eqs 4 and 6 have no Appendix A pot and are 61-65 (not
  in the report's table): a0, a1, g2 from pots 14, 18, 23 over pot 17
  (a0 = 0.48485, a1 = 1.08485, g2 = 0.038939), g = 21.12 m/s^2 from pot 1 so that
  (F-X)/m - g = 0 exactly, as in the report's a_42.
  Loop: beta -> P4 -> Vd_n -> P64 -> A1 -> A1_n -> P63 -> beta, loop gain
  +F_s g2/m = +0.690; the report's factor 1/(1 - F_s g2/m) = 3.23.
  Filter stage: press-filter-L304.yaml (max values V_w 100 m/s, dV_w/dt 50 m/s^2,
  int V_w 10 m, int V* 20; time scale 1).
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
  # =================== (10) weighting filter: the input stage ===================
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
    note: "the impulse area 10 is this IC (the white-noise input I is zero in the impulse runs). Printed max 1.90 would need IC 5.26 MU."
  - id: Vwd
    kind: summer
    inputs:
      - { from: P52, gain: 10 }
      - { from: P53, gain: 1 }
      - { from: P54, gain: 1 }
    variable: Vwd
    max: 50.0
    units: "m/s^2"
    definition: "+V̇_w/V̇_wm"
    equation: "Appendix A (10)"
    note: "printed max 5.25 m/s² would overload 8.5 × at t = 0+"
  - id: Vw_n
    kind: integrator
    inputs:
      - { from: P55, gain: 1 }
      - { from: P57, gain: 1 }
    ic: -0.18158415959529095
    variable: Vw
    max: 100.0
    units: "m/s"
    definition: "−V_w/V_wm"
    equation: "Appendix A (10)"
    note: "IC −C4 × 10/V_wm: the δ's direct path through C4"
  - id: Vw
    kind: inverter
    inputs: [{ from: Vw_n }]
    variable: Vw
    max: 100.0
    units: "m/s"
    definition: "+V_w/V_wm"
    equation: "Appendix A (10)"
  - id: intVw
    kind: integrator
    inputs:
      - { from: Vw_n, gain: 10 }
    variable: intVw
    max: 10.0
    units: "m"
    definition: "+∫V_w dt/∫V_w max"
    equation: "Appendix A (10)"
    note: "time scale 100/10 = 10 on one ×10 input"
  - id: P52
    kind: pot
    number: 52
    input: Vw
    setting: 0.6907894736842105
    definition: "C1 (V_wm/V̇_wm)"
    equation: "Appendix A (10)"
    note: "not in the report's table. (2/τ)(100/50) = 6.9079 = 0.69079 × 10; 65.8 with the printed max values"
  - id: P53
    kind: pot
    number: 53
    input: intVw
    setting: 0.5964876211911357
    definition: "C2 (∫V_w max/V̇_wm)"
    equation: "Appendix A (10)"
    note: "not in the report's table. (1/τ²)(10/50); 107.9 with the printed max values"
  - id: P54
    kind: pot
    number: 54
    input: intI_n
    setting: 0.7242075433819661
    definition: "C3 (∫V* max/V̇_wm)"
    equation: "Appendix A (10)"
    note: "not in the report's table. (K/τ²)(20/50)"
  - id: P55
    kind: pot
    number: 55
    input: Vwd
    setting: 0.5
    definition: "V̇_wm/V_wm"
    equation: "Appendix A (10)"
    note: "not in the report's table; time scale 50/100"

  # ========================== eq 5: angle of attack =============================
  - id: alpha
    kind: summer
    inputs:
      - { from: P51, gain: 1 }
      - { from: P21, gain: 1 }
      - { from: P22, gain: 1 }
    variable: alpha
    max: 0.2
    units: "rad"
    definition: "+α/α_m"
    equation: "main text eq 5"
  - id: alpha_n
    kind: inverter
    inputs: [{ from: alpha }]
    variable: alpha
    max: 0.2
    units: "rad"
    definition: "−α/α_m"
    equation: "main text eq 5"
  - id: P51
    kind: pot
    number: 51
    input: phi_n
    setting: 0.05
    definition: "φ_m/α_m"
    equation: "main text eq 5"
    note: "not in the report's table (as in Figure 16)"
  - id: P21
    kind: pot
    number: 21
    input: V
    setting: 0.00475
    definition: "1/V (Ẏ_m/α)"
    equation: "main text eq 5"
    note: "Appendix A pot 21; enters −V/V_0"
  - id: P22
    kind: pot
    number: 22
    input: Vw_n
    setting: 0.950
    definition: "1/V (Y_wm/α)"
    equation: "main text eq 5"
    note: "the input V_w through 1/V (a_5). Appendix A pot 22, the reading's 0.950 (printed 0.929, readings §4)"

  # ========================== eqs 1, 2: pitch (P = phid, q = phi) ===============
  - id: phidd
    kind: summer
    inputs:
      - { from: P9, gain: 4 }
      - { from: P10, gain: 4 }
    variable: phidd
    max: 0.02
    units: "rad/s^2"
    definition: "+Ṗ/φ̈_m"
    equation: "main text eq 1"
    note: "max 0.02 rad/s² (Figure 16's 0.01 doubled): with +g2 the algebraic loop multiplies the gust's step in β by 1/(1 − F_s g2/m) = 3.23, and Ṗ reaches 0.016 rad/s² at t = 0+"
  - id: phid_n
    kind: integrator
    inputs:
      - { from: P11, gain: 10 }
    variable: phid
    max: 0.01
    units: "rad/s"
    definition: "−P/φ̇_m"
    equation: "main text eq 1"
  - id: phi
    kind: integrator
    inputs:
      - { from: P12, gain: 10 }
    variable: phi
    max: 0.01
    units: "rad"
    definition: "+q/φ_m"
    equation: "main text eq 2"
  - id: phi_n
    kind: inverter
    inputs: [{ from: phi }]
    variable: phi
    max: 0.01
    units: "rad"
    definition: "−q/φ_m"
    equation: "main text eq 2"
  - id: P9
    kind: pot
    number: 9
    input: beta
    setting: 0.3035
    definition: "F_s X_E/I (β_m/φ̈_m)"
    equation: "main text eq 1"
    note: "printed 0.607 at Figure 16's max values; × 1/2 for φ̈_m = 0.02; Appendix A pot 9; enters −F_s X_E/I β"
  - id: P10
    kind: pot
    number: 10
    input: alpha_n
    setting: 0.2355
    definition: "QF_1/I (α_m/φ̈_m)"
    equation: "main text eq 1"
    note: "printed 0.471 at Figure 16's max values; × 1/2 for φ̈_m = 0.02; Appendix A pot 10; enters +|QF_1/I| α (F_1 < 0: unstable vehicle, readings §5)"
  - id: P11
    kind: pot
    number: 11
    input: phidd
    setting: 0.2
    definition: "φ̈_m/φ̇_m"
    equation: "main text eq 1"
    note: "printed 0.100 at Figure 16's max values; × 2 for φ̈_m = 0.02"
  - id: P12
    kind: pot
    number: 12
    input: phid_n
    setting: 0.100
    definition: "φ̇_m/φ_m"
    equation: "main text eq 2"

  # ========================== eq 3: translation (V = Yd) ========================
  - id: Vd_n
    kind: summer
    inputs:
      - { from: P1, gain: 4 }
      - { from: P4, gain: 4 }
      - { from: P5, gain: 10 }
    variable: Ydd
    max: 0.5
    units: "m/s^2"
    definition: "−V̇/Ÿ_m"
    equation: "main text eq 3"
    note: "max 0.5 m/s² (Figure 16's 0.3, printed 0.2): the loop's factor 3.23 takes V̇ to 0.41 m/s² at t = 0+"
  - id: V
    kind: integrator
    inputs:
      - { from: P6, gain: 10 }
    variable: Yd
    max: 0.5
    units: "m/s"
    definition: "+V/Ẏ_m"
    equation: "main text eq 3"
  - id: P1
    kind: pot
    number: 1
    input: phi
    setting: 0.1056
    definition: "(F−X)/m (φ_m/Ÿ_m)"
    equation: "main text eq 3"
    note: "printed 0.264 at Figure 16's max values; × 0.4 for Ÿ_m = 0.5; Appendix A pot 1 (g = (F−X)/m = 21.12 m/s²)"
  - id: P4
    kind: pot
    number: 4
    input: beta
    setting: 0.1772
    definition: "F_s/m (β_m/Ÿ_m)"
    equation: "main text eq 3"
    note: "printed 0.443 at Figure 16's max values; × 0.4 for Ÿ_m = 0.5"
  - id: P5
    kind: pot
    number: 5
    input: alpha
    setting: 0.148
    definition: "QF_o/m (α_m/Ÿ_m)"
    equation: "main text eq 3"
    note: "printed 0.370 at Figure 16's max values; × 0.4 for Ÿ_m = 0.5"
  - id: P6
    kind: pot
    number: 6
    input: Vd_n
    setting: 0.1
    definition: "Ÿ_m/Ẏ_m"
    equation: "main text eq 3"
    note: "printed 0.040 at Figure 16's max values; × 2.5 for Ÿ_m = 0.5"
  # ========================== eq 6: indicated acceleration ======================
  # A1 = V' - g q: the summer adds -V', +q and inverts.
  - id: A1
    kind: summer
    inputs:
      - { from: P64, gain: 1 }
      - { from: P65, gain: 1 }
    variable: A1
    max: 1.0
    units: "m/s^2"
    definition: "+A_1/A_1m"
    equation: "main text eq 6"
  - id: A1_n
    kind: inverter
    inputs: [{ from: A1 }]
    variable: A1
    max: 1.0
    units: "m/s^2"
    definition: "−A_1/A_1m"
    equation: "main text eqs 4, 6"
    note: "so pot 63 feeds +g2 A_1 into the inverting beta summer (the sign of the main text's eq 3)"
  - id: P64
    kind: pot
    number: 64
    input: Vd_n
    setting: 0.5
    definition: "Ÿ_m/A_1m"
    equation: "main text eq 6"
    note: "printed 0.2 at Figure 16's max values; × 2.5 for Ÿ_m = 0.5; not in the report's table"
  - id: P65
    kind: pot
    number: 65
    input: phi
    setting: 0.2112
    definition: "g (φ_m/A_1m)"
    equation: "main text eq 6"
    note: "not in the report's table; g = 21.12 m/s² as pot 1, so the gq terms of eqs 3 and 6 cancel"

  # ========================== eq 4: gimbal command (algebraic) ==================
  # beta = a0 q + a1 P + g2 A1: the summer adds -q, -P, -A1 and inverts.
  - id: beta
    kind: summer
    inputs:
      - { from: P61, gain: 1 }
      - { from: P62, gain: 1 }
      - { from: P63, gain: 4 }
    variable: beta
    max: 0.02
    units: "rad"
    definition: "+β/β_m"
    equation: "main text eq 4"
    note: "closes the algebraic loop β → V̇ → A_1 → β"
  - id: P61
    kind: pot
    number: 61
    input: phi_n
    setting: 0.24242424242424243
    definition: "a_o (φ_m/β_m)"
    equation: "main text eq 4"
    note: "not in the report's table; a0 = 512/1056 (pots 14/17)"
  - id: P62
    kind: pot
    number: 62
    input: phid_n
    setting: 0.5424242424242424
    definition: "a_1 (φ̇_m/β_m)"
    equation: "main text eq 4"
    note: "not in the report's table; a1 = 1145.6/1056 (pots 18/17)"
  - id: P63
    kind: pot
    number: 63
    input: A1_n
    setting: 0.48674242424242425
    definition: "g_2 (A_1m/β_m)"
    equation: "main text eq 4"
    note: "not in the report's table; g2 = 41.12/1056 (pots 23/17), 1.947 = 0.48674 × 4; enters +g2 A1, the main text's eq 3 and Figure 16's sign (docs/er1193-readings.md §10)"

  # ========================== eq 7: bending moment ==============================
  - id: BM
    kind: summer
    inputs:
      - { from: P31, gain: 4 }
      - { from: P32, gain: 1 }
    variable: BR
    max: 2.0e7
    units: "N*m"
    definition: "+BM/BM_Rm"
    equation: "main text eq 7"
  - id: P31
    kind: pot
    number: 31
    input: alpha_n
    setting: 0.288
    definition: "M'_α (α_m/BM_m)"
    equation: "main text eq 7"
  - id: P32
    kind: pot
    number: 32
    input: beta
    setting: 0.304
    definition: "M'_β (β_m/BM_m)"
    equation: "main text eq 7"
    note: "printed −0.304: the minus by the wiring"
recorder:
  channels:
    - { signal: BM, label: "BM" }
    - { signal: alpha, label: "alpha" }
    - { signal: V, label: "Yd" }
    - { signal: beta, label: "beta" }
    - { signal: phi, label: "phi" }
    - { signal: Vw, label: "V_w" }
    - { signal: A1, label: "A1" }
run:
  method: dopri5
  rtol: 1.0e-9
  atol: 1.0e-12
  sample: 0.01
  modes:
    - { mode: ic, duration: 0 }
    - { mode: op, duration: 10 }
