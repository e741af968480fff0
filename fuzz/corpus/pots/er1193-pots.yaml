# ER-1193 Appendix A, "ANALOG DIAGRAM COMPONENT DEFINITIONS": the whole pot table, pots 1-50.
#
# Convention (confirmed by the integrator time-scale pots 6, 11, 12, 39, 40):
#     setting x input gain = coefficient x ratio of max values
# e.g. pot 6: Ydd_m/Yd_m = 0.2/0.5 = 0.4 = 0.040 x 10.
#
# Fields
#   number              pot number.
#   setting_printed     the setting exactly as OCR'd (blank = "").
#   setting             that string parsed (signed as printed); null when blank.
#                       The loader checks that it matches setting_printed, and the
#                       printed digits set the precision: half a unit in the last
#                       printed digit.
#   gain_printed        the amplifier input gain exactly as printed ("" = blank).
#   gain                the gain used (1, 4 or 10). It must equal gain_printed
#                       unless gain_reason says why not.
#   definition_printed  the printed definition (LaTeX from the OCR), garbling and all.
#   definition          our reading of it (LaTeX), taken from scaled equations (1)-(10).
#   equation            the scaled equation (1)-(10) the pot serves.
#   output, input       the machine variables (max-value symbols): the pot
#                       multiplies `input` into the amplifier that computes `output`.
#   coefficient         the physical coefficient as a monomial of coefficient
#                       symbols (er1193-coefficients.yaml):
#                       { factor, num: [...], den: [...] } = factor x product(num) / product(den);
#                       factor defaults to 1; a bare symbol `g` means { num: [g] },
#                       and {} is 1 (time-scale pots).
#   ratio               the max-value ratio: product(num) / product(den), in max-value symbols.
#   sign                +1 / -1: the sign of the term in its scaled equation,
#                       written as `output = sum of sign x setting x gain x input`.
#                       Pot settings are magnitudes, and the wiring that set the sign
#                       (Figure 16) is lost, so every sign is a choice and
#                       sign_reason says why.
#   status              ok           used by the reverse pass; must round-trip
#                       inconsistent printed setting contradicts the rest of the
#                       report; left out of the reverse pass
#                       (status_reason, expected_setting)
#                       blank        nothing printed (or nothing usable)
#   notes               anything else a reader should know.
#
# Physical signs were checked with an eigen-analysis of the closed loop
# (rigid body + gimbal + accelerometer + bending mode 1) at the coefficients of
# er1193-coefficients.yaml; see docs/er1193-readings.md.
#
# Missing from the printed table: the phi term of eq (5)
# (phi_m/alpha_m = 0.05) and the time-scale pots of the beta and A1
# integrator chains (betadd/betad = 40, betad/beta = 10, A1dd/A1d = 40,
# A1d/A1 = 10), and the weighting-filter pots C1..C4 of eq (10). The patch
# needs them anyway; they are not in this sheet because nothing was printed.

source: "ER-1193 Appendix A, ANALOG DIAGRAM COMPONENT DEFINITIONS (OCR: /work/shared/seeds/000_0afc4c321ff37695.txt)"

pots:
  # ======================= (1) lateral translation =======================
  - number: 1
    setting_printed: "0.264"
    setting: 0.264
    gain_printed: "4"
    gain: 4
    definition_printed: 'g(\phi_m / \ddot{Y}_m)'
    definition: 'g\,\phi_m/\ddot{Y}_m'
    equation: 1
    output: Ydd
    input: phi
    coefficient: g
    ratio: { num: [phi], den: [Ydd] }
    sign: +1
    sign_reason: >-
      As printed in eq (1) and in Equation 1 ((F-X)/m phi): the thrust vector tilts
      with the body, so a positive phi pushes towards +Y.
    status: ok

  - number: 2
    setting_printed: "0.532"
    setting: 0.532
    gain_printed: "1"
    gain: 1
    definition_printed: "gY'_1 E(\\eta_{1m} / \\ddot{Y}_m)"
    definition: "g\\,Y'_{1E}\\,\\eta_{1m}/\\ddot{Y}_m"
    equation: 1
    output: Ydd
    input: eta1
    coefficient: { num: [g, Y1pE] }
    ratio: { num: [eta1], den: [Ydd] }
    sign: -1
    sign_reason: >-
      As printed in eq (1) and Equation 1 (-(F-X)/m Y'_E eta): bending rotates the
      thrust line at the gimbal by -Y'_1E eta. The sign depends on how the mode shape
      was normalized, so we keep the report's. The coupling is weak: flipping it
      moves the slowest closed-loop root by 0.01 1/s.
    status: ok

  - number: 3
    setting_printed: ""
    setting: null
    gain_printed: ""
    gain: null
    definition_printed: "gY'_2 E(\\eta_{2m} / \\ddot{Y}_m)"
    equation: 1
    status: blank
    notes: >-
      Second bending mode term. The report simulates one bending mode (assumption 4d),
      so it is left blank; eta2 has no max value.

  - number: 4
    setting_printed: "0.443"
    setting: 0.443
    gain_printed: "4"
    gain: 4
    definition_printed: '\frac{F_s}{m} (\beta_m / \ddot{Y}_m)'
    definition: '\frac{F_s}{m}\,\beta_m/\ddot{Y}_m'
    equation: 1
    output: Ydd
    input: beta
    coefficient: Fs_over_m
    ratio: { num: [beta], den: [Ydd] }
    sign: +1
    sign_reason: "As printed in eq (1). It defines positive beta: a positive swivel gives side thrust towards +Y."
    status: ok

  - number: 5
    setting_printed: "0.370"
    setting: 0.370
    gain_printed: "10"
    gain: 10
    definition_printed: '\frac{QF_o}{m} (\alpha_m / \ddot{Y}_m)'
    definition: '\frac{QF_0}{m}\,\alpha_m/\ddot{Y}_m'
    equation: 1
    output: Ydd
    input: alpha
    coefficient: QF0_over_m
    ratio: { num: [alpha], den: [Ydd] }
    sign: +1
    sign_reason: "As printed in eq (1): the aerodynamic normal force is towards +Y for positive alpha (alpha = phi - Yd/V + Vw/V)."
    status: ok
    notes: >-
      The operator used x10 (0.370) although x4 gives 0.925 <= 1. This is one of
      the documented exceptions to the gain rule.

  - number: 6
    setting_printed: "0.040"
    setting: 0.040
    gain_printed: "10"
    gain: 10
    definition_printed: '\ddot{Y}_m / \dot{Y}_m'
    definition: '\ddot{Y}_m/\dot{Y}_m'
    equation: 1
    output: Yd
    input: Ydd
    coefficient: {}
    ratio: { num: [Ydd], den: [Yd] }
    sign: +1
    sign_reason: "Time-scale pot of the Ydd -> Yd integrator: Yd is the integral of Ydd. The integrator's inversion is a wiring matter, not a sign of the equation."
    status: ok
    notes: "0.2/0.5 = 0.4 = 0.040 x 10. This pot confirms the reading convention setting x gain = coefficient x ratio."

  # ========================= (2) pitch rotation ==========================
  - number: 7
    setting_printed: "0.244"
    setting: 0.244
    gain_printed: "1"
    gain: 1
    definition_printed: '\frac{F-X}{I} (X_E Y''_1 E - Y_1 E) \left(\frac{\eta_{1m}}{\ddot{\phi}_m} \right)'
    definition: '\frac{F-X}{I}\,(X_E Y''_{1E} - Y_{1E})\,\eta_{1m}/\ddot{\phi}_m'
    equation: 2
    output: phidd
    input: eta1
    coefficient: FX_bend_over_I
    ratio: { num: [eta1], den: [phidd] }
    sign: +1
    sign_reason: "As printed in eq (2). Mode-shape sign convention; weak coupling (flipping changes no root by more than 0.02 1/s)."
    status: ok

  - number: 8
    setting_printed: ""
    setting: null
    gain_printed: ""
    gain: null
    definition_printed: ""
    equation: 2
    status: blank
    notes: "Nothing printed. This is the slot of the second-mode term of eq (2), (F-X)/I (X_E Y'_2E - Y_2E) eta2_m/phidd_m."

  - number: 9
    setting_printed: "0.607"
    setting: 0.607
    gain_printed: "4"
    gain: 4
    definition_printed: '\frac{F}{I} X_E (\beta_m / \ddot{\phi}_m)'
    definition: '\frac{F_s X_E}{I}\,\beta_m/\ddot{\phi}_m'
    equation: 2
    output: phidd
    input: beta
    coefficient: FsXE_over_I
    ratio: { num: [beta], den: [phidd] }
    sign: -1
    sign_reason: >-
      As printed in eq (2). Once pot 4 fixes positive beta, physics fixes this
      sign: side thrust at the gimbal (X_E > 0, aft of the c.g.) turns the nose
      the other way. This is also the sign that makes attitude feedback
      (pots 14, 18) restoring.
    status: ok
    notes: "The printed F/I is F_s/I; eq (2) has F_s X_E/I."

  - number: 10
    setting_printed: "0.471"
    setting: 0.471
    gain_printed: "4"
    gain: 4
    definition_printed: '\frac{QF_1}{I} (\alpha_m / \ddot{\phi}_m)'
    definition: '\frac{QF_1}{I}\,\alpha_m/\ddot{\phi}_m'
    equation: 2
    output: phidd
    input: alpha
    coefficient: QF1_over_I
    ratio: { num: [alpha], den: [phidd] }
    sign: +1
    sign_reason: >-
      Eq (2) prints -QF1/I alpha with F1 signed, and the pot holds only the
      magnitude |QF1/I| = 0.0942 1/s^2. At max q the Saturn V is
      aerodynamically unstable (centre of pressure ahead of the c.g., so F1 < 0
      with X positive aft), which makes the net term +|QF1/I| alpha. The
      closed-loop eigen-analysis agrees. With + the nominal gains give rigid-body
      roots -0.12 +/- 0.08j and -0.53 1/s, which is the "near critical rigid-body
      damping" the report states, and the drift returns to zero. With - the
      slowest root is -0.006 1/s, so the drift would not return to zero within
      the 10 s of Figure 5.
    status: ok

  - number: 11
    setting_printed: "0.100"
    setting: 0.100
    gain_printed: "10"
    gain: 10
    definition_printed: '\ddot{\phi}_m / \dot{\phi}_m'
    definition: '\ddot{\phi}_m/\dot{\phi}_m'
    equation: 2
    output: phid
    input: phidd
    coefficient: {}
    ratio: { num: [phidd], den: [phid] }
    sign: +1
    sign_reason: "Time-scale pot of the phidd -> phid integrator."
    status: ok
    notes: "Ratio 1 = 0.100 x 10."

  - number: 12
    setting_printed: "0.100"
    setting: 0.100
    gain_printed: "10"
    gain: 10
    definition_printed: '\dot{\phi}_m / \phi_m'
    definition: '\dot{\phi}_m/\phi_m'
    equation: 2
    output: phi
    input: phid
    coefficient: {}
    ratio: { num: [phid], den: [phi] }
    sign: +1
    sign_reason: "Time-scale pot of the phid -> phi integrator."
    status: ok
    notes: "Ratio 1 = 0.100 x 10."

  # ================= (3) engine gimbal and control equations =============
  - number: 13
    setting_printed: "0.292"
    setting: 0.292
    gain_printed: "4"
    gain: 4
    definition_printed: '\frac{m_1}{m_2} (\dot{\beta}_m / \ddot{\beta}_m)'
    definition: '\frac{m_1}{m_2}\,\dot{\beta}_m/\ddot{\beta}_m'
    equation: 3
    output: betadd
    input: betad
    coefficient: { num: [m1], den: [m2] }
    ratio: { num: [betad], den: [betadd] }
    sign: -1
    sign_reason: "Gimbal damping (m2 betadd + m1 betad + beta = command), as printed in eq (3)."
    status: ok
    notes: "With betad_m = 0.2 (corrected, see the max-value sheet) m1/m2 = 46.7 1/s and zeta_g = 0.72."

  - number: 14
    setting_printed: "0.160"
    setting: 0.160
    gain_printed: "4"
    gain: 4
    definition_printed: '\frac{a_o}{m_2} (\phi_m / \ddot{\beta}_m)'
    definition: '\frac{a_0}{m_2}\,\phi_m/\ddot{\beta}_m'
    equation: 3
    output: betadd
    input: phi
    coefficient: { num: [a0], den: [m2] }
    ratio: { num: [phi], den: [betadd] }
    sign: +1
    sign_reason: "Attitude feedback must be restoring: beta = +a0 phi gives phidd = -(FsXE/I) a0 phi. As printed."
    status: ok
    notes: >-
      With pot 17 this gives a0 = 0.4848 (stated .48). The operator used x4 (0.160)
      although x1 gives 0.64; this is a gain-rule exception.

  - number: 15
    setting_printed: "0.242"
    setting: 0.242
    gain_printed: "1"
    gain: 1
    definition_printed: "\\frac{a_o}{m_2} Y'_{1g} \\left(\\frac{\\eta_{1m}}{\\beta_m} \\right)"
    definition: "\\frac{a_0}{m_2}\\,Y'_{1g}\\,\\eta_{1m}/\\ddot{\\beta}_m"
    equation: 3
    output: betadd
    input: eta1
    coefficient: { num: [a0, Y1pg], den: [m2] }
    ratio: { num: [eta1], den: [betadd] }
    sign: -1
    sign_reason: "As printed in eq (3): the attitude gyro senses phi - Y'_1g eta. Mode-shape convention; weak coupling."
    status: inconsistent
    status_reason: >-
      Pots 14, 15, 18 and 19 cannot all be right, because
      (pot14 x pot19)/(pot15 x pot18) would have to equal 1
      (a0, a1, m2 and Y'_1g cancel), and the printed values give
      (512 x 44.4)/(19.36 x 1145.6) = 1.025, against a printing tolerance of
      about 0.6 %. At least one of the four is wrong.
      Dropping pot 14 gives a0 = 0.473, which contradicts the stated a0 = .48.
      Dropping 18 or 19 needs two printed digits to be wrong
      (0.367 for 0.358, 0.217 for 0.222). Dropping 15 needs only its last digit
      (0.248 for 0.242) and keeps a0 = 0.485 and a1 = 1.085, both of which round
      to the stated .48 and 1.1. The alternative reading, with the stated a0
      and a1 taken exactly, keeps 15 and 19 and rejects 14 and 18 instead; see
      docs/er1193-readings.md.
    expected_setting: 0.248
    notes: "The printed ratio eta_1m/beta_m has lost its two dots; eq (3) has eta_1m/betadd_m."

  - number: 16
    setting_printed: ""
    setting: null
    gain_printed: ""
    gain: null
    definition_printed: ""
    equation: 3
    status: blank
    notes: "Nothing printed. This is the slot of the second-mode gyro term -a0/m2 Y'_2g eta2 of eq (3)."

  - number: 17
    setting_printed: "0.264"
    setting: 0.264
    gain_printed: "10"
    gain: 10
    definition_printed: '\frac{1}{m_2} (\beta_m / \dot{\beta}_m)'
    definition: '\frac{1}{m_2}\,\beta_m/\ddot{\beta}_m'
    equation: 3
    output: betadd
    input: beta
    coefficient: { den: [m2] }
    ratio: { num: [beta], den: [betadd] }
    sign: -1
    sign_reason: "Gimbal stiffness, as printed in eq (3)."
    status: ok
    notes: >-
      The printed ratio beta_m/betad_m has lost a dot (eq (3) has beta_m/betadd_m).
      1/m2 = 1056 1/s^2 and omega_g = 32.5 rad/s. The operator used x10 (0.264)
      although x4 gives 0.66; this is a gain-rule exception.

  - number: 18
    setting_printed: "0.358"
    setting: 0.358
    gain_printed: "4"
    gain: 4
    definition_printed: '\frac{a_1}{m_2} (\dot{\phi}_m / \dot{\beta}_m)'
    definition: '\frac{a_1}{m_2}\,\dot{\phi}_m/\ddot{\beta}_m'
    equation: 3
    output: betadd
    input: phid
    coefficient: { num: [a1], den: [m2] }
    ratio: { num: [phid], den: [betadd] }
    sign: +1
    sign_reason: "Rate feedback must damp: beta = +a1 phid. As printed."
    status: ok
    notes: "With pot 17, a1 = 1.0848 (stated 1.1). The printed betad_m is read as betadd_m (eq (3))."

  - number: 19
    setting_printed: "0.222"
    setting: 0.222
    gain_printed: "10"
    gain: 10
    definition_printed: "-\\frac{a_1}{m_2} (Y'_{1g}) (\\ddot{\\eta}_{1m} / \\dot{\\beta}_m)"
    definition: "-\\frac{a_1}{m_2}\\,Y'_{1g}\\,\\dot{\\eta}_{1m}/\\ddot{\\beta}_m"
    equation: 3
    output: betadd
    input: eta1d
    coefficient: { num: [a1, Y1pg], den: [m2] }
    ratio: { num: [eta1d], den: [betadd] }
    sign: -1
    sign_reason: >-
      Printed twice: in eq (3) and as the minus sign in this pot's own definition
      (the only sign the definition column prints). Stability confirms it: the
      product of the signs of pots 19 and 44 must be negative. Flipping either
      makes bending mode 1 unstable (real part +0.18 or +0.46 1/s), while the
      printed signs give -0.36 +/- 6.21j.
    status: ok
    notes: >-
      The printed ratio eta1dd_m/betad_m is garbled: the rate gyro senses the
      slope rate Y'_1g eta1d, and eq (3) has eta1d_m/betadd_m. The operator
      used x10 (0.222) although x4 gives 0.555; this is a gain-rule exception.

  - number: 20
    setting_printed: ""
    setting: null
    gain_printed: ""
    gain: null
    definition_printed: ""
    equation: 3
    status: blank
    notes: "Nothing printed. This is the slot of the second-mode rate term -a1/m2 Y'_2g eta2d of eq (3)."

  # ===================== (5) angle of attack ==============================
  - number: 21
    setting_printed: "0.00475"
    setting: 0.00475
    gain_printed: "1"
    gain: 1
    definition_printed: '\frac{1}{V} \left(\frac{\dot{Y}_m}{\alpha} \right)'
    definition: '\frac{1}{V}\,\dot{Y}_m/\alpha_m'
    equation: 5
    output: alpha
    input: Yd
    coefficient: { den: [V] }
    ratio: { num: [Yd], den: [alpha] }
    sign: -1
    sign_reason: "alpha = phi - Yd/V + Vw/V: lateral velocity reduces the angle of attack. As printed in eq (5)."
    status: ok
    notes: >-
      1/V = 0.00475/2.5 = 0.0019 s/m, so V = 526.3 m/s. That is 1/525 = 0.001905
      rounded to two significant figures; Figure 3 gives V = 525 m/s. A setting of
      0.005 is poorly resolved, but no offered gain can raise it.

  - number: 22
    setting_printed: "0.929"
    setting: 0.929
    gain_printed: ""
    gain: 1
    gain_reason: "Blank gain read as unity: any larger gain would put V below 140 m/s."
    definition_printed: '\frac{1}{V} \left(\frac{Y_{wm}}{\alpha} \right)'
    definition: '\frac{1}{V}\,V_{wm}/\alpha_m'
    equation: 5
    output: alpha
    input: Vw
    coefficient: { den: [V] }
    ratio: { num: [Vw], den: [alpha] }
    sign: +1
    sign_reason: "Defines the positive wind direction (a gust angle Vw/V adds to alpha), as printed in eq (5)."
    status: inconsistent
    status_reason: >-
      Taken alone, 0.929 = (1/V)(100/0.2) gives V = 538 m/s. That contradicts
      pot 21 (526.3 m/s) and Figure 3 (525 m/s) by 2.3 %, against a printing
      tolerance of 0.05 %. The same 1/V serves both pots, so at most one can be
      right. Pot 21 agrees with the stated velocity, so it is kept. With
      1/V = 0.0019 this pot should read 0.950.
    expected_setting: 0.950
    notes: "The printed Y_wm is V_wm."

  # ========================= (3) continued =================================
  - number: 23
    setting_printed: "0.514"
    setting: 0.514
    gain_printed: "10"
    gain: 10
    definition_printed: '\frac{g_{21}}{m_2} (A_{1m} / \dot{\beta}_m)'
    definition: '\frac{g_{2}}{m_2}\,A_{1m}/\ddot{\beta}_m'
    equation: 3
    output: betadd
    input: A1
    coefficient: { num: [g2], den: [m2] }
    ratio: { num: [A1], den: [betadd] }
    sign: +1
    sign_reason: >-
      The main text prints +g2 three times (Equation 1 row 4, the simplified
      eq 3 beta = a0 phi + a1 phid + g2 A2, and the a_ij with their factor
      1/(1 - F_s g2/m)); Appendix A eq (3) alone prints -g21/m2. Pot settings
      are magnitudes, so the print decides nothing; the joint search of
      docs/er1193-readings.md section 10 scores every combination of the open
      signs against the report's own statements (scaling/er1193-claims.yaml),
      and the 119 it ranks first of the 4096 physically admissible ones all
      have + (the best with - satisfies 15 of 24 claims and needs an
      aerodynamically stable vehicle, pot 10 -). With + the drift returns within 2 s at the
      nominal gains, stops returning as g2 is lowered, and accelerometer
      feedback lowers 3 sigma BM and drift, the example's stated purpose;
      with - neither holds. The + makes the gimbal's side force, sensed by the
      accelerometer, feed back positively (loop gain F_s g2/m = 0.69): the
      report's own factor. The earlier reading (-) is the patch variant
      appendix-signs.
    status: ok
    notes: "g2 = 41.12/1056 = 0.0389 (stated .039). The printed betad_m is read as betadd_m."

  # ======================= (4) lateral acceleration ========================
  - number: 24
    setting_printed: ".338"
    setting: 0.338
    gain_printed: "4"
    gain: 4
    definition_printed: '\omega_{A_1}^2 \ddot{Y}_m / \ddot{A}_{1m}'
    definition: '\omega_{A_1}^2\,\ddot{Y}_m/\ddot{A}_{1m}'
    equation: 4
    output: A1dd
    input: Ydd
    coefficient: { num: [omega_A, omega_A] }
    ratio: { num: [Ydd], den: [A1dd] }
    sign: +1
    sign_reason: "A1 = Ydd - X_A phidd - g phi + ... (eq (4); main-text eq 5 A1 = Ydd - g phi)."
    status: ok
    notes: "omega_A^2 = 1.352/0.0005 = 2704, so omega_A = 52.0 rad/s."

  - number: 25
    setting_printed: ".183"
    setting: 0.183
    gain_printed: "4"
    gain: 4
    definition_printed: "\\omega_{A_1}^2 g Y'_{1A_1} (\\ddot{\\eta}_{1m} / \\ddot{A}_{1m})"
    definition: "\\omega_{A_1}^2\\,g\\,Y'_{1A_1}\\,\\eta_{1m}/\\ddot{A}_{1m}"
    equation: 4
    output: A1dd
    input: eta1
    coefficient: { num: [omega_A, omega_A, g, Y1pA] }
    ratio: { num: [eta1], den: [A1dd] }
    sign: -1
    sign_reason: >-
      Eq (4) prints +g Y'_1A eta: the local tilt of the accelerometer changes
      the sensed component of g. The value Y'_1A is not printed and may be
      negative. The joint search (docs/er1193-readings.md section 10) ranks
      the combinations where the term enters - (Y'_1A < 0, with Y_1A < 0,
      pot 27) first; the earlier + is the variant appendix-signs.
    status: ok
    notes: >-
      The printed ratio eta1dd_m/A1dd_m is read as eta1_m/A1dd_m. The gravity
      term multiplies the displacement eta, as in eq (4) (g Y'_1A eta_1m/A_1m)
      and in pot 2. That reading gives Y'_1A = 0.0513 1/m, close to Y'_1E =
      0.050. The printed ratio would give 0.0032 1/m, which is hard to square
      with Y_1A = 0.27. The operator used x4 (0.183) although x1 gives 0.732;
      this is a gain-rule exception.

  - number: 26
    setting_printed: ".455"
    setting: 0.455
    gain_printed: "4"
    gain: 4
    definition_printed: '\frac{2\zeta_{A_1} \omega_{A_1} \dot{A}_{1m}}{A_{1m}}'
    definition: '2\zeta_{A_1}\omega_{A_1}\,\dot{A}_{1m}/\ddot{A}_{1m}'
    equation: 4
    output: A1dd
    input: A1d
    coefficient: { factor: 2, num: [zeta_A, omega_A] }
    ratio: { num: [A1d], den: [A1dd] }
    sign: -1
    sign_reason: "Accelerometer damping, as printed in eq (4)."
    status: ok
    notes: "2 zeta_A omega_A = 1.82/0.025 = 72.8 = 2 x 0.700 x 52.0. The printed A_1m in the denominator is A1dd_m."

  - number: 27
    setting_printed: ".735"
    setting: 0.735
    gain_printed: "4"
    gain: 4
    definition_printed: '\omega_{A_1}^2 Y_{1A_1} (\ddot{\eta}_{1m} / \ddot{A}_{1m})'
    definition: '\omega_{A_1}^2\,Y_{1A_1}\,\ddot{\eta}_{1m}/\ddot{A}_{1m}'
    equation: 4
    output: A1dd
    input: eta1dd
    coefficient: { num: [omega_A, omega_A, Y1A] }
    ratio: { num: [eta1dd], den: [A1dd] }
    sign: -1
    sign_reason: >-
      Eq (4) prints +Y_1A eta1dd: the local bending acceleration is sensed.
      The value Y_1A is not printed. With the accelerometer near the c.g.
      (X_A = 0) and the gimbal at the tail, a first free-free bending mode
      moves the two in opposite directions, so Y_1A and Y_1E (pot 44) have
      opposite signs, and the joint search (docs/er1193-readings.md section
      10) puts every combination it ranks first with this term -. The earlier
      + is the variant appendix-signs.
    status: ok

  - number: 28
    setting_printed: ". 626"
    setting: 0.626
    gain_printed: "10"
    gain: 10
    definition_printed: '\omega_{A_1}^2 \left(\frac{A_{1m}}{A_{1m}} \right)'
    definition: '\omega_{A_1}^2\,A_{1m}/\ddot{A}_{1m}'
    equation: 4
    output: A1dd
    input: A1
    coefficient: { num: [omega_A, omega_A] }
    ratio: { num: [A1], den: [A1dd] }
    sign: -1
    sign_reason: "Accelerometer stiffness, as printed in eq (4)."
    status: inconsistent
    status_reason: >-
      0.626 x 10 x 400 gives omega_A^2 = 2504 (omega_A = 50.0 rad/s). Pot 24
      gives 2704 (52.0 rad/s), and pot 26 with that frequency gives exactly
      zeta_A = 0.700, a designer's round value. Pot 28 alone gives zeta_A =
      0.727. The same omega_A^2 serves both pots, so at most one can be right.
      Two pots and a round damping ratio agree on 52, so pot 28 should read
      0.676 (the printed 2 is most likely a misread 7).
    expected_setting: 0.676

  - number: 29
    setting_printed: "0"
    setting: 0
    gain_printed: "1"
    gain: 1
    definition_printed: '\omega_{A_1}^2 X_{A_1} (\ddot{\phi}_m / \ddot{A}_{1m})'
    definition: '\omega_{A_1}^2\,X_{A_1}\,\ddot{\phi}_m/\ddot{A}_{1m}'
    equation: 4
    output: A1dd
    input: phidd
    coefficient: { num: [omega_A, omega_A, X_A] }
    ratio: { num: [phidd], den: [A1dd] }
    sign: -1
    sign_reason: "As printed in eq (4) (-X_A phidd, X positive aft). The sign does not matter while X_A = 0."
    status: ok
    notes: >-
      Set to 0, so X_A = 0 (accelerometer at the c.g.) for the tabulated setup.
      The Figure 6/7 runs used X_A = -5 m, which would be 2704 x 5 x 2.5e-5 = 0.338
      on gain 1. Pots 29 and 30 print the same definition; 30 is the g phi term
      (see there).

  - number: 30
    setting_printed: ". 356"
    setting: 0.356
    gain_printed: "4"
    gain: 4
    definition_printed: '\omega_{A_1}^2 X_{A_1} (\ddot{\phi}_m / \ddot{A}_{1m})'
    definition: '\omega_{A_1}^2\,g\,\phi_m/\ddot{A}_{1m}'
    equation: 4
    output: A1dd
    input: phi
    coefficient: { num: [omega_A, omega_A, g] }
    ratio: { num: [phi], den: [A1dd] }
    sign: -1
    sign_reason: "A1 = Ydd - g phi (main-text eq 5; the -g phi term of eq (4))."
    status: ok
    notes: >-
      The printed definition duplicates pot 29 word for word. But eq (4) needs an
      omega_A^2 g phi_m/A1dd_m term (the accelerometer senses Ydd - g phi), and
      the table has no other pot for it. As that term: 2704 x g x 0.01/400 =
      0.356 x 4 gives g = 21.07 m/s^2, in agreement with pot 1 (21.12) within
      their printed precision. That agreement is the cross-check. If 30 really
      were omega_A^2 X_A, X_A would be 21 m, and the g phi term would be missing.

  # ====================== (6) rigid-body bending moment ===================
  - number: 31
    setting_printed: "0. 288"
    setting: 0.288
    gain_printed: "4"
    gain: 4
    definition_printed: "M'_\\alpha (\\alpha_m / BM_m)"
    definition: "M'_\\alpha\\,\\alpha_m/B_{Rm}"
    equation: 6
    output: BR
    input: alpha
    coefficient: M_alpha
    ratio: { num: [alpha], den: [BR] }
    sign: +1
    sign_reason: "Defines positive bending moment (BR = M'_alpha alpha + M'_beta beta, eq (6))."
    status: ok

  - number: 32
    setting_printed: "-0. 304"
    setting: -0.304
    gain_printed: "1"
    gain: 1
    definition_printed: "M'_\\beta (\\beta_m / BM_m)"
    definition: "M'_\\beta\\,\\beta_m/B_{Rm}"
    equation: 6
    output: BR
    input: beta
    coefficient: M_beta
    ratio: { num: [beta], den: [BR] }
    sign: -1
    sign_reason: >-
      The printed setting carries the only minus sign in the setting column, so
      it is kept: M'_beta and M'_alpha have opposite signs at the load station.
      At a station aft of the c.g. the direct side force of the gimbal and the
      inertial relief of the aerodynamic load bend the structure in opposite
      senses.
    status: ok
    notes: "The magnitude is 0.304 and the sign is carried separately; the reverse pass uses |setting|."

  - { number: 33, setting_printed: "", setting: null, gain_printed: "", gain: null, definition_printed: "", status: blank, notes: "Nothing printed. Probably the second-mode / bending-moment slots." }
  - { number: 34, setting_printed: "", setting: null, gain_printed: "", gain: null, definition_printed: "", status: blank, notes: "Nothing printed." }
  - { number: 35, setting_printed: "", setting: null, gain_printed: "", gain: null, definition_printed: "", status: blank, notes: "Nothing printed." }
  - { number: 36, setting_printed: "", setting: null, gain_printed: "", gain: null, definition_printed: "", status: blank, notes: "Nothing printed." }
  - { number: 37, setting_printed: "", setting: null, gain_printed: "", gain: null, definition_printed: "", status: blank, notes: "Nothing printed." }
  - { number: 38, setting_printed: "", setting: null, gain_printed: "", gain: null, definition_printed: "", status: blank, notes: "Nothing printed." }

  # ======================= (7) first bending mode ==========================
  - number: 39
    setting_printed: "0. 400"
    setting: 0.400
    gain_printed: "1"
    gain: 10
    gain_reason: >-
      eta1dd_m/eta1d_m = 1.6/0.4 = 4, and 0.400 reproduces that only at x10. All
      five integrator time-scale pots (6, 11, 12, 39, 40) then use the x10 input.
      The printed 1 has most likely lost its 0.
    definition_printed: '\dot{\eta}_{1m} / \dot{\eta}_{1m}'
    definition: '\ddot{\eta}_{1m}/\dot{\eta}_{1m}'
    equation: 7
    output: eta1d
    input: eta1dd
    coefficient: {}
    ratio: { num: [eta1dd], den: [eta1d] }
    sign: +1
    sign_reason: "Time-scale pot of the eta1dd -> eta1d integrator."
    status: ok
    notes: "The printed eta1d/eta1d is meaningless; this is the eta1dd -> eta1d integrator, and pot 40 is the next one."

  - number: 40
    setting_printed: "0. 400"
    setting: 0.400
    gain_printed: "1"
    gain: 10
    gain_reason: "eta1d_m/eta1_m = 0.4/0.1 = 4 = 0.400 x 10; the printed 1 cannot reproduce it (same as pot 39)."
    definition_printed: '\dot{\eta}_{1m} / \eta_{1m}'
    definition: '\dot{\eta}_{1m}/\eta_{1m}'
    equation: 7
    output: eta1
    input: eta1d
    coefficient: {}
    ratio: { num: [eta1d], den: [eta1] }
    sign: +1
    sign_reason: "Time-scale pot of the eta1d -> eta1 integrator."
    status: ok

  - number: 41
    setting_printed: "0.0167"
    setting: 0.0167
    gain_printed: "1"
    gain: 1
    definition_printed: '\frac{2 \zeta_{B_1} W_{B_1} \dot{\eta}_{1m}}{\ddot{\eta}_{1m}}'
    definition: '2\zeta_{B_1}\omega_{B_1}\,\dot{\eta}_{1m}/\ddot{\eta}_{1m}'
    equation: 7
    output: eta1dd
    input: eta1d
    coefficient: { factor: 2, num: [zeta_B, omega_B] }
    ratio: { num: [eta1d], den: [eta1dd] }
    sign: -1
    sign_reason: "Structural damping, as printed in eq (7)."
    status: ok
    notes: >-
      2 zeta omega = 0.0167/0.25 = 0.0668, so zeta_B1 = 0.0668/(2 x 6.693) =
      0.0050, the customary structural damping. That confirms the gain of 1. A
      setting of 0.017 is poorly resolved, but no offered gain raises it.

  - number: 42
    setting_printed: "0.700"
    setting: 0.700
    gain_printed: "4"
    gain: 4
    definition_printed: '\omega_{B_1}^2 (\eta_{1m} / \dot{\eta}_{1m})'
    definition: '\omega_{B_1}^2\,\eta_{1m}/\ddot{\eta}_{1m}'
    equation: 7
    output: eta1dd
    input: eta1
    coefficient: { num: [omega_B, omega_B] }
    ratio: { num: [eta1], den: [eta1dd] }
    sign: -1
    sign_reason: "Modal stiffness, as printed in eq (7)."
    status: ok
    notes: >-
      The printed eta1d_m in the denominator is eta1dd_m (eq (7)).
      omega_B1^2 = 2.8 x 16 = 44.8, so omega_B1 = 6.69 rad/s (1.07 Hz), a
      Saturn V first bending mode. The printed ratio would give 0.53 Hz.

  - number: 43
    setting_printed: "0.545"
    setting: 0.545
    gain_printed: "1"
    gain: 1
    definition_printed: '\left(\frac{QD_1}{M_{B_1}} \right) \left(\frac{\alpha_m}{\ddot{\eta}_{1m}} \right)'
    definition: '\frac{QD_1}{M_{B_1}}\,\alpha_m/\ddot{\eta}_{1m}'
    equation: 7
    output: eta1dd
    input: alpha
    coefficient: QD1_over_MB1
    ratio: { num: [alpha], den: [eta1dd] }
    sign: -1
    sign_reason: >-
      Eq (7) prints +QD1/M_B1 alpha, the generalized aerodynamic force of
      mode 1; D1 is not printed and may be negative. The joint search
      (docs/er1193-readings.md section 10) ranks - first (17 of 24 claims):
      the bending mode then carries 4.5 % of the BM mean square, the report's
      "small contribution". With + (the variant d1-as-printed, 16 claims) the
      printed max values fit every run but the mode carries 31 %, and
      accelerometer feedback raises 3 sigma BM.
    status: ok

  - number: 44
    setting_printed: "0.302"
    setting: 0.302
    gain_printed: "1"
    gain: 1
    definition_printed: '\frac{F_{s_1} Y_E}{M_{B_1}} \frac{\beta_m}{\ddot{\eta}_{1m}}'
    definition: '\frac{F_s Y_{1E}}{M_{B_1}}\,\beta_m/\ddot{\eta}_{1m}'
    equation: 7
    output: eta1dd
    input: beta
    coefficient: FsY1E_over_MB1
    ratio: { num: [beta], den: [eta1dd] }
    sign: +1
    sign_reason: "As printed in eq (7). Paired with pot 19: their sign product must be negative for a stable bending mode (see pot 19)."
    status: ok

  - { number: 45, setting_printed: "", setting: null, gain_printed: "", gain: null, definition_printed: "", equation: 7, status: blank, notes: "Nothing printed. The second-mode eq (7) slots (2 zeta omega, omega^2, QD2, Fs Y2E) would be 45-48." }
  - { number: 46, setting_printed: "", setting: null, gain_printed: "", gain: null, definition_printed: "", equation: 7, status: blank, notes: "Nothing printed." }
  - { number: 47, setting_printed: "", setting: null, gain_printed: "", gain: null, definition_printed: "", equation: 7, status: blank, notes: "Nothing printed." }
  - { number: 48, setting_printed: "", setting: null, gain_printed: "", gain: null, definition_printed: "", equation: 7, status: blank, notes: "Nothing printed." }

  # ==================== (8), (9) mean squared outputs =====================
  - number: 49
    setting_printed: "0.0785"
    setting: 0.0785
    gain_printed: ""
    gain: 1
    gain_reason: "Blank gain read as unity, like pots 22 and 50."
    definition_printed: '3.14 \dot{Y}_m^2 / \sigma^2 \dot{Y}_m'
    definition: '\frac{3.14}{10}\,\dot{Y}_m^2/\sigma^2_{\dot{Y}_m}'
    equation: 8
    output: sigmaYd
    input: Yd
    coefficient: { factor: 0.314 }
    ratio: { num: [Yd, Yd], den: [sigmaYd, sigmaYd] }
    sign: +1
    sign_reason: "Integrates the square of Yd; a mean square is positive."
    status: ok
    notes: >-
      The pot feeds the integral of Yd^2 (a squarer output). The printed
      definition has lost the "/10" of eq (8). With eq (8), 0.0785 = 0.314 x
      0.25, which implies sigma_Ydm = 1.0 m/s (max-value sheet, `implied`).
      The 3.14 undoes the 1/sqrt(pi) in the filter gain K = sigma sqrt(L/(pi V)):
      the report factors a one-sided spectrum and forgets the 1/pi of its
      white-noise density.

  - number: 50
    setting_printed: "0.314"
    setting: 0.314
    gain_printed: ""
    gain: 1
    gain_reason: "Blank gain read as unity: 0.314 is exactly 3.14/10 with the ratio at 1."
    definition_printed: '\left(\frac{3.14}{10} \right) \frac{BM_m^2}{\sigma^2 BM_m}'
    definition: '\frac{3.14}{10}\,B_{Rm}^2/\sigma^2_{BM_m}'
    equation: 9
    output: sigmaBR
    input: BR
    coefficient: { factor: 0.314 }
    ratio: { num: [BR, BR], den: [sigmaBR, sigmaBR] }
    sign: +1
    sign_reason: "Integrates the square of BR; a mean square is positive."
    status: ok
    notes: "Implies sigma_BMm = BR_m = 2.0e7 N m (max-value sheet, `implied`)."
