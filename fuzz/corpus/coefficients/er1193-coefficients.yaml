# ER-1193 Saturn V model at t = 80 s (max q): the physical coefficients behind the pot table.
#
# Reading convention (confirmed by the time-scale pots 6, 11, 12, 39, 40):
#     setting x gain = coefficient x ratio of max values
#  => coefficient = setting x gain / ratio.
# Max values: er1193-max-values.yaml (betad_m read as 0.2 rad/s).
# Pots and their definitions: er1193-pots.yaml.
#
# `coefficients` are the symbols the pot definitions use. The reverse pass
# (anacomp_scaling::reverse) solves for exactly these. The values below are
# the reverse-pass values rounded to 4-5 significant figures. Where a round
# design value lies inside every printed tolerance it is preferred
# (omega_A = 52.0, zeta_A = 0.700, zeta_B = 0.0050). The forward pass on these
# values reproduces every `ok` pot of the sheet; the crate's tests check that.
# Values are magnitudes: the sign of each term is on its pot (sign,
# sign_reason).
#
# Fields: symbol, value, units, tex, meaning, pots (the pots it comes from),
# arithmetic (one line per pot: setting x gain = coefficient x ratio),
# consistency (only where two pots, or a pot and a statement, meet).
#
# `derived` lists quantities computed from the coefficients, for readers and
# for the models: gimbal frequency and damping, the coefficient groups exactly
# as the pots see them, and the weighting-filter and mean-square constants.
# `checks` compares against values the report states in its text and figures.

source: "ER-1193 (1965), Appendix A pot table + MAXIMUM VALUES; main text (Figure 3, Figure 5 text)"
epoch: "t = 80 s, constant coefficients (assumption 1), one bending mode, V = 525 m/s (Figure 3)"

coefficients:
  # ------------------------------ translation -----------------------------
  - symbol: g
    tex: 'g = (F-X)/m'
    value: 21.09
    units: m/s^2
    meaning: "Longitudinal acceleration of the vehicle (List of Symbols), the (F-X)/m of Equation 1."
    pots: [1, 30]
    arithmetic:
      - "pot 1: 0.264 x 4 = 1.056 = g x phi_m/Ydd_m = g x 0.01/0.2 => g = 21.12 (print allows 21.08 .. 21.16)"
      - "pot 30: 0.356 x 4 = 1.424 = omega_A^2 g x phi_m/A1dd_m = 2704 g x 2.5e-5 => g = 21.07 (21.04 .. 21.09 with omega_A^2 = 2704)"
    consistency: >-
      The two pots are independent measurements of g: pot 30 goes through the
      accelerometer scaling (A1dd_m = 400, omega_A from pot 24). Both prints
      hold for g in [21.08, 21.09]; 21.09 is used. That is about 2.15 g0,
      plausible for a Saturn V at 80 s.

  - symbol: Y1pE
    tex: "Y'_{1E}"
    value: 0.05045
    units: 1/m
    meaning: "Slope of bending mode 1 at the gimbal (per unit of the generalized coordinate eta1, in m)."
    pots: [2]
    arithmetic:
      - "pot 2: 0.532 x 1 = g Y'_1E x eta1_m/Ydd_m = g Y'_1E x 0.5 => g Y'_1E = 1.064 => Y'_1E = 1.064/21.09 = 0.05045"

  - symbol: Fs_over_m
    tex: 'F_s/m'
    value: 17.72
    units: m/s^2/rad
    meaning: "Swivel-engine thrust over vehicle mass."
    pots: [4]
    arithmetic:
      - "pot 4: 0.443 x 4 = 1.772 = Fs/m x beta_m/Ydd_m = Fs/m x 0.1 => 17.72"
    consistency: "Fs/g = 0.84 of (F-X): four swivelling F-1s out of five, less drag. Plausible."

  - symbol: QF0_over_m
    tex: 'QF_0/m'
    value: 3.700
    units: m/s^2/rad
    meaning: "Aerodynamic normal-force slope over mass."
    pots: [5]
    arithmetic:
      - "pot 5: 0.370 x 10 = 3.70 = QF0/m x alpha_m/Ydd_m = QF0/m x 1 => 3.70"

  # -------------------------------- rotation ------------------------------
  - symbol: FX_bend_over_I
    tex: '\frac{F-X}{I}(X_E Y''_{1E} - Y_{1E})'
    value: 0.02440
    units: rad/(m*s^2)
    meaning: "Pitch acceleration per metre of eta1 from the thrust line bent by mode 1."
    pots: [7]
    arithmetic:
      - "pot 7: 0.244 x 1 = coef x eta1_m/phidd_m = coef x 10 => 0.0244"

  - symbol: FsXE_over_I
    tex: 'F_s X_E/I'
    value: 1.214
    units: 1/s^2
    meaning: "Control moment per radian of swivel (control effectiveness)."
    pots: [9]
    arithmetic:
      - "pot 9: 0.607 x 4 = 2.428 = Fs X_E/I x beta_m/phidd_m = coef x 2 => 1.214"

  - symbol: QF1_over_I
    tex: '|QF_1/I|'
    value: 0.09420
    units: 1/s^2
    meaning: "Aerodynamic moment slope (magnitude). Unstable: the term enters as +0.0942 alpha (pot 10 sign)."
    pots: [10]
    arithmetic:
      - "pot 10: 0.471 x 4 = 1.884 = QF1/I x alpha_m/phidd_m = coef x 20 => 0.0942"

  # ------------------------------ gimbal + control -------------------------
  - symbol: m2
    tex: 'm_2'
    value: 9.4697e-4
    units: s^2
    meaning: "Gimbal inertia coefficient: m2 betadd + m1 betad + beta = a0 phi + a1 phid - g2 A1 + ..."
    pots: [17]
    arithmetic:
      - "pot 17: 0.264 x 10 = 2.64 = (1/m2) x beta_m/betadd_m = (1/m2) x 0.0025 => 1/m2 = 1056 1/s^2 => m2 = 9.4697e-4 s^2"

  - symbol: m1
    tex: 'm_1'
    value: 4.4242e-2
    units: s
    meaning: "Gimbal damping coefficient."
    pots: [13]
    arithmetic:
      - "pot 13: 0.292 x 4 = 1.168 = (m1/m2) x betad_m/betadd_m = (m1/m2) x 0.2/8 => m1/m2 = 46.72 1/s => m1 = 46.72 x 9.4697e-4 = 0.044242 s"
    consistency: "Needs betad_m = 0.2 rad/s. The printed 0.02 would give m1/m2 = 467 and zeta_g = 7.2."

  - symbol: a0
    tex: 'a_0'
    value: 0.48485
    units: rad/rad
    meaning: "Attitude gain of the attitude control system."
    pots: [14]
    arithmetic:
      - "pot 14: 0.160 x 4 = 0.64 = (a0/m2) x phi_m/betadd_m = (a0/m2) x 0.00125 => a0/m2 = 512 => a0 = 512/1056 = 0.4848"
    consistency: >-
      Stated a0 = .48 (Figure 5 text): +1.0 %, within the two printed digits.
      See `checks`, and pot 15 in the pot sheet for the 14/15/18/19
      inconsistency.

  - symbol: a1
    tex: 'a_1'
    value: 1.08485
    units: s
    meaning: "Rate gain of the attitude control system."
    pots: [18]
    arithmetic:
      - "pot 18: 0.358 x 4 = 1.432 = (a1/m2) x phid_m/betadd_m = (a1/m2) x 0.00125 => a1/m2 = 1145.6 => a1 = 1145.6/1056 = 1.0848"
    consistency: "Stated a1 = 1.1: -1.4 %, within the two printed digits."

  - symbol: Y1pg
    tex: "Y'_{1g}"
    value: 0.038757
    units: 1/m
    meaning: "Slope of bending mode 1 at the attitude/rate gyro."
    pots: [19]
    arithmetic:
      - "pot 19: 0.222 x 10 = 2.22 = (a1/m2) Y'_1g x eta1d_m/betadd_m = (a1/m2) Y'_1g x 0.05 => (a1/m2) Y'_1g = 44.4 => Y'_1g = 44.4/1145.6 = 0.03876"
    consistency: >-
      Pot 15 (left out, inconsistent) would give (a0/m2) Y'_1g = 0.242/0.0125 =
      19.36, so Y'_1g = 19.36/512 = 0.03781, 2.5 % lower. With this value pot 15
      should read 0.248.

  - symbol: g2
    tex: 'g_2'
    value: 0.038939
    units: rad/(m/s^2)
    meaning: "Accelerometer feedback gain (g21 in eq (3))."
    pots: [23]
    arithmetic:
      - "pot 23: 0.514 x 10 = 5.14 = (g2/m2) x A1_m/betadd_m = (g2/m2) x 0.125 => g2/m2 = 41.12 => g2 = 41.12/1056 = 0.03894"
    consistency: "Stated g2 = .039 (nominal, Figure 5 text; Figure 6 curve .039): -0.2 %."

  # ------------------------------ angle of attack -------------------------
  - symbol: V
    tex: 'V'
    value: 526.32
    units: m/s
    meaning: "Vehicle velocity."
    pots: [21]
    arithmetic:
      - "pot 21: 0.00475 x 1 = (1/V) x Yd_m/alpha_m = (1/V) x 2.5 => 1/V = 0.0019 s/m => V = 526.3 m/s (print allows 525.7 .. 526.9)"
    consistency: >-
      Figure 3 says 525 m/s, and 1/525 = 0.001905 rounds to 0.0019, which is
      what pot 21 holds. The designer evidently used 1/V = 0.0019. Pot 22
      (left out, inconsistent) would give V = 538 m/s.

  # ------------------------------ accelerometer ---------------------------
  - symbol: omega_A
    tex: '\omega_{A_1}'
    value: 52.00
    units: rad/s
    meaning: "Accelerometer natural frequency (8.28 Hz)."
    pots: [24, 25, 26, 27, 30]
    arithmetic:
      - "pot 24: 0.338 x 4 = 1.352 = omega_A^2 x Ydd_m/A1dd_m = omega_A^2 x 0.0005 => omega_A^2 = 2704 => omega_A = 52.00 (51.96 .. 52.04)"
    consistency: >-
      Pot 28 (left out, inconsistent) would give omega_A^2 = 0.626 x 10 x 400 =
      2504 (50.04 rad/s). Pot 26 with 52.0 gives zeta_A = 0.700 exactly, and
      pot 30 with 52.0 gives g in agreement with pot 1. The reverse pass puts
      omega_A at 51.98, inside the same tolerance.

  - symbol: zeta_A
    tex: '\zeta_{A_1}'
    value: 0.700
    units: "1"
    meaning: "Accelerometer damping ratio."
    pots: [26]
    arithmetic:
      - "pot 26: 0.455 x 4 = 1.82 = 2 zeta_A omega_A x A1d_m/A1dd_m = 2 zeta_A omega_A x 0.025 => 2 zeta_A omega_A = 72.8 => zeta_A = 72.8/104 = 0.700"

  - symbol: Y1A
    tex: 'Y_{1A_1}'
    value: 0.27182
    units: "1"
    meaning: "Displacement of bending mode 1 at the accelerometer."
    pots: [27]
    arithmetic:
      - "pot 27: 0.735 x 4 = 2.94 = omega_A^2 Y_1A x eta1dd_m/A1dd_m = omega_A^2 Y_1A x 0.004 => omega_A^2 Y_1A = 735 => Y_1A = 735/2704 = 0.2718"

  - symbol: Y1pA
    tex: "Y'_{1A_1}"
    value: 0.051344
    units: 1/m
    meaning: "Slope of bending mode 1 at the accelerometer."
    pots: [25]
    arithmetic:
      - "pot 25: 0.183 x 4 = 0.732 = omega_A^2 g Y'_1A x eta1_m/A1dd_m = omega_A^2 g Y'_1A x 2.5e-4 => omega_A^2 g Y'_1A = 2928 => Y'_1A = 2928/(2704 x 21.09) = 0.05134"
    consistency: "Read with eta1_m, not the printed eta1dd_m (see pot 25); comparable with Y'_1E = 0.0504."

  - symbol: X_A
    tex: 'X_{A_1}'
    value: 0.0
    units: m
    meaning: "Accelerometer station from the c.g. (positive aft)."
    pots: [29]
    arithmetic:
      - "pot 29: 0 x 1 = omega_A^2 X_A x phidd_m/A1dd_m => X_A = 0 (Figures 6/7 runs: X_A = -5 m, pot 29 = 0.338 on x1)"

  # ------------------------------ bending moment --------------------------
  - symbol: M_alpha
    tex: "M'_\\alpha"
    value: 1.152e8
    units: N*m/rad
    meaning: "Rigid-body bending moment per radian of angle of attack (load station)."
    pots: [31]
    arithmetic:
      - "pot 31: 0.288 x 4 = 1.152 = M'_alpha x alpha_m/BR_m = M'_alpha x 1e-8 => 1.152e8"

  - symbol: M_beta
    tex: "|M'_\\beta|"
    value: 3.040e8
    units: N*m/rad
    meaning: "Rigid-body bending moment per radian of swivel (magnitude; printed negative, sign on pot 32)."
    pots: [32]
    arithmetic:
      - "pot 32: |-0.304| x 1 = M'_beta x beta_m/BR_m = M'_beta x 1e-9 => 3.04e8"

  # ------------------------------ bending mode 1 --------------------------
  - symbol: omega_B
    tex: '\omega_{B_1}'
    value: 6.6933
    units: rad/s
    meaning: "First bending mode frequency (1.065 Hz)."
    pots: [41, 42]
    arithmetic:
      - "pot 42: 0.700 x 4 = 2.8 = omega_B^2 x eta1_m/eta1dd_m = omega_B^2 x 0.0625 => omega_B^2 = 44.8 => omega_B = 6.693"

  - symbol: zeta_B
    tex: '\zeta_{B_1}'
    value: 0.0050
    units: "1"
    meaning: "First bending mode damping ratio."
    pots: [41]
    arithmetic:
      - "pot 41: 0.0167 x 1 = 2 zeta_B omega_B x eta1d_m/eta1dd_m = 2 zeta_B omega_B x 0.25 => 2 zeta_B omega_B = 0.0668 => zeta_B = 0.0668/13.387 = 0.00499"
    consistency: "0.005 is the customary structural damping and prints as 0.0167; the fit gives 0.00499."

  - symbol: QD1_over_MB1
    tex: 'QD_1/M_{B_1}'
    value: 4.360
    units: m/s^2/rad
    meaning: "Generalized aerodynamic force on mode 1 per radian of alpha, over generalized mass."
    pots: [43]
    arithmetic:
      - "pot 43: 0.545 x 1 = coef x alpha_m/eta1dd_m = coef x 0.125 => 4.36"

  - symbol: FsY1E_over_MB1
    tex: 'F_s Y_{1E}/M_{B_1}'
    value: 24.16
    units: m/s^2/rad
    meaning: "Generalized swivel-thrust force on mode 1 per radian, over generalized mass."
    pots: [44]
    arithmetic:
      - "pot 44: 0.302 x 1 = coef x beta_m/eta1dd_m = coef x 0.0125 => 24.16"

derived:
  # ---- the pot-level groups, exactly as the pots see them -----------------
  - { symbol: inv_m2, value: 1056.0, units: 1/s^2, formula: "1/m2", arithmetic: "pot 17" }
  - { symbol: m1_over_m2, value: 46.72, units: 1/s, formula: "m1/m2", arithmetic: "pot 13" }
  - { symbol: a0_over_m2, value: 512.0, units: 1/s^2, formula: "a0/m2", arithmetic: "pot 14" }
  - { symbol: a1_over_m2, value: 1145.6, units: 1/s, formula: "a1/m2", arithmetic: "pot 18" }
  - { symbol: a0_Y1pg_over_m2, value: 19.843, units: 1/(m*s^2), formula: "a0*Y1pg/m2", arithmetic: "512 x 0.038757; pot 15 as printed says 19.36" }
  - { symbol: a1_Y1pg_over_m2, value: 44.4, units: 1/(m*s), formula: "a1*Y1pg/m2", arithmetic: "pot 19" }
  - { symbol: g2_over_m2, value: 41.12, units: rad/m, formula: "g2/m2", arithmetic: "pot 23" }
  - { symbol: inv_V, value: 0.0019, units: s/m, formula: "1/V", arithmetic: "pot 21" }
  - { symbol: g_Y1pE, value: 1.064, units: 1/s^2, formula: "g*Y1pE", arithmetic: "pot 2" }
  - { symbol: omega_A2, value: 2704.0, units: 1/s^2, formula: "omega_A^2", arithmetic: "pot 24" }
  - { symbol: omega_B2, value: 44.8, units: 1/s^2, formula: "omega_B^2", arithmetic: "pot 42" }

  # ---- gimbal servo ---------------------------------------------------------
  - symbol: omega_g
    value: 32.496
    units: rad/s
    formula: "1/sqrt(m2)"
    arithmetic: "sqrt(1056) = 32.50 rad/s (5.17 Hz)"
  - symbol: zeta_g
    value: 0.7189
    units: "1"
    formula: "m1/(2*sqrt(m2))"
    arithmetic: "46.72/(2 x 32.496) = 0.719"
    note: "With the printed betad_m = 0.02 this would be 7.19 (see the max-value sheet)."
  - symbol: load_relief_factor
    value: 0.3100
    units: "1"
    formula: "1 - g2*Fs_over_m"
    arithmetic: "1 - 0.03894 x 17.72 = 0.310"
    note: "The 1 - Fs g2/m of the main text's a41..a63, for anyone checking the adjoint matrix."

  # ---- frequencies ---------------------------------------------------------
  - { symbol: f_A, value: 8.276, units: Hz, formula: "omega_A/(2 pi)" }
  - { symbol: f_B1, value: 1.0653, units: Hz, formula: "omega_B/(2 pi)" }

  # ---- weighting filter, eq (10) (no pots printed) ------------------------
  # From the main text: Vw/I = K (1 + sqrt(3) T s)/(1 + T s)^2, T = L/V,
  # K = sigma sqrt(L/(pi V)). Then dVw/dt = -C1 Vw - C2 int Vw + C3 int I + C4 I
  # with C1 = 2/T, C2 = 1/T^2, C3 = K/T^2, C4 = sqrt(3) K/T. V = 525 m/s (Figure 3).
  - { symbol: T_L304, value: 0.57905, units: s, formula: "L/V", arithmetic: "304/525" }
  - { symbol: K_L304, value: 0.60706, units: m/s^0.5, formula: "sigma*sqrt(L/(pi*V))", arithmetic: "1.414 x sqrt(304/(pi x 525))" }
  - { symbol: C1_L304, value: 3.4539, units: 1/s, formula: "2/T" }
  - { symbol: C2_L304, value: 2.9824, units: 1/s^2, formula: "1/T^2" }
  - { symbol: C3_L304, value: 1.8105, units: "m/s^3 per unit int V*", formula: "K/T^2" }
  - { symbol: C4_L304, value: 1.8158, units: "m/s^2 per unit V*", formula: "sqrt(3)*K/T" }
  - { symbol: T_L1000, value: 1.90476, units: s, formula: "L/V", arithmetic: "1000/525" }
  - { symbol: K_L1000, value: 1.94664, units: m/s^0.5, formula: "sigma*sqrt(L/(pi*V))", arithmetic: "2.5 x sqrt(1000/(pi x 525))" }
  - symbol: C1_L1000
    value: 1.0500
    units: 1/s
    formula: "2/T"
    note: >-
      The filter max values fit L = 1000. intVw_m/Vw_m = 190/100 = 1.9 s =
      intVstar_m/Vstar_m, and T(L=1000) = 1.905 s. With Vwd_m = 5.25 the scaled
      C1 term C1 Vw_m/Vwd_m is 20.0 here and 65.8 for L = 304. No single x10
      input can set either, so eq (10) as printed cannot be patched. The patch
      will need new filter max values or a split input.
  - { symbol: C2_L1000, value: 0.27563, units: 1/s^2, formula: "1/T^2" }
  - { symbol: C3_L1000, value: 0.53654, units: "m/s^3 per unit int V*", formula: "K/T^2" }
  - { symbol: C4_L1000, value: 1.77013, units: "m/s^2 per unit V*", formula: "sqrt(3)*K/T" }
  # ---- mean-square integrators, eqs (8), (9) ------------------------------
  - symbol: ms_factor
    value: 0.314
    units: "1"
    formula: "3.14/10 (as printed in eqs (8) and (9))"
    note: >-
      The 3.14 undoes the 1/sqrt(pi) in K: the report factors the one-sided
      spectrum as H H* but its white noise has density 1/pi. The /10 is as
      printed; it is probably the machine's squarer scale (x y/10 on a 10-unit
      reference), but that cannot be checked.

checks:
  - quantity: a0
    stated: 0.48
    stated_tolerance: 0.005
    source: "Figure 5 text: 'a1 = 1.1, a0 = .48, g2 = .039, i.e., nominal values'"
    derived: 0.48485
    from: "pot 14 / pot 17: 512/1056"
    verdict: consistent
    note: "+1.0 %. Stated to two digits. Taking a0 = 0.48 exactly (the alternative reading) makes pot 14 read 0.158."
  - quantity: a1
    stated: 1.1
    stated_tolerance: 0.05
    source: "Figure 5 text"
    derived: 1.08485
    from: "pot 18 / pot 17: 1145.6/1056"
    verdict: consistent
    note: "-1.4 %. Taking a1 = 1.1 exactly makes pot 18 read 0.363."
  - quantity: a1/a0
    stated: 2.2917
    stated_tolerance: 0.13
    source: "1.1/.48 from the Figure 5 text; the tolerance spans 1.05..1.15 over .475..0.485"
    derived: 2.2375
    from: "pot 18 / pot 14"
    verdict: consistent
    note: >-
      Pots 19/15 give 44.4/19.36 = 2.2934, within 0.07 % of 1.1/0.48. The two
      pairs disagree with each other by 2.5 %, which is why pot 15 (or, in the
      alternative reading, pots 14 and 18) cannot round-trip.
  - quantity: g2
    stated: 0.039
    stated_tolerance: 0.0005
    source: "Figure 5 text; Figure 6 curve g2 = .039"
    derived: 0.038939
    from: "pot 23 / pot 17: 41.12/1056"
    verdict: consistent
    note: "-0.2 %."
  - quantity: V
    stated: 525.0
    stated_tolerance: 0.5
    source: "Figure 3: 'Vehicle Velocity = 525 M/Sec'"
    derived: 526.32
    from: "pot 21: 1/V = 0.00475/2.5 = 0.0019"
    verdict: inconsistent
    note: >-
      +0.25 %, outside the 3-digit statement but explained: 1/525 = 0.001905
      rounded to 0.0019 is exactly what pot 21 holds. The brief's
      0.5/(0.2 x 0.00475) = 526 m/s is the same number. Pot 22 (0.929) would
      give 538 m/s and is rejected.
  - quantity: V (pot 22)
    stated: 525.0
    stated_tolerance: 0.5
    source: "Figure 3"
    derived: 538.21
    from: "pot 22: 0.929 = (1/V)(100/0.2)"
    verdict: inconsistent
    note: "+2.5 %. Pot 22 is marked inconsistent and left out."
  - quantity: omega_A (pot 28)
    stated: 52.0
    stated_tolerance: 0.06
    source: "pot 24 (omega_A = 52.00 +/- 0.04); pot 26 then gives zeta_A = 0.700. Tolerance: both prints' half-units added."
    derived: 50.04
    from: "pot 28: sqrt(0.626 x 10 x 400)"
    verdict: inconsistent
    note: "Pot 28 is marked inconsistent (it should read 0.676) and left out."
  - quantity: g (pot 30)
    stated: 21.12
    stated_tolerance: 0.07
    source: "pot 1: 0.264 x 4/0.05 = 21.12 +/- 0.04. Tolerance: pot 1's +/-0.04 plus pot 30's +/-0.03 (at omega_A^2 = 2704)."
    derived: 21.065
    from: "pot 30 read as omega_A^2 g phi_m/A1dd_m: 1.424/(2704 x 2.5e-5)"
    verdict: consistent
    note: >-
      Both prints hold for g in [21.08, 21.09]; the reverse pass finds 21.095
      with omega_A = 51.98. This agreement is the evidence that pot 30 is the
      g-phi term of eq (4), not the omega_A^2 X_A term its printed definition
      repeats from pot 29.
