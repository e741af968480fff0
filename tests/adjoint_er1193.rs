//! End-to-end proofs of the adjoint pass on the ER-1193 patches.
//!
//! 1. Figure 2 (`patchboards/er1193-fig2.yaml`, written by hand from the six
//!    rules) is the same patch as `anacomp_adjoint::adjoint` of Figure 1's
//!    vehicle for the input V_w and the output BM, up to element names
//!    (petgraph isomorphism), with the same impulse ICs.
//! 2. The adjoint of the adjoint is Figure 1's vehicle again.
//! 3. Figure 1 made time-varying (`er1193-fig1-tv.yaml`): the adjoint run at
//!    t̄ = t2 − t1 equals direct impulse runs at t1 read at t2.
//! 4. Figure 16 with its weighting filter, input I, outputs BM and Yd: the
//!    same against direct runs.
//!
//! The input point. In Figure 1 the wind enters the vehicle where pot P22
//! (1/V) reads `Vw_n` (−V_w/V_wm); `Vw` (+V_w) feeds only the filter's own
//! feedback. `anacomp_adjoint::adjoint` refuses both `Vw` and `Vw_n` on the
//! full Figure 1 ("the input point is inside a feedback loop": the filter
//! loop Vw_n → Vw → P52 → Vwd → P55 → Vw_n), although its comment says the
//! generator is cut off. So the filter is cut off here, as the report's
//! Figure 2 does: `Vw_n` becomes a white-noise source (the wind itself)
//! feeding P22 exactly as before, and the input is `Vw_n`.

use anacomp_adjoint::{adjoint, Adjoint, Request};
use anacomp_netlist::{validate, ElementKind, Ic, Mode, Netlist, Part, ValidateOptions};
use anacomp_patch::{ElementSpec, InputSpec, PatchFile, Sp};
use anacomp_program::Program;
use anacomp_run::{run, Record, RunOptions, Solver};
use petgraph::graph::{DiGraph, NodeIndex};
use std::collections::BTreeMap;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../");

fn tight() -> Solver {
    Solver::dopri5(1e-11, 1e-13).unwrap()
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(format!("{ROOT}{rel}")).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn net_of(name: &str, text: &str) -> Netlist {
    let p = anacomp_patch::load_str(name, text).unwrap_or_else(|e| panic!("{name}: {e}"));
    validate(&p, ValidateOptions::default())
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .0
}

fn reload(file: &PatchFile) -> Netlist {
    net_of("adjoint.yaml", &anacomp_patch::to_yaml(file).unwrap())
}

/// Figure 1 with its Press filter cut off where V_w enters the vehicle:
/// `Vw_n` (the filter's output integrator, −V_w/V_wm) becomes a white-noise
/// source of the same id, so P22 reads the wind itself.
fn fig1_vehicle() -> Netlist {
    let text = read("patchboards/er1193-fig1.yaml");
    let old = "  - id: Vw_n\n    kind: integrator\n    inputs:\n      - { from: P55, gain: 1 }\n      - { from: P57, gain: 1 }\n    ic: -0.18158415959529095\n";
    assert!(text.contains(old), "Figure 1's Vw_n block has changed");
    let text = text.replace(
        old,
        "  - id: Vw_n\n    kind: noise\n    intensity: 0\n    seed: 2\n",
    );
    net_of("er1193-fig1-cut.yaml", &text)
}

fn req(input: &str, output: &str, t2: f64) -> Request {
    Request {
        input: input.into(),
        output: output.into(),
        t2,
        mean_square: false,
        step_response: false,
    }
}

/// The patch as a labelled graph: a node per element, labelled by its kind
/// (and a pot's setting); an edge source → consumer per input, labelled by
/// the input gain (1 for inverters, pots, multipliers, function generators).
fn graph(net: &Netlist, skip: &[&str]) -> DiGraph<(String, f64), f64> {
    let mut g = DiGraph::new();
    let mut idx: BTreeMap<usize, NodeIndex> = BTreeMap::new();
    for (i, e) in net.elements.iter().enumerate() {
        if skip.contains(&e.name.as_str()) {
            continue;
        }
        let setting = if let Part::Pot { setting, .. } = e.part {
            setting
        } else {
            0.0
        };
        idx.insert(i, g.add_node((e.kind().name().to_string(), setting)));
    }
    for (i, e) in net.elements.iter().enumerate() {
        let Some(&to) = idx.get(&i) else { continue };
        let ins: Vec<(usize, f64)> = e
            .part
            .inputs()
            .iter()
            .map(|x| (x.source.index(), x.gain))
            .collect();
        for (from, gain) in ins {
            if let Some(&f) = idx.get(&from) {
                g.add_edge(f, to, gain);
            }
        }
    }
    g
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
}

fn isomorphic(a: &DiGraph<(String, f64), f64>, b: &DiGraph<(String, f64), f64>) -> bool {
    petgraph::algo::is_isomorphic_matching(
        a,
        b,
        |x, y| x.0 == y.0 && close(x.1, y.1),
        |x, y| close(*x, *y),
    )
}

fn ic_of(net: &Netlist, name: &str) -> f64 {
    let i = net.find(name).unwrap_or_else(|| panic!("no {name}"));
    let e = &net.elements[i.index()];
    let Part::Integrator {
        ic: Ic::Value(v), ..
    } = e.part
    else {
        panic!("{name} is a {}", e.kind())
    };
    v
}

#[test]
fn figure_2_by_hand_is_the_adjoint_of_figure_1() {
    let fig1 = fig1_vehicle();
    let adj = adjoint(&fig1, &req("Vw_n", "BM", 10.0)).unwrap();
    let tool = reload(&adj.file);
    let fig2 = net_of("er1193-fig2.yaml", &read("patchboards/er1193-fig2.yaml"));
    let (gt, g2) = (graph(&tool, &[]), graph(&fig2, &[]));
    assert_eq!(
        (gt.node_count(), gt.edge_count()),
        (g2.node_count(), g2.edge_count()),
        "element and wire counts of the tool's adjoint and the hand-made Figure 2"
    );
    assert!(
        isomorphic(&gt, &g2),
        "the tool's adjoint and Figure 2 must be isomorphic (kinds, pot settings and gains equal within 1e-12 relative)"
    );
    // The ICs: the hand values are the unit impulse × 1/10 (Figure 2's notes:
    // the transposed loop's gain 1/(1 − F_s g2/m) = 3.23 would take A1* to
    // 8 MU), and W's max undoes it; the tool's are scaled by its own factor.
    const HAND_SCALE: f64 = 0.1;
    let w = fig2.element(fig2.find("Vw_n*").unwrap());
    assert_eq!(
        w.scale.as_ref().unwrap().max,
        2e7 / 100.0 / HAND_SCALE,
        "W's max undoes Figure 2's impulse scale"
    );
    assert_eq!(adj.ics.len(), 3, "three adjoint integrators p*, q*, v*");
    for (id, ic) in &adj.ics {
        let hand = ic_of(&fig2, id) / HAND_SCALE;
        let tool_unit = ic / adj.impulse_scale;
        println!(
            "IC {id}: tool {tool_unit:.17e}, Figure 2 {hand:.17e}, relative difference {:.1e}",
            (tool_unit - hand).abs() / hand.abs()
        );
        assert!(
            (tool_unit - hand).abs() <= 1e-12 * hand.abs(),
            "IC of {id}: tool {tool_unit:e} (impulse scale {}) vs Figure 2 {hand:e} (tol 1e-12 relative)",
            adj.impulse_scale
        );
    }
    // a6·BM*: the direct feedthrough −P22 × α*'s impulse weight, −0.95 × (−0.260900).
    let d = adj.direct / adj.impulse_scale;
    assert!(
        (d - 0.24785458953254244).abs() < 1e-12,
        "direct feedthrough {d} vs 0.24785458953254244 (tol 1e-12)"
    );
    // On the full Figure 1 the input point Vw_n cuts the weighting filter off
    // (its inputs are not part of the system seen from the wind), so the pass
    // gives Figure 2 directly, without the noise-source stand-in.
    let full = net_of("er1193-fig1.yaml", &read("patchboards/er1193-fig1.yaml"));
    let adj_full = adjoint(&full, &req("Vw_n", "BM", 10.0)).unwrap();
    assert!(
        isomorphic(&graph(&reload(&adj_full.file), &[]), &g2),
        "adjoint(full Figure 1, input Vw_n) is Figure 2"
    );
}

/// The state jump B: the derivative of every state per unit input, all
/// states zero, clocks at their start (the patch's ICs and time bases as given).
fn input_jump(net: &Netlist, input: &str, ts: f64) -> Vec<(String, f64)> {
    let s = net.find(input).unwrap();
    let prog = Program::compile(net).unwrap();
    let mut ws = prog.new_workspace();
    let mut y0 = vec![0.0; prog.n_states()];
    prog.initial_state(&mut ws, &mut y0).unwrap();
    let slots: Vec<u32> = prog.state_slots().collect();
    for (k, &slot) in slots.iter().enumerate() {
        if net.elements[slot as usize].kind() == ElementKind::Integrator {
            y0[k] = 0.0;
        }
    }
    let mut d0 = vec![0.0; y0.len()];
    let mut d1 = vec![0.0; y0.len()];
    ws.values[s.index()] = 0.0;
    prog.rhs(&mut ws, Mode::Op, &y0, &mut d0).unwrap();
    ws.values[s.index()] = 1.0 / ts;
    prog.rhs(&mut ws, Mode::Op, &y0, &mut d1).unwrap();
    slots
        .iter()
        .enumerate()
        .filter(|(_, &slot)| net.elements[slot as usize].kind() == ElementKind::Integrator)
        .map(|(k, &slot)| (net.elements[slot as usize].name.clone(), d1[k] - d0[k]))
        .collect()
}

/// The adjoint of the adjoint gives back the original.
///
/// Design: take an output that is an integrator, phi (q). Its adjoint phi* is
/// an integrator whose impulse is its IC (rule 5), and the adjoint's output is
/// W = Vw_n*. To take the adjoint again the adjoint needs an input: a white-
/// noise source N is patched into phi* (gain 1), which is exactly where the
/// second adjoint's impulse lands, and the output is W = Vw_n*. By the rules,
/// the second adjoint has X** for every X of the first, pots reversed twice
/// (back where they were), N* = the observation of phi**, and the impulse into
/// Vw_n** is propagated through P22** into alpha**: Vw_n** and P22** carry
/// only the impulse and are left off, and the ICs are the input's state jump
/// B of Figure 1. So: second adjoint minus N* ≅ Figure 1's vehicle on the path
/// from V_w to phi (no BM, P31, P32, nothing of the filter, minus the input
/// Vw_n and its pot P22), N* reads phi** at gain 1, and the ICs equal B.
#[test]
fn the_adjoint_of_the_adjoint_is_figure_1() {
    let fig1 = fig1_vehicle();
    let adj1 = adjoint(&fig1, &req("Vw_n", "phi", 10.0)).unwrap();
    let mut file = adj1.file.clone();
    let els = &mut file.elements.value;
    let phi_star = els
        .iter_mut()
        .find(|e| e.value.id.value == "phi*")
        .expect("phi*");
    assert_eq!(phi_star.value.kind.value, "integrator");
    phi_star
        .value
        .inputs
        .get_or_insert_with(|| Sp::new(Vec::new()))
        .value
        .push(Sp::new(InputSpec::new("N", 1.0)));
    els.push(Sp::new(ElementSpec {
        id: Sp::new("N".into()),
        kind: Sp::new("noise".into()),
        intensity: Some(Sp::new(0.0)),
        seed: Some(Sp::new(3)),
        note: Some("the second adjoint's input: where its impulse enters (phi*)".into()),
        ..ElementSpec::default()
    }));
    let net2 = reload(&file);
    let adj2 = adjoint(&net2, &req("N", &adj1.w_id, 10.0)).unwrap();
    let back = reload(&adj2.file);
    assert_eq!(adj2.w_id, "N*");
    // N* observes phi**.
    let n = back.find("N*").unwrap();
    let phi2 = back.find("phi**").expect("phi**").index();
    let Part::Inverter { input } = &back.elements[n.index()].part else {
        panic!("N* is a {}", back.elements[n.index()].kind())
    };
    assert_eq!(input.index(), phi2, "N* reads phi**");
    let vehicle_skip = [
        "I", "P56", "P57", "intI_n", "Vwd", "Vw", "intVw", "P52", "P53", "P54", "P55", "Vw_n",
        "P22", "BM", "P31", "P32",
    ];
    let (g_back, g_fig1) = (graph(&back, &["N*"]), graph(&fig1, &vehicle_skip));
    assert_eq!(
        (g_back.node_count(), g_back.edge_count()),
        (g_fig1.node_count(), g_fig1.edge_count()),
        "element and wire counts of the adjoint of the adjoint and Figure 1's vehicle"
    );
    assert!(
        isomorphic(&g_back, &g_fig1),
        "adjoint of the adjoint must be isomorphic to Figure 1's vehicle (settings and gains within 1e-12 relative)"
    );
    // The names come back too: X** for every vehicle element X.
    for e in &fig1.elements {
        if !vehicle_skip.contains(&e.name.as_str()) {
            assert!(
                back.find(&format!("{}**", e.name)).is_some(),
                "{}** missing",
                e.name
            );
        }
    }
    // ICs: the impulse into Vw_n** is the input's state jump B of Figure 1.
    let b = input_jump(&fig1, "Vw_n", 1.0);
    for (id, ic) in &adj2.ics {
        let x = id.trim_end_matches("**");
        let want = b.iter().find(|(n, _)| n == x).expect("state of Figure 1").1;
        let got = ic / adj2.impulse_scale;
        assert!(
            (got - want).abs() <= 1e-12 * (1.0 + want.abs()),
            "IC of {id}: {got:e} vs Figure 1's B[{x}] {want:e} (tol 1e-12 relative)"
        );
    }
}

/// The adjoint's W trace in physical units, on its sample grid (raw adjoint).
fn adjoint_w(adj: &Adjoint) -> (Vec<f64>, Vec<f64>) {
    let an = reload(&adj.file);
    let prog = Program::compile(&an).unwrap();
    let w = an.find(&adj.w_id).unwrap().0;
    let r = run(
        &an,
        &prog,
        &RunOptions {
            solver: Some(tight()),
            record: Record::Slots(vec![w]),
            halt_on_overload: false,
            ..RunOptions::default()
        },
    )
    .unwrap();
    let w = r.traces[0].iter().map(|v| v * adj.w_per_mu).collect();
    (r.time, w)
}

/// W(t2, t1) by a direct run (as `direct_w` in crates/adjoint/src/tests.rs):
/// every IC 0, the time bases advanced to t1, the state set to the jump B(t1)
/// of a unit impulse of the input, the original patch run from t1 to t2.
fn direct_w(net: &Netlist, input: &str, output: &str, t1: f64, t2: f64) -> f64 {
    let mut net = net.clone();
    let s = net.find(input).unwrap();
    if let Part::Noise { intensity, .. } = &mut net.elements[s.index()].part {
        *intensity = 0.0;
    }
    let ts = net.run.time_scale;
    for e in net.elements.iter_mut() {
        if let Part::TimeBase { start, rate } = &mut e.part {
            *start += *rate * t1 * ts;
        }
        if let Part::Integrator { ic, .. } = &mut e.part {
            *ic = Ic::Value(0.0);
        }
    }
    for (name, b) in input_jump(&net, input, ts) {
        let i = net.find(&name).unwrap().index();
        if let Part::Integrator { ic, .. } = &mut net.elements[i].part {
            *ic = Ic::Value(b);
        }
    }
    let prog = Program::compile(&net).unwrap();
    let y = net.find(output).unwrap().0;
    let r = run(
        &net,
        &prog,
        &RunOptions {
            solver: Some(tight()),
            until: Some(t2 - t1),
            record: Record::Slots(vec![y]),
            halt_on_overload: false,
            ..RunOptions::default()
        },
    )
    .unwrap();
    let scale = |i: usize| net.elements[i].scale.as_ref().map(|s| s.max).unwrap_or(1.0);
    r.traces[0].last().unwrap() * scale(y as usize) / scale(s.index())
}

/// Max |direct − adjoint| / peak |W| over the impulse times `t1s`.
fn worst_discrepancy(net: &Netlist, input: &str, output: &str, t2: f64, t1s: &[f64]) -> f64 {
    let adj = adjoint(net, &req(input, output, t2)).unwrap();
    let (t, w) = adjoint_w(&adj);
    let peak = w.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(peak > 0.0, "W of {output} is zero");
    let mut worst = 0.0f64;
    for &t1 in t1s {
        let d = direct_w(net, input, output, t1, t2);
        let i = t
            .iter()
            .position(|&x| (x - (t2 - t1)).abs() < 1e-9)
            .expect("t̄ on the sample grid");
        worst = worst.max((d - w[i]).abs() / peak);
    }
    println!(
        "{}: W({output}) for input {input}, t2 = {t2}: peak {peak:.6e}, max |direct − adjoint| / peak = {worst:.3e} over {} impulse times",
        net.title,
        t1s.len()
    );
    worst
}

#[test]
fn time_varying_figure_1_adjoint_equals_direct_runs() {
    let net = net_of(
        "er1193-fig1-tv.yaml",
        &read("patchboards/er1193-fig1-tv.yaml"),
    );
    // Rule 4 in the generated patch: the time base starts at T(t2) = 1 and runs back.
    let adj = adjoint(&net, &req("Vw_n", "BM", 20.0)).unwrap();
    let an = reload(&adj.file);
    let Part::TimeBase { start, rate } = an.elements[an.find("T~").expect("T~").index()].part
    else {
        panic!("T~ is not a time base")
    };
    assert!(
        (start - 1.0).abs() < 1e-12 && (rate + 0.05).abs() < 1e-15,
        "T~ starts at {start} with rate {rate}: want 1 and −0.05 (tol 1e-12)"
    );
    let t1s: Vec<f64> = (0..21).map(|k| 0.5 + 0.9 * k as f64).collect();
    let worst = worst_discrepancy(&net, "Vw_n", "BM", 20.0, &t1s);
    assert!(
        worst <= 1e-6,
        "time-varying Figure 1: max |direct − adjoint| / peak W = {worst:e} (tol 1e-6)"
    );
}

/// Figure 2 run as it stands: its W channel at t̄ = t2 − t1 equals direct
/// impulse runs of Figure 1's vehicle at t1 read at t2 (the hand-made patch
/// is right numerically, not only structurally).
#[test]
fn figure_2_run_equals_direct_runs_of_figure_1() {
    let fig1 = fig1_vehicle();
    let fig2 = net_of("er1193-fig2.yaml", &read("patchboards/er1193-fig2.yaml"));
    let adj = adjoint(&fig1, &req("Vw_n", "BM", 10.0)).unwrap();
    // Both undo their impulse scale in W's max: per unit impulse, W per MU
    // is BM_m/V_wm = 2e5 for both (Figure 2's impulse is 1/10, the tool's its own).
    let w_max = fig2
        .element(fig2.find("Vw_n*").unwrap())
        .scale
        .as_ref()
        .unwrap()
        .max;
    for (who, per_mu) in [
        ("tool", adj.w_per_mu * adj.impulse_scale),
        ("Figure 2", w_max * 0.1),
    ] {
        assert!(
            (per_mu - 200000.0).abs() < 1e-6,
            "{who}: W per MU per unit impulse {per_mu} vs BM_m/V_wm = 2e5 (tol 1e-6)"
        );
    }
    let prog = Program::compile(&fig2).unwrap();
    let w = fig2.find("Vw_n*").unwrap().0;
    let r = run(
        &fig2,
        &prog,
        &RunOptions {
            solver: Some(tight()),
            record: Record::Slots(vec![w]),
            ..RunOptions::default()
        },
    )
    .unwrap();
    let wv: Vec<f64> = r.traces[0].iter().map(|v| v * w_max).collect();
    let peak = wv.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst = 0.0f64;
    for k in 0..20 {
        let t1 = 0.25 + 0.48 * k as f64;
        let d = direct_w(&fig1, "Vw_n", "BM", t1, 10.0);
        let i = r
            .time
            .iter()
            .position(|&x| (x - (10.0 - t1)).abs() < 1e-9)
            .expect("t̄ on the sample grid");
        worst = worst.max((d - wv[i]).abs() / peak);
    }
    println!("Figure 2 (by hand): peak W {peak:.6e} N·m per (m/s)·s, max |direct − Figure 2| / peak = {worst:.3e} over 20 impulse times");
    assert!(
        worst <= 1e-6,
        "Figure 2 against direct runs of Figure 1: {worst:e} of peak W (tol 1e-6)"
    );
}

#[test]
fn figure_16_with_the_filter_adjoint_equals_direct_runs() {
    let net = net_of("er1193-fig16.yaml", &read("patchboards/er1193-fig16.yaml"));
    let t1s: Vec<f64> = (0..20).map(|k| 0.25 + 0.48 * k as f64).collect();
    for output in ["BM", "Yd"] {
        let worst = worst_discrepancy(&net, "I", output, 10.0, &t1s);
        assert!(
            worst <= 1e-6,
            "Figure 16, W({output}) for input I: max |direct − adjoint| / peak W = {worst:e} (tol 1e-6)"
        );
    }
}

/// The adjoint run's time is t̄ = t2 − t1, and its chart says so: the
/// patch's `run: time_axis` becomes the recording's time label (the strip
/// chart's axis caption); the original keeps "time, s".
#[test]
fn the_adjoint_chart_labels_its_time_axis_t_bar() {
    let net = fig1_vehicle();
    let adj = adjoint(&net, &req("Vw_n", "BM", 10.0)).unwrap();
    let text = anacomp_patch::to_yaml(&adj.file).unwrap();
    assert!(
        text.contains(&format!("time_axis: {}", anacomp_adjoint::TIME_AXIS)),
        "{text}"
    );
    assert_eq!(anacomp_adjoint::TIME_AXIS, "t\u{304} = t₂ − t₁ (s)");
    let back = reload(&adj.file);
    let rec = anacomp_run::Recording::new(&back, &[0.0, 1.0], &[], String::new());
    assert_eq!(rec.time_label, anacomp_adjoint::TIME_AXIS);
    let rec = anacomp_run::Recording::new(&net, &[0.0, 1.0], &[], String::new());
    assert_eq!(rec.time_label, "time, s");
}

/// W and its mean square are physical values: their channels carry the
/// output's units (the <BM²> lane was charted "MU" when its channel named
/// no units and its max made it physical).
#[test]
fn the_adjoint_channels_carry_physical_units() {
    let net = fig1_vehicle();
    let mut r = req("Vw_n", "BM", 10.0);
    r.mean_square = true;
    let adj = adjoint(&net, &r).unwrap();
    let back = reload(&adj.file);
    let units: Vec<&str> = back.channels.iter().map(|c| c.units.as_str()).collect();
    assert_eq!(units.len(), 2, "{units:?}");
    assert!(units[0].contains(" per ") && units[0] != "MU", "{units:?}");
    assert!(units[1].ends_with(")² per unit intensity"), "{units:?}");
}
