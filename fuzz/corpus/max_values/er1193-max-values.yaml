# ER-1193 (Hayes International, 29 Nov 1965), Appendix A, "MAXIMUM VALUES".
#
# One entry per printed line of the table, in the printed order (left column,
# then right column). A max value is the physical magnitude that one machine
# unit (the computer's reference voltage) stands for on that variable's
# amplifier: machine variable = physical variable / max value.
#
# Fields
#   symbol   ASCII name used by the pot sheet and the code.
#   tex      the symbol as printed (LaTeX from the OCR).
#   printed  value and units exactly as the OCR gives them (strings).
#   used     the number the scaling code uses, in `units`.
#   units    normalized SI spelling of the printed units.
#   reading  as_printed | corrected | reinterpreted
#            corrected:     `used` differs from the printed number.
#            reinterpreted: same number, but the symbol or units as printed
#                           are garbled and were read differently.
#   reason   required unless reading is as_printed: why, and which pots or
#            statements of the report decide it.
#   evidence optional: pots whose arithmetic confirms an as_printed value.
#
# `implied` lists max values the table does not print but the pot table needs
# (the mean-square integrators, pots 49 and 50). They are derived, never
# printed, so they carry a reason instead of a `printed` field.
#
# Nothing is silently corrected: the loader refuses an entry whose `used`
# differs from the printed number without a reason.

source: "ER-1193 Appendix A, MAXIMUM VALUES (OCR: /work/shared/seeds/000_0afc4c321ff37695.txt)"

values:
  # ---- left column -------------------------------------------------------
  - symbol: Ydd
    tex: '\ddot{Y}_m'
    printed: { value: "0.2", units: "m/sec^2" }
    used: 0.2
    units: m/s^2
    reading: as_printed
    evidence: "pot 6 (Ydd/Yd = 0.4 = 0.040 x 10); pots 1, 2, 4, 5, 24"

  - symbol: Yd
    tex: '\dot{Y}_m'
    printed: { value: "0.5", units: "m/sec" }
    used: 0.5
    units: m/s
    reading: as_printed
    evidence: "pot 6; pot 21 (1/V = 0.0019 s/m, V = 526 m/s, Figure 3 says 525)"

  - symbol: Y
    tex: 'Y_m'
    printed: { value: "20", units: "m" }
    used: 20.0
    units: m
    reading: as_printed
    evidence: "no pot in the table uses it (the Yd -> Y integrator is not listed)"

  - symbol: phidd
    tex: '\ddot{\phi}_m'
    printed: { value: "0.01", units: "rad/sec^2" }
    used: 0.01
    units: rad/s^2
    reading: as_printed
    evidence: "pot 11 (phidd/phid = 1 = 0.100 x 10); pots 7, 9, 10"

  - symbol: phid
    tex: '\dot{\phi}_m'
    printed: { value: "0.01", units: "rad/sec" }
    used: 0.01
    units: rad/s
    reading: as_printed
    evidence: "pots 11, 12, 18"

  - symbol: phi
    tex: '\phi_m'
    printed: { value: "0.01", units: "rad" }
    used: 0.01
    units: rad
    reading: as_printed
    evidence: "pot 12; pot 1 (g = 21.1 m/s^2) agrees with pot 30 (omega_A^2 g)"

  - symbol: betadd
    tex: '\ddot{\beta}_m'
    printed: { value: "8", units: "rad/sec^2" }
    used: 8.0
    units: rad/s^2
    reading: as_printed
    evidence: "pots 13-23; with it pot 23 gives g2 = 0.0389 (stated .039)"

  - symbol: betad
    tex: '\dot{\beta}_m'
    printed: { value: "0.02", units: "rad/sec" }
    used: 0.2
    units: rad/s
    reading: corrected
    reason: >-
      Pot 13 is (m1/m2)(betad_m/betadd_m) = 0.292 x 4 = 1.168. With the printed
      0.02 rad/s this gives m1/m2 = 467 1/s; with 1/m2 = 1056 1/s^2 from pot 17
      (omega_g = 32.5 rad/s) the gimbal damping ratio would be 7.2, an actuator
      with a 0.44 s lag, which contradicts the report's remark that "most of
      the oscillation evident in the gimbal angle time history is due to gimbal
      dynamics". With 0.2 rad/s, m1/m2 = 46.7 1/s and zeta_g = 0.72, a normal
      servo-actuator model. 0.2 also gives integrator ratios betadd/betad = 40
      and betad/beta = 10, the same pair as the accelerometer chain
      (A1dd/A1d = 40, A1d/A1 = 10), which looks like the designer's choice.
      The printed 0.02 repeats the beta_m line right below it, which is probably
      a copying slip. Pot 17 does not use betad: its printed ratio
      beta_m/betad_m has lost a dot. Scaled equation (3) has beta_m/betadd_m,
      and only that ratio gives a gimbal frequency
      (with beta_m/betad_m, 1/m2 would be 26.4 or 2.64 1/s^2).

  - symbol: beta
    tex: '\beta_m'
    printed: { value: "0.02", units: "rad" }
    used: 0.02
    units: rad
    reading: as_printed
    evidence: "pots 4, 9, 17, 32, 44"

  - symbol: A1dd
    tex: '\ddot{A}_{1m}'
    printed: { value: "400", units: "m/sec^4" }
    used: 400.0
    units: m/s^4
    reading: as_printed
    evidence: >-
      pots 24 and 26 give omega_A = 52.0 rad/s and zeta_A = 0.700 exactly; the
      units m/s^4 are right (A1 is an acceleration, so its second derivative is m/s^4)

  - symbol: A1d
    tex: '\dot{A}_{1m}'
    printed: { value: "10", units: "m/sec^3" }
    used: 10.0
    units: m/s^3
    reading: as_printed
    evidence: "pot 26 (2 zeta_A omega_A = 72.8 = 2 x 0.7 x 52)"

  - symbol: A1
    tex: 'A_{1m}'
    printed: { value: "1", units: "m/sec^2" }
    used: 1.0
    units: m/s^2
    reading: as_printed
    evidence: "pot 23 (g2 = 0.0389); pot 28"

  # ---- right column ------------------------------------------------------
  - symbol: alpha
    tex: '\alpha_m'
    printed: { value: "0.2", units: "rad" }
    used: 0.2
    units: rad
    reading: as_printed
    evidence: "pots 5, 10, 21, 31, 43"

  - symbol: Vw
    tex: 'V_{wm}'
    printed: { value: "100", units: "m/sec" }
    used: 100.0
    units: m/s
    reading: as_printed
    evidence: "pot 22 uses it; pot 22 is inconsistent with pot 21 (see the pot sheet)"

  - symbol: BR
    tex: 'B_{Rm}'
    printed: { value: "200 × 10^5", units: "Newtons-Meter" }
    used: 2.0e7
    units: N*m
    reading: as_printed
    evidence: >-
      200 x 10^5 = 2.0e7 N m. Pots 31 and 32 then give M'_alpha = 1.15e8 and
      M'_beta = 3.04e8 N m/rad. That is plausible: QF0/m = 3.70 m/s^2/rad with
      m of about 1.8e6 kg is a normal force of about 6.7e6 N/rad, on an arm of
      about 17 m. A 10^3 reading would make the moments 100 times too small.
      The pot table writes the same quantity as BM_m.

  - symbol: eta1
    tex: '\eta_{1m}'
    printed: { value: "0.1", units: "m" }
    used: 0.1
    units: m
    reading: as_printed
    evidence: "pot 40 (eta1d/eta1 = 4 = 0.400 x 10); pots 2, 7, 15, 42"

  - symbol: eta1d
    tex: '\dot{\eta}_{1m}'
    printed: { value: "0.4", units: "m/sec" }
    used: 0.4
    units: m/s
    reading: as_printed
    evidence: "pots 39, 40, 19, 41 (zeta_B1 = 0.0050)"

  - symbol: eta1dd
    tex: '\ddot{\eta}_{1m}'
    printed: { value: "1.6", units: "m/sec^2", symbol: '\ddot{\eta}_m' }
    used: 1.6
    units: m/s^2
    reading: reinterpreted
    reason: >-
      The symbol is printed as eta-double-dot_m with no mode subscript. Only one
      bending mode is simulated and the eta1 chain needs it: pot 39 gives
      eta1dd/eta1d = 4 = 0.400 x 10, and pots 41-44 and 27 use it.

  - symbol: Vwd
    tex: '\dot{V}_{wm}'
    printed: { value: "5.25", units: "m/sec^2" }
    used: 5.25
    units: m/s^2
    reading: as_printed
    evidence: "scale of the weighting-filter output derivative, eq (10); no pot printed (5.25 = V/100)"

  - symbol: intVw
    tex: '\int_{\max} V_w'
    printed: { value: "190.", units: "m" }
    used: 190.0
    units: m
    reading: as_printed
    evidence: "weighting filter, eq (10); no pot printed"

  - symbol: intVstar
    tex: '\int_{\max} V^*'
    printed: { value: "1.90", units: "" }
    used: 1.9
    units: "1*s"
    reading: as_printed
    evidence: >-
      weighting filter, eq (10); no pot printed. No units are printed. V* is
      the filter's unit-impulse input, so its integral has units of V* times s.

  - symbol: Vstar
    tex: 'V_{wm}^*'
    printed: { value: "1.0", units: "" }
    used: 1.0
    units: "1"
    reading: as_printed
    evidence: "weighting-filter input (pseudo white-noise impulse), eq (10); no units printed"

implied:
  - symbol: sigmaYd
    tex: '\sigma_{\dot{Y}_m}'
    used: 1.0
    units: m/s
    reading: implied
    reason: >-
      Eq (8): sigma^2_Yd = (3.14/10)(Yd_m^2/sigma^2_Ydm) times the integral of
      Yd^2 dt. Pot 49 is 0.0785 = 0.314 x 0.25, so Yd_m^2/sigma^2 = 0.25 and
      sigma_Ydm = 2 Yd_m = 1.0 m/s (full scale of the mean square is 1 m^2/s^2).
      The printed gain is blank; it is read as 1, like pots 22 and 50.
      The printed pot definition "3.14 Yd_m^2/sigma^2" has lost the "/10" of
      eq (8); taken literally it would give sigma_Ydm = 3.16 m/s, which is not a
      round number.

  - symbol: sigmaBR
    tex: '\sigma_{BM_m}'
    used: 2.0e7
    units: N*m
    reading: implied
    reason: >-
      Eq (9) and pot 50: (3.14/10)(BM_m^2/sigma^2_BMm) = 0.314, so the ratio is
      1 and sigma_BMm = BR_m = 2.0e7 N m. The gain is blank and read as 1.
