# ER-1193 (Hayes International, 29 Nov 1965): what the report says about its
# own results, as measurable criteria.
#
# Why this sheet exists. The wiring of Figure 16 is lost, and the pot table
# prints magnitudes, so the signs of a dozen terms are a reading. A reading is
# judged by how many of the report's statements about its results it makes
# true when the rebuilt machine runs. This sheet writes those statements down,
# each with the quotation, the figure, a criterion that a run or the linear
# model can decide, and the threshold with the argument for it. It was
# written and committed before any sign combination was scored, so the
# search could not tune it (docs/er1193-readings.md §10 gives the history).
#
# How it is used: `anacomp claims PATCH` evaluates every claim on a patch (or
# one of its named variants) and prints the verdicts; `anacomp claims PATCH
# --search` scores every combination of the open signs against every claim.
# The loader is crates/claims.
#
# Conventions shared by all criteria
# - W*(τ) is the response of the patch to its 10 × unit impulse (the ICs of
#   the filter's integrators), divided by 10: the report's weighting
#   function, against τ in seconds (time scale 1). "Peak" is max |W*| over
#   0 ≤ τ ≤ horizon.
# - Mean squares are σ²(t2) = q ∫0^t2 W*(τ)² dτ with q = π (the report's
#   unit one-sided density, docs/spectra.md), at t2 = horizon unless a
#   criterion says otherwise; 3σ = 3 √σ².
# - "Vehicle roots" are the eigenvalues of the closed loop without the
#   weighting filter (the filter feeds the vehicle and is not fed back, so its
#   roots are its own). Each root is given to the mode whose states carry the
#   largest share of its participation factors |v_i w_i| (right and left
#   eigenvectors; scale-free), using `modes` below.
# - Operating points: g2, g3 and g4 are dialled on their pots through
#   `operating_points` (setting = per_unit × gain; the nominal g2 is the
#   patch's own pot 23). X_A = −5 m (captions of Figures 6 and 7) and
#   L = 1000 m are the patch's named variants XA-5 and L1000. "Without the
#   bending mode" sets pots 43 and 44 to 0 (η₁ is then never forced).
#
# Thresholds follow four rules, used the same way everywhere:
# - A statement about what a reader *sees* on a 10 s strip chart ("returns to
#   zero", "differs", "slightly") uses the chart band: one division of the
#   five a peak spans, 20 % of the peak.
# - "Minor", "small", "little value": at most 10 % (of the mean square or of
#   3σ, as the statement speaks of one or the other). "Large" must be well
#   beyond minor: at least 25 %. "Most", "primarily": more than half.
# - "Near critical" damping: ζ ≥ 0.7. A pair at ζ = 0.7 overshoots by 4.6 %,
#   which no chart shows; below about 0.6 the overshoot passes 10 % and is
#   plainly oscillatory.
# - Growth (instability): see `growth` below.

source: "ER-1193, section APPLICATION TO A SATURN V MODEL, the Figure 4 paragraph, Figures 3-16 (OCR: /work/shared/seeds/000_0afc4c321ff37695.txt)"

# Problem seconds. The report reads its mean squares at 10 s ("the mean square
# value must be determined for a given time (10 seconds)") and its figures
# are 10 s runs.
horizon: 10.0

# The chart band of the first threshold rule (fraction of a trace's peak).
chart_band: 0.2

growth:
  # 1/s. A vehicle root counts as growing (the report's "divergent",
  # "instabilities") only when Re λ ≥ ln 2 / horizon = 0.0693 1/s: the mode at
  # least doubles within the 10 s the report looks at. The report itself
  # expects slow drift roots: "either becomes divergent or has a constant
  # bias as time becomes large". A root with 0 < Re λ < 0.0693 grows by less
  # than 2 × in 10 s; on the report's record it is indistinguishable from a
  # constant bias, and the report would not have called it an instability.
  # The same threshold, mirrored, separates a "bias" (|Re λ| < 0.0693, a time
  # constant over 14 s) from a mode that decays within the record.
  rate: 0.0693

operating_points:
  g2:
    pot: P23
    # pot 23 = (g2/m2)(A_1m/β̈_m) on ×10: 1056 × 1/8 × g2 = 10 × setting.
    setting_per_unit: 13.2
    # Figure 6 caption: .043, .039, .031, .023, .016 (also the range of
    # Figures 10-12 and 15, whose axes are g2).
    sweep: [0.016, 0.023, 0.031, 0.039, 0.043]
    nominal: 0.039
  g3:
    pot: P59
    # pot 59 = (g3/m2)(Ẏ_m/β̈_m) on ×10: 1056 × 0.5/8 × g3 = 10 × setting.
    setting_per_unit: 6.6
    # The report prints no g3 range. Pot 59 on ×10 spans g3 = 0 … 0.15; the
    # sweep is its lower 40 %, settings 0.05 … 0.40 (the range of
    # docs/results.md, set before this sheet).
    sweep: [0.0076, 0.0152, 0.0227, 0.0303, 0.0379, 0.0455, 0.0530, 0.0606]
  g4:
    pot: P58
    # pot 58 = (g4/m2)(α_m/β̈_m) on ×10: 1056 × 0.2/8 × g4 = 10 × setting.
    setting_per_unit: 2.64
  bending_off: [P43, P44]
  xa_minus_5: XA-5
  l1000: L1000
  # The report's two turbulence cases (assumption 3): σ = 1.414 m/s at
  # L = 304 m, σ = 2.5 m/s at L = 1000 m.
  sigma_l304: 1.414
  sigma_l1000: 2.5

# State groups for giving each vehicle root to a mode (element ids of the
# integrators of Figure 16).
modes:
  rigid-body: [Yd, phid_n, phi]
  bending: [etad, eta_n]
  gimbal: [betad_n, beta]
  accelerometer: [Ad_n, A1]

# The weighting filter's integrators (eq (10)); everything else is vehicle.
filter: [intI_n, Vw_n, intVw]

# Figure 5's recorded channels ("Items recorded are BM, α, ẏ, β, φ, and
# V_w(t)"); V_w is the filter's and does not depend on any sign.
recorded: [BM, alpha, Yd, beta, phi]

# The report's max values, for the max-value claims: each amplifier's peak
# is read against the sheet's value of the variable it declares, not against
# the patch's (a patch may have been rescaled).
max_values: er1193-max-values.yaml

# Where the report prints the sign of each open term. Used only to break ties
# between sign combinations that satisfy the same claims: the combination that
# contradicts fewer printed statements ranks first. "+1" means the term enters
# its equation with + when the printed symbols are taken as positive numbers.
# A pot whose coefficient contains a mode-shape value (Y'_1E, Y_1E, Y'_1g,
# Y'_1A, Y_1A, D_1) or F_1 can have either sign without contradicting any
# print (the value itself is never printed), so these statements are weak;
# they are still the report's.
sign_statements:
  - { pot: 1,  sign: +1, where: ["Appendix A eq (1)", "Equation 1 row 2", "simplified eq 2", "a_32"] }
  - { pot: 2,  sign: -1, where: ["Appendix A eq (1)", "Equation 1 row 2"] }
  - { pot: 7,  sign: +1, where: ["Appendix A eq (2)", "Equation 1 row 1"] }
  - { pot: 10, sign: -1, where: ["Appendix A eq (2)", "Equation 1 row 1", "simplified eq 1", "a_15"] }
  - { pot: 14, sign: +1, where: ["Appendix A eq (3)", "Equation 1 row 4", "simplified eq 3", "a_42"] }
  - { pot: 15, sign: -1, where: ["Appendix A eq (3)", "Equation 1 row 4"] }
  - { pot: 19, sign: -1, where: ["Appendix A eq (3)", "Equation 1 row 4", "pot 19's own definition"] }
  - { pot: 23, sign: -1, where: ["Appendix A eq (3)"] }
  - { pot: 23, sign: +1, where: ["Equation 1 row 4", "simplified eq 3", "a_41, a_42, a_4, a_6 (1 − F_s g2/m)"] }
  - { pot: 25, sign: +1, where: ["Appendix A eq (4)", "Equation 1 row 5"] }
  - { pot: 27, sign: +1, where: ["Appendix A eq (4)", "Equation 1 row 5"] }
  - { pot: 43, sign: +1, where: ["Appendix A eq (7)", "Equation 1 row 3"] }
  - { pot: 44, sign: +1, where: ["Appendix A eq (7)", "Equation 1 row 3"] }
  - { pot: 58, sign: +1, where: ["Appendix A eq (3)"] }
  - { pot: 59, sign: +1, where: ["Appendix A eq (3)"] }

claims:
  # ============================== Figure 4 ==================================
  - id: fig4-filter-persists
    figure: "4"
    quote: "It should be noted that the larger the value of L, the longer the input, V_w(t), into the system persists."
    criterion: { kind: filter-persists }
    measure: >-
      The time after which the filter's V_w stays inside the chart band of its
      peak, for L = 1000 (variant L1000) against L = 304.
    threshold: "longer for L = 1000 (strictly)"
    argument: >-
      A statement about the filter alone; no sign of the vehicle enters. It is
      kept so the table shows that every reading satisfies it and so the
      filter variant is checked with the rest.

  - id: fig4-vehicle-memory
    figure: "4"
    quote: "The actual system response to a real unit impulse would have a memory time of less than 10 seconds"
    criterion: { kind: vehicle-memory, outputs: [BM, Yd], over: 30.0 }
    measure: >-
      The vehicle without the filter, hit by a unit impulse of V_w: for BM
      and Ẏ, the last time in 0-30 s at which |response| is outside the chart
      band of its peak.
    threshold: "before 10 s for both outputs"
    argument: >-
      "Memory time" is how long the response stays sizeable; a response that
      has come back within one chart division of zero has been forgotten.
      30 s is three horizons, long enough to see a slow mode's tail.

  # ============================== Figure 5 ==================================
  - id: fig5-rigid-damping
    figure: "5"
    quote: "This particular configuration has near critical rigid body damping."
    criterion: { kind: rigid-damping, min_zeta: 0.7 }
    measure: >-
      At the nominal gains: the damping ratio of every complex pair of vehicle
      roots given to the rigid body, and the growth of every rigid-body root.
    threshold: "every rigid-body pair ζ ≥ 0.7 (no pair at all also passes), and no rigid-body root grows"
    argument: "Near critical means ζ close to 1; the threshold rule above. A growing mode has no damping to speak of."

  - id: fig5-drift-returns
    figure: "5"
    quote: "Notice how the lateral drift quickly returns to zero for this set of system gains."
    criterion: { kind: returns-to-zero, output: Yd, settle_by: 5.0 }
    measure: "W*_Ẏ at the nominal gains: the last time in 0-10 s at which |W*_Ẏ| is outside the chart band of its peak."
    threshold: "by 5 s"
    argument: >-
      The reader is asked to notice it on the 10 s chart. "Returns to zero":
      back within one division of zero; "quickly": in the first half of the
      record, and it stays there.

  - id: fig5-bending-low
    figure: "5"
    quote: "The first bending mode is excited at a very low level by the psuedo-wind impulse"
    criterion: { kind: bending-low, state: eta_n, max_fraction: 0.1 }
    measure: "Peak |η₁| of the nominal 10 × impulse run over 0-10 s against η_1m = 0.1 m, and the growth of the bending roots."
    threshold: "peak ≤ 10 % of η_1m and no bending root grows"
    argument: >-
      The operator set η_1m for the study; "very low" is at most a tenth of
      full scale. A growing bending mode is not excited at a low level.

  - id: fig5-bending-small-share
    figure: "5"
    quote: "and has only a small contribution to the mean squared bending moment."
    criterion: { kind: bending-share, output: BM, quantity: mean-square, max_change: 0.1, over_sweep: false }
    measure: "σ²_BM(10 s) at the nominal gains with and without the bending mode: |1 − σ²_without/σ²_with|."
    threshold: "≤ 0.10"
    argument: "\"Small\": the second rule, on the mean square, which is what the statement names."

  - id: fig5-gimbal-oscillation
    figure: "5"
    quote: "Most of the oscillation evident in the gimbal angle time history is due to gimbal dynamics and bending."
    criterion: { kind: gimbal-oscillation, state: beta, from_modes: [gimbal, bending], min_share: 0.5, oscillatory_below_zeta: 0.7 }
    measure: >-
      β(t) of the nominal 10 × impulse run split into the contributions of the
      vehicle's modes. Among the oscillatory modes (complex pairs with
      ζ < 0.7, the ones whose oscillation a chart shows), the share of
      ∫0^10 β_mode² dt that belongs to the gimbal and bending modes.
    threshold: "> 0.5"
    argument: "\"Most\": more than half. Well-damped pairs (ζ ≥ 0.7) show no evident oscillation."

  - id: fig5-max-values
    figure: "5"
    quote: "MAXIMUM VALUES (Appendix A), used for the run of Figure 5"
    criterion: { kind: max-values-fit, runs: [nominal], readable: null }
    measure: >-
      Peak of every vehicle amplifier in the nominal 10 × impulse run, in
      machine units of the report's max value of its variable (the sheet's,
      Ä_1m = 400 m/s⁴, not a patch's rescaling), including the mean-square
      channels (3.14/10) ∫(10 W*)² dt against σ²_Ẏm = 1 m²/s² and
      σ²_BMm = (2 × 10⁷ N·m)².
    threshold: "≤ 1.0 MU everywhere"
    argument: >-
      The table is the operator's scaling for these runs; a value the run
      exceeds would have lit the overload lamp. The filter's printed values
      are excluded: they overload or cannot be set under every reading
      (docs/er1193.md), so they say nothing about the signs.

  - id: fig5-9-max-values
    figure: "6, 7, 8, 9"
    quote: "MAXIMUM VALUES (Appendix A), the one table for all the runs"
    criterion: { kind: max-values-fit, runs: [g2-sweep-xa5, l1000], readable: 0.1 }
    measure: >-
      As fig5-max-values, over the runs of Figures 6-7 (X_A = −5 m, every g2
      of the sweep) and Figure 9 (L = 1000 m, nominal gains); and, for the
      recorded channels BM, α, Ẏ, β, φ, the largest peak over these runs and
      the nominal one.
    threshold: "≤ 1.0 MU in every run; every recorded channel reaches ≥ 0.1 MU in at least one run"
    argument: >-
      The report prints one table and mentions no rescaling between runs. A
      recorded channel that never passes a tenth of full scale would be an
      unreadable trace, which an operator would have rescaled.

  # ============================== Figure 6 ==================================
  - id: fig6-mean-square-rises
    figure: "6"
    quote: "The more oscillatory response obtained for higher values of g_2 cause a larger mean square value than the well damped response characteristics obtained as gain is lowered."
    criterion: { kind: rises-with-gain, output: BM, variant: xa_minus_5 }
    measure: "σ²_BM(10 s) at each g2 of the sweep, X_A = −5 m (the caption's)."
    threshold: "strictly increasing with g2"
    argument: "The statement orders the five curves of the figure by gain."

  - id: fig6-more-oscillatory
    figure: "6"
    quote: "The more oscillatory response obtained for higher values of g_2 ... than the well damped response characteristics obtained as gain is lowered."
    criterion: { kind: more-oscillatory, output: BM, variant: xa_minus_5 }
    measure: >-
      Oscillation index of W*_BM over 0-10 s: total variation divided by
      (max − min); 1 for a monotone curve, 2 for one hump, more for each
      further swing. At the highest and lowest g2 of the sweep, X_A = −5 m.
    threshold: "index at g2 = .043 greater than at g2 = .016"
    argument: "Counts swings against their size, which is what \"more oscillatory\" compares."

  - id: fig6-rigid-body-slight
    figure: "6"
    quote: "The change in rigid body dynamics as g_2 is varied color the results, slightly."
    criterion: { kind: rigid-part-slight, output: BM, variant: xa_minus_5 }
    measure: >-
      The rigid-body modes' part of W*_BM (modal split, as fig5-gimbal-
      oscillation) at g2 = .043 minus that at .016, max over 0-10 s, against
      the peak of W*_BM at the nominal gains.
    threshold: "≤ the chart band (0.2)"
    argument: "\"Slightly\": a change a reader would not see beyond one division."

  # ============================== Figure 7 ==================================
  - id: fig7-drift-stops-returning
    figure: "7"
    quote: "The main point of interest here is that as g_2 is lowered the value of Y-dot ceases to return to zero and either becomes divergent or has a constant bias as time becomes large."
    criterion: { kind: stops-returning, output: Yd, variant: xa_minus_5 }
    measure: "|W*_Ẏ(10 s)|/peak at g2 = .016 and at the nominal .039, X_A = −5 m."
    threshold: "above the chart band at .016, and larger at .016 than at .039"
    argument: >-
      Not back within one division at the end of the record is "ceases to
      return"; a bias or a divergence both leave the trace high at 10 s. The
      comparison makes it a trend with g2, as the sentence is.

  - id: fig7-transient-mean-square
    figure: "7"
    quote: "Because of the characteristic response of Y-dot the mean square value must be determined for a given time (10 seconds) since the value of the integral of W_y*(t)^2 gets large with time."
    criterion: { kind: transient-mean-square, output: Yd, g2: 0.016, variant: xa_minus_5, later: 20.0, min_growth: 1.5 }
    measure: "σ²_Ẏ(20 s)/σ²_Ẏ(10 s) at g2 = .016, X_A = −5 m."
    threshold: "≥ 1.5"
    argument: >-
      A constant bias doubles the integral between 10 and 20 s (ratio ≈ 2), a
      divergence more; a returned trace leaves it near 1. 1.5 is halfway.

  # ========================= Figure 5, mean squares =========================
  - id: fig5-bm-mean-square-settles
    figure: "5"
    quote: "The value of <Y_BM^2(t)> and <Y_y^2(t)> for a particular time (for a stable system after <Y_y^2(t)> and <Y_BM^2(t)> have stabilized."
    criterion: { kind: mean-square-settled, output: BM, later: 20.0, max_growth: 1.1 }
    measure: "σ²_BM(20 s)/σ²_BM(10 s) at the nominal gains."
    threshold: "≤ 1.1"
    argument: >-
      Read after it has stabilized: within the 10 % rule of its later value.
      Only BM: the report says at once that Ẏ's value "must be interpreted as
      the transient statistical response".

  # ============================ Figures 8, 9 ================================
  - id: fig8-9-l-differs-early
    figure: "8, 9"
    quote: "Comparison of these two figures shows that the difference is primarily evident in the initial part of W_BM*(t) and W_Y*(t)."
    criterion: { kind: differs-early, outputs: [BM, Yd], variant: l1000, late_from: 5.0 }
    measure: >-
      W* at L = 304 (σ = 1.414) and at L = 1000 (σ = 2.5), nominal gains, as
      the two figures plot them: max over 5-10 s of |W*_1000 − W*_304|,
      against the larger of the two peaks, for BM and for Ẏ.
    threshold: "≤ the chart band (0.2) for both"
    argument: >-
      "Primarily in the initial part": over the second half of the record the
      two curves coincide to within a division.

  # =========================== Figures 10, 11 ===============================
  - id: fig10-load-relief
    figure: "10"
    quote: "The simplified Saturn V mathematical model described in equation (1) is used as a basis for a simple investigation of the role of accelerometer feedback in alleviating load and reducing drift. / FIGURE 10: EFFECT OF ACCELEROMETER FEEDBACK ON LOAD RELIEF"
    criterion: { kind: feedback-reduces, output: BM, gain: g2, off: 0.0 }
    measure: "3σ_BM(10 s) at the nominal gains against g2 = 0 (a0, a1 nominal), X_A = 0."
    threshold: "lower with the accelerometer (strictly)"
    argument: "The purpose of the example presupposes it: accelerometer feedback relieves load."

  - id: fig11-drift-reduction
    figure: "11"
    quote: "... the role of accelerometer feedback in alleviating load and reducing drift. / FIGURE 11: EFFECT OF ACCELEROMETER FEEDBACK ON LATERAL DRIFT"
    criterion: { kind: feedback-reduces, output: Yd, gain: g2, off: 0.0 }
    measure: "3σ_Ẏ(10 s) at the nominal gains against g2 = 0, X_A = 0."
    threshold: "lower with the accelerometer (strictly)"
    argument: "As fig10-load-relief, for the drift."

  # ============================== Figure 12 =================================
  - id: fig12-bending-minor
    figure: "12"
    quote: "The effect on 3σ bending moment at Station 25 due to the addition of one bending mode is minor."
    criterion: { kind: bending-share, output: BM, quantity: three-sigma, max_change: 0.1, over_sweep: true }
    measure: "|3σ_BM with / 3σ_BM without the bending mode − 1| at every g2 of the sweep, X_A = 0."
    threshold: "≤ 0.10 at every g2"
    argument: "\"Minor\": the second rule, on 3σ, which is what the statement names."

  - id: fig12-gimbal-excursions
    figure: "12"
    quote: "variations in the 3σ bending moment are primarily due to decreased stability of some modes which cause larger gimbal excursions which contribute greatly to rigid vehicle bending moment."
    criterion: { kind: gimbal-excursions, output: BM, state: beta, pot: P32, min_share: 0.5 }
    measure: >-
      Between g2 = .016 and .043 (X_A = 0): the change of 3σ_BM, of 3σ_β, and
      of the smallest damping ratio of any oscillatory vehicle pair; and, at
      the nominal gains, the variance of the M'_β β term (pot 32's part of
      BM) against the variance of BM.
    threshold: >-
      3σ_β changes the same way as 3σ_BM, the smallest ζ the opposite way
      (less stable where BM is larger), and var(M'_β β) > 0.5 var(BM)
    argument: >-
      The sentence is a causal chain: less stability → larger gimbal
      excursions → larger BM; "contribute greatly" is read as more than half,
      the third rule.

  # ============================== Figure 13 =================================
  - id: fig13-alpha-like-accelerometer
    figure: "13"
    quote: "It can be seen that the α meter feedback is very similar to accelerometer feedback but is not quite as sensitive to gain changes"
    criterion: { kind: alpha-like-accelerometer, outputs: [BM, Yd], equivalent_per_g2: 3.70 }
    measure: >-
      From the configuration without either loop (g2 = g4 = 0): the change of
      3σ_BM and 3σ_Ẏ when the accelerometer loop is closed at g2 = .039, and
      when instead the α loop is closed at the equivalent gain
      g4 = (QF0/m) g2 = 3.70 × .039 = 0.144 (the accelerometer senses
      (QF0/m) α plus the gimbal's side force, so this g4 feeds back the
      aerodynamic part of what it senses).
    threshold: "for BM and for Ẏ: the same sign of change, and a smaller magnitude with the α loop"
    argument: "\"Very similar\": same direction of effect. \"Not quite as sensitive\": smaller effect at equal loop gain."

  # ============================== Figure 14 =================================
  - id: fig14-drift-feedback-unstable
    figure: "14"
    quote: "Y-dot feedback is of little value, primarily because of lateral drift instabilities incurred."
    criterion: { kind: drift-feedback-unstable, outputs: [BM, Yd], min_keep: 0.9 }
    measure: >-
      Over the g3 sweep at the nominal g2 (X_A = 0): which g3 make a vehicle
      root grow, and for the g3 that do not, 3σ_BM and 3σ_Ẏ against g3 = 0.
    threshold: >-
      some g3 of the sweep makes a root grow; and no g3 without a growing
      root lowers 3σ_BM or 3σ_Ẏ by more than 10 % (both stay ≥ 0.9 × their
      g3 = 0 values)
    argument: "\"Instabilities incurred\": growth, as defined above. \"Little value\": no more than a minor improvement where it is stable."

  # ============================== Figure 15 =================================
  - id: fig15-l-raises-bm
    figure: "15"
    quote: "Increase in L (a measure of the average effective length of the turbulence wavelengths) causes large increase in vehicle bending moment response"
    criterion: { kind: increases-with-l, output: BM, per_unit_sigma: false, min_ratio: 1.25 }
    measure: "3σ_BM(10 s) at L = 1000 (σ = 2.5) over L = 304 (σ = 1.414) at every g2 of the sweep, X_A = 0."
    threshold: "≥ 1.25 at every g2"
    argument: "\"Large\": the second rule."

  - id: fig15-long-wavelengths
    figure: "15"
    quote: "i. e., the vehicle is sensitive to long wavelength disturbances which contribute significantly to the vehicle response."
    criterion: { kind: increases-with-l, output: BM, per_unit_sigma: true, min_ratio: 1.0 }
    measure: "As fig15-l-raises-bm, with each 3σ divided by its wind σ."
    threshold: "> 1.0 at every g2"
    argument: >-
      The report gives the increase to the longer wavelengths, not to the
      larger σ that comes with its L = 1000 case; per unit σ that is a
      strict increase.
