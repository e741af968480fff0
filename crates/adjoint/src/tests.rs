//! The adjoint proved against direct runs and against the transposition it
//! must be: analytic first-order systems, a time-varying system checked at
//! many impulse times, and random linear patches whose state matrices must
//! transpose.

use anacomp_netlist::{validate, Ic, Netlist, Part, ValidateOptions};
use anacomp_program::Program;
use anacomp_run::{run, Record, RunOptions, Solver};
use proptest::prelude::*;

use crate::{adjoint, Request};

fn net_of(text: &str) -> Netlist {
    let p = anacomp_patch::load_str("t.yaml", text).unwrap_or_else(|e| panic!("{e}"));
    validate(&p, ValidateOptions::default())
        .unwrap_or_else(|e| panic!("{e}\n{text}"))
        .0
}

fn reload(file: &anacomp_patch::PatchFile) -> Netlist {
    let text = anacomp_patch::to_yaml(file).unwrap();
    net_of(&text)
}

fn tight() -> Solver {
    Solver::dopri5(1e-11, 1e-13).unwrap()
}

/// The adjoint's W trace (physical), sampled on its run grid.
fn adjoint_w(net: &Netlist, input: &str, output: &str, t2: f64) -> (Vec<f64>, Vec<f64>) {
    let adj = adjoint(
        net,
        &Request {
            input: input.into(),
            output: output.into(),
            t2,
            mean_square: false,
            step_response: false,
        },
    )
    .unwrap();
    let an = reload(&adj.file);
    let prog = Program::compile(&an).unwrap();
    let r = run(
        &an,
        &prog,
        &RunOptions {
            solver: Some(tight()),
            record: Record::Channels,
            ..RunOptions::default()
        },
    )
    .unwrap();
    let w = r.traces[0].iter().map(|v| v * adj.w_per_mu).collect();
    (r.time, w)
}

/// W(t2, t1) by a direct run: the impulse at t1 as a jump of the state by
/// B(t1), then the original patch run from t1 to t2.
pub(crate) fn direct_w(net: &Netlist, input: &str, output: &str, t1: f64, t2: f64) -> f64 {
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
    // B(t1): the derivative of every state per unit input, all states zero but the clocks.
    let prog = Program::compile(&net).unwrap();
    let mut ws = prog.new_workspace();
    let mut y0 = vec![0.0; prog.n_states()];
    prog.initial_state(&mut ws, &mut y0).unwrap();
    let mut d0 = vec![0.0; y0.len()];
    let mut d1 = vec![0.0; y0.len()];
    ws.values[s.index()] = 0.0;
    prog.rhs(&mut ws, anacomp_netlist::Mode::Op, &y0, &mut d0)
        .unwrap();
    ws.values[s.index()] = 1.0 / ts;
    prog.rhs(&mut ws, anacomp_netlist::Mode::Op, &y0, &mut d1)
        .unwrap();
    let slots: Vec<u32> = prog.state_slots().collect();
    for (k, &slot) in slots.iter().enumerate() {
        if let Part::Integrator { ic, .. } = &mut net.elements[slot as usize].part {
            *ic = Ic::Value(d1[k] - d0[k]);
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
            ..RunOptions::default()
        },
    )
    .unwrap();
    let y_max = net.elements[y as usize]
        .scale
        .as_ref()
        .map(|s| s.max)
        .unwrap_or(1.0);
    let u_max = net.elements[s.index()]
        .scale
        .as_ref()
        .map(|s| s.max)
        .unwrap_or(1.0);
    r.traces[0].last().unwrap() * y_max / u_max
}

const HEAD: &str = "title: t\nmachine: { preset: er1193 }\n";

/// x' = −0.5·x − 0.8·u, u a noise input, x recorded.
fn first_order() -> Netlist {
    net_of(&format!(
        "{HEAD}elements:\n  - {{id: U, kind: noise, intensity: 0, seed: 1}}\n  - {{id: X, kind: integrator, inputs: [{{from: PA}}, {{from: PB}}]}}\n  - {{id: PA, kind: pot, setting: 0.5, input: X}}\n  - {{id: PB, kind: pot, setting: 0.8, input: U}}\nrecorder:\n  channels: [{{signal: X}}]\n"
    ))
}

#[test]
fn first_order_system_has_the_analytic_weighting_function() {
    // x' = −0.5·x − 0.8·u: W(t2, t1) = −0.8·e^{−0.5 (t2 − t1)}.
    let net = first_order();
    let adj = adjoint(
        &net,
        &Request {
            input: "U".into(),
            output: "X".into(),
            t2: 4.0,
            mean_square: false,
            step_response: false,
        },
    )
    .unwrap();
    assert_eq!(adj.ics.len(), 1);
    assert_eq!(adj.ics[0].0, "X*");
    assert!(
        (adj.ics[0].1 / adj.impulse_scale - 1.0).abs() < 1e-15,
        "rule 5: unit impulse into the output integrator"
    );
    let (t, w) = adjoint_w(&net, "U", "X", 4.0);
    for (tb, wv) in t.iter().zip(&w) {
        let want = -0.8 * (-0.5 * tb).exp();
        assert!(
            (wv - want).abs() < 1e-9,
            "t̄ = {tb}: {wv} vs {want} (tol 1e-9)"
        );
    }
    let d = direct_w(&net, "U", "X", 1.5, 4.0);
    assert!(
        (d - (-0.8 * (-0.5f64 * 2.5).exp())).abs() < 1e-9,
        "direct {d}"
    );
}

#[test]
fn the_step_response_is_the_integral_of_w_in_the_same_run() {
    // x' = −0.5·x − 0.8·u: a unit step at u from t2 − t̄ on gives
    // x(t2) = −1.6·(1 − e^{−0.5 t̄}).
    let net = first_order();
    let adj = adjoint(
        &net,
        &Request {
            input: "U".into(),
            output: "X".into(),
            t2: 4.0,
            mean_square: true,
            step_response: true,
        },
    )
    .unwrap();
    let step = adj.step_id.clone().expect("a step-response integrator");
    let an = reload(&adj.file);
    let prog = Program::compile(&an).unwrap();
    let slot = an.find(&step).unwrap().0;
    let r = run(
        &an,
        &prog,
        &RunOptions {
            solver: Some(tight()),
            record: Record::Slots(vec![slot]),
            ..RunOptions::default()
        },
    )
    .unwrap();
    let per_mu = an
        .element(an.find(&step).unwrap())
        .scale
        .as_ref()
        .unwrap()
        .max;
    assert_eq!(per_mu, adj.w_per_mu);
    for (tb, v) in r.time.iter().zip(&r.traces[0]) {
        let want = -1.6 * (1.0 - (-0.5 * tb).exp());
        assert!(
            (v * per_mu - want).abs() < 1e-9,
            "t̄ = {tb}: {} vs {want} (tol 1e-9)",
            v * per_mu
        );
    }
    assert!(an.channels.iter().any(|c| c.label == "step X"));
}

/// A second-order system with an algebraic output and time-varying
/// coefficients from function generators on a time base: the report's rule 4.
fn time_varying() -> String {
    format!(
        "{HEAD}elements:\n\
         \x20 - {{id: U, kind: noise, intensity: 0, seed: 1, max: 2, units: m/s}}\n\
         \x20 - {{id: T, kind: timebase, rate: 0.1}}\n\
         \x20 - {{id: F, kind: function, input: T, table: [[0, 0.4], [0.5, 0.9], [1, 0.6]]}}\n\
         \x20 - {{id: G, kind: function, input: T, table: [[0, 0.2], [1, 0.7]]}}\n\
         \x20 - {{id: MF, kind: multiplier, inputs: [{{from: F}}, {{from: X}}]}}\n\
         \x20 - {{id: MG, kind: multiplier, inputs: [{{from: G}}, {{from: U}}]}}\n\
         \x20 - {{id: V, kind: integrator, inputs: [{{from: MF, gain: 4}}, {{from: PD}}, {{from: MG, gain: 4}}]}}\n\
         \x20 - {{id: PD, kind: pot, setting: 0.6, input: V}}\n\
         \x20 - {{id: N, kind: inverter, inputs: [{{from: V}}]}}\n\
         \x20 - {{id: X, kind: integrator, inputs: [{{from: N, gain: 1}}]}}\n\
         \x20 - {{id: PY1, kind: pot, setting: 0.3, input: V}}\n\
         \x20 - {{id: PY2, kind: pot, setting: 0.7, input: X}}\n\
         \x20 - {{id: Y, kind: summer, inputs: [{{from: PY1}}, {{from: PY2, gain: 4}}, {{from: U}}], max: 5, units: N}}\n\
         recorder:\n  channels: [{{signal: Y}}]\n"
    )
}

#[test]
fn time_varying_adjoint_equals_direct_runs_at_many_impulse_times() {
    let net = net_of(&time_varying());
    let t2 = 10.0;
    let adj = adjoint(
        &net,
        &Request {
            input: "U".into(),
            output: "Y".into(),
            t2,
            mean_square: false,
            step_response: false,
        },
    )
    .unwrap();
    // Y has a direct path from U: W contains 5/2 · (−1)·δ, reported, not recorded.
    assert!(
        (adj.direct / adj.impulse_scale + 1.0).abs() < 1e-12,
        "D = {}",
        adj.direct
    );
    let (t, w) = adjoint_w(&net, "U", "Y", t2);
    let peak = w.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst = 0.0f64;
    for k in 0..24 {
        let t1 = 0.2 + k as f64 * 0.4;
        let d = direct_w(&net, "U", "Y", t1, t2);
        let tb = t2 - t1;
        let i = t
            .iter()
            .position(|&x| (x - tb).abs() < 1e-9)
            .expect("t̄ on the sample grid");
        worst = worst.max((d - w[i]).abs() / peak);
    }
    assert!(
        worst < 1e-6,
        "max |direct − adjoint| / peak W = {worst:e} (tol 1e-6)"
    );
}

/// A random linear patch: summers, pots and integrators, fed by one noise input.
fn random_linear() -> impl Strategy<Value = String> {
    (2usize..5, 2usize..8, any::<u64>()).prop_map(|(n_int, n_alg, seed)| {
        let mut r = seed | 1;
        let mut next = move |m: usize| {
            r ^= r << 13;
            r ^= r >> 7;
            r ^= r << 17;
            (r % m as u64) as usize
        };
        let gains = [1, 4, 10];
        let mut lines = vec!["  - {id: U, kind: noise, intensity: 0, seed: 1}".to_string()];
        let mut pool: Vec<String> = (0..n_int).map(|i| format!("I{i}")).collect();
        pool.push("U".into());
        for k in 0..n_alg {
            let id = format!("E{k}");
            if next(2) == 0 {
                lines.push(format!(
                    "  - {{id: {id}, kind: pot, setting: 0.{}, input: {}}}",
                    next(9) + 1,
                    pool[next(pool.len())]
                ));
            } else {
                let ins: Vec<String> = (0..1 + next(3))
                    .map(|_| {
                        format!(
                            "{{from: {}, gain: {}}}",
                            pool[next(pool.len())],
                            gains[next(3)]
                        )
                    })
                    .collect();
                lines.push(format!(
                    "  - {{id: {id}, kind: summer, inputs: [{}]}}",
                    ins.join(", ")
                ));
            }
            pool.push(id);
        }
        for i in 0..n_int {
            let ins: Vec<String> = (0..1 + next(2))
                .map(|_| {
                    format!(
                        "{{from: {}, gain: {}}}",
                        pool[n_int + next(pool.len() - n_int)],
                        gains[next(3)]
                    )
                })
                .collect();
            lines.push(format!(
                "  - {{id: I{i}, kind: integrator, inputs: [{}]}}",
                ins.join(", ")
            ));
        }
        let out = format!("I{}", next(n_int));
        format!(
            "{HEAD}elements:\n{}\nrecorder:\n  channels: [{{signal: {out}}}]\n# output {out}\n",
            lines.join("\n")
        )
    })
}

fn state_matrix(net: &Netlist) -> (Vec<String>, nalgebra::DMatrix<f64>) {
    let prog = Program::compile(net).unwrap();
    let lf = prog.linear_form().expect("linear patch");
    let names: Vec<String> = prog
        .state_slots()
        .map(|s| net.elements[s as usize].name.clone())
        .collect();
    let n = names.len();
    let mut a = nalgebra::DMatrix::zeros(n, n);
    for (i, row) in lf.derivs.iter().enumerate() {
        for &(c, v) in row {
            if (c as usize) < n {
                a[(i, c as usize)] += v;
            }
        }
    }
    (names, a)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn adjoint_state_matrix_is_the_transpose(text in random_linear()) {
        let net = net_of(&text);
        let out = text.lines().last().unwrap().trim_start_matches("# output ").to_string();
        let adj = match adjoint(&net, &Request { input: "U".into(), output: out.clone(), t2: 1.0, mean_square: false, step_response: false }) {
            Ok(a) => a,
            // The output may not depend on the input in a random patch.
            Err(crate::AdjointError::Unreachable { .. }) => return Ok(()),
            Err(e) => panic!("{e}"),
        };
        let an = reload(&adj.file);
        let (names, a) = state_matrix(&net);
        let (anames, aa) = state_matrix(&an);
        // Adjoint states are the states on a path from U to the output; compare on those.
        for (i, ni) in anames.iter().enumerate() {
            for (j, nj) in anames.iter().enumerate() {
                let oi = names.iter().position(|x| format!("{x}*") == *ni).unwrap();
                let oj = names.iter().position(|x| format!("{x}*") == *nj).unwrap();
                prop_assert!((aa[(i, j)] - a[(oj, oi)]).abs() < 1e-12 * (1.0 + a[(oj, oi)].abs()), "A*[{ni},{nj}] = {} vs A[{},{}] = {}", aa[(i, j)], names[oj], names[oi], a[(oj, oi)]);
            }
        }
    }
}

#[test]
fn refuses_what_has_no_adjoint() {
    let squared = format!(
        "{HEAD}elements:\n  - {{id: U, kind: noise, intensity: 0, seed: 1}}\n  - {{id: M, kind: multiplier, inputs: [{{from: X}}, {{from: X}}]}}\n  - {{id: X, kind: integrator, inputs: [{{from: M}}, {{from: U}}]}}\nrecorder:\n  channels: [{{signal: X}}]\n"
    );
    let e = adjoint(
        &net_of(&squared),
        &Request {
            input: "U".into(),
            output: "X".into(),
            t2: 1.0,
            mean_square: false,
            step_response: false,
        },
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("`M`") && e.to_string().contains("product of two signals"),
        "{e}"
    );
    let two_noises = format!(
        "{HEAD}elements:\n  - {{id: U, kind: noise, intensity: 0, seed: 1}}\n  - {{id: W, kind: noise, intensity: 1, seed: 2}}\n  - {{id: X, kind: integrator, inputs: [{{from: W}}, {{from: U}}]}}\nrecorder:\n  channels: [{{signal: X}}]\n"
    );
    let e = adjoint(
        &net_of(&two_noises),
        &Request {
            input: "U".into(),
            output: "X".into(),
            t2: 1.0,
            mean_square: false,
            step_response: false,
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("`W`"), "{e}");
    // The other way round, the second source is silent (intensity 0): it is
    // a zero signal, so W's weighting function is that of X = −∫W alone.
    let (_, w) = adjoint_w(&net_of(&two_noises), "W", "X", 1.0);
    assert!(
        w.iter().all(|v| (v + 1.0).abs() < 1e-9),
        "W(t̄) = −1 for one machine integration (tol 1e-9): {w:?}"
    );
    // The input point's generator is cut off: X (an integrator in a loop with PA,
    // driven by U) as the input of Z = −∫X leaves only Z's integration: W = +1.
    let looped = format!(
        "{HEAD}elements:\n  - {{id: U, kind: noise, intensity: 0, seed: 1}}\n  - {{id: X, kind: integrator, inputs: [{{from: PA}}, {{from: U}}]}}\n  - {{id: PA, kind: pot, setting: 0.5, input: X}}\n  - {{id: Z, kind: integrator, inputs: [{{from: X}}]}}\n  - {{id: Y, kind: inverter, inputs: [{{from: Z}}]}}\nrecorder:\n  channels: [{{signal: Y}}]\n"
    );
    let net = net_of(&looped);
    let adj = adjoint(
        &net,
        &Request {
            input: "X".into(),
            output: "Z".into(),
            t2: 2.0,
            mean_square: false,
            step_response: false,
        },
    )
    .unwrap();
    assert!(
        !adj.file
            .elements
            .value
            .iter()
            .any(|e| e.value.id.value == "PA*"),
        "the generator of X is cut off"
    );
    let x_star = adj
        .file
        .elements
        .value
        .iter()
        .find(|e| e.value.id.value == "X*")
        .unwrap();
    assert_ne!(
        x_star.value.kind.value, "integrator",
        "rule 6: W is a summing point even at an integrator's output"
    );
    let (_, w) = adjoint_w(&net, "X", "Z", 2.0);
    for v in w {
        // Z = −∫X: a unit impulse of X steps Z by −1, so W(t2, t1) = −1.
        assert!((v + 1.0).abs() < 1e-12, "W = {v}");
    }
}
