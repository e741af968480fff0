# patchboards/er1193-fig16.yaml: ER-1193 (Hayes International, 1965)
# Figure 16, "Analog diagram": the whole Appendix A machine, rebuilt from the
# scaled equations (1)-(10), the MAXIMUM VALUES table and the pot table
# (the figure itself is lost). Saturn V at t = 80 s, one bending mode,
# nominal gains a0 = .48, a1 = 1.1, g2 = .039, X_A = 0, driven by the L = 304
# Press filter's response to a 10 x unit impulse: the run of Figure 5.
#
# How it was rebuilt (amplifiers, pots and signs per equation) and what it
# shows: docs/er1193.md. Every reading of a garbled pot, max value or sign is
# docs/er1193-readings.md (cited below as "readings"). Checked against the
# unscaled equations by tests/er1193.rs.
#
# Conventions. An id ending in _n carries minus its variable. Each amplifier's
# definition starts with the sign of what it carries (e.g. "−Ÿ/Ÿ_m"), and its
# max is the physical value of 1 MU. Pot settings are magnitudes; every sign is
# made by which amplifier (and so how many inversions) a pot is wired into,
# following the sign column of scaling/er1193-pots.yaml (readings section 5).
#
# The reading. The signs are the ones the joint search over every open sign
# ranks first against the report's own statements (readings section 10,
# scaling/er1193-claims.yaml; `anacomp claims patchboards/er1193-fig16.yaml
# --search --hold "1+ 14+"`): the accelerometer feedback enters +g2 A1 as the
# main text prints it three times, and the first mode's displacement and
# slope at the accelerometer and its aerodynamic generalized force are
# negative. The earlier reading, Appendix A eq (3)'s -g21 with every mode
# value positive, is the variant appendix-signs; the other defensible reading
# is d1-as-printed.
title: "ER-1193 Figure 16: Saturn V at t = 80 s, response to the L = 304 filtered 10 x unit impulse (Figure 5)"
source: "ER-1193 (Hayes International, 29 Nov 1965), Appendix A: scaled equations (1)-(10), MAXIMUM VALUES, ANALOG DIAGRAM COMPONENT DEFINITIONS; Figure 16 (lost), Figure 5"
notes: |
  Pots as printed except: 15 = 0.248 (printed 0.242), 22 = 0.950 (printed 0.929),
  28 = 0.676 (printed .626), the inconsistent entries of readings section 4; 39 and 40
  on x10 (printed 1), 22, 49, 50 on x1 (blank); betad_m = 0.2 rad/s (printed 0.02).
  Rescaled: Ydd_m = 0.3 m/s^2 (printed 0.2), because in this reading Ydd peaks at
  0.22 m/s^2 (0.26 with the L = 1000 filter): pots 1, 2, 4, 5 x 2/3, pots 6 and 24 x 3/2.
  A1dd_m = 500 m/s^4 (printed 400), because the 10 x impulse puts the
  accelerometer summer at 1.14 MU in IC and at t = 0+ (the gust's step in alpha
  reaches Ydd and etadd at once); pots 24-30 are the printed settings x 0.8, with
  the printed value in each note, and the Add -> Ad time scale is 50.
  Filter (eq (10)) max values, as press-filter-L304.yaml: V_w 100 m/s,
  dV_w/dt 50 m/s^2, int V_w 10 m, int V* 20; time scale 1.
  Pots added (not in the report's table): 51 (phi term of eq (5)), 52-55 (filter).
  Spare inverters for the reading's signs (readings section 10): A1_n (pot 23 takes
  -A1, so +g2 A1 enters the inverting betadd summer) and etadd (pot 27 takes +etadd).
  Time scales without pots: betadd -> betad 40 (four x10 inputs), betad -> beta 10,
  Add -> Ad 50 (five x10 inputs), Ad -> A1 10 (one x10 input each).
  Left blank (second bending mode, not simulated): pots 3, 8, 16, 20, 33-38, 45-48.
  Not patched: the Yd -> Y integrator (Y_m = 20 m; no pot uses it) and the g3 Yd,
  g4 alpha feedbacks of eq (3) (zero at the nominal gains; Figures 13, 14).
  Mean squares: the MS outputs read 0.314 x integral of the 10 x response squared,
  i.e. 10 x the variance of the unit-intensity process; divide by 10 (docs/er1193.md).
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

  # =========================== (5) angle of attack ==============================
  # alpha = phi - Yd/V + Vw/V; the summer adds -phi, +Yd, -Vw and inverts.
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
    equation: "Appendix A (5)"
  - id: alpha_n
    kind: inverter
    inputs: [{ from: alpha }]
    variable: alpha
    max: 0.2
    units: "rad"
    definition: "−α/α_m"
    equation: "Appendix A (5)"
  - id: P51
    kind: pot
    number: 51
    input: phi_n
    setting: 0.05
    definition: "φ_m/α_m"
    equation: "Appendix A (5)"
    note: "not in the report's table: eq (5) needs the φ term (0.01/0.2) and no pot is printed"
  - id: P21
    kind: pot
    number: 21
    input: Yd
    setting: 0.00475
    definition: "1/V (Ẏ_m/α)"
    equation: "Appendix A (5)"
    note: "1/V = 0.0019 s/m (V = 526.3 m/s); enters −Ẏ/V"
  - id: P22
    kind: pot
    number: 22
    input: Vw_n
    setting: 0.950
    definition: "1/V (Y_wm/α)"
    equation: "Appendix A (5)"
    note: "printed 0.929, inconsistent with pot 21 and V = 525 m/s (it gives V = 538); the reading's 0.950 = 0.0019 × 100/0.2 (readings §4). Gain blank, read ×1. Printed Y_wm is V_wm"

  # ========================== (1) lateral translation ===========================
  # The summer adds +phi, -eta, +beta, +alpha and inverts: its output is -Ydd.
  - id: Ydd_n
    kind: summer
    inputs:
      - { from: P1, gain: 4 }
      - { from: P2, gain: 1 }
      - { from: P4, gain: 4 }
      - { from: P5, gain: 10 }
    variable: Ydd
    max: 0.3
    units: "m/s^2"
    definition: "−Ÿ/Ÿ_m"
    equation: "Appendix A (1)"
    note: "max rescaled from the printed 0.2 m/s²: in this reading Ÿ peaks at 0.22 m/s² (1.10 MU) 0.15 s into the run, and at 0.26 m/s² with the L = 1000 filter; pots 1, 2, 4, 5 are the printed settings × 2/3, pots 6 and 24 × 3/2 (readings §10)"
  - id: Yd
    kind: integrator
    inputs:
      - { from: P6, gain: 10 }
    variable: Yd
    max: 0.5
    units: "m/s"
    definition: "+Ẏ/Ẏ_m"
    equation: "Appendix A (1)"
  - id: Yd_n
    kind: inverter
    inputs: [{ from: Yd }]
    variable: Yd
    max: 0.5
    units: "m/s"
    definition: "−Ẏ/Ẏ_m"
    equation: "Appendix A (8)"
    note: "the squarer's second input"
  - id: P1
    kind: pot
    number: 1
    input: phi
    setting: 0.176
    definition: "g(φ_m/Ÿ_m)"
    equation: "Appendix A (1)"
    note: "printed 0.264 at Ÿ_m = 0.2; × 2/3 for Ÿ_m = 0.3"
  - id: P2
    kind: pot
    number: 2
    input: eta_n
    setting: 0.35466666666666669
    definition: "gY'_1E(η_1m/Ÿ_m)"
    equation: "Appendix A (1)"
    note: "printed 0.532 at Ÿ_m = 0.2; × 2/3 for Ÿ_m = 0.3; enters −gY'_1E η_1 (printed sign)"
  - id: P4
    kind: pot
    number: 4
    input: beta
    setting: 0.29533333333333334
    definition: "F_s/m (β_m/Ÿ_m)"
    equation: "Appendix A (1)"
    note: "printed 0.443 at Ÿ_m = 0.2; × 2/3 for Ÿ_m = 0.3"
  - id: P5
    kind: pot
    number: 5
    input: alpha
    setting: 0.24666666666666667
    definition: "QF_o/m (α_m/Ÿ_m)"
    equation: "Appendix A (1)"
    note: "printed 0.370 at Ÿ_m = 0.2; × 2/3 for Ÿ_m = 0.3"
  - id: P6
    kind: pot
    number: 6
    input: Ydd_n
    setting: 0.06
    definition: "Ÿ_m/Ẏ_m"
    equation: "Appendix A (1)"

  # ============================ (2) pitch rotation ==============================
  # The summer adds -eta, +beta, -alpha and inverts: its output is +phidd.
    note: "printed 0.040 at Ÿ_m = 0.2; × 3/2 for Ÿ_m = 0.3"
  - id: phidd
    kind: summer
    inputs:
      - { from: P7, gain: 1 }
      - { from: P9, gain: 4 }
      - { from: P10, gain: 4 }
    variable: phidd
    max: 0.01
    units: "rad/s^2"
    definition: "+φ̈/φ̈_m"
    equation: "Appendix A (2)"
  - id: phid_n
    kind: integrator
    inputs:
      - { from: P11, gain: 10 }
    variable: phid
    max: 0.01
    units: "rad/s"
    definition: "−φ̇/φ̇_m"
    equation: "Appendix A (2)"
  - id: phi
    kind: integrator
    inputs:
      - { from: P12, gain: 10 }
    variable: phi
    max: 0.01
    units: "rad"
    definition: "+φ/φ_m"
    equation: "Appendix A (2)"
  - id: phi_n
    kind: inverter
    inputs: [{ from: phi }]
    variable: phi
    max: 0.01
    units: "rad"
    definition: "−φ/φ_m"
    equation: "Appendix A (2)"
  - id: P7
    kind: pot
    number: 7
    input: eta_n
    setting: 0.244
    definition: "(F−X)/I (X_E Y'_1E − Y_1E)(η_1m/φ̈_m)"
    equation: "Appendix A (2)"
  - id: P9
    kind: pot
    number: 9
    input: beta
    setting: 0.607
    definition: "F/I X_E (β_m/φ̈_m)"
    equation: "Appendix A (2)"
    note: "read F_s X_E/I; enters −F_s X_E/I β"
  - id: P10
    kind: pot
    number: 10
    input: alpha_n
    setting: 0.471
    definition: "QF_1/I (α_m/φ̈_m)"
    equation: "Appendix A (2)"
    note: "enters +|QF_1/I| α: aerodynamically unstable vehicle (readings §5)"
  - id: P11
    kind: pot
    number: 11
    input: phidd
    setting: 0.100
    definition: "φ̈_m/φ̇_m"
    equation: "Appendix A (2)"
  - id: P12
    kind: pot
    number: 12
    input: phid_n
    setting: 0.100
    definition: "φ̇_m/φ_m"
    equation: "Appendix A (2)"

  # ===================== (3) engine gimbal and control ==========================
  # The summer adds +betad, +beta, -phi, +eta, -phid, +etad, -A1 and inverts:
  # its output is +betadd = -(m1/m2) betad - (1/m2) beta + (a0/m2)(phi - Y'1g eta)
  #                        + (a1/m2)(phid - Y'1g etad) + (g2/m2) A1.
  - id: betadd
    kind: summer
    inputs:
      - { from: P13, gain: 4 }
      - { from: P17, gain: 10 }
      - { from: P14, gain: 4 }
      - { from: P15, gain: 1 }
      - { from: P18, gain: 4 }
      - { from: P19, gain: 10 }
      - { from: P23, gain: 10 }
      - { from: P58, gain: 10 }
      - { from: P59, gain: 10 }
    variable: betadd
    max: 8.0
    units: "rad/s^2"
    definition: "+β̈/β̈_m"
    equation: "Appendix A (3)"
  - id: betad_n
    kind: integrator
    inputs:
      - { from: betadd, gain: 10 }
      - { from: betadd, gain: 10 }
      - { from: betadd, gain: 10 }
      - { from: betadd, gain: 10 }
    variable: betad
    max: 0.2
    units: "rad/s"
    definition: "−β̇/β̇_m"
    equation: "Appendix A (3)"
    note: "β̈_m/β̇_m = 8/0.2 = 40: four parallel ×10 inputs (no pot in the table). β̇_m read 0.2 (printed 0.02, readings §2; with 0.02 this amplifier would peak at 3.7 MU)"
  - id: betad
    kind: inverter
    inputs: [{ from: betad_n }]
    variable: betad
    max: 0.2
    units: "rad/s"
    definition: "+β̇/β̇_m"
    equation: "Appendix A (3)"
  - id: beta
    kind: integrator
    inputs:
      - { from: betad_n, gain: 10 }
    variable: beta
    max: 0.02
    units: "rad"
    definition: "+β/β_m"
    equation: "Appendix A (3)"
    note: "β̇_m/β_m = 10 on one ×10 input (no pot in the table)"
  - id: P13
    kind: pot
    number: 13
    input: betad
    setting: 0.292
    definition: "m_1/m_2 (β̇_m/β̈_m)"
    equation: "Appendix A (3)"
  - id: P14
    kind: pot
    number: 14
    input: phi_n
    setting: 0.160
    definition: "a_o/m_2 (φ_m/β̈_m)"
    equation: "Appendix A (3)"
  - id: P15
    kind: pot
    number: 15
    input: eta
    setting: 0.248
    definition: "a_o/m_2 Y'_1g (η_1m/β_m)"
    equation: "Appendix A (3)"
    note: "printed 0.242: pots 14, 15, 18, 19 cannot all hold ((14×19)/(15×18) = 1.025); the reading drops 15 and sets a0 Y'_1g/m2 = 512 × 0.03876 → 0.248 (readings §4). Ratio read η_1m/β̈_m"
  - id: P17
    kind: pot
    number: 17
    input: beta
    setting: 0.264
    definition: "1/m_2 (β_m/β̇_m)"
    equation: "Appendix A (3)"
    note: "ratio read β_m/β̈_m (eq (3))"
  - id: P18
    kind: pot
    number: 18
    input: phid_n
    setting: 0.358
    definition: "a_1/m_2 (φ̇_m/β̇_m)"
    equation: "Appendix A (3)"
    note: "ratio read φ̇_m/β̈_m"
  - id: P19
    kind: pot
    number: 19
    input: etad
    setting: 0.222
    definition: "−a_1/m_2 (Y'_1g)(η̈_1m/β̇_m)"
    equation: "Appendix A (3)"
    note: "ratio read η̇_1m/β̈_m; enters − (printed, and needed for a stable bending mode with pot 44)"
  - id: P23
    kind: pot
    number: 23
    input: A1_n
    setting: 0.514
    definition: "g_21/m_2 (A_1m/β̇_m)"
    equation: "Appendix A (3)"
    note: "ratio read A_1m/β̈_m; enters +g2/m2 A1, the sign of the main text's eq (1) row 4, its eq 3 and its a_ij (readings §5, §10); fed from −A_1. Appendix A eq (3) prints −g_21: variant appendix-signs"
  - id: P58
    kind: pot
    number: 58
    input: alpha_n
    setting: 0
    definition: "g_41/m_2 (α_m/β̈_m)"
    equation: "Appendix A (3)"
    note: "not in the report's table: the α feedback g4 of eq (3) (Figure 13), 0 at the nominal gains. Coefficient g4 × 1056 × 0.2/8 = 26.4 g4 on ×10: g4 = 0.379 × setting. Enters +g4/m2 α, the sign eq (3) prints (fed from −α; the other sign is in docs/results.md)"
  - id: P59
    kind: pot
    number: 59
    input: Yd_n
    setting: 0
    definition: "g_31/m_2 (Ẏ_m/β̈_m)"
    equation: "Appendix A (3)"
    note: "not in the report's table: the drift-rate feedback g3 of eq (3) (Figure 14), 0 at the nominal gains. Coefficient g3 × 1056 × 0.5/8 = 66 g3 on ×10: g3 = 0.1515 × setting. Enters +g3/m2 Ẏ, the sign eq (3) prints (fed from −Ẏ; docs/results.md)"

  # ====================== (4) lateral acceleration (accelerometer) ==============
  # The summer adds -Ydd, +eta, +Ad, +etadd, +A1, +phidd, +phi and inverts: its
  # output is +A1dd = wA^2 (Ydd - X_A phidd - g phi + Y1A etadd + g Y'1A eta)
  #                   - wA^2 A1 - 2 zA wA A1d, with Y1A < 0 and Y'1A < 0.
  - id: Add
    kind: summer
    inputs:
      - { from: P24, gain: 4 }
      - { from: P25, gain: 4 }
      - { from: P26, gain: 4 }
      - { from: P27, gain: 4 }
      - { from: P28, gain: 10 }
      - { from: P29, gain: 1 }
      - { from: P30, gain: 4 }
    variable: A1dd
    max: 500.0
    units: "m/s^4"
    definition: "+Ä_1/Ä_1m"
    equation: "Appendix A (4)"
    note: "max rescaled from the printed 400 m/s⁴: with 400 the 10 × impulse gives 455.8 m/s⁴ = 1.14 MU in IC and at t = 0+"
  - id: Ad_n
    kind: integrator
    inputs:
      - { from: Add, gain: 10 }
      - { from: Add, gain: 10 }
      - { from: Add, gain: 10 }
      - { from: Add, gain: 10 }
      - { from: Add, gain: 10 }
    variable: A1d
    max: 10.0
    units: "m/s^3"
    definition: "−Ȧ_1/Ȧ_1m"
    equation: "Appendix A (4)"
    note: "Ä_1m/Ȧ_1m = 500/10 = 50: five parallel ×10 inputs (40 = four with the printed 400)"
  - id: Ad
    kind: inverter
    inputs: [{ from: Ad_n }]
    variable: A1d
    max: 10.0
    units: "m/s^3"
    definition: "+Ȧ_1/Ȧ_1m"
    equation: "Appendix A (4)"
  - id: A1
    kind: integrator
    inputs:
      - { from: Ad_n, gain: 10 }
    variable: A1
    max: 1.0
    units: "m/s^2"
    definition: "+A_1/A_1m"
    equation: "Appendix A (4)"
    note: "Ȧ_1m/A_1m = 10 on one ×10 input"
  - id: A1_n
    kind: inverter
    inputs: [{ from: A1 }]
    variable: A1
    max: 1.0
    units: "m/s^2"
    definition: "−A_1/A_1m"
    equation: "Appendix A (3), (4)"
    note: "not in the report's diagram: a spare inverter, so pot 23 feeds +g2 A_1 into the inverting β̈ summer (readings §10)"
  - id: P24
    kind: pot
    number: 24
    input: Ydd_n
    setting: 0.4056
    definition: "ω_A1² Ÿ_m/Ä_1m"
    equation: "Appendix A (4)"
    note: "printed .338 at Ä_1m = 400 and Ÿ_m = 0.2; × 0.8 for Ä_1m = 500 and × 3/2 for Ÿ_m = 0.3"
  - id: P25
    kind: pot
    number: 25
    input: eta
    setting: 0.1464
    definition: "ω_A1² g Y'_1A1 (η̈_1m/Ä_1m)"
    equation: "Appendix A (4)"
    note: "printed .183 at Ä_1m = 400; × 0.8 for Ä_1m = 500. Ratio read η_1m/Ä_1m. Enters −ω_A² g |Y'_1A| η_1: the accelerometer's mode slope Y'_1A is negative in this reading (readings §10); fed from +η_1"
  - id: P26
    kind: pot
    number: 26
    input: Ad
    setting: 0.364
    definition: "2ζ_A1 ω_A1 Ȧ_1m/A_1m"
    equation: "Appendix A (4)"
    note: "printed .455 at Ä_1m = 400; × 0.8 for Ä_1m = 500. Denominator read Ä_1m"
  - id: P27
    kind: pot
    number: 27
    input: etadd
    setting: 0.588
    definition: "ω_A1² Y_1A1 (η̈_1m/Ä_1m)"
    equation: "Appendix A (4)"
    note: "printed .735 at Ä_1m = 400; × 0.8 for Ä_1m = 500. Enters −ω_A² |Y_1A| η̈_1: the mode displacement at the accelerometer Y_1A is negative in this reading (readings §10); fed from +η̈_1"
  - id: P28
    kind: pot
    number: 28
    input: A1
    setting: 0.5408
    definition: "ω_A1² (A_1m/A_1m)"
    equation: "Appendix A (4)"
    note: "printed .626, inconsistent with pots 24 and 26 (ω_A = 50.0 against 52.0); the reading's 0.676 (readings §4), × 0.8 for Ä_1m = 500. Ratio read A_1m/Ä_1m"
  - id: P29
    kind: pot
    number: 29
    input: phidd
    setting: 0
    definition: "ω_A1² X_A1 (φ̈_m/Ä_1m)"
    equation: "Appendix A (4)"
    note: "printed 0: X_A = 0, accelerometer at the c.g. (Figures 6, 7: X_A = −5 m, 0.338 × 0.8 on ×1)"
  - id: P30
    kind: pot
    number: 30
    input: phi
    setting: 0.2848
    definition: "ω_A1² X_A1 (φ̈_m/Ä_1m)"
    equation: "Appendix A (4)"
    note: "definition printed as a copy of pot 29; read ω_A² g φ_m/Ä_1m, the −gφ term (readings §3). Printed . 356 at Ä_1m = 400; × 0.8 for Ä_1m = 500"

  # ====================== (6) rigid-body bending moment =========================
  - id: BM
    kind: summer
    inputs:
      - { from: P31, gain: 4 }
      - { from: P32, gain: 1 }
    variable: BR
    max: 2.0e7
    units: "N*m"
    definition: "+BM_R/BM_Rm"
    equation: "Appendix A (6)"
  - id: BM_n
    kind: inverter
    inputs: [{ from: BM }]
    variable: BR
    max: 2.0e7
    units: "N*m"
    definition: "−BM_R/BM_Rm"
    equation: "Appendix A (9)"
    note: "the squarer's second input"
  - id: P31
    kind: pot
    number: 31
    input: alpha_n
    setting: 0.288
    definition: "M'_α (α_m/BM_m)"
    equation: "Appendix A (6)"
  - id: P32
    kind: pot
    number: 32
    input: beta
    setting: 0.304
    definition: "M'_β (β_m/BM_m)"
    equation: "Appendix A (6)"
    note: "printed −0.304: the magnitude here, the minus by the wiring (+β into the inverting BM summer)"

  # ========================== (7) first bending mode ============================
  # The summer adds -etad, -eta, -alpha, +beta and inverts: its output is -etadd
  # (D1 < 0: the alpha term enters -|QD1/M_B1| alpha).
  - id: etadd_n
    kind: summer
    inputs:
      - { from: P41, gain: 1 }
      - { from: P42, gain: 4 }
      - { from: P43, gain: 1 }
      - { from: P44, gain: 1 }
    variable: eta1dd
    max: 1.6
    units: "m/s^2"
    definition: "−η̈_1/η̈_1m"
    equation: "Appendix A (7)"
  - id: etadd
    kind: inverter
    inputs: [{ from: etadd_n }]
    variable: eta1dd
    max: 1.6
    units: "m/s^2"
    definition: "+η̈_1/η̈_1m"
    equation: "Appendix A (4), (7)"
    note: "not in the report's diagram: a spare inverter, so pot 27 can feed −ω_A² |Y_1A| η̈_1 (readings §10)"
  - id: etad
    kind: integrator
    inputs:
      - { from: P39, gain: 10 }
    variable: eta1d
    max: 0.4
    units: "m/s"
    definition: "+η̇_1/η̇_1m"
    equation: "Appendix A (7)"
  - id: etad_n
    kind: inverter
    inputs: [{ from: etad }]
    variable: eta1d
    max: 0.4
    units: "m/s"
    definition: "−η̇_1/η̇_1m"
    equation: "Appendix A (7)"
  - id: eta_n
    kind: integrator
    inputs:
      - { from: P40, gain: 10 }
    variable: eta1
    max: 0.1
    units: "m"
    definition: "−η_1/η_1m"
    equation: "Appendix A (7)"
  - id: eta
    kind: inverter
    inputs: [{ from: eta_n }]
    variable: eta1
    max: 0.1
    units: "m"
    definition: "+η_1/η_1m"
    equation: "Appendix A (7)"
  - id: P39
    kind: pot
    number: 39
    input: etadd_n
    setting: 0.400
    definition: "η̇_1m/η̇_1m"
    equation: "Appendix A (7)"
    note: "read η̈_1m/η̇_1m = 4; printed gain 1 read ×10 (readings §1)"
  - id: P40
    kind: pot
    number: 40
    input: etad
    setting: 0.400
    definition: "η̇_1m/η_1m"
    equation: "Appendix A (7)"
    note: "printed gain 1 read ×10 (readings §1)"
  - id: P41
    kind: pot
    number: 41
    input: etad_n
    setting: 0.0167
    definition: "2ζ_B1 W_B1 η̇_1m/η̈_1m"
    equation: "Appendix A (7)"
  - id: P42
    kind: pot
    number: 42
    input: eta_n
    setting: 0.700
    definition: "ω_B1² (η_1m/η̇_1m)"
    equation: "Appendix A (7)"
    note: "denominator read η̈_1m"
  - id: P43
    kind: pot
    number: 43
    input: alpha_n
    setting: 0.545
    definition: "(QD_1/M_B1)(α_m/η̈_1m)"
    equation: "Appendix A (7)"
    note: "enters −|QD_1/M_B1| α: the generalized aerodynamic force D_1 of mode 1 is negative in this reading (readings §10); fed from −α"
  - id: P44
    kind: pot
    number: 44
    input: beta
    setting: 0.302
    definition: "F_s1 Y_E/M_B1 β_m/η̈_1m"
    equation: "Appendix A (7)"

  # ==================== (8), (9) mean squared drift and moment ==================
  # Squarers take +x and -x (as a quarter-square multiplier would), so the
  # integrators, which invert, give a positive mean square.
  - id: Ydsq_n
    kind: multiplier
    inputs: [{ from: Yd }, { from: Yd_n }]
    variable: "Yd^2"
    max: 0.25
    units: "m^2/s^2"
    definition: "−Ẏ²/Ẏ_m²"
    equation: "Appendix A (8)"
  - id: msYd
    kind: integrator
    inputs:
      - { from: P49, gain: 1 }
    variable: "sigmaYd^2"
    max: 1.0
    units: "m^2/s^2"
    definition: "+σ²_Ẏ/σ²_Ẏm"
    equation: "Appendix A (8)"
    note: "σ_Ẏm = 1.0 m/s implied by pot 49 (readings §3). Reads 0.314 ∫Ẏ² dt of the 10 × response = 10 × the variance"
  - id: P49
    kind: pot
    number: 49
    input: Ydsq_n
    setting: 0.0785
    definition: "3.14 Ẏ_m²/σ² Ẏ_m"
    equation: "Appendix A (8)"
    note: "read (3.14/10) Ẏ_m²/σ²_Ẏm as in eq (8); gain blank, read ×1"
  - id: BMsq_n
    kind: multiplier
    inputs: [{ from: BM }, { from: BM_n }]
    variable: "BR^2"
    max: 4.0e14
    units: "(N*m)^2"
    definition: "−BM_R²/BM_Rm²"
    equation: "Appendix A (9)"
  - id: msBM
    kind: integrator
    inputs:
      - { from: P50, gain: 1 }
    variable: "sigmaBR^2"
    max: 4.0e14
    units: "(N*m)^2"
    definition: "+σ²_BM/σ²_BMm"
    equation: "Appendix A (9)"
    note: "σ_BMm = BM_Rm = 2e7 N·m implied by pot 50. With the report's scaling this output stays near 0.3 % of reference in Figure 5's run (docs/er1193.md)"
  - id: P50
    kind: pot
    number: 50
    input: BMsq_n
    setting: 0.314
    definition: "(3.14/10) BM_m²/σ² BM_m"
    equation: "Appendix A (9)"
    note: "gain blank, read ×1"
recorder:
  # Chart scales set like a recorder's attenuators for the 10 x impulse run
  # (each lane spans five divisions either side of zero): every peak of this
  # reading's run within 2-4 divisions (Ẏ 0.076 m/s, β 7.6e-3 rad).
  channels:
    - { signal: BM, label: "BM", per_division: 1.0e6 }
    - { signal: alpha, label: "alpha", per_division: 0.01 }
    - { signal: Yd, label: "Yd", per_division: 0.02 }
    - { signal: beta, label: "beta", per_division: 0.002 }
    - { signal: phi, label: "phi", per_division: 0.0005 }
    - { signal: Vw, label: "V_w", per_division: 4.0 }
    - { signal: msYd, label: "sigma^2 Yd (x10)", per_division: 0.0005 }
    - { signal: msBM, label: "sigma^2 BM (x10)", per_division: 2.0e11 }
run:
  method: dopri5
  rtol: 1.0e-9
  atol: 1.0e-12
  sample: 0.01
  modes:
    - { mode: ic, duration: 0 }
    - { mode: op, duration: 10 }

# ================================ variants =====================================
# Named overlays of this board (anacomp variants patchboards/er1193-fig16.yaml;
# every command takes --variant NAME; docs/patch-format.md, "Variants").
variants:
  - name: appendix-signs
    description: >-
      The earlier reading (docs/er1193-readings.md §5): the accelerometer feedback
      with Appendix A eq (3)'s −g21 A1, and every mode-shape value and D_1 taken
      positive, so pots 25, 27 and 43 enter with the signs eqs (4) and (7) print.
      It satisfies 12 of the 24 claims; the drift does not return within 10 s
      (Ẏ(10 s) is 99 % of its peak) and accelerometer feedback raises both 3σ BM
      and 3σ Ẏ.
    change:
      - id: P23
        input: A1
        note: "ratio read A_1m/β̈_m; enters −g2/m2 A1 (Appendix A eq (3)); variant appendix-signs"
      - id: P25
        input: eta_n
        note: "printed .183 at Ä_1m = 400; × 0.8 for Ä_1m = 500. Enters +ω_A² g Y'_1A η_1 (Y'_1A > 0); variant appendix-signs"
      - id: P27
        input: etadd_n
        note: "printed .735 at Ä_1m = 400; × 0.8 for Ä_1m = 500. Enters +ω_A² Y_1A η̈_1 (Y_1A > 0); variant appendix-signs"
      - id: P43
        input: alpha
        note: "enters +QD_1/M_B1 α (D_1 > 0); variant appendix-signs"
    remove: [A1_n, etadd]
    recorder:
      # This reading's drift is five times larger (Ẏ 0.35 m/s at 9 s).
      channels:
        - { signal: BM, label: "BM", per_division: 1.0e6 }
        - { signal: alpha, label: "alpha", per_division: 0.01 }
        - { signal: Yd, label: "Yd", per_division: 0.1 }
        - { signal: beta, label: "beta", per_division: 0.001 }
        - { signal: phi, label: "phi", per_division: 0.0005 }
        - { signal: Vw, label: "V_w", per_division: 4.0 }
        - { signal: msYd, label: "sigma^2 Yd (x10)", per_division: 0.05 }
        - { signal: msBM, label: "sigma^2 BM (x10)", per_division: 4.0e11 }
  - name: d1-as-printed
    description: >-
      The runner-up reading of the joint search (docs/er1193-readings.md §10): +g2 A1
      and the accelerometer's mode displacement and slope negative as in the default,
      but the aerodynamic generalized force D_1 positive, so pot 43 enters +QD_1/M_B1 α
      as eq (7) prints it. It satisfies 16 of the 24 claims: the printed max values
      fit every run (Ä_1 at t = 0+ is 0.59 of the printed 400 m/s⁴), but the bending
      mode carries 31 % of σ²_BM and accelerometer feedback raises 3σ BM by 4.6 %.
    change:
      - id: P43
        input: alpha
        note: "enters +QD_1/M_B1 α (D_1 > 0, as eq (7) prints); variant d1-as-printed"
  - name: XA-5
    description: >-
      The accelerometer 5 m forward of the c.g., X_A = −5 m, as the captions of
      Figures 6 and 7 have it (the pot table prints pot 29 = 0, X_A = 0). A pot
      cannot go negative, so an operator dials X_A < 0 by feeding pot 29 from −φ̈
      through a spare inverter; 5/18.49 = 0.2704 on ×1 at Ä_1m = 500 m/s⁴.
    change:
      - id: P29
        input: phidd_n
        setting: 0.2704
        note: "X_A = −5 m (Figures 6, 7): 5/18.49 = 0.2704 on ×1 (the readings' 0.338 × 0.8), fed from −φ̈ for the negative X_A; the table prints 0 (X_A = 0)"
    add:
      - id: phidd_n
        kind: inverter
        inputs:
          - { from: phidd, gain: 1 }
        variable: phidd
        max: 0.01
        units: "rad/s^2"
        definition: "−φ̈/φ̈_m"
        equation: "Appendix A (4), X_A < 0"
        note: "not in the report's diagram: patched so pot 29 can give X_A = −5 m"
  - name: L1000
    description: >-
      The L = 1000 m, σ = 2.5 m/s Press filter in place of L = 304 m, σ = 1.414 m/s:
      the second turbulence case of Figures 9 and 15. The filter stage is
      patchboards/press-filter-L1000.yaml's (V̇_wm 20 m/s², ∫V_w max 25 m,
      ∫V* max 20, V_wm 100 m/s); the vehicle is unchanged.
    title: "ER-1193 Figure 16 with the L = 1000 m, sigma = 2.5 m/s filter: Saturn V at t = 80 s, response to the filtered 10 x unit impulse (Figures 9, 15)"
    recorder:
      # The longer gust doubles the drift (Ẏ 0.14 m/s) and its mean square.
      channels:
        - { signal: BM, label: "BM", per_division: 1.0e6 }
        - { signal: alpha, label: "alpha", per_division: 0.01 }
        - { signal: Yd, label: "Yd", per_division: 0.05 }
        - { signal: beta, label: "beta", per_division: 0.002 }
        - { signal: phi, label: "phi", per_division: 0.001 }
        - { signal: Vw, label: "V_w", per_division: 4.0 }
        - { signal: msYd, label: "sigma^2 Yd (x10)", per_division: 0.002 }
        - { signal: msBM, label: "sigma^2 BM (x10)", per_division: 4.0e11 }
    change:
      - id: P57
        setting: 0.017701307697799307
        note: "not in the report's table: the white noise's direct path √3K/τ into V_w (C4/100), L = 1000"
      - id: Vwd
        max: 20.0
        note: "L = 1000: printed max 5.25 m/s² would overload 2.5 × at t = 0+"
      - id: Vw_n
        ic: -0.17701307697799307
        note: "IC −C4 × 10/V_wm = −17.701 m/s: the δ's direct path through C4 (L = 1000)"
      - id: intVw
        inputs:
          - { from: Vw_n, gain: 4 }
        max: 25.0
        note: "time scale V_wm/∫V_w max = 100/25 = 4: one ×4 input, no pot. Printed max 190 m would peak at 11 %"
      - id: P52
        setting: 0.525
        definition: "C1 (V_wm/V̇_wm) = (2/τ)(100/20)"
        note: "not in the report's table. 5.25 = 0.525 × 10 (L = 1000); 20.0 with the printed max values"
      - id: P53
        setting: 0.34453125
        definition: "C2 (∫V_w max/V̇_wm) = (1/τ²)(25/20)"
        note: "not in the report's table (L = 1000); 9.97 with the printed max values"
      - id: P54
        setting: 0.5365423751274733
        definition: "C3 (∫V* max/V̇_wm) = (K/τ²)(20/20)"
        note: "not in the report's table (L = 1000)"
      - id: P55
        setting: 0.2
        definition: "V̇_wm/V_wm = 20/100"
        note: "not in the report's table; time scale of the V̇_w → V_w integrator (L = 1000)"
