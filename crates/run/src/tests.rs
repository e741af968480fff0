//! Analytic checks of the engine: models whose exact solution is known,
//! each with its tolerance, and properties over random patches.

use anacomp_netlist::{validate, Netlist, ValidateOptions};
use anacomp_program::Program;
use proptest::prelude::*;

use crate::{run, Record, Run, RunOptions, Solver, StopReason};

const HEAD: &str = "title: test\nmachine: { preset: er1193 }\n";

fn build(body: &str) -> (Netlist, Program) {
    let text = format!("{HEAD}{body}");
    let p = anacomp_patch::load_str("t.yaml", &text).unwrap_or_else(|e| panic!("{e}"));
    let (n, _) = validate(&p, ValidateOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let prog = Program::compile(&n).unwrap();
    (n, prog)
}

fn go(body: &str, opts: RunOptions) -> Run {
    let (n, p) = build(body);
    run(&n, &p, &opts).unwrap_or_else(|e| panic!("{e}"))
}

fn all(solver: Solver, until: f64) -> RunOptions {
    RunOptions {
        solver: Some(solver),
        until: Some(until),
        record: Record::All,
        ..RunOptions::default()
    }
}

fn last(r: &Run, name: &str) -> f64 {
    *r.trace(name).unwrap().last().unwrap()
}

#[test]
fn exponential_decay() {
    // x' = −0.5 x, x(0) = 0.8.
    let body = "elements:\n  - {id: X, kind: integrator, ic: 0.8, inputs: [{from: P}]}\n  - {id: P, kind: pot, setting: 0.5, input: X}\n";
    for integ in [
        Solver::rk4(1e-3).unwrap(),
        Solver::dopri5(1e-10, 1e-12).unwrap(),
    ] {
        let r = go(body, all(integ, 4.0));
        let x = r.trace("X").unwrap();
        for (i, &t) in r.time.iter().enumerate() {
            let want = 0.8 * (-0.5 * t).exp();
            // RK4 at dt 1e-3 has global error ~1e-14 here; Hermite sampling between steps adds < 1e-12.
            assert!(
                (x[i] - want).abs() < 1e-9,
                "{integ:?} t={t}: {} vs {want} (tol 1e-9)",
                x[i]
            );
        }
    }
}

const OSC: &str = "elements:\n  - {id: A, kind: integrator, ic: 0.5, inputs: [{from: B}]}\n  - {id: B, kind: integrator, ic: 0.0, inputs: [{from: C}]}\n  - {id: C, kind: inverter, inputs: [{from: A}]}\n";

#[test]
fn harmonic_oscillator_dopri5_ten_periods() {
    // A'' = −A: A = 0.5 cos t, B = 0.5 sin t, over 10 periods.
    let t_end = 20.0 * std::f64::consts::PI;
    let r = go(
        OSC,
        RunOptions {
            sample: Some(0.05),
            ..all(Solver::dopri5(1e-10, 1e-12).unwrap(), t_end)
        },
    );
    let (a, b) = (r.trace("A").unwrap(), r.trace("B").unwrap());
    let mut worst = 0.0f64;
    for (i, &t) in r.time.iter().enumerate() {
        worst = worst
            .max((a[i] - 0.5 * t.cos()).abs())
            .max((b[i] - 0.5 * t.sin()).abs());
    }
    // Dense-output samples included; the issue asks for error below 1e-7 of the amplitude.
    assert!(
        worst < 1e-7 * 0.5,
        "max error {worst:e} over 10 periods (tol 5e-8)"
    );
}

#[test]
fn harmonic_oscillator_rk4_is_fourth_order() {
    let t_end = 20.0 * std::f64::consts::PI;
    let err = |dt: f64| {
        let r = go(OSC, all(Solver::rk4(dt).unwrap(), t_end));
        let t = *r.time.last().unwrap();
        assert!((t - t_end).abs() < 1e-9);
        (last(&r, "A") - 0.5 * t.cos())
            .abs()
            .max((last(&r, "B") - 0.5 * t.sin()).abs())
    };
    let (e1, e2) = (err(0.02), err(0.01));
    let ratio = e1 / e2;
    // 4th order: halving dt divides the error by 16.
    assert!(
        (14.0..18.0).contains(&ratio),
        "error ratio {ratio} (e1 {e1:e}, e2 {e2:e}), expected 16 ± 2"
    );
}

#[test]
fn integrator_chain_gives_powers_of_t() {
    // I1 = t, I2 = −t²/2, I3 = t³/6, I4 = −t⁴/24 (each integrator inverts).
    let body = "elements:\n  - {id: R, kind: reference, value: -1}\n  - {id: I1, kind: integrator, inputs: [{from: R}]}\n  - {id: I2, kind: integrator, inputs: [{from: I1}]}\n  - {id: I3, kind: integrator, inputs: [{from: I2}]}\n  - {id: I4, kind: integrator, inputs: [{from: I3}]}\n";
    let r = go(body, all(Solver::rk4(0.01).unwrap(), 1.0));
    for (i, &t) in r.time.iter().enumerate() {
        let want = [t, -t * t / 2.0, t.powi(3) / 6.0, -t.powi(4) / 24.0];
        for (k, w) in want.iter().enumerate() {
            let got = r.trace(&format!("I{}", k + 1)).unwrap()[i];
            // RK4 is exact for polynomials of degree ≤ 4: only rounding remains.
            assert!(
                (got - w).abs() < 1e-13,
                "I{} at t={t}: {got} vs {w} (tol 1e-13)",
                k + 1
            );
        }
    }
}

#[test]
fn multiplier_and_function_generator() {
    // T = t; M = T·T = t²; F = table(T) with breakpoints.
    let body = "elements:\n  - {id: T, kind: timebase, rate: 1}\n  - {id: M, kind: multiplier, inputs: [{from: T}, {from: T}]}\n  - {id: F, kind: function, input: T, table: [[0, 0], [0.25, 0.5], [0.5, -0.5], [1, 0]]}\n";
    let r = go(
        body,
        RunOptions {
            sample: Some(0.01),
            ..all(Solver::rk4(1e-3).unwrap(), 0.9)
        },
    );
    let (m, f) = (r.trace("M").unwrap(), r.trace("F").unwrap());
    for (i, &t) in r.time.iter().enumerate() {
        assert!(
            (m[i] - t * t).abs() < 1e-12,
            "M at {t}: {} (tol 1e-12)",
            m[i]
        );
        let want = if t <= 0.25 {
            2.0 * t
        } else if t <= 0.5 {
            0.5 - 4.0 * (t - 0.25)
        } else {
            -0.5 + (t - 0.5)
        };
        assert!(
            (f[i] - want).abs() < 1e-12,
            "F at {t}: {} vs {want} (tol 1e-12)",
            f[i]
        );
    }
}

#[test]
fn hold_freezes_and_ic_resets() {
    // A ramp through OP 1 s, HOLD 1 s, OP 0.5 s, IC 0.5 s.
    let body = "elements:\n  - {id: R, kind: reference, value: -1}\n  - {id: P, kind: pot, setting: 0.5, input: R}\n  - {id: I, kind: integrator, ic: 0.1, inputs: [{from: P}]}\nrun:\n  modes: [{mode: op, duration: 1}, {mode: hold, duration: 1}, {mode: op, duration: 0.5}, {mode: ic, duration: 0.5}]\n";
    let r = go(
        body,
        RunOptions {
            record: Record::All,
            ..RunOptions::default()
        },
    );
    let x = r.trace("I").unwrap();
    for (i, &t) in r.time.iter().enumerate() {
        let want = if t <= 1.0 + 1e-9 {
            0.1 + 0.5 * t
        } else if t <= 2.0 + 1e-9 {
            0.6
        } else if t < 2.5 - 1e-9 {
            0.6 + 0.5 * (t - 2.0)
        } else if (t - 2.5).abs() < 1e-9 {
            // A sample at the OP → IC switch instant shows the state just before the switch.
            0.85
        } else {
            0.1
        };
        assert!((x[i] - want).abs() < 1e-12, "t={t}: {} vs {want}", x[i]);
    }
    assert_eq!(r.stop, StopReason::Completed { time: 3.0 });
}

#[test]
fn overload_latched_at_analytic_crossing() {
    // x' = x, x(0) = 0.1: x passes 1 MU at t = ln 10.
    let body = "elements:\n  - {id: X, kind: integrator, ic: 0.1, inputs: [{from: N}]}\n  - {id: N, kind: inverter, inputs: [{from: X}]}\n";
    let dt = 1e-3;
    let r = go(body, all(Solver::rk4(dt).unwrap(), 3.0));
    let o = r
        .overloads
        .iter()
        .find(|o| o.element == "X")
        .expect("X overloads");
    let want = 10f64.ln();
    assert!(
        (o.first_time - want).abs() < dt,
        "latched at {} vs ln 10 = {want} (tol one step {dt})",
        o.first_time
    );
    assert!((o.peak - 0.1 * 3f64.exp()).abs() < 1e-6, "peak {}", o.peak);
    let halted = go(
        body,
        RunOptions {
            halt_on_overload: true,
            ..all(Solver::rk4(dt).unwrap(), 3.0)
        },
    );
    match &halted.stop {
        StopReason::HaltedOnOverload { time, element } => {
            assert_eq!(element, "X");
            assert!((time - want).abs() < dt);
        }
        s => panic!("expected a halt, got {s:?}"),
    }
    let (t_last, x_last) = (
        *halted.time.last().unwrap(),
        *halted.trace("X").unwrap().last().unwrap(),
    );
    assert!(
        (t_last - want).abs() < dt,
        "the trace ends at the halt: {t_last}"
    );
    assert!(
        (x_last - 1.0).abs() < 1e-3,
        "at the halt X is at the limit: {x_last}"
    );
    assert!(
        halted.time.windows(2).all(|w| w[1] > w[0]),
        "sample times increase"
    );
}

#[test]
fn an_overload_from_a_step_that_ends_at_the_reference_is_latched_at_that_step() {
    // x = 1e-12 + t at dt = 0.25: at t = 1 the output is 1 + 1e-12 MU, at
    // the reference within the rounding allowance, so not an overload yet;
    // the next step passes the limit, which it did from its start: the
    // latch and the halt say t = 1, not the step's end 1.25.
    let body = "elements:\n  - {id: R, kind: reference, value: -1}\n  - {id: X, kind: integrator, ic: 0.000000000001, inputs: [{from: R}]}\n";
    let ((na, pa), (nb, pb)) = both_paths(body);
    for (net, prog) in [(&na, &pa), (&nb, &pb)] {
        let opts = RunOptions {
            halt_on_overload: true,
            ..all(Solver::rk4(0.25).unwrap(), 2.0)
        };
        let r = run(net, prog, &opts).unwrap();
        let o = r.overloads.iter().find(|o| o.element == "X").unwrap();
        assert!(
            (o.first_time - 1.0).abs() < 1e-9,
            "latched at {}",
            o.first_time
        );
        match &r.stop {
            StopReason::HaltedOnOverload { time, .. } => {
                assert!((time - 1.0).abs() < 1e-9, "halted at {time}")
            }
            s => panic!("expected a halt, got {s:?}"),
        }
    }
}

#[test]
fn linear_algebraic_loop_in_a_run() {
    // Integrator I = t; loop X = −(I + 4·0.5·X) ⇒ X = −I/3.
    let body = "elements:\n  - {id: R, kind: reference, value: -1}\n  - {id: I, kind: integrator, inputs: [{from: R}]}\n  - {id: X, kind: summer, inputs: [{from: I}, {from: P, gain: 4}]}\n  - {id: P, kind: pot, setting: 0.5, input: X}\n";
    let r = go(body, all(Solver::rk4(1e-2).unwrap(), 1.0));
    for (i, &t) in r.time.iter().enumerate() {
        assert!((r.trace("X").unwrap()[i] + t / 3.0).abs() < 1e-14, "t={t}");
    }
}

#[test]
fn runaway_is_a_non_finite_error_naming_the_element() {
    // x' = 10·x·x blows up in finite time; the run must stop with an error, not NaN traces.
    let body = "elements:\n  - {id: X, kind: integrator, ic: 0.5, inputs: [{from: N, gain: 10}]}\n  - {id: M, kind: multiplier, inputs: [{from: X}, {from: X}]}\n  - {id: N, kind: inverter, inputs: [{from: M}]}\n";
    let (n, p) = build(body);
    for integ in [
        Solver::rk4(1e-2).unwrap(),
        Solver::dopri5(1e-6, 1e-9).unwrap(),
    ] {
        let e = run(
            &n,
            &p,
            &RunOptions {
                solver: Some(integ),
                until: Some(5.0),
                ..RunOptions::default()
            },
        )
        .unwrap_err();
        let s = e.to_string();
        assert!(
            matches!(
                e,
                crate::RunError::NonFinite { .. } | crate::RunError::Solver { .. }
            ),
            "{s}"
        );
        assert!(s.contains('X') || s.contains('M') || s.contains('N'), "{s}");
        assert!(
            s.contains("t = 0.2"),
            "x = 0.5/(1 − 5t) blows up at t = 0.2: {s}"
        );
    }
}

#[test]
fn noise_is_reproducible_and_has_the_right_intensity() {
    // X = −∫ n dt is a Wiener process of variance q·t. One long run: the increments over
    // 0.1 s are independent with variance q·0.1; 1000 of them give a 5σ bound of ±22 %.
    let body = "elements:\n  - {id: W, kind: noise, intensity: 0.004, seed: 9}\n  - {id: X, kind: integrator, inputs: [{from: W}]}\nrun: {noise_clock: 0.01, dt: 0.01}\n";
    let opts = RunOptions {
        sample: Some(0.1),
        ..all(Solver::rk4(0.01).unwrap(), 100.0)
    };
    let a = go(body, opts.clone());
    let b = go(body, opts);
    assert_eq!(a.trace("X"), b.trace("X"), "same seed, same run");
    let x = a.trace("X").unwrap();
    let incs: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let var = incs.iter().map(|d| d * d).sum::<f64>() / incs.len() as f64;
    let want = 0.004 * 0.1;
    assert!(
        (var / want - 1.0).abs() < 0.22,
        "increment variance {var:e} vs q·Δt = {want:e} (5σ ≈ 22 %)"
    );
    // And the same noise under dopri5: the value is held per clock tick, so the integral agrees.
    let c = go(
        body,
        RunOptions {
            sample: Some(0.1),
            ..all(Solver::dopri5(1e-10, 1e-12).unwrap(), 100.0)
        },
    );
    let xc = c.trace("X").unwrap();
    for i in 0..x.len() {
        assert!(
            (x[i] - xc[i]).abs() < 1e-9,
            "rk4 and dopri5 integrate the same held noise"
        );
    }
}

/// A random patch of summers, pots and integrators with no algebraic loop:
/// computed elements read integrators and earlier computed elements only.
fn random_patch() -> impl Strategy<Value = Vec<String>> {
    (2usize..5, 2usize..10, any::<u64>()).prop_map(|(n_int, n_alg, seed)| {
        let mut rng = seed | 1;
        let mut next = move |m: usize| {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng % m as u64) as usize
        };
        let gains = [1, 4, 10];
        let mut lines = vec!["  - {id: R, kind: reference, value: 1}".to_string()];
        let mut computed: Vec<String> = vec!["R".into()];
        for k in 0..n_alg {
            let id = format!("E{k}");
            let pool: Vec<String> = computed
                .iter()
                .cloned()
                .chain((0..n_int).map(|i| format!("I{i}")))
                .collect();
            if next(2) == 0 {
                let src = &pool[next(pool.len())];
                lines.push(format!(
                    "  - {{id: {id}, kind: pot, setting: 0.{}, input: {src}}}",
                    next(9) + 1
                ));
            } else {
                let n_in = 1 + next(3);
                let ins: Vec<String> = (0..n_in)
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
            computed.push(id);
        }
        for i in 0..n_int {
            let src = &computed[1 + next(computed.len() - 1)];
            lines.push(format!(
                "  - {{id: I{i}, kind: integrator, ic: 0.0{}, inputs: [{{from: {src}}}]}}",
                next(9)
            ));
        }
        lines
    })
}

fn compile_lines(lines: &[String]) -> (Netlist, Program) {
    build(&format!("elements:\n{}\n", lines.join("\n")))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn tape_order_respects_dependencies(lines in random_patch()) {
        let (net, prog) = compile_lines(&lines);
        let order = prog.evaluation_order();
        let mut done = vec![false; net.elements.len()];
        for s in prog.state_slots() { done[s as usize] = true; }
        for e in net.ids() {
            if net.element(e).kind() == anacomp_netlist::ElementKind::Reference { done[e.index()] = true; }
        }
        for s in order {
            for src in net.element(anacomp_netlist::ElementId(s)).part.sources() {
                prop_assert!(done[src.index()], "{} read before {} was computed", net.name(anacomp_netlist::ElementId(s)), net.name(src));
            }
            done[s as usize] = true;
        }
    }

    #[test]
    fn listing_order_does_not_change_the_run(lines in random_patch(), shuffle in any::<u64>()) {
        let mut shuffled = lines.clone();
        let mut r = shuffle | 1;
        for i in (1..shuffled.len()).rev() {
            r ^= r << 13; r ^= r >> 7; r ^= r << 17;
            shuffled.swap(i, (r % (i as u64 + 1)) as usize);
        }
        let opts = all(Solver::rk4(0.01).unwrap(), 0.5);
        let (n1, p1) = compile_lines(&lines);
        let (n2, p2) = compile_lines(&shuffled);
        let a = run(&n1, &p1, &opts).unwrap();
        let b = run(&n2, &p2, &stage_wise(&opts)).unwrap();
        // Random gains make some patches unstable, and a run that grows past
        // 100 MU (a hundred times overload) is rounding on rounding: a summer
        // reading the difference of two states at 1e9, or 10·E1 + E3 with both
        // at 1e78 and the 8 between them lost (the saved cases in
        // proptest-regressions). The machine would have stopped long before;
        // the property is about runs it could make.
        let peak = a.traces.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        prop_assume!(peak < 100.0);
        for (slot, name) in &a.signals {
            let ta = &a.traces[*slot as usize];
            let tb = b.trace(name).unwrap();
            // Equal up to rounding: the folded linear form and the RK4 matrix
            // sum in column order, which follows the listing (1e-12 relative,
            // against ~1e-16 rounding).
            for (x, y) in ta.iter().zip(tb) {
                prop_assert!((x - y).abs() <= 1e-12 * x.abs().max(1.0), "{}: {} vs {}", name, x, y);
            }
        }
    }
}

/// The same patch twice: as written (linear and time-invariant, so RK4 takes
/// the matrix path) and with an unused multiplier of a multiplier (stage-wise
/// RK4: an op of an op is no tail of the matrix path).
fn both_paths(body: &str) -> ((Netlist, Program), (Netlist, Program)) {
    let with_mul = body.replacen(
        "elements:\n",
        "elements:\n  - {id: R9, kind: reference, value: 1}\n  - {id: M9, kind: multiplier, inputs: [{from: R9}, {from: R9}]}\n  - {id: M10, kind: multiplier, inputs: [{from: M9}, {from: R9}]}\n",
        1,
    );
    let a = build(body);
    let b = build(&with_mul);
    assert!(a.1.lti_rk4(0.01).is_some() && b.1.lti_rk4(0.01).is_none());
    assert!(b.1.folded_rk4().is_some());
    (a, b)
}

/// The same options on the stage-wise stepper.
fn stage_wise(opts: &RunOptions) -> RunOptions {
    RunOptions {
        stage_wise: true,
        ..opts.clone()
    }
}

/// Everything a run reports agrees to rounding between the two paths.
fn assert_same_run(a: &Run, b: &Run, names: &[&str]) {
    assert_eq!(a.time.len(), b.time.len());
    for (x, y) in a.time.iter().zip(&b.time) {
        assert!((x - y).abs() <= 1e-12, "sample time {x} vs {y}");
    }
    for name in names {
        for (x, y) in a.trace(name).unwrap().iter().zip(b.trace(name).unwrap()) {
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(1.0),
                "{name}: {x} vs {y} (tol 1e-12)"
            );
        }
    }
    let pb: Vec<_> = b
        .peaks
        .iter()
        .filter(|p| p.element != "M9" && p.element != "M10")
        .collect();
    assert_eq!(a.peaks.len(), pb.len());
    for (pa, pb) in a.peaks.iter().zip(pb) {
        assert_eq!(pa.element, pb.element);
        assert!(
            (pa.peak - pb.peak).abs() <= 1e-12 * pa.peak.max(1.0) && pa.time == pb.time,
            "{}: peak {} at {} vs {} at {}",
            pa.element,
            pa.peak,
            pa.time,
            pb.peak,
            pb.time
        );
    }
    assert_eq!(a.overloads.len(), b.overloads.len());
    // Elements that latch in the same step may be listed in either order.
    let by_name = |r: &Run| {
        let mut o = r.overloads.clone();
        o.sort_by(|x, y| x.element.cmp(&y.element));
        o
    };
    for (oa, ob) in by_name(a).iter().zip(&by_name(b)) {
        assert_eq!(oa.element, ob.element);
        assert!(
            (oa.first_time - ob.first_time).abs() <= 1e-10,
            "{} latched at {} vs {}",
            oa.element,
            oa.first_time,
            ob.first_time
        );
    }
    match (&a.stop, &b.stop) {
        (StopReason::Completed { time: x }, StopReason::Completed { time: y }) => {
            assert!((x - y).abs() <= 1e-12)
        }
        (
            StopReason::HaltedOnOverload {
                time: x,
                element: ex,
            },
            StopReason::HaltedOnOverload {
                time: y,
                element: ey,
            },
        ) => assert!(
            ex == ey && (x - y).abs() <= 1e-10,
            "{ex} at {x} vs {ey} at {y}"
        ),
        (x, y) => panic!("stops differ: {x:?} vs {y:?}"),
    }
    assert_eq!(a.stats.steps, b.stats.steps);
}

/// The matrix-path tests' oscillator: it grows (PD feeds −A back into A),
/// so it overloads in the second OP segment whatever the noise's numbers,
/// with an inverter of a summer (NS) and of a state (NA).
const OSCILLATOR: &str = "  - {id: W, kind: noise, intensity: 0.01, seed: 5}\n  - {id: A, kind: integrator, ic: 0.3, inputs: [{from: B}, {from: W}, {from: PD}]}\n  - {id: PD, kind: pot, setting: 0.6, input: NA}\n  - {id: PG, kind: pot, setting: 0.15, input: A}\n  - {id: B, kind: integrator, inputs: [{from: C, gain: 4}]}\n  - {id: C, kind: summer, inputs: [{from: A}, {from: PG}]}\n  - {id: S, kind: summer, inputs: [{from: A}, {from: B}]}\n  - {id: NS, kind: inverter, inputs: [{from: S}]}\n  - {id: NA, kind: inverter, inputs: [{from: A}]}\n";

/// IC, OP, HOLD and OP segments whose lengths are not whole steps, and a
/// noise clock off the step grid.
const FOUR_SEGMENTS: &str = "run:\n  noise_clock: 0.025\n  modes: [{mode: ic, duration: 0.5}, {mode: op, duration: 1.234}, {mode: hold, duration: 0.3}, {mode: op, duration: 5.0055}]\n";

#[test]
fn matrix_path_handles_modes_short_steps_off_grid_ticks_and_overloads() {
    // A growing oscillation (a pot feeds −A back into A, so it overloads in
    // the second OP segment whatever the noise's numbers) driven by noise whose
    // clock (0.025) is off the step grid (0.01), through IC, OP, HOLD, OP segments
    // whose lengths are not whole steps, sampled off the step grid (0.037) so the
    // Hermite slopes are used. Two inverters (of a state and of a summer) are
    // read from their sources on the matrix path. Both paths must report the
    // same run to rounding.
    let body = format!("elements:\n{OSCILLATOR}{FOUR_SEGMENTS}");
    let ((n1, p1), (n2, p2)) = both_paths(&body);
    assert_eq!(
        p1.lti_rk4(0.01).unwrap().mirrors.len(),
        2,
        "NS and NA are mirrors"
    );
    for halt in [false, true] {
        for sample in [0.05, 0.037] {
            let opts = RunOptions {
                solver: Some(Solver::rk4(0.01).unwrap()),
                sample: Some(sample),
                halt_on_overload: halt,
                record: Record::All,
                ..RunOptions::default()
            };
            let a = run(&n1, &p1, &opts).unwrap();
            let b = run(&n2, &p2, &stage_wise(&opts)).unwrap();
            assert!(!a.overloads.is_empty(), "the test patch must overload");
            assert_eq!(
                matches!(a.stop, StopReason::HaltedOnOverload { .. }),
                halt,
                "{:?}",
                a.stop
            );
            assert_same_run(&a, &b, &["A", "B", "C", "S", "PG", "W", "NS", "NA"]);
        }
    }
}

#[test]
fn a_tie_at_the_halt_names_the_output_listed_first_on_both_paths() {
    // N = −X crosses the limit at the very instant X does. N is listed first, so
    // the halt names N on both paths, though the matrix path looks at the state
    // X before the other outputs.
    let body = "elements:\n  - {id: N, kind: inverter, inputs: [{from: X}]}\n  - {id: X, kind: integrator, ic: 0.1, inputs: [{from: N}]}\n";
    let ((n1, p1), (n2, p2)) = both_paths(body);
    let opts = RunOptions {
        halt_on_overload: true,
        ..all(Solver::rk4(0.01).unwrap(), 5.0)
    };
    for (net, prog) in [(&n1, &p1), (&n2, &p2)] {
        match run(net, prog, &opts).unwrap().stop {
            StopReason::HaltedOnOverload { element, .. } => assert_eq!(element, "N"),
            s => panic!("expected a halt, got {s:?}"),
        }
    }
}

#[test]
fn matrix_path_stops_on_a_non_finite_state() {
    // x' = 10 x from 0.1 overflows near t = ln(1.8e309)/10 = 71.2. Both paths stop
    // with an error naming X; the stage-wise path can stop a few steps sooner,
    // when a stage's slope (10× the state) overflows first.
    let body = "elements:\n  - {id: X, kind: integrator, ic: 0.1, inputs: [{from: N, gain: 10}]}\n  - {id: N, kind: inverter, inputs: [{from: X}]}\n";
    let ((n1, p1), (n2, p2)) = both_paths(body);
    let opts = RunOptions {
        solver: Some(Solver::rk4(0.01).unwrap()),
        until: Some(100.0),
        ..RunOptions::default()
    };
    for (net, prog, window) in [(&n1, &p1, (71.1, 71.3)), (&n2, &p2, (70.5, 71.3))] {
        match run(net, prog, &opts).unwrap_err() {
            crate::RunError::NonFinite { element, time, .. } => {
                assert_eq!(element, "X");
                assert!(
                    time > window.0 && time < window.1,
                    "stopped at {time}, expected within {window:?}"
                );
            }
            e => panic!("expected a non-finite stop, got {e}"),
        }
    }
}

#[test]
fn matrix_rk4_equals_stagewise_rk4() {
    // A linear time-invariant patch takes the matrix form of RK4; the same patch
    // with an (unused) multiplier is not linear and takes the four stages. The
    // two must agree to rounding, noise (held one step) included.
    let body = "elements:\n  - {id: W, kind: noise, intensity: 0.02, seed: 3}\n  - {id: A, kind: integrator, ic: 0.5, inputs: [{from: B}, {from: PD}, {from: W}]}\n  - {id: PD, kind: pot, setting: 0.3, input: A}\n  - {id: B, kind: integrator, inputs: [{from: C, gain: 4}]}\n  - {id: C, kind: inverter, inputs: [{from: A}]}\n  - {id: S, kind: summer, inputs: [{from: A}, {from: B, gain: 4}]}\nrun: {noise_clock: 0.01}\n";
    let ((n1, p1), (n2, p2)) = both_paths(body);
    let opts = RunOptions {
        sample: Some(0.05),
        ..all(Solver::rk4(0.01).unwrap(), 7.0)
    };
    let a = run(&n1, &p1, &opts).unwrap();
    let b = run(&n2, &p2, &stage_wise(&opts)).unwrap();
    assert_same_run(&a, &b, &["A", "B", "C", "S", "PD"]);
}

#[test]
fn a_recording_puts_the_channels_on_paper_in_physical_units() {
    // x = 0.5 cos t on a channel of max 4 m with a chart scale; a plotter of
    // −x against x.
    let body = "elements:\n  - {id: A, kind: integrator, ic: 0.5, inputs: [{from: N}]}\n  - {id: B, kind: integrator, inputs: [{from: A}]}\n  - {id: N, kind: inverter, inputs: [{from: B}]}\nrecorder:\n  channels: [{signal: A, label: x, units: m, max: 4, per_division: 0.5}, {signal: B}]\n  plotters: [{x: A, y: N, name: phase}]\n";
    let (net, prog) = build(body);
    let opts = RunOptions {
        solver: Some(Solver::rk4(1e-3).unwrap()),
        until: Some(1.0),
        record: Record::Recorder,
        ..RunOptions::default()
    };
    let r = run(&net, &prog, &opts).unwrap();
    let rec = crate::Recording::of_run(&net, &r);
    assert_eq!(rec.time, r.time);
    assert_eq!(rec.subtitle, "run to t = 1 s");
    let [x, b] = &rec.columns[..] else {
        panic!("two columns: {:?}", rec.columns)
    };
    assert_eq!((x.label.as_str(), x.units.as_str()), ("x", "m"));
    assert_eq!(
        (x.scale, x.full_scale, x.per_division),
        (4.0, 2.5, Some(0.5))
    );
    for (v, mu) in x.values.iter().zip(r.trace("A").unwrap()) {
        assert_eq!(*v, 4.0 * mu, "physical = MU × max (exact)");
    }
    assert_eq!(
        (b.label.as_str(), b.units.as_str(), b.full_scale),
        ("B", "MU", 1.0)
    );
    let [s] = &rec.sheets[..] else {
        panic!("one sheet")
    };
    assert_eq!(
        (s.name.as_str(), s.curves[0].points.len()),
        ("phase", r.time.len())
    );
    assert_eq!(s.curves[0].label, "N against x");
    // Without channels, every amplifier in machine units, in patch order.
    let bare = "elements:\n  - {id: A, kind: integrator, ic: 0.5, inputs: [{from: N}]}\n  - {id: B, kind: integrator, inputs: [{from: A}]}\n  - {id: N, kind: inverter, inputs: [{from: B}]}\n";
    let (net, prog) = build(bare);
    let r = run(&net, &prog, &opts).unwrap();
    let rec = crate::Recording::of_run(&net, &r);
    let labels: Vec<&str> = rec.columns.iter().map(|c| c.label.as_str()).collect();
    assert_eq!(labels, ["A", "B", "N"]);
    assert!(rec
        .columns
        .iter()
        .all(|c| c.units == "MU" && c.scale == 1.0));
}

/// x' = −sgn x from 0.5: x reaches 0 at t = 0.5 s, where the ideal relay
/// would have to chatter without end (a sliding mode). The run stops there
/// with an error that names the comparator, in bounded work, for both solvers.
#[test]
fn a_sliding_mode_is_an_error_not_a_hang() {
    let body = "elements:\n  - {id: X, kind: integrator, ic: 0.5, inputs: [{from: C}]}\n  - {id: C, kind: comparator, inputs: [{from: X}]}\n";
    for integ in [
        Solver::rk4(1e-3).unwrap(),
        Solver::dopri5(1e-8, 1e-10).unwrap(),
    ] {
        let (n, p) = build(body);
        let e = run(&n, &p, &all(integ, 2.0)).unwrap_err();
        let msg = e.to_string();
        let crate::RunError::Sliding { time, .. } = e else {
            panic!("{integ:?}: {msg}");
        };
        assert!(msg.contains("`C`") && msg.contains("sliding mode"), "{msg}");
        assert!((time - 0.5).abs() < 1e-6, "{integ:?}: at {time} (want 0.5)");
    }
}

#[test]
fn a_mean_square_tail_takes_the_matrix_path_and_equals_the_four_stages() {
    // The report's mean-square circuit on a noisy, overloading oscillator: a
    // squarer of a summer and its inverter (Q = S·NS = −S²) into an integrator,
    // an inverter of the squarer (read from the squarer's place), a function
    // generator of a state into its own integrator, and the same four-segment
    // modes, off-grid noise clock and samples as the linear case. Nothing
    // reads the tail back, so RK4 is still one product a step, and it must
    // report the same run as the four stages to rounding.
    let body = format!(
        "elements:\n{OSCILLATOR}  - {{id: Q, kind: multiplier, inputs: [{{from: S}}, {{from: NS}}]}}\n  - {{id: NQ, kind: inverter, inputs: [{{from: Q}}]}}\n  - {{id: PQ, kind: pot, setting: 0.5, input: Q}}\n  - {{id: MS, kind: integrator, inputs: [{{from: PQ}}, {{from: W}}]}}\n  - {{id: F, kind: function, input: A, table: [[-1, 0.5], [0, 0], [0.3, 0.2], [1, -0.4]]}}\n  - {{id: FI, kind: integrator, inputs: [{{from: F}}, {{from: A}}]}}\n{FOUR_SEGMENTS}"
    );
    let ((n1, p1), (n2, p2)) = both_paths(&body);
    let l = p1.lti_rk4(0.01).unwrap();
    assert_eq!(l.nl.len(), 2, "Q and F are the tail's ops");
    assert!(
        l.mirrors.iter().any(|m| p1.name(m.0) == "NQ"),
        "NQ reads Q's place"
    );
    for halt in [false, true] {
        for sample in [0.05, 0.037] {
            let opts = RunOptions {
                solver: Some(Solver::rk4(0.01).unwrap()),
                sample: Some(sample),
                halt_on_overload: halt,
                record: Record::All,
                ..RunOptions::default()
            };
            let a = run(&n1, &p1, &opts).unwrap();
            let b = run(&n2, &p2, &stage_wise(&opts)).unwrap();
            assert!(!a.overloads.is_empty(), "the test patch must overload");
            assert_same_run(
                &a,
                &b,
                &["A", "B", "S", "NS", "Q", "NQ", "PQ", "MS", "F", "FI"],
            );
        }
    }
}

#[test]
fn a_tail_read_back_keeps_the_four_stages() {
    // The squarer feeds the oscillator back (a Duffing-like term), so its
    // integrator is read by the rest: not a tail, and no matrix path. Nor is a
    // summer of the squarer (an amplifier reading the tail).
    let fed_back = "elements:\n  - {id: A, kind: integrator, ic: 0.2, inputs: [{from: B}, {from: Q}]}\n  - {id: B, kind: integrator, inputs: [{from: NA}]}\n  - {id: NA, kind: inverter, inputs: [{from: A}]}\n  - {id: Q, kind: multiplier, inputs: [{from: A}, {from: A}]}\n";
    assert!(build(fed_back).1.lti_rk4(0.01).is_none());
    let summed = "elements:\n  - {id: A, kind: integrator, ic: 0.2, inputs: [{from: B}]}\n  - {id: B, kind: integrator, inputs: [{from: NA}]}\n  - {id: NA, kind: inverter, inputs: [{from: A}]}\n  - {id: Q, kind: multiplier, inputs: [{from: A}, {from: A}]}\n  - {id: S, kind: summer, inputs: [{from: Q}, {from: A}]}\n";
    assert!(build(summed).1.lti_rk4(0.01).is_none());
    let tail_only = "elements:\n  - {id: A, kind: integrator, ic: 0.2, inputs: [{from: B}]}\n  - {id: B, kind: integrator, inputs: [{from: NA}]}\n  - {id: NA, kind: inverter, inputs: [{from: A}]}\n  - {id: Q, kind: multiplier, inputs: [{from: A}, {from: A}]}\n  - {id: M, kind: integrator, inputs: [{from: Q}]}\n";
    assert!(build(tail_only).1.lti_rk4(0.01).is_some());
}

#[test]
fn the_folded_rows_equal_the_four_stages_on_a_nonlinear_patch() {
    // A noisy Van der Pol-like loop that grows into overload (the multipliers
    // are read back, so no matrix path), a function generator in the loop, an
    // inverter of a multiplier, and the four-segment modes, the off-grid noise
    // clock and samples of the linear case: the folded rows must report the
    // same run as the stage-wise stepper to rounding.
    let body = "elements:\n  - {id: W, kind: noise, intensity: 0.01, seed: 5}\n  - {id: X, kind: integrator, ic: 0.3, inputs: [{from: NV}]}\n  - {id: V, kind: integrator, inputs: [{from: NV}, {from: P9, gain: 4}, {from: X}, {from: W}, {from: F}]}\n  - {id: NV, kind: inverter, inputs: [{from: V}]}\n  - {id: M1, kind: multiplier, inputs: [{from: X}, {from: X}]}\n  - {id: M2, kind: multiplier, inputs: [{from: M1}, {from: V}]}\n  - {id: NM, kind: inverter, inputs: [{from: M2}]}\n  - {id: P9, kind: pot, setting: 0.2, input: M2}\n  - {id: F, kind: function, input: X, table: [[-1, 0.05], [0, 0], [1, -0.05]]}\n  - {id: S, kind: summer, inputs: [{from: X}, {from: M1, gain: 4}]}\nrun:\n  noise_clock: 0.025\n  modes: [{mode: ic, duration: 0.5}, {mode: op, duration: 1.234}, {mode: hold, duration: 0.3}, {mode: op, duration: 5.0055}]\n";
    let (net, prog) = build(body);
    assert!(prog.lti_rk4(0.01).is_none());
    let f = prog.folded_rk4().expect("the patch folds");
    assert_eq!(f.nl.len(), 3);
    assert!(f.mirrors.iter().any(|m| prog.name(m.0) == "NM"));
    for halt in [false, true] {
        for sample in [0.05, 0.037] {
            let opts = RunOptions {
                solver: Some(Solver::rk4(0.01).unwrap()),
                sample: Some(sample),
                halt_on_overload: halt,
                record: Record::All,
                ..RunOptions::default()
            };
            let a = run(&net, &prog, &opts).unwrap();
            let b = run(&net, &prog, &stage_wise(&opts)).unwrap();
            assert!(!a.overloads.is_empty(), "the test patch must overload");
            assert_same_run(
                &a,
                &b,
                &["X", "V", "NV", "M1", "M2", "NM", "P9", "F", "S", "W"],
            );
        }
    }
}

/// `blocks` copies of the growing oscillator of the matrix-path test, each
/// coupled to the one before through a chain of summers (C reads the C
/// before it through a pot, so its folded row would grow with the chain),
/// with a summer and two inverters per block and the same modes, noise
/// clock and segments that are not whole steps.
fn summer_chain(blocks: usize) -> String {
    let mut s = String::from("elements:\n  - {id: W, kind: noise, intensity: 0.01, seed: 5}\n");
    for b in 0..blocks {
        let prev = if b == 0 {
            "W".to_string()
        } else {
            format!("C{}", b - 1)
        };
        s.push_str(&format!(
            "  - {{id: A{b}, kind: integrator, ic: 0.3, inputs: [{{from: B{b}}}, {{from: W}}, {{from: PD{b}}}]}}\n\
             \x20 - {{id: PD{b}, kind: pot, setting: 0.6, input: NA{b}}}\n\
             \x20 - {{id: PG{b}, kind: pot, setting: 0.15, input: A{b}}}\n\
             \x20 - {{id: PC{b}, kind: pot, setting: 0.05, input: {prev}}}\n\
             \x20 - {{id: B{b}, kind: integrator, inputs: [{{from: C{b}, gain: 4}}]}}\n\
             \x20 - {{id: C{b}, kind: summer, inputs: [{{from: A{b}}}, {{from: PG{b}}}, {{from: PC{b}}}]}}\n\
             \x20 - {{id: S{b}, kind: summer, inputs: [{{from: A{b}}}, {{from: B{b}}}]}}\n\
             \x20 - {{id: NS{b}, kind: inverter, inputs: [{{from: S{b}}}]}}\n\
             \x20 - {{id: NA{b}, kind: inverter, inputs: [{{from: A{b}}}]}}\n"
        ));
    }
    s.push_str(FOUR_SEGMENTS);
    s
}

#[test]
fn a_long_summer_chain_is_cut_into_columns_and_equals_the_tape() {
    // 80 blocks: 160 states (too many for the matrix path), a chain of 80
    // summers whose rows would fill in, 480 amplifiers (enough for the
    // watch's one-pass bookkeeping). The cut rows must report the same run
    // as the stage-wise stepper on the tape alone, through IC, OP, HOLD and
    // OP segments that are not whole steps, an off-grid noise clock, samples
    // on and off the step grid, overload latches and the halt.
    let (net, prog) = build(&summer_chain(80));
    let tape = prog.tape_only();
    assert!(prog.lti_rk4(0.01).is_none() && tape.folded_rk4().is_none());
    let f = prog.folded_rk4().expect("the cut rows fold");
    assert!(
        f.nl.len() >= 20 && f.nl.iter().all(|&s| prog.name(s).starts_with(['C', 'P'])),
        "the chain is cut: {} columns",
        f.nl.len()
    );
    // Every row stays short: a few entries per input, not one per block.
    let (d, c, x) = f.nnz();
    assert!(
        d <= 6 * f.n && c <= 6 * f.nl.len() && x <= 6 * f.extra.len(),
        "{:?}",
        f.nnz()
    );
    assert!(prog.amplifier_slots().len() >= 256);
    let names: Vec<String> = [0, 1, 39, 79]
        .iter()
        .flat_map(|b| ["A", "B", "C", "PC", "S", "NS", "NA"].map(|k| format!("{k}{b}")))
        .chain(["W".to_string()])
        .collect();
    let names: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    for halt in [false, true] {
        for sample in [0.05, 0.037] {
            let opts = RunOptions {
                solver: Some(Solver::rk4(0.01).unwrap()),
                sample: Some(sample),
                halt_on_overload: halt,
                record: Record::All,
                ..RunOptions::default()
            };
            let a = run(&net, &prog, &opts).unwrap();
            let b = run(&net, &tape, &stage_wise(&opts)).unwrap();
            assert!(!a.overloads.is_empty(), "the test patch must overload");
            assert_eq!(
                matches!(a.stop, StopReason::HaltedOnOverload { .. }),
                halt,
                "{:?}",
                a.stop
            );
            assert_same_run(&a, &b, &names);
        }
    }
}
