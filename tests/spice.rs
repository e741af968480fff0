//! End-to-end tests of `anacomp spice`: the deck is always written; with
//! ngspice on the PATH the circuit is simulated and must agree with
//! anacomp's run; without it the command says so and keeps the deck.

mod cli_support;
use cli_support::*;

use std::path::Path;
use std::process::{Command, Output};

fn anacomp(args: &[&str], path_env: Option<&str>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_anacomp"));
    c.args(args).current_dir(root());
    if let Some(p) = path_env {
        c.env("PATH", p);
    }
    c.output().expect("run anacomp")
}

fn have_ngspice() -> bool {
    Command::new("ngspice")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// The comparison's rows from `--json`: (signal, difference / peak).
fn deviations(o: &Output) -> Vec<(String, f64)> {
    let v: serde_json::Value =
        serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("not JSON ({e}): {}", text(o)));
    assert_eq!(v["simulated"], true, "{v}");
    v["signals"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["signal"].as_str().unwrap().to_string(),
                r["relative"].as_f64().unwrap(),
            )
        })
        .collect()
}

/// `anacomp spice PATCH` (no run) into a new directory: the directory and the deck.
fn deck_of(patch: &str) -> (tempfile::TempDir, String) {
    let out = tempfile::tempdir().unwrap();
    let o = anacomp(
        &["spice", patch, "--out", out.path().to_str().unwrap()],
        None,
    );
    assert!(o.status.success(), "{}", text(&o));
    let stem = Path::new(patch).file_stem().unwrap().to_str().unwrap();
    let deck = std::fs::read_to_string(out.path().join(format!("{stem}.cir"))).unwrap();
    (out, deck)
}

#[test]
fn the_deck_is_written_without_running_it() {
    let (out, deck) = deck_of("patchboards/er1193-fig1.yaml");
    assert!(deck.contains(".tran 1e-2 1e1 0 5e-4 uic"), "{deck}");
    assert!(deck.lines().filter(|l| l.starts_with('E')).count() > 20);
    assert!(!out.path().join("spice-traces.csv").exists());
}

/// IC, OP and HOLD in one run: an integrator ramp, an oscillator whose IC
/// comes from a pot, a time base.
const MODES: &str = "title: modes on the machine\nmachine: { preset: er1193 }\nelements:\n  - { id: R, kind: reference, value: -1 }\n  - { id: P, kind: pot, setting: 0.5, input: R }\n  - { id: I, kind: integrator, ic: 0.1, inputs: [{ from: P }] }\n  - { id: Q, kind: pot, setting: 0.3, input: R }\n  - { id: A1, kind: integrator, inputs: [{ from: PD }, { from: PK, gain: 4 }] }\n  - { id: A2, kind: integrator, ic_from: Q, inputs: [{ from: PX, gain: 4 }] }\n  - { id: N, kind: inverter, inputs: [{ from: A1 }] }\n  - { id: PD, kind: pot, setting: 0.4, input: A1 }\n  - { id: PK, kind: pot, setting: 0.5, input: A2 }\n  - { id: PX, kind: pot, setting: 0.5, input: N }\n  - { id: T, kind: timebase, rate: 0.2 }\nrecorder:\n  channels: [{ signal: I }, { signal: A1 }, { signal: A2 }, { signal: T }]\nrun:\n  sample: 0.01\n  modes: [{mode: ic, duration: 0.2}, {mode: op, duration: 1}, {mode: hold, duration: 1}, {mode: op, duration: 0.5}, {mode: ic, duration: 0.5}, {mode: op, duration: 2}]\n";

#[test]
fn a_run_with_hold_and_ic_gets_the_mode_relays() {
    let dir = tempfile::tempdir().unwrap();
    let patch = dir.path().join("modes.yaml");
    std::fs::write(&patch, MODES).unwrap();
    let (_out, deck) = deck_of(patch.to_str().unwrap());
    // Every integrator input through a switch closed in OP, and an IC network
    // through switches closed in IC; A2's IC network reads Q itself.
    for want in [
        "S2_0 m2_0 sj2 opctl 0 relay",
        "Sic2 icm2 sj2 icctl 0 relay",
        "Vic2 icv2 0 DC -1e1",
        "Ric5 n3_Q icm5 1e1",
        ".model relay SW(",
        ".tran 1e-2 5.2e0 0 5e-4 uic",
    ] {
        assert!(deck.contains(want), "missing `{want}` in\n{deck}");
    }
    // The control sources switch just after each boundary.
    assert!(
        deck.contains("Vopctl opctl 0 PWL( 0e0 0 2e-1 0 2.0000010000000001e-1 1 1.2e0 1"),
        "{deck}"
    );
    // A single OP run has no relays (the golden deck below).
    let (_o, plain) = deck_of("patchboards/damped-oscillator.yaml");
    assert!(!plain.contains("relay"));
}

/// The deck of the shipped damped oscillator, line for line, against
/// `tests/spice-golden/damped-oscillator.cir` (regenerate with
/// `ANACOMP_BLESS=1 cargo test --test spice`).
#[test]
fn the_deck_matches_its_golden_file() {
    let (_out, got) = deck_of("patchboards/damped-oscillator.yaml");
    let golden = root().join("tests/spice-golden/damped-oscillator.cir");
    if std::env::var_os("ANACOMP_BLESS").is_some() {
        std::fs::create_dir_all(golden.parent().unwrap()).unwrap();
        std::fs::write(&golden, &got).unwrap();
    }
    let want = std::fs::read_to_string(&golden).unwrap_or_else(|_| {
        panic!(
            "no golden file {}; run with ANACOMP_BLESS=1",
            golden.display()
        )
    });
    assert_eq!(
        got, want,
        "the deck changed; if on purpose, rerun with ANACOMP_BLESS=1"
    );
}

#[test]
fn without_ngspice_the_command_says_so_and_keeps_the_deck() {
    let out = tempfile::tempdir().unwrap();
    let o = anacomp(
        &[
            "spice",
            "patchboards/damped-oscillator.yaml",
            "--out",
            out.path().to_str().unwrap(),
            "--run",
        ],
        Some(""),
    );
    assert!(o.status.success(), "{}", text(&o));
    let s = text(&o);
    assert!(s.contains("ngspice is not installed"), "{s}");
    assert!(out.path().join("damped-oscillator.cir").exists());
    let o = anacomp(
        &[
            "spice",
            "patchboards/damped-oscillator.yaml",
            "--out",
            out.path().to_str().unwrap(),
            "--run",
            "--json",
        ],
        Some(""),
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["simulated"], false);
    assert!(v["deck"]
        .as_str()
        .unwrap()
        .ends_with("damped-oscillator.cir"));
}

#[test]
fn bad_spice_options_are_usage_errors() {
    let o = anacomp(
        &["spice", "patchboards/er1193-fig1.yaml", "--until", "0"],
        None,
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("--until must be a positive number"),
        "{}",
        text(&o)
    );
    let o = anacomp(
        &["spice", "patchboards/er1193-fig1.yaml", "--r0", "0"],
        None,
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("r0 must be positive"), "{}", text(&o));
}

/// Writes `patch_text` as a patch, simulates it in ngspice and checks every one of
/// its `signals` against anacomp to `tol` of the signal's peak.
fn circuit_agrees(name: &str, patch_text: &str, signals: usize, tol: f64) {
    let dir = tempfile::tempdir().unwrap();
    let patch = dir.path().join(format!("{name}.yaml"));
    std::fs::write(&patch, patch_text).unwrap();
    let o = anacomp(
        &[
            "spice",
            patch.to_str().unwrap(),
            "--out",
            dir.path().to_str().unwrap(),
            "--run",
            "--json",
        ],
        None,
    );
    assert!(o.status.success(), "{}", text(&o));
    let dev = deviations(&o);
    assert_eq!(dev.len(), signals, "{}", text(&o));
    for (signal, d) in &dev {
        assert!(
            *d < tol,
            "{name} patch: {signal} deviates {d:e} of its peak (tol {tol:e})"
        );
    }
}

#[test]
fn the_circuit_in_ngspice_agrees_with_anacomp() {
    if !have_ngspice() {
        // Checked above without it; this half needs the simulator.
        eprintln!("ngspice is not on the PATH: the circuit comparison is not run");
        return;
    }
    // Figure 1 (linear, with its algebraic loop) at the default step, and
    // Figure 16 (multipliers, the mean-square circuit) at a finer one.
    // Measured: worst 1.3e-6 and 2.0e-6 of each trace's peak; the residual is
    // the simulator's step (it falls as --max-step does) and the op-amps'
    // finite gain (1e8).
    for (patch, extra, tol) in [
        ("patchboards/er1193-fig1.yaml", vec![], 1e-5),
        (
            "patchboards/er1193-fig16.yaml",
            vec!["--max-step", "1e-4"],
            1e-5,
        ),
    ] {
        let out = tempfile::tempdir().unwrap();
        let mut args = vec![
            "spice",
            patch,
            "--out",
            out.path().to_str().unwrap(),
            "--run",
            "--json",
        ];
        args.extend(extra);
        let o = anacomp(&args, None);
        assert!(o.status.success(), "{}", text(&o));
        let s = text(&o);
        let dev = deviations(&o);
        assert!(dev.len() >= 5, "{s}");
        for (name, d) in &dev {
            assert!(
                *d < tol,
                "{patch}: {name} deviates {d:e} of its peak (tol {tol:e})\n{s}"
            );
        }
        let csv = std::fs::read_to_string(out.path().join("spice-traces.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1002, "header and 1001 samples");
        let png = std::fs::read(out.path().join("spice-traces.png")).unwrap();
        assert_eq!(&png[..4], b"\x89PNG");
    }
    // IC, OP, HOLD, OP, IC, OP through the relays. Measured: worst 3.7e-7.
    circuit_agrees("modes", MODES, 4, 1e-5);
    // Noise: anacomp's held sequence as a PWL source, a time base, a signal
    // that reads the noise directly. Measured: worst 1.7e-6 of peak.
    circuit_agrees(
        "noise",
        "title: noise through a lag\nmachine: { preset: er1193 }\nelements:\n  - {id: W, kind: noise, intensity: 0.02, seed: 4}\n  - {id: X, kind: integrator, inputs: [{from: W}, {from: P}]}\n  - {id: P, kind: pot, setting: 0.5, input: X}\n  - {id: S, kind: summer, inputs: [{from: X}, {from: W}]}\n  - {id: T, kind: timebase, rate: 0.1}\nrecorder:\n  channels:\n    - {signal: X, label: X, units: MU, max: 1}\n    - {signal: S, label: S, units: MU, max: 1}\n    - {signal: T, label: T, units: MU, max: 1}\nrun: {noise_clock: 0.01, sample: 0.01, modes: [{mode: op, duration: 5}]}\n",
        3,
        1e-5,
    );

    // A finite open-loop gain shows: 1e4 leaves errors of order 1e-4.
    let out = tempfile::tempdir().unwrap();
    let o = anacomp(
        &[
            "spice",
            "patchboards/er1193-fig1.yaml",
            "--out",
            out.path().to_str().unwrap(),
            "--run",
            "--open-loop-gain",
            "1e4",
            "--json",
        ],
        None,
    );
    let worst = deviations(&o).iter().fold(0.0f64, |m, d| m.max(d.1));
    assert!(worst > 1e-4, "gain 1e4 must show its error: {worst:e}");
}
