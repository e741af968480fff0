//! End-to-end tests of the `anacomp` binary: the commands a user types,
//! their files, exit codes and messages.

mod cli_support;
use cli_support::*;

use std::path::Path;
use std::process::Command;

#[test]
fn run_writes_csv_and_png_and_a_summary() {
    let out = tempfile::tempdir().unwrap();
    let o = anacomp(&[
        "run",
        "patchboards/damped-oscillator.yaml",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let s = text(&o);
    assert!(s.contains("stop: completed at t = 10 s"), "{s}");
    assert!(s.contains("overloads: none"), "{s}");
    assert!(
        s.contains("A2         integrator      0.8000"),
        "peaks table lists A2 at its IC 0.8:\n{s}"
    );
    let csv = std::fs::read_to_string(out.path().join("traces.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t,x,x'"));
    assert_eq!(csv.lines().count(), 1 + 1001, "t = 0, 0.01, …, 10");
    // x(t) of the damped oscillator, checked at t = 1 s against the closed form
    // x = e^{−ζωt}(x₀ cos ω_d t + (ζω x₀/ω_d) sin ω_d t), in physical units (m).
    let row: Vec<f64> = csv
        .lines()
        .nth(101)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let (w, z, x0) = (2.0f64, 0.2f64, 0.8f64);
    let wd = w * (1.0 - z * z).sqrt();
    let t = row[0];
    let x = (-z * w * t).exp() * (x0 * (wd * t).cos() + z * w * x0 / wd * (wd * t).sin());
    assert!(
        (row[1] - x).abs() < 1e-9,
        "x(1) = {} vs {x} (RK4 dt 1e-3: tol 1e-9)",
        row[1]
    );
    let png = std::fs::read(out.path().join("traces.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    // The patch's X-Y plotter (x' against x) is its own sheet.
    let xy = std::fs::read(out.path().join("phase.png")).unwrap();
    assert_eq!(&xy[..8], b"\x89PNG\r\n\x1a\n");
    assert!(s.contains("phase.png"), "{s}");
    let leftovers: Vec<_> = std::fs::read_dir(out.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        leftovers.len(),
        4,
        "only the three outputs and the manifest, no temporary files: {leftovers:?}"
    );
}

#[test]
fn json_summary_parses() {
    let out = tempfile::tempdir().unwrap();
    let o = anacomp(&[
        "run",
        "patchboards/damped-oscillator.yaml",
        "--json",
        "--until",
        "2",
        "--method",
        "dopri5",
        "--rtol",
        "1e-9",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("stdout is JSON");
    assert_eq!(v["stop"]["reason"], "completed");
    assert_eq!(v["stop"]["time"], 2.0);
    assert!(v["method"].as_str().unwrap().starts_with("dopri5"));
    assert_eq!(v["peaks"].as_array().unwrap().len(), 3);
}

#[test]
fn halt_on_overload_exits_3_with_traces_up_to_the_halt() {
    let dir = tempfile::tempdir().unwrap();
    let patch = dir.path().join("grow.yaml");
    std::fs::write(
        &patch,
        "title: growth\nmachine: { preset: er1193 }\nelements:\n  - {id: X, kind: integrator, ic: 0.1, inputs: [{from: N}]}\n  - {id: N, kind: inverter, inputs: [{from: X}]}\nrecorder:\n  channels: [{signal: X, label: x, max: 1}]\n",
    )
    .unwrap();
    let out = dir.path().join("o");
    let o = anacomp(&[
        "run",
        patch.to_str().unwrap(),
        "--until",
        "5",
        "--halt-on-overload",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    let s = text(&o);
    assert!(
        s.contains("HALTED on overload of X at t = 2.30"),
        "ln 10 = 2.3026:\n{s}"
    );
    let csv = std::fs::read_to_string(out.join("traces.csv")).unwrap();
    let last_t: f64 = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (last_t - 10f64.ln()).abs() < 2e-3,
        "the trace ends at the halt, {last_t}"
    );
    // Without the halt the run completes and lists the overload.
    let o = anacomp(&[
        "run",
        patch.to_str().unwrap(),
        "--until",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert!(text(&o).contains("OVERLOADS"), "{}", text(&o));
}

#[test]
fn a_runaway_run_fails_without_leaving_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let patch = dir.path().join("blowup.yaml");
    std::fs::write(
        &patch,
        "title: blow-up\nmachine: { preset: er1193 }\nelements:\n  - {id: X, kind: integrator, ic: 0.5, inputs: [{from: N, gain: 10}]}\n  - {id: M, kind: multiplier, inputs: [{from: X}, {from: X}]}\n  - {id: N, kind: inverter, inputs: [{from: M}]}\n",
    )
    .unwrap();
    let out = dir.path().join("o");
    let o = anacomp(&[
        "run",
        patch.to_str().unwrap(),
        "--until",
        "1",
        "--dt",
        "0.01",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let s = text(&o);
    assert!(s.contains("non-finite") && s.contains("t = 0.2"), "{s}");
    assert!(!out.join("traces.csv").exists() && !out.join("traces.png").exists());
}

#[test]
fn bad_options_are_usage_errors() {
    let o = anacomp(&["run", "patchboards/damped-oscillator.yaml", "--dt=-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("--dt must be a positive number"),
        "{}",
        text(&o)
    );
    let o = anacomp(&[
        "run",
        "patchboards/damped-oscillator.yaml",
        "--method",
        "rk4",
        "--rtol",
        "1e-6",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = anacomp(&["frobnicate"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn solver_flags_go_over_the_patch_and_are_checked_once() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().to_str().unwrap();
    // --max-step limits Dormand–Prince: 2 s at most 1 ms a step.
    let o = anacomp(&[
        "run",
        "patchboards/damped-oscillator.yaml",
        "--method",
        "dopri5",
        "--max-step",
        "0.001",
        "--until",
        "2",
        "--json",
        "--out",
        dir,
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        v["method"].as_str().unwrap().ends_with("max step 0.001 s"),
        "{}",
        v["method"]
    );
    assert!(
        v["stats"]["steps"].as_u64().unwrap() >= 2000,
        "{}",
        v["stats"]
    );
    // A setting of the other method is a usage error naming both.
    let o = anacomp(&[
        "run",
        "patchboards/damped-oscillator.yaml",
        "--max-step",
        "0.1",
        "--out",
        dir,
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("--max-step does not apply to rk4, which takes --dt"),
        "{}",
        text(&o)
    );
    // The patch's own max_step is checked where it is written.
    let patch = out.path().join("p.yaml");
    let body = std::fs::read_to_string(root().join("patchboards/damped-oscillator.yaml"))
        .unwrap()
        .replace("  dt: 0.001\n", "  dt: 0.001\n  max_step: -2\n");
    std::fs::write(&patch, body).unwrap();
    let o = anacomp(&["check", patch.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("run `max_step` must be a positive number, not -2"),
        "{}",
        text(&o)
    );
}

#[test]
fn help_shows_an_example_for_each_command() {
    for cmd in ["run", "check"] {
        let o = anacomp(&[cmd, "--help"]);
        assert!(o.status.success());
        let s = text(&o);
        assert!(
            s.contains("Example") && s.contains(&format!("anacomp {cmd} ")),
            "{cmd} --help:\n{s}"
        );
    }
    let o = anacomp(&["--help"]);
    assert!(text(&o).contains("Examples:"));
}

#[test]
fn check_reports_ok_on_shipped_patches() {
    for entry in std::fs::read_dir(root().join("patchboards")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().and_then(|e| e.to_str()) != Some("yaml") {
            continue;
        }
        let o = anacomp(&["check", p.to_str().unwrap()]);
        assert!(o.status.success(), "{}: {}", p.display(), text(&o));
        assert!(text(&o).contains(": ok"), "{}", text(&o));
        // Every shipped patch runs its own mode sequence without an overload.
        let out = tempfile::tempdir().unwrap();
        let o = anacomp(&[
            "run",
            p.to_str().unwrap(),
            "--json",
            "--no-png",
            "--out",
            out.path().to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}: {}", p.display(), text(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(
            v["overloads"].as_array().unwrap().len(),
            0,
            "{}: {}",
            p.display(),
            v["overloads"]
        );
    }
}

#[test]
fn time_scaling_by_10_gives_the_same_traces_in_problem_time() {
    let dir = tempfile::tempdir().unwrap();
    let slow = dir.path().join("slow.yaml");
    let o = anacomp(&[
        "scale",
        "time",
        "patchboards/damped-oscillator.yaml",
        "--factor",
        "10",
        "-o",
        slow.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let run = |patch: &str, out: &Path| {
        let o = anacomp(&["run", patch, "--out", out.to_str().unwrap(), "--no-png"]);
        assert!(o.status.success(), "{}", text(&o));
        std::fs::read_to_string(out.join("traces.csv")).unwrap()
    };
    let a = run("patchboards/damped-oscillator.yaml", &dir.path().join("a"));
    let b = run(slow.to_str().unwrap(), &dir.path().join("b"));
    assert_eq!(a.lines().count(), b.lines().count());
    for (la, lb) in a.lines().zip(b.lines()).skip(1) {
        let va: Vec<f64> = la.split(',').map(|v| v.parse().unwrap()).collect();
        let vb: Vec<f64> = lb.split(',').map(|v| v.parse().unwrap()).collect();
        for (x, y) in va.iter().zip(&vb) {
            // The same RK4 steps in problem time; only the pot/gain factoring differs (rounding).
            assert!((x - y).abs() < 1e-12, "{la} vs {lb} (tol 1e-12)");
        }
    }
    // The slowed patch really runs 10 times longer in machine time.
    let yaml = std::fs::read_to_string(&slow).unwrap();
    assert!(yaml.contains("time_scale: 10"), "{yaml}");
    assert!(yaml.contains("duration: 100"), "{yaml}");
}

#[test]
fn suggest_rescales_to_80_percent() {
    let o = anacomp(&[
        "scale",
        "suggest",
        "patchboards/damped-oscillator.yaml",
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = v.as_array().unwrap();
    // A2 (x, max 1 m) peaks at its IC 0.8 m: 1 × 0.8/0.8 = 1 m, already right.
    let a2 = rows.iter().find(|r| r["element"] == "A2").unwrap();
    assert_eq!(a2["suggested_max"], 1.0);
    // A1 (x', max 2 m/s) peaks at 60.5 %: 2 × 0.605/0.8 = 1.51 → the next operator value, 2.
    let a1 = rows.iter().find(|r| r["element"] == "A1").unwrap();
    assert!((a1["peak"].as_f64().unwrap() - 0.6049).abs() < 1e-3);
    assert_eq!(a1["suggested_max"], 2.0);
}

#[test]
fn pots_prints_the_sheet() {
    let o = anacomp(&["pots", "patchboards/damped-oscillator.yaml"]);
    assert!(o.status.success(), "{}", text(&o));
    let s = text(&o);
    assert!(s.contains("ANALOG DIAGRAM COMPONENT DEFINITIONS"), "{s}");
    assert!(
        s.lines().any(|l| l.starts_with("(2)")
            && l.contains("0.5000")
            && l.contains(" 4 ")
            && l.contains("A2 → A1")),
        "{s}"
    );
}

#[test]
fn scale_forward_and_reverse_on_the_report_sheets() {
    let o = anacomp(&["scale", "reverse", "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // g2 recovered from pot 23 (0.514 ×10) and pot 17: the report's nominal .039.
    assert!((v["g2"].as_f64().unwrap() - 0.039).abs() < 0.0005, "{v}");
    let o = anacomp(&["scale", "forward", "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let s11 = v["settings"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["number"] == 11)
        .unwrap();
    assert_eq!((s11["setting"].as_f64().unwrap() * 1000.0).round(), 100.0);
    assert_eq!(s11["gain"], 10.0);
    let o = anacomp(&["scale", "forward", "--set", "nope=1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("no coefficient `nope`"));
}

#[test]
fn draw_writes_dot_and_explains_a_missing_graphviz() {
    let dir = tempfile::tempdir().unwrap();
    let dot = dir.path().join("osc.dot");
    let o = anacomp(&[
        "draw",
        "patchboards/damped-oscillator.yaml",
        "-o",
        dot.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let d = std::fs::read_to_string(&dot).unwrap();
    assert!(d.starts_with("digraph patch {"));
    assert!(
        d.contains("\"A1\" [shape=triangle, label=\"∫ A1\\nxd\""),
        "integrator symbol: {d}"
    );
    assert!(
        d.contains("\"P2\" [shape=circle, label=\"(2)\\n0.5\""),
        "pot circle with its number: {d}"
    );
    assert!(
        d.contains("\"P2\" -> \"A1\" [headlabel=\"4\"]"),
        "input gain on the arrow: {d}"
    );
    // Without Graphviz on the PATH an SVG request falls back to DOT, saying so.
    let svg = dir.path().join("osc.svg");
    let o = Command::new(env!("CARGO_BIN_EXE_anacomp"))
        .args([
            "draw",
            "patchboards/damped-oscillator.yaml",
            "-o",
            svg.to_str().unwrap(),
        ])
        .current_dir(root())
        .env("PATH", dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("Graphviz (`dot`) is not installed"),
        "{}",
        text(&o)
    );
    assert!(dir.path().join("osc.dot").exists() && !svg.exists());
    let o = anacomp(&["draw", "patchboards/damped-oscillator.yaml", "-o", "x.pdf"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn adjoint_command_writes_a_patch_every_command_accepts() {
    let dir = tempfile::tempdir().unwrap();
    let patch = dir.path().join("first-order.yaml");
    std::fs::write(&patch, "title: first order\nmachine: { preset: er1193 }\nelements:\n  - {id: U, kind: noise, intensity: 0, seed: 1}\n  - {id: X, kind: integrator, inputs: [{from: PA}, {from: PB}]}\n  - {id: PA, kind: pot, number: 1, setting: 0.5, input: X}\n  - {id: PB, kind: pot, number: 2, setting: 0.8, input: U}\nrecorder:\n  channels: [{signal: X}]\n").unwrap();
    let adj = dir.path().join("adj.yaml");
    let o = anacomp(&[
        "adjoint",
        patch.to_str().unwrap(),
        "--input",
        "U",
        "--output",
        "X",
        "--t2",
        "4",
        "--mean-square",
        "-o",
        adj.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    for cmd in [
        vec!["check"],
        vec!["pots"],
        vec!["run", "--out"],
        vec!["draw", "-o"],
    ] {
        let mut args: Vec<String> = vec![cmd[0].to_string(), adj.to_str().unwrap().to_string()];
        if cmd.len() > 1 {
            args.push(cmd[1].to_string());
            args.push(
                dir.path()
                    .join(if cmd[0] == "run" { "run" } else { "adj.dot" })
                    .to_str()
                    .unwrap()
                    .to_string(),
            );
        }
        let args: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        let o = anacomp(&args);
        assert!(o.status.success(), "{cmd:?}: {}", text(&o));
    }
    let yaml = std::fs::read_to_string(&adj).unwrap();
    assert!(
        yaml.contains("rule 3: pot PA with input and output exchanged"),
        "{yaml}"
    );
    // The W channel in physical units: W(t̄) = −0.8 e^{−t̄/2}.
    let csv = std::fs::read_to_string(dir.path().join("run/traces.csv")).unwrap();
    let row: Vec<f64> = csv
        .lines()
        .nth(101)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(
        (row[1] + 0.8 * (-0.5 * row[0]).exp()).abs() < 1e-6,
        "{row:?}"
    );
    // Mean square at t̄ = 1: 0.64 (1 − e^{−1}).
    assert!(
        (row[2] - 0.64 * (1.0 - (-1.0f64).exp())).abs() < 1e-6,
        "{row:?}"
    );
    let o = anacomp(&[
        "adjoint",
        patch.to_str().unwrap(),
        "--input",
        "X",
        "--output",
        "X",
        "-o",
        adj.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("both the input point and the output"),
        "{}",
        text(&o)
    );
}

const TIME_VARYING: &str = "title: time-varying\nmachine: { preset: er1193 }\nelements:\n  - {id: U, kind: noise, intensity: 1, seed: 1}\n  - {id: T, kind: timebase, rate: 0.1}\n  - {id: F, kind: function, input: T, table: [[0, 0.4], [0.5, 0.9], [1, 0.6]]}\n  - {id: MF, kind: multiplier, inputs: [{from: F}, {from: X}]}\n  - {id: V, kind: integrator, inputs: [{from: MF, gain: 4}, {from: PD}, {from: U, gain: 4}], max: 2, units: m/s}\n  - {id: PD, kind: pot, setting: 0.6, input: V}\n  - {id: N, kind: inverter, inputs: [{from: V}]}\n  - {id: X, kind: integrator, inputs: [{from: N}], max: 5, units: m}\nrecorder:\n  channels: [{signal: X}, {signal: V}]\n";

#[test]
fn stats_and_sweep_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let patch = dir.path().join("tv.yaml");
    std::fs::write(&patch, TIME_VARYING).unwrap();
    let p = patch.to_str().unwrap();
    let ms = |method: &str| -> f64 {
        let o = anacomp(&[
            "stats", p, "--input", "U", "--output", "X", "--t2", "5", "--method", method, "--runs",
            "400", "--json",
        ]);
        assert!(o.status.success(), "{}", text(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["results"][0]["mean_square"].as_f64().unwrap()
    };
    let (a, l) = (ms("adjoint"), ms("lyapunov"));
    assert!((a - l).abs() < 1e-6 * l, "adjoint {a} vs Lyapunov {l}");
    let m = ms("monte-carlo");
    // 400 runs: the relative standard error of a mean square is about √(2/400) = 7 %.
    assert!((m - l).abs() < 0.3 * l, "Monte Carlo {m} vs {l}");
    // A sweep gives the same table whatever the number of threads.
    let table = |threads: &str| {
        let csv = dir.path().join(format!("s{threads}.csv"));
        let o = Command::new(env!("CARGO_BIN_EXE_anacomp"))
            .args([
                "sweep",
                p,
                "--input",
                "U",
                "--output",
                "X",
                "--vary",
                "PD=0.3:0.9:4",
                "--method",
                "monte-carlo",
                "--runs",
                "50",
                "--t2",
                "2",
                "--csv",
                csv.to_str().unwrap(),
                "--png",
                dir.path().join("s.png").to_str().unwrap(),
            ])
            .env("RAYON_NUM_THREADS", threads)
            .current_dir(root())
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o));
        std::fs::read_to_string(csv).unwrap()
    };
    let (one, two) = (table("1"), table("2"));
    assert_eq!(
        one, two,
        "per-sample seeds make the sweep independent of the thread count"
    );
    assert_eq!(one.lines().count(), 5);
    assert!(one.starts_with("PD,output,units,mean_square,three_sigma\n"));
    assert_eq!(
        &std::fs::read(dir.path().join("s.png")).unwrap()[..4],
        b"\x89PNG"
    );
    let o = anacomp(&[
        "sweep",
        p,
        "--input",
        "U",
        "--output",
        "X",
        "--vary",
        "nothing=1:2:3",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("neither a pot of the patch nor a coefficient"),
        "{}",
        text(&o)
    );
}

#[test]
fn forward_pass_on_a_patch_uses_the_patch_max_values() {
    // Figure 16 rescaled Ä₁m from the printed 400 to 500 m/s⁴ (its `Add` output)
    // and Ÿ_m from 0.2 to 0.3 m/s² (`Ydd_n`): a forward pass written into it must
    // keep pot 24 (ω_A² Ÿ_m/Ä_1m) at 0.338 × (400/500) × (0.3/0.2).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fig16-g2.yaml");
    let o = anacomp(&[
        "scale",
        "forward",
        "--set",
        "g2=0.023",
        "--patch",
        "patchboards/er1193-fig16.yaml",
        "-o",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let o = anacomp(&["pots", out.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // setting × input gain: the coefficient the pot and its input give together.
    let pot = |n: u64| {
        let p = v
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["number"] == n)
            .unwrap();
        p["setting"].as_f64().unwrap() * p["gains"][0].as_f64().unwrap()
    };
    assert!(
        (pot(24) - 4.0 * 0.338 * 0.8 * 1.5).abs() < 4e-3,
        "pot 24 × gain = {}",
        pot(24)
    );
    // g2 = 0.023 through pot 23 (printed 0.514 ×10 at g2 = 0.03894).
    assert!(
        (pot(23) - 5.14 * 0.023 / 0.03894).abs() < 2e-2,
        "pot 23 × gain = {}",
        pot(23)
    );
}

#[test]
fn sweeping_a_coefficient_resets_only_the_pots_that_use_it() {
    // The X_A = −5 m variant rewires pot 29 (fed from −φ̈, 0.2704). Varying g2
    // through the sheet must leave it so: --vary g2 = 0.039 is then the same
    // as dialling pot 23 = 13.2 × 0.039 by hand, and differs from Figure 16.
    let dir = tempfile::tempdir().unwrap();
    let three_sigma = |variant: &[&str], vary: &str, name: &str| -> Vec<f64> {
        let csv = dir.path().join(name);
        let mut args = vec!["sweep", "patchboards/er1193-fig16.yaml"];
        args.extend_from_slice(variant);
        let o = anacomp(
            &[
                &args[..],
                &[
                    "--input",
                    "I",
                    "--output",
                    "BM",
                    "--output",
                    "Yd",
                    "--t2",
                    "10",
                    "--intensity",
                    "3.141592653589793",
                    "--vary",
                    vary,
                    "--csv",
                    csv.to_str().unwrap(),
                ],
            ]
            .concat(),
        );
        assert!(o.status.success(), "{}", text(&o));
        std::fs::read_to_string(csv)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
            .collect()
    };
    let xa = ["--variant", "XA-5"];
    let by_sheet = three_sigma(&xa, "g2=0.039", "a.csv");
    let by_dial = three_sigma(&xa, "P23=0.5148", "b.csv");
    let nominal = three_sigma(&[], "P23=0.5148", "c.csv");
    // The sheet's 1/m2 is not exactly 1056: the two pot 23 settings differ by 1e-7.
    for (s, d) in by_sheet.iter().zip(&by_dial) {
        assert!(
            (s - d).abs() <= 1e-6 * d,
            "sheet {s} vs dial {d} (tol 1e-6)"
        );
    }
    // X_A = −5 m lowers 3σ BM by 15.6 % at g2 = .039 (6.4747e5 against
    // 7.6741e5): forward of the c.g. the accelerometer relieves more load.
    assert!(
        (by_sheet[0] / nominal[0] - 0.8437).abs() < 2e-3,
        "{} / {}",
        by_sheet[0],
        nominal[0]
    );
}

#[test]
fn run_draws_an_xy_plot_asked_for_on_the_command_line() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().to_str().unwrap();
    let with_xy = |spec: &str| {
        anacomp(&[
            "run",
            "patchboards/damped-oscillator.yaml",
            "--out",
            dir,
            "--xy",
            spec,
        ])
    };
    // The damped oscillator has its own plotter (phase.png); --xy adds xy-2.
    let o = with_xy("A3,A2");
    assert!(o.status.success(), "{}", text(&o));
    for f in ["phase.png", "xy-2.png"] {
        let png = std::fs::read(out.path().join(f)).unwrap();
        assert_eq!(&png[..4], b"\x89PNG", "{f}");
    }
    let o = with_xy("A3");
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("give two element ids"), "{}", text(&o));
    let o = with_xy("A3,A9");
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("no element `A9`") && text(&o).contains("did you mean `A"),
        "{}",
        text(&o)
    );
}

/// Issue 13, item 9: `time_scale` written by hand without the gains is
/// warned about (the golden case tests/bad-input/time-scale-without-gains);
/// the same time scale made by `anacomp scale time` is not, and neither is
/// any shipped patch.
#[test]
fn a_time_scale_made_by_scale_time_passes_where_one_written_by_hand_warns() {
    let dir = tempfile::tempdir().unwrap();
    let slow = dir.path().join("slow.yaml");
    let slow_s = slow.to_str().unwrap();
    let o = anacomp(&[
        "scale",
        "time",
        "patchboards/damped-oscillator.yaml",
        "--factor",
        "10",
        "-o",
        slow_s,
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let o = anacomp(&["check", slow_s]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!text(&o).contains("time-scale-mismatch"), "{}", text(&o));
    let hand = std::fs::read_to_string(root().join("patchboards/damped-oscillator.yaml"))
        .unwrap()
        .replace(
            "run:\n  method: rk4\n",
            "run:\n  method: rk4\n  time_scale: 10\n",
        );
    let hand_path = dir.path().join("hand.yaml");
    std::fs::write(&hand_path, hand).unwrap();
    let o = anacomp(&["check", hand_path.to_str().unwrap()]);
    assert!(o.status.success(), "a warning, not an error: {}", text(&o));
    assert!(
        text(&o).contains("warning[time-scale-mismatch]"),
        "{}",
        text(&o)
    );
    for p in std::fs::read_dir(root().join("patchboards")).unwrap() {
        let p = p.unwrap().path();
        if p.extension().is_some_and(|e| e == "yaml") {
            let o = anacomp(&["check", p.to_str().unwrap()]);
            let t = text(&o);
            for code in [
                "time-scale-mismatch",
                "table-beyond-range",
                "raw-noise-overload",
            ] {
                assert!(!t.contains(code), "{}: {t}", p.display());
            }
        }
    }
}
