//! A silent noise generator does not pin the step (docs/performance.md,
//! "Whole process"). Figure 16's input `I` has intensity 0 in the recorded
//! runs (its impulse is an IC), so its held value is 0 at every tick; the
//! default Dormand–Prince run must take the steps the dynamics need, not one
//! per 1 ms noise tick, and give the same traces.

use std::path::PathBuf;

use anacomp_netlist::{validate, Netlist, ValidateOptions};
use anacomp_program::Program;
use anacomp_run::{run, Record, Run, RunOptions, Solver};

fn load_text(name: &str, text: &str) -> (Netlist, Program) {
    let p = anacomp_patch::load_str(name, text).unwrap_or_else(|e| panic!("{e}"));
    let (n, _) = validate(&p, ValidateOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let prog = Program::compile(&n).unwrap();
    (n, prog)
}

fn fig16() -> (Netlist, Program) {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../patchboards/er1193-fig16.yaml");
    let text = std::fs::read_to_string(&path).unwrap();
    load_text("er1193-fig16.yaml", &text)
}

/// The largest difference between two runs' traces, each relative to that
/// trace's peak (machine units), and the signal where it is.
fn worst(a: &Run, b: &Run) -> (f64, String) {
    assert_eq!(a.time.len(), b.time.len());
    let mut w = (0.0, String::new());
    for ((_, name), (ta, tb)) in a.signals.iter().zip(a.traces.iter().zip(&b.traces)) {
        let peak = ta.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-3);
        for (x, y) in ta.iter().zip(tb) {
            let d = (x - y).abs() / peak;
            if d > w.0 {
                w = (d, name.clone());
            }
        }
    }
    w
}

#[test]
fn figure16_default_run_takes_the_steps_its_dynamics_need() {
    let (net, prog) = fig16();
    let all = |solver: Option<Solver>| RunOptions {
        solver,
        record: Record::All,
        ..RunOptions::default()
    };
    // The patch's own solver: Dormand–Prince at rtol 1e-9, atol 1e-12.
    let default = run(&net, &prog, &all(None)).unwrap();
    // Before the fix the run stopped on every 1 ms noise tick: 10,033 steps.
    assert!(
        default.stats.steps <= 1_500,
        "the default run of Figure 16 took {} steps (at most 1,500: the noise input has intensity 0)",
        default.stats.steps
    );
    // A reference 1,000 times tighter: the default run's traces are those
    // of the problem to the solver's tolerance.
    let tight = Solver::dopri5(1e-12, 1e-15).unwrap();
    let reference = run(&net, &prog, &all(Some(tight))).unwrap();
    let (d, at) = worst(&default, &reference);
    eprintln!(
        "default run: {} steps; vs dopri5 rtol 1e-12: {d:e} of the peak at {at}",
        default.stats.steps
    );
    assert!(
        d < 1e-8,
        "default run vs dopri5 rtol 1e-12: {d:e} of the peak at {at} (tolerance 1e-8 of each trace's peak)"
    );
    // And RK4 at 1e-4 s, an independent method.
    let rk4 = run(&net, &prog, &all(Some(Solver::rk4(1e-4).unwrap()))).unwrap();
    let (d, at) = worst(&default, &rk4);
    eprintln!("vs RK4 1e-4: {d:e} of the peak at {at}");
    assert!(
        d < 1e-8,
        "default run vs RK4 1e-4: {d:e} of the peak at {at} (tolerance 1e-8 of each trace's peak)"
    );
}

const OSC: &str = "title: t\nmachine: { preset: er1193 }\nelements:\n  - {id: A, kind: integrator, ic: 0.5, inputs: [{from: B}, {from: PW}]}\n  - {id: B, kind: integrator, inputs: [{from: C}]}\n  - {id: C, kind: inverter, inputs: [{from: A}]}\n";

fn steps_of(extra: &str, record: Record) -> Run {
    let text =
        format!("{OSC}{extra}run: {{noise_clock: 0.001, modes: [{{mode: op, duration: 2}}]}}\n");
    let (net, prog) = load_text("t.yaml", &text);
    run(
        &net,
        &prog,
        &RunOptions {
            solver: Some(Solver::dopri5(1e-9, 1e-12).unwrap()),
            record,
            ..RunOptions::default()
        },
    )
    .unwrap()
}

#[test]
fn only_an_audible_generator_pins_the_step() {
    let silent = "  - {id: W, kind: noise, intensity: 0, seed: 3}\n  - {id: PW, kind: pot, setting: 0.5, input: W}\n";
    let loud = "  - {id: W, kind: noise, intensity: 0.01, seed: 3}\n  - {id: PW, kind: pot, setting: 0.5, input: W}\n";
    // A loud generator that nothing reads: PW reads a reference, set to 0.
    let unread = "  - {id: W, kind: noise, intensity: 0.01, seed: 3}\n  - {id: Z, kind: reference, value: 1}\n  - {id: PW, kind: pot, setting: 0, input: Z}\n";
    let s = steps_of(silent, Record::All);
    let l = steps_of(loud, Record::All);
    let u = steps_of(unread, Record::Channels);
    // 2 s at a 1 ms clock: a step ends on each of the 2,000 ticks.
    assert!(l.stats.steps >= 2_000, "loud: {} steps", l.stats.steps);
    assert!(s.stats.steps < 200, "silent: {} steps", s.stats.steps);
    assert!(u.stats.steps < 200, "unread: {} steps", u.stats.steps);
    // The silent one's traces are the noiseless oscillator's.
    assert!(s.trace("W").unwrap().iter().all(|&w| w == 0.0));
    // Recorded, the unread generator is heard: its trace is the held noise,
    // so its ticks still end the steps.
    let r = steps_of(unread, Record::All);
    assert!(
        r.stats.steps >= 2_000,
        "unread but recorded: {} steps",
        r.stats.steps
    );
    let w = r.trace("W").unwrap();
    assert!(w.iter().filter(|&&v| v != 0.0).count() > w.len() / 2);
}
