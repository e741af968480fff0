# patchboards/er1193-fig1-tv.yaml: ER-1193 Figure 1 (the simplified rigid
# vehicle of main-text eqs 1-7, patchboards/er1193-fig1.yaml) made TIME-VARYING,
# as the adjoint method is meant for, along a documented SYNTHETIC trajectory
# (not from the report: it ran the constant t = 80 s vehicle only):
#
#   flight time t = 70 + t_machine s, t_machine in [0, 20] s (time scale 1)
#   V(t) = V_80 (1 + 0.2 (t - 80)/10)        velocity: 0.8 V_80 .. 1.2 V_80
#   Q(t) = Q_80 (1 - 0.2 ((t - 80)/10)^2)    dynamic pressure: max q at 80 s
#
# Coefficients that vary (rule 4: a pot for a time-varying coefficient becomes
# a multiplier driven by the coefficient as a function of time):
#   1/V    pot 21 (alpha's -V/V term) and pot 22 (alpha's V_w/V term): M21, M22,
#          driven by FV = (V_80/V(t))/2 (halved so it stays within 1 MU; the
#          pots are doubled: P21 0.0095, P22 0.19 at gain 10 for 0.95);
#   Q F0/m pot 5 (M5), Q F1/I pot 10 (M10), M'_alpha pot 31 (M31), driven by
#          FQ = Q(t)/Q_80.
# Everything else (mass, thrust, control gains a0, a1, g2, M'_beta, g) stays
# at its t = 80 s value; at t = 80 s (T = 0.5) the patch is Figure 1 exactly.
# FV and FQ are function generators with 21 breakpoints 1 s apart on the
# time base T (0.05 MU/s); the machine realises their piecewise-linear
# interpolation, which is the trajectory the tests use.
#
# The wind: Figure 1's Press filter stage is cut off; the wind enters as the
# white-noise source Vw_n (-V_w/V_wm, intensity 0 in the impulse runs) where
# Figure 1's Vw_n fed pot 22. (The filter's tau = L/V would vary with V too.)
# tests/adjoint_er1193.rs checks that `anacomp_adjoint::adjoint` of this
# patch (time bases reversed, rule 4) gives, at t-bar = t2 - t1, the same
# W(BM; t2, t1) as direct impulse runs at 21 impulse times t1.
title: "ER-1193 Figure 1 made time-varying: rigid vehicle with V(t), Q(t) along a synthetic trajectory (flight 70-90 s), wind as white noise at V_w"
source: "ER-1193 (Hayes International, 29 Nov 1965), main text eqs 1-7 (patchboards/er1193-fig1.yaml); the trajectory is synthetic (±20 % around the t = 80 s values)"
notes: |
  Same pots, gains, signs and max values as patchboards/er1193-fig1.yaml,
  except: P21 0.0095 (= 2 x 0.00475) and P22 0.19 (= 0.950 x 2/10) because
  FV carries (V_80/V)/2; alpha reads M21 at gain 1 and M22 at gain 10;
  Vd_n reads M5 (gain 10), phidd reads M10 (gain 4), BM reads M31 (gain 4).
  The filter elements (I, P52-P57, intI_n, Vwd, Vw, intVw) are left out.
  Algebraic loop beta -> V' -> A1 -> beta as in Figure 1 (constant pots).
machine:
  preset: er1193
elements:
  # ================= the wind: white noise where V_w enters ===================
  - id: Vw_n
    kind: noise
    intensity: 0
    seed: 1
    variable: Vw
    max: 100.0
    units: "m/s"
    definition: "−V_w/V_wm: the wind, white noise where it enters the vehicle (through 1/V into alpha)"
    equation: "main text eq 5"
    note: "replaces Figure 1's Press filter stage (cut off): intensity 0, the impulse runs inject the impulse; for statistics give the intensity of the wind's white-noise model"
  # ================= rule-4 coefficients: the synthetic trajectory ==============
  - id: T
    kind: timebase
    start: 0
    rate: 0.05
    definition: "flight time (t − 70 s)/20 s"
    note: "machine time 0..20 s = flight time 70..90 s; T = 0.5 is t = 80 s (Figure 1's values)"
  - id: FV
    kind: function
    input: T
    table: [[0.0, 0.625], [0.05, 0.609756097560976], [0.1, 0.595238095238095], [0.15, 0.581395348837209], [0.2, 0.568181818181818], [0.25, 0.555555555555556], [0.3, 0.543478260869565], [0.35, 0.531914893617021], [0.4, 0.520833333333333], [0.45, 0.510204081632653], [0.5, 0.5], [0.55, 0.490196078431373], [0.6, 0.480769230769231], [0.65, 0.471698113207547], [0.7, 0.462962962962963], [0.75, 0.454545454545455], [0.8, 0.446428571428571], [0.85, 0.43859649122807], [0.9, 0.431034482758621], [0.95, 0.423728813559322], [1.0, 0.416666666666667]]
    definition: "(V_80/V(t))/2"
    note: "V(t) = V_80 (1 + 0.2 (t − 80 s)/10 s): 0.8 V_80 at 70 s, 1.2 V_80 at 90 s; 1/V therefore 1.25..0.833 of its t = 80 s value, halved to stay inside 1 MU; 21 breakpoints, 1 s apart (the patch realises the piecewise-linear interpolation)"
  - id: FQ
    kind: function
    input: T
    table: [[0.0, 0.8], [0.05, 0.838], [0.1, 0.872], [0.15, 0.902], [0.2, 0.928], [0.25, 0.95], [0.3, 0.968], [0.35, 0.982], [0.4, 0.992], [0.45, 0.998], [0.5, 1], [0.55, 0.998], [0.6, 0.992], [0.65, 0.982], [0.7, 0.968], [0.75, 0.95], [0.8, 0.928], [0.85, 0.902], [0.9, 0.872], [0.95, 0.838], [1.0, 0.8]]
    definition: "Q(t)/Q_80"
    note: "Q(t) = Q_80 (1 − 0.2 ((t − 80 s)/10 s)²): max q at 80 s, 0.8 Q_80 at 70 and 90 s; 21 breakpoints 1 s apart"
  - id: M21
    kind: multiplier
    inputs: [{ from: FV }, { from: P21 }]
    definition: "(1/V(t)) (Ẏ_m/α_m) V"
    equation: "main text eq 5"
    note: "rule 4's time-varying pot: P21 × (V_80/V(t))/2"
  - id: M22
    kind: multiplier
    inputs: [{ from: FV }, { from: P22 }]
    definition: "(1/V(t)) (V_wm/α_m) V_w"
    equation: "main text eq 5"
    note: "P22 × (V_80/V(t))/2, into alpha at gain 10: 0.19 × 10 × FV = 0.95 V_80/V(t)"
  - id: M5
    kind: multiplier
    inputs: [{ from: FQ }, { from: P5 }]
    definition: "Q(t) F_0/m (α_m/Ÿ_m) α"
    equation: "main text eq 3"
    note: "P5 × Q(t)/Q_80"
  - id: M10
    kind: multiplier
    inputs: [{ from: FQ }, { from: P10 }]
    definition: "Q(t) F_1/I (α_m/φ̈_m) α"
    equation: "main text eq 1"
    note: "P10 × Q(t)/Q_80"
  - id: M31
    kind: multiplier
    inputs: [{ from: FQ }, { from: P31 }]
    definition: "M'_α(t) (α_m/BM_m) α"
    equation: "main text eq 7"
    note: "M'_α is aerodynamic, proportional to Q: P31 × Q(t)/Q_80"
  - id: alpha
    kind: summer
    inputs:
      - { from: P51, gain: 1 }
      - { from: M21, gain: 1 }
      - { from: M22, gain: 10 }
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
    setting: 0.0095
    definition: "1/V (Ẏ_m/α)"
    equation: "main text eq 5"
    note: "Appendix A pot 21 (0.00475 at t = 80 s), set to 2 × 0.00475 because FV carries (V_80/V(t))/2; enters −V/V_0 through M21"
  - id: P22
    kind: pot
    number: 22
    input: Vw_n
    setting: 0.19
    definition: "1/V (Y_wm/α)"
    equation: "main text eq 5"
    note: "the input V_w through 1/V (a_5). Appendix A pot 22, 0.950 at t = 80 s (readings §4), here 0.950 × 2/10 = 0.19: FV carries (V_80/V(t))/2 and M22 enters alpha at gain 10"

  # ========================== eqs 1, 2: pitch (P = phid, q = phi) ===============
  - id: phidd
    kind: summer
    inputs:
      - { from: P9, gain: 4 }
      - { from: M10, gain: 4 }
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
      - { from: M5, gain: 10 }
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
      - { from: M31, gain: 4 }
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
    - { signal: FV, label: "(V_80/V)/2" }
    - { signal: FQ, label: "Q/Q_80" }
run:
  method: dopri5
  rtol: 1.0e-9
  atol: 1.0e-12
  sample: 0.01
  modes:
    - { mode: ic, duration: 0 }
    - { mode: op, duration: 20 }
