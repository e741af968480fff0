# patchboards/er1193-fig2.yaml: ER-1193 (Hayes International, 1965) Figure 2,
# "Adjoint analog diagram" (the figure itself is lost), rebuilt BY HAND from
# patchboards/er1193-fig1.yaml by the report's six rules (main text p. 15),
# element by element, for the input V_w (the wind; the Press filter upstream is
# cut off where V_w enters the vehicle) and the output BM, t2 = 10 s.
#
# Where the wind enters Figure 1: pot P22 (1/V) reads Vw_n, which carries
# -V_w/V_wm, into the alpha summer. The inverter `Vw` (+V_w) feeds only the
# filter's own feedback, so the vehicle's input point is Vw_n; the weighting
# function here is per unit of -V_w/V_wm (physical W for +V_w = -trace x max).
#
# Rules, as applied below:
#   1, 6  the input point Vw_n becomes the output W = Vw_n*, measured where
#         V_w entered (it reads P22* at P22's input gain 1: an inverter);
#   2     every amplifier X of the vehicle has an adjoint X* (integrators stay
#         integrators, summers/inverters stay summers/inverters) whose inputs
#         are the adjoints of X's consumers, at the gains of the inputs fed;
#   3     every pot is reversed: driven by the adjoint of the amplifier it fed,
#         it feeds the adjoint of the amplifier it read, at the same setting;
#   4     no coefficient varies (t = 80 s frozen): no multipliers;
#   5     the unit impulse goes into BM*. BM has no consumer, so BM* carries
#         nothing but the impulse: BM*, P31* and P32* would be zero for
#         t > 0 and are left off; the impulse is propagated through
#         P31* -> alpha_n*, P32* -> beta* and the transposed algebraic loop
#         beta* -> P63* -> A1_n* -> A1* -> P64* -> Vd_n* -> P4* -> beta* and lands as
#         the ICs of phid_n*, phi*, V* (computed by hand in the notes).
#
# The report's modified adjoint system (p. 17):
#   [p*' q*' v*' beta* alpha*] = A^T-like matrix x [p* q* v* beta* alpha*]
#                                + [a61 a62 a63 0 0] BM*,
#   w(t2 - t1, t2) = a4 beta* + a5 alpha* + a6 BM*.
# Here p* = phid_n*, q* = phi*, v* = V* (integrators), beta* and alpha* are
# the summers of the same names, BM* is the impulse. The report eliminated
# the algebraic loop by hand (factor 1/(1 - F_s g2/m) = 3.23 with Figure 1's
# +g2, docs/er1193-readings.md section 10); this patch keeps the
# loop, transposed, as the machine would settle it. w: V_w enters only
# through 1/V into alpha (a5), so W = -P22* = -0.95 alpha*; the report's
# a4 beta* is the loop's share (V_w -> alpha -> V' -> A1 -> beta), which here
# reaches alpha* through P5* from Vd_n*; a6 BM* is the direct feedthrough
# delta(t2 - t1) (weight +0.24785 MU: P22 x alpha*'s impulse share -0.26090),
# which no run records. tests/adjoint_er1193.rs proves this patch isomorphic
# to `anacomp_adjoint::adjoint` of Figure 1 and the ICs equal within 1e-12.
title: "ER-1193 Figure 2: modified adjoint analog of the simplified rigid vehicle (Figure 1), input V_w, output BM, t2 = 10 s (by hand)"
source: "ER-1193 (Hayes International, 29 Nov 1965), main text 'Determination of the system weighting function by the adjoint-analog method', the six rules and the modified adjoint matrix; Figure 2 (lost); drawn from patchboards/er1193-fig1.yaml"
notes: |
  Hand propagation of the unit impulse (rule 5), BM* = delta at t-bar = 0.
  An amplifier gives -sum(g x); the delta-weights z of the algebraic nodes:
    P31* = 0.288, P32* = 0.304 (BM* = 1)
    phidd* = -10 P11* = 0 (P11* reads the integrator phid_n*), so P10* = P9* = 0
    alpha_n* = -4 P31* = -1.152
    loop: A1_n* = -4 (0.48674) beta*, A1* = -A1_n* = 1.94697 beta*,
          Vd_n* = -0.5 A1* = -0.973485 beta*,
          beta* = -(4 (0.1772) Vd_n* + P32*) -> beta* = -0.304/(1 - 0.690006) = -0.980664
          Vd_n* = 0.954662, A1* = -1.909324, A1_n* = 1.909324
    alpha* = -(alpha_n* + 10 (0.148) Vd_n*) = -0.260900
    phi_n* = -(0.05 alpha* + 0.24242 beta*) = 0.250782
  Integrator ICs (each integrates the delta at its inputs):
    phid_n* = -(1 x 0.54242 beta*)                      = +0.531936
    phi*    = -(phi_n* + 4 (0.1056) Vd_n* + 0.2112 A1*)  = -0.250782
              (the g q terms of eqs 3 and 6 cancel: 4 (0.1056) = 0.2112/0.5)
    V*      = -(0.00475 alpha*)                         = +0.0012393
  Pots at Figure 1's settings (its phidd_m = 0.02 and Ydd_m = 0.5: pots 1, 4, 5,
  6, 9, 10, 11 and 64 differ from Appendix A's print by the rescaling).
  The impulse is scaled by 1/10 to fit the machine: with the unit impulse
  the transposed loop (its gain F_s g2/m = 0.69, so 1/(1 - 0.69) = 3.23)
  drives A1* to 8.1 MU at t-bar = 0. The ICs below are the unit-impulse
  values above x 0.1; W's max, 10 x BM_m / V_wm = 10 x 2e7 / 100, undoes it.
machine:
  preset: er1193
elements:
  # ===== rules 1 and 6: the weighting function where V_w entered =====
  - id: Vw_n*
    kind: inverter
    inputs: [{ from: P22* }]
    variable: W_BM
    max: 2000000.0
    units: "N*m per (-V_w m/s)·s"
    definition: "adjoint of −V_w/V_wm: W(BM; t2, t2 − t̄) per unit of −V_w/V_wm"
    equation: "Appendix A (10)"
    note: "rules 1 and 6: Vw_n (the signal that carries −V_w into the vehicle through P22) becomes the output; its one consumer was P22 → alpha at gain 1, so it reads P22* at gain 1 (an inverter). The report's w = a4 β* + a5 α* + a6 BM*: a5 α* is P22*, a4 β* is inside α* (loop), a6 BM* the unrecorded δ"
  # ===== eq 5: alpha (a summer) and its inverter =====
  - id: alpha*
    kind: summer
    inputs:
      - { from: alpha_n*, gain: 1 }
      - { from: P5*, gain: 10 }
    definition: "adjoint of +α/α_m"
    equation: "main text eq 5"
    note: "rule 2: alpha fed the inverter alpha_n (gain 1) and P5 → Vd_n (gain 10); report's α* (row 5 of the modified adjoint matrix: a15 p* + a35 v*)"
  - id: alpha_n*
    kind: summer
    inputs:
      - { from: P10*, gain: 4 }
    definition: "adjoint of −α/α_m"
    equation: "main text eq 5"
    note: "rule 2: alpha_n fed P10 → phidd (gain 4) and P31 → BM (gain 4); the BM* branch carries only the impulse (rule 5: δ-weight 4 × 0.288)"
  # ===== eqs 1, 2: pitch =====
  - id: phidd*
    kind: summer
    inputs:
      - { from: P11*, gain: 10 }
    definition: "adjoint of +Ṗ/φ̈_m"
    equation: "main text eq 1"
    note: "rule 2: phidd fed P11 → phid_n (gain 10); a single ×10 input, so a summer"
  - id: phid_n*
    kind: integrator
    inputs:
      - { from: P12*, gain: 10 }
      - { from: P62*, gain: 1 }
    ic: 0.053193610823281
    definition: "adjoint of −P/φ̇_m"
    equation: "main text eq 1"
    note: "rule 2: phid_n fed P12 → phi (gain 10) and P62 → beta (gain 1); report's p* (ṗ* = a21 q* + a41 β* + a61 BM*); rule 5: IC = −0.54242 β*'s δ-weight, × 0.1"
  - id: phi*
    kind: integrator
    inputs:
      - { from: phi_n*, gain: 1 }
      - { from: P1*, gain: 4 }
      - { from: P65*, gain: 1 }
    ic: -0.025078178654519154
    definition: "adjoint of +q/φ_m"
    equation: "main text eq 2"
    note: "rule 2: phi fed the inverter phi_n (1), P1 → Vd_n (4), P65 → A1 (1); report's q* (q̇* = a32 v* + a42 β* + a52 α* + a62 BM*); rule 5 IC in the notes (× 0.1)"
  - id: phi_n*
    kind: summer
    inputs:
      - { from: P51*, gain: 1 }
      - { from: P61*, gain: 1 }
    definition: "adjoint of −q/φ_m"
    equation: "main text eq 2"
    note: "rule 2: phi_n fed P51 → alpha (1) and P61 → beta (1)"
  # ===== eq 3: translation =====
  - id: Vd_n*
    kind: summer
    inputs:
      - { from: P6*, gain: 10 }
      - { from: P64*, gain: 1 }
    definition: "adjoint of −V̇/Ÿ_m"
    equation: "main text eq 3"
    note: "rule 2: Vd_n fed P6 → V (10) and P64 → A1 (1); in the transposed loop β* → A1_n* → A1* → Vd_n* → β*"
  - id: V*
    kind: integrator
    inputs:
      - { from: P21*, gain: 1 }
    ic: 0.00012392729476627112
    definition: "adjoint of +V/Ẏ_m"
    equation: "main text eq 3"
    note: "rule 2: V fed P21 → alpha (1); report's v* (v̇* = a43 β* + a53 α* + a63 BM*); rule 5: IC = −0.00475 α*'s δ-weight, × 0.1"
  # ===== eq 6 =====
  - id: A1*
    kind: inverter
    inputs:
      - { from: A1_n*, gain: 1 }
    definition: "adjoint of +A_1/A_1m"
    equation: "main text eq 6"
    note: "rule 2: A1 fed the inverter A1_n (1); in the transposed loop"
  - id: A1_n*
    kind: summer
    inputs:
      - { from: P63*, gain: 4 }
    definition: "adjoint of −A_1/A_1m"
    equation: "main text eqs 4, 6"
    note: "rule 2: A1_n fed P63 → beta (4); in the transposed loop (a single ×4 input, so a summer)"
  # ===== eq 4 =====
  - id: beta*
    kind: summer
    inputs:
      - { from: P9*, gain: 4 }
      - { from: P4*, gain: 4 }
    definition: "adjoint of +β/β_m"
    equation: "main text eq 4"
    note: "rule 2: beta fed P9 → phidd (4), P4 → Vd_n (4) and P32 → BM (1); the BM* branch carries only the impulse (δ-weight 0.304); report's β* (row 4: a14 p* + a34 v*); closes the transposed loop β* → P63* → A1_n* → A1* → P64* → Vd_n* → P4* → β*"
  # ===== rule 3: the pots, input and output exchanged (same settings) =====
  - { id: P22*, kind: pot, number: 22, input: alpha*, setting: 0.950, definition: "1/V (Y_wm/α)", equation: "main text eq 5", note: "rule 3: P22 read Vw_n and fed alpha; now reads alpha*, feeds Vw_n* (W) at gain 1: a5 = 1/V" }
  - { id: P51*, kind: pot, number: 51, input: alpha*, setting: 0.05, definition: "φ_m/α_m", equation: "main text eq 5", note: "rule 3: P51 read phi_n and fed alpha (1); now alpha* → phi_n*: a52" }
  - { id: P21*, kind: pot, number: 21, input: alpha*, setting: 0.00475, definition: "1/V (Ẏ_m/α)", equation: "main text eq 5", note: "rule 3: P21 read V and fed alpha (1); now alpha* → V*: a53" }
  - { id: P9*, kind: pot, number: 9, input: phidd*, setting: 0.3035, definition: "F_s X_E/I (β_m/φ̈_m)", equation: "main text eq 1", note: "rule 3: P9 read beta and fed phidd (4); now phidd* → beta*: a14" }
  - { id: P10*, kind: pot, number: 10, input: phidd*, setting: 0.2355, definition: "QF_1/I (α_m/φ̈_m)", equation: "main text eq 1", note: "rule 3: P10 read alpha_n and fed phidd (4); now phidd* → alpha_n*: a15" }
  - { id: P11*, kind: pot, number: 11, input: phid_n*, setting: 0.2, definition: "φ̈_m/φ̇_m", equation: "main text eq 1", note: "rule 3: P11 read phidd and fed phid_n (10); now phid_n* → phidd*" }
  - { id: P12*, kind: pot, number: 12, input: phi*, setting: 0.100, definition: "φ̇_m/φ_m", equation: "main text eq 2", note: "rule 3: P12 read phid_n and fed phi (10); now phi* → phid_n*: a21" }
  - { id: P1*, kind: pot, number: 1, input: Vd_n*, setting: 0.1056, definition: "(F−X)/m (φ_m/Ÿ_m)", equation: "main text eq 3", note: "rule 3: P1 read phi and fed Vd_n (4); now Vd_n* → phi*: a32" }
  - { id: P4*, kind: pot, number: 4, input: Vd_n*, setting: 0.1772, definition: "F_s/m (β_m/Ÿ_m)", equation: "main text eq 3", note: "rule 3: P4 read beta and fed Vd_n (4); now Vd_n* → beta*: a34" }
  - { id: P5*, kind: pot, number: 5, input: Vd_n*, setting: 0.148, definition: "QF_o/m (α_m/Ÿ_m)", equation: "main text eq 3", note: "rule 3: P5 read alpha and fed Vd_n (10); now Vd_n* → alpha*: a35" }
  - { id: P6*, kind: pot, number: 6, input: V*, setting: 0.1, definition: "Ÿ_m/Ẏ_m", equation: "main text eq 3", note: "rule 3: P6 read Vd_n and fed V (10); now V* → Vd_n*" }
  - { id: P64*, kind: pot, number: 64, input: A1*, setting: 0.5, definition: "Ÿ_m/A_1m", equation: "main text eq 6", note: "rule 3: P64 read Vd_n and fed A1 (1); now A1* → Vd_n*" }
  - { id: P65*, kind: pot, number: 65, input: A1*, setting: 0.2112, definition: "g (φ_m/A_1m)", equation: "main text eq 6", note: "rule 3: P65 read phi and fed A1 (1); now A1* → phi*" }
  - { id: P61*, kind: pot, number: 61, input: beta*, setting: 0.24242424242424243, definition: "a_o (φ_m/β_m)", equation: "main text eq 4", note: "rule 3: P61 read phi_n and fed beta (1); now beta* → phi_n*: a42's a0 term" }
  - { id: P62*, kind: pot, number: 62, input: beta*, setting: 0.5424242424242424, definition: "a_1 (φ̇_m/β_m)", equation: "main text eq 4", note: "rule 3: P62 read phid_n and fed beta (1); now beta* → phid_n*: a41's a1 term" }
  - { id: P63*, kind: pot, number: 63, input: beta*, setting: 0.48674242424242425, definition: "g_2 (A_1m/β_m)", equation: "main text eq 4", note: "rule 3: P63 read A1_n and fed beta (4); now beta* → A1_n*" }
recorder:
  channels:
    - { signal: Vw_n*, label: "W BM", units: "N*m per (-V_w m/s)·s", max: 2000000.0 }
    - { signal: alpha*, label: "alpha*" }
    - { signal: beta*, label: "beta*" }
    - { signal: phid_n*, label: "p*" }
    - { signal: phi*, label: "q*" }
    - { signal: V*, label: "v*" }
run:
  method: dopri5
  rtol: 1.0e-9
  atol: 1.0e-12
  sample: 0.01
  modes:
    - { mode: ic, duration: 0 }
    - { mode: op, duration: 10 }
