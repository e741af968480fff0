//! Hard to misuse: every reproducer of the reliability review as a CLI test
//! (docs/reliability.md lists them by class). Each asserts the exit status,
//! the one-line message, that nothing was written or overwritten, and that
//! the refusal came quickly (the budget is checked before any work starts).

mod cli_support;
use cli_support::*;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn fixture(name: &str) -> PathBuf {
    root().join("tests/reliability").join(name)
}

fn fig16() -> PathBuf {
    root().join("patchboards/er1193-fig16.yaml")
}

/// Runs anacomp in `dir`; the exit status, stderr, stdout and the time taken.
fn anacomp_in(dir: &Path, args: &[&str]) -> (i32, String, String, Duration) {
    let t0 = Instant::now();
    let o: Output = Command::new(env!("CARGO_BIN_EXE_anacomp"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .expect("run anacomp");
    let code = o.status.code().expect("exited, not killed by a signal");
    (
        code,
        String::from_utf8_lossy(&o.stderr).into_owned(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        t0.elapsed(),
    )
}

/// The names in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The last non-empty line of stderr: the error (warnings come before it).
fn last_line(s: &str) -> &str {
    s.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("")
}

/// Asserts a refusal: `code`, a last line holding every one of `want`, no
/// new file in `dir`, within 10 s (under 5 s on an idle machine).
fn refused(dir: &Path, args: &[&str], code: i32, want: &[&str]) -> String {
    let before = listing(dir);
    let (c, err, _, took) = anacomp_in(dir, args);
    let line = last_line(&err).to_string();
    assert_eq!(c, code, "{args:?}: {err}");
    for w in want {
        assert!(line.contains(w), "{args:?}: `{w}` not in: {line}");
    }
    assert_eq!(listing(dir), before, "{args:?} wrote a file");
    assert!(took < Duration::from_secs(10), "{args:?} took {took:?}");
    line
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(|s| s.as_str()).collect()
}

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn stats_and_adjoint_over_a_long_t2_are_refused_by_the_budget() {
    let d = tmp();
    let p = fig16();
    let p = p.to_str().unwrap();
    for m in ["adjoint", "lyapunov", "monte-carlo"] {
        refused(
            d.path(),
            &[
                "stats",
                p,
                "--input",
                "I",
                "--output",
                "BM",
                "--intensity",
                "3.14",
                "--t2",
                "1e9",
                "--method",
                m,
            ],
            2,
            &[
                "integration steps",
                "over the budget of 2.0e9",
                "--max-steps",
            ],
        );
    }
    refused(
        d.path(),
        &[
            "adjoint", p, "--input", "I", "--output", "BM", "--t2", "1e9", "-o", "adj.yaml",
        ],
        2,
        &["over the budget", "--max-"],
    );
}

#[test]
fn runs_longer_or_finer_than_the_budget_are_refused() {
    let d = tmp();
    let base = std::fs::read_to_string(root().join("patchboards/damped-oscillator.yaml")).unwrap();
    // Mode durations are machine seconds; time_scale converts problem
    // seconds (--until, --sample) to them.
    for (what, from, to, extra) in [
        ("dt", "dt: 0.001", "dt: 1e-300", None),
        ("duration", "duration: 10 }", "duration: 1e308 }", None),
        (
            "time_scale",
            "  method: rk4",
            "  method: rk4\n  time_scale: 1e300",
            Some("--until=10"),
        ),
    ] {
        assert!(base.contains(from), "{from}");
        let p = d.path().join(format!("{what}.yaml"));
        std::fs::write(&p, base.replacen(from, to, 1)).unwrap();
        let name = format!("{what}.yaml");
        let mut args = vec!["run", &name, "-o", "out"];
        args.extend(extra);
        let line = refused(d.path(), &args, 2, &["over the budget", "--max-"]);
        assert!(line.contains(&name), "located: {line}");
    }
    std::fs::write(d.path().join("p.yaml"), &base).unwrap();
    refused(
        d.path(),
        &["run", "p.yaml", "--until", "1e308", "-o", "out"],
        2,
        &["integration steps", "--max-steps"],
    );
    // The limit is the user's to raise: a tighter one refuses the shipped run.
    refused(
        d.path(),
        &["run", "p.yaml", "--max-steps", "1000", "-o", "out"],
        2,
        &["10000 integration steps", "--max-steps 10000"],
    );
}

#[test]
fn monte_carlo_runs_and_fine_steps_are_weighed_before_they_start() {
    let d = tmp();
    let p = fig16();
    let p = p.to_str().unwrap();
    let q = ["--input", "I", "--output", "BM", "--intensity", "3.14"];
    let mut a = vec!["stats", p];
    a.extend(q);
    let mut runs = a.clone();
    runs.extend(["--method", "monte-carlo", "--runs", "1000000000"]);
    refused(
        d.path(),
        &runs,
        2,
        &["1000000000 Monte Carlo runs", "--max-steps"],
    );
    let mut fine = a.clone();
    fine.extend(["--method", "lyapunov", "--dt", "1e-12"]);
    refused(d.path(), &fine, 2, &["Lyapunov equation", "dt = 1e-12"]);
}

#[test]
fn a_chart_too_large_for_memory_is_refused_before_the_run() {
    let d = tmp();
    let mut y = String::from("title: many integrators\nmachine: { preset: er1193 }\nelements:\n  - { id: R, kind: reference, value: 1 }\n");
    for i in 0..5000 {
        y.push_str(&format!(
            "  - {{ id: A{i}, kind: integrator, inputs: [{{ from: R }}] }}\n"
        ));
    }
    y.push_str("run: { dt: 0.01, sample: 0.1, modes: [{ mode: ic, duration: 0 }, { mode: op, duration: 1 }] }\n");
    std::fs::write(d.path().join("many.yaml"), y).unwrap();
    refused(
        d.path(),
        &["run", "many.yaml", "-o", "out"],
        2,
        &["strip chart of 5000 channels", "--max-memory", "--no-png"],
    );
}

#[test]
fn a_spice_deck_of_a_very_long_noisy_run_is_refused() {
    let d = tmp();
    let t = std::fs::read_to_string(fixture("lag.yaml")).unwrap();
    std::fs::write(
        d.path().join("long.yaml"),
        t.replace("duration: 2 }", "duration: 1e7 }"),
    )
    .unwrap();
    refused(
        d.path(),
        &["spice", "long.yaml", "--out", "deck"],
        2,
        &["long.yaml", "held noise values", "--max-memory"],
    );
}

#[cfg(unix)]
#[test]
fn every_sheet_read_has_a_size_cap() {
    let d = tmp();
    let pots = root().join("scaling/er1193-pots.yaml");
    refused(
        d.path(),
        &["scale", "reverse", "--pots", "/dev/zero"],
        2,
        &["/dev/zero", "byte limit for pot sheet"],
    );
    refused(
        d.path(),
        &[
            "scale",
            "reverse",
            "--pots",
            pots.to_str().unwrap(),
            "--max",
            "/dev/zero",
        ],
        2,
        &["/dev/zero", "byte limit for max-value sheet"],
    );
    let big = d.path().join("big.yaml");
    std::fs::write(&big, vec![b'#'; 5 << 20]).unwrap();
    refused(
        d.path(),
        &["scale", "reverse", "--pots", "big.yaml"],
        2,
        &["big.yaml: the file is 5242880 bytes"],
    );
}

#[test]
fn a_repeated_vary_and_bad_values_are_usage_errors() {
    let d = tmp();
    let p = fixture("lag.yaml");
    let p = p.to_str().unwrap();
    let s = [
        "sweep", p, "--input", "N", "--output", "X", "--method", "lyapunov",
    ];
    let with =
        |v: &[&'static str]| -> Vec<String> { s.iter().chain(v).map(|x| x.to_string()).collect() };
    refused(
        d.path(),
        &strs(&with(&[
            "--vary",
            "P1=0.2:0.6:3",
            "--vary",
            "P1=0.1,0.2",
            "--csv",
            "t.csv",
        ])),
        2,
        &["--vary P1 is given twice"],
    );
    refused(
        d.path(),
        &strs(&with(&["--vary", "P1=abc"])),
        2,
        &["`abc` is not a number"],
    );
    refused(
        d.path(),
        &strs(&with(&["--vary", "P1=0,inf"])),
        2,
        &["not a finite number"],
    );
    refused(
        d.path(),
        &strs(&with(&["--vary", "P1=0:1:1000", "--vary", "P2=0:1:1000"])),
        2,
        &["1.0e6 grid points", "--max-points"],
    );
}

#[test]
fn non_finite_results_exit_1_naming_the_element_and_time() {
    let d = tmp();
    let p = fixture("huge-gains.yaml");
    let line = refused(
        d.path(),
        &["run", p.to_str().unwrap(), "-o", "out"],
        1,
        &["non-finite at t = 0", "output of S is -inf"],
    );
    assert!(line.contains("gains"), "{line}");
    // Not recorded, only watched: still no result.
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replace("{ signal: S, label: s,", "{ signal: R, label: r,");
    let q = d.path().join("unrecorded.yaml");
    std::fs::write(&q, text).unwrap();
    let line = refused(
        d.path(),
        &["run", q.to_str().unwrap(), "-o", "out"],
        1,
        &["non-finite at t = 0", "output of S is -inf"],
    );
    assert!(line.contains("gains"), "{line}");
    let f = fig16();
    refused(
        d.path(),
        &[
            "stats",
            f.to_str().unwrap(),
            "--input",
            "I",
            "--output",
            "BM",
            "--intensity",
            "1e308",
            "--method",
            "lyapunov",
        ],
        1,
        &["mean square of `BM`", "not a finite number"],
    );
}

#[test]
fn lyapunov_refuses_a_nonlinear_patch_unless_told_to_linearize() {
    let d = tmp();
    let p = fixture("van-der-pol.yaml");
    let p = p.to_str().unwrap();
    let s = ["stats", p, "--input", "N", "--output", "X", "--t2", "2"];
    let with =
        |v: &[&'static str]| -> Vec<String> { s.iter().chain(v).map(|x| x.to_string()).collect() };
    refused(
        d.path(),
        &strs(&with(&["--method", "lyapunov"])),
        2,
        &["M1", "--linearize"],
    );
    refused(d.path(), &strs(&with(&["--method", "adjoint"])), 2, &["M1"]);
    // Told, it says what it did.
    let (c, err, out, _) = anacomp_in(
        d.path(),
        &strs(&with(&["--method", "lyapunov", "--linearize"])),
    );
    assert_eq!(c, 0, "{err}");
    assert!(err.contains("tangent linearization at rest"), "{err}");
    assert!(
        out.contains("lyapunov") || out.contains("Lyapunov"),
        "{out}"
    );
    // Only Lyapunov linearizes: Monte Carlo runs the nonlinear patch itself.
    refused(
        d.path(),
        &strs(&with(&["--method", "monte-carlo", "--linearize"])),
        2,
        &["--linearize is for the Lyapunov method"],
    );
}

#[test]
fn no_command_overwrites_its_input_by_any_name() {
    let d = tmp();
    let orig = std::fs::read(fig16()).unwrap();
    std::fs::write(d.path().join("p.yaml"), &orig).unwrap();
    std::fs::hard_link(d.path().join("p.yaml"), d.path().join("hard.yaml")).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink("p.yaml", d.path().join("sym.yaml")).unwrap();
    let q = ["--input", "I", "--output", "BM", "--intensity", "3.14"];
    let mut cases: Vec<Vec<&str>> = vec![
        vec![
            "adjoint", "p.yaml", "--input", "I", "--output", "BM", "-o", "p.yaml",
        ],
        vec![
            "adjoint",
            "p.yaml",
            "--input",
            "I",
            "--output",
            "BM",
            "-o",
            "./hard.yaml",
        ],
        vec!["scale", "time", "p.yaml", "--factor", "10", "-o", "p.yaml"],
        vec![
            "scale",
            "time",
            "p.yaml",
            "--factor",
            "10",
            "-o",
            "hard.yaml",
        ],
        vec!["scale", "suggest", "p.yaml", "--apply", "-o", "./p.yaml"],
    ];
    #[cfg(unix)]
    cases.push(vec![
        "scale", "time", "p.yaml", "--factor", "10", "-o", "sym.yaml",
    ]);
    for out in ["--png", "--csv"] {
        for name in ["p.yaml", "hard.yaml"] {
            let mut v = vec!["sweep", "p.yaml"];
            v.extend(q);
            v.extend(["--vary", "P23=0.2:0.6:3", out, name]);
            cases.push(v);
        }
    }
    for c in &cases {
        refused(
            d.path(),
            c,
            2,
            &["refusing to write", "an input of this command"],
        );
        assert_eq!(
            std::fs::read(d.path().join("p.yaml")).unwrap(),
            orig,
            "{c:?}"
        );
    }
}

#[test]
fn escapes_in_a_patch_never_reach_the_terminal() {
    let d = tmp();
    std::fs::write(
        d.path().join("id.yaml"),
        "title: t\nmachine: { preset: er1193 }\nelements:\n  - { id: \"A\\e]0;owned\\a\", kind: reference, value: 1 }\n",
    )
    .unwrap();
    let (c, err, out, _) = anacomp_in(d.path(), &["check", "id.yaml"]);
    assert_eq!(c, 2);
    assert!(
        err.contains("error[bad-id]: `A\\u{1b}]0;owned\\u{7}` is not a usable element id"),
        "{err}"
    );
    assert!(
        !err.contains('\u{1b}') && !err.contains('\u{7}') && !out.contains('\u{1b}'),
        "{err:?}"
    );
    std::fs::write(
        d.path().join("title.yaml"),
        "title: \"evil\\e[2J\\e]0;x\\a\"\nmachine: { preset: er1193 }\nelements:\n  - { id: R, kind: reference, value: 1 }\n  - { id: A1, kind: integrator, inputs: [{ from: R }] }\n",
    )
    .unwrap();
    for args in [
        vec!["run", "title.yaml", "-o", "o", "--no-png"],
        vec!["check", "title.yaml"],
    ] {
        let (c, err, out, _) = anacomp_in(d.path(), &args);
        assert_eq!(c, 0, "{err}");
        assert!(
            !err.contains('\u{1b}') && !out.contains('\u{1b}') && !out.contains('\u{7}'),
            "{out:?}"
        );
    }
    let (_, _, out, _) = anacomp_in(d.path(), &["run", "title.yaml", "-o", "o", "--no-png"]);
    assert!(out.contains("evil\\u{1b}[2J"), "{out}");
}

#[test]
fn scale_time_by_an_absurd_factor_is_a_usage_error() {
    let d = tmp();
    let p = root().join("patchboards/damped-oscillator.yaml");
    refused(
        d.path(),
        &[
            "scale",
            "time",
            p.to_str().unwrap(),
            "--factor",
            "1e308",
            "-o",
            "slow.yaml",
        ],
        2,
        &["--factor 1e308", "would not be valid"],
    );
}

/// Sends SIGINT to `child` after `after`, and waits for it.
#[cfg(unix)]
fn interrupt(mut child: std::process::Child, after: Duration) -> (i32, String) {
    std::thread::sleep(after);
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let status = child.wait().unwrap();
    let mut err = String::new();
    use std::io::Read;
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    (
        status.code().expect("exited by itself after the signal"),
        err,
    )
}

#[cfg(unix)]
#[test]
fn an_interrupted_sweep_keeps_its_rows_and_resumes_to_the_same_bytes() {
    let d = tmp();
    let p = fixture("lag.yaml");
    let p = p.to_str().unwrap();
    let args = [
        "sweep",
        p,
        "--input",
        "N",
        "--output",
        "X",
        "--method",
        "lyapunov",
        "--vary",
        "P1=0:1:500",
        "--vary",
        "P2=0:1:100",
    ];
    let child = Command::new(env!("CARGO_BIN_EXE_anacomp"))
        .args(args)
        .args(["--csv", "part.csv"])
        .current_dir(d.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // 50,000 Lyapunov points take about 2 s unloaded (a sweep computes no
    // error estimate): 1 s in, about half are still to do.
    let (c, err) = interrupt(child, Duration::from_millis(1000));
    assert_eq!(c, 130, "{err}");
    assert!(err.contains("continue with --resume part.csv"), "{err}");
    assert_eq!(
        listing(d.path()),
        vec!["part.csv".to_string()],
        "no temporary file left"
    );
    let kept = std::fs::read_to_string(d.path().join("part.csv")).unwrap();
    let n = kept.lines().count();
    assert!(n > 1 && n < 50001, "{n} lines kept");
    let (c, err, _, _) = anacomp_in(d.path(), &[&args[..], &["--resume", "part.csv"]].concat());
    assert_eq!(c, 0, "{err}");
    let (c, err, _, _) = anacomp_in(d.path(), &[&args[..], &["--csv", "whole.csv"]].concat());
    assert_eq!(c, 0, "{err}");
    let (a, b) = (
        std::fs::read(d.path().join("part.csv")).unwrap(),
        std::fs::read(d.path().join("whole.csv")).unwrap(),
    );
    assert_eq!(a.len(), b.len());
    assert!(a == b, "the resumed CSV differs from the uninterrupted one");
    assert_eq!(String::from_utf8(a).unwrap().lines().count(), 50001);
}

#[cfg(unix)]
#[test]
fn an_interrupted_monte_carlo_reports_its_finished_runs_as_incomplete() {
    let d = tmp();
    let f = fig16();
    let mut child = Command::new(env!("CARGO_BIN_EXE_anacomp"))
        .args([
            "stats",
            f.to_str().unwrap(),
            "--input",
            "I",
            "--observe",
            "BM",
            "--intensity",
            "3.14",
            "--method",
            "monte-carlo",
            "--runs",
            "200000",
        ])
        .current_dir(d.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut pipe = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        use std::io::Read;
        let mut s = String::new();
        pipe.read_to_string(&mut s).unwrap();
        s
    });
    let (c, err) = interrupt(child, Duration::from_secs(2));
    let out = reader.join().unwrap();
    assert_eq!(c, 130, "{err}");
    assert!(out.contains("INCOMPLETE: interrupted after"), "{out}");
    assert!(out.contains("of 200000 runs"), "{out}");
    assert!(out.contains("99 % interval"), "{out}");
    assert!(listing(d.path()).is_empty());
}

#[cfg(unix)]
#[test]
fn an_interrupted_run_leaves_no_temporary_file() {
    let d = tmp();
    let base = std::fs::read_to_string(root().join("patchboards/damped-oscillator.yaml")).unwrap();
    // A long run: 2e7 steps, well within the budget, interrupted in its loop.
    std::fs::write(
        d.path().join("p.yaml"),
        base.replacen("duration: 10 }", "duration: 20000 }", 1),
    )
    .unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_anacomp"))
        .args(["run", "p.yaml", "-o", "out", "--no-png"])
        .current_dir(d.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (c, err) = interrupt(child, Duration::from_millis(1500));
    assert_eq!(c, 130, "{err}");
    let left: Vec<String> = listing(d.path())
        .into_iter()
        .filter(|n| n != "p.yaml" && n != "out")
        .collect();
    assert!(left.is_empty(), "{left:?}");
    if d.path().join("out").exists() {
        assert!(listing(&d.path().join("out"))
            .iter()
            .all(|n| !n.ends_with(".tmp")));
    }
}

#[test]
fn a_sweep_over_variants_resumes_to_the_same_bytes_and_refuses_a_foreign_row() {
    let d = tmp();
    let f = fig16();
    let args = [
        "sweep",
        f.to_str().unwrap(),
        "--input",
        "I",
        "--intensity",
        "3.141592653589793",
        "--output",
        "BM",
        "--output",
        "Yd",
        "--method",
        "lyapunov",
        "--vary",
        "P23=0.1:0.9:4",
        "--variant",
        "base",
        "--variant",
        "appendix-signs",
    ];
    let (c, err, _, _) = anacomp_in(d.path(), &[&args[..], &["--csv", "whole.csv"]].concat());
    assert_eq!(c, 0, "{err}");
    let whole = std::fs::read_to_string(d.path().join("whole.csv")).unwrap();
    // Header + 2 variants × 4 points × 2 outputs, the variant in the first column.
    assert_eq!(whole.lines().count(), 17);
    assert!(whole.starts_with("variant,P23,output,"), "{whole}");
    // An interrupt leaves whole points and perhaps a line cut short.
    let lines: Vec<&str> = whole.split_inclusive('\n').collect();
    let mut part: String = lines[..11].concat();
    part.push_str("appendix-signs,0.1,B");
    std::fs::write(d.path().join("part.csv"), &part).unwrap();
    let (c, err, _, _) = anacomp_in(d.path(), &[&args[..], &["--resume", "part.csv"]].concat());
    assert_eq!(c, 0, "{err}");
    assert!(
        std::fs::read_to_string(d.path().join("part.csv")).unwrap() == whole,
        "the resumed CSV differs from the uninterrupted one"
    );
    // A row of another variant where this one belongs is not this sweep's.
    let foreign = whole.replacen("appendix-signs,0.1,BM", "base,0.1,BM", 1);
    std::fs::write(d.path().join("foreign.csv"), foreign).unwrap();
    let (c, err, _, _) = anacomp_in(
        d.path(),
        &[&args[..], &["--resume", "foreign.csv"]].concat(),
    );
    assert_eq!(c, 2, "{err}");
    assert!(err.contains("is not this sweep's"), "{err}");
}

/// `anacomp ARGS` with stderr on a terminal (a pty from util-linux
/// `script`), returning what the terminal showed; None without `script`.
fn on_a_terminal(args: &[&str]) -> Option<String> {
    let quoted: Vec<String> = std::iter::once(env!("CARGO_BIN_EXE_anacomp"))
        .chain(args.iter().copied())
        .map(|a| format!("'{a}'"))
        .collect();
    let o = Command::new("script")
        .args(["-qefc", &quoted.join(" "), "/dev/null"])
        .current_dir(root())
        .stdin(Stdio::null())
        .output()
        .ok()?;
    assert!(o.status.success(), "{}", text(&o));
    Some(text(&o))
}

/// `stats` of BM on Figure 16 at the report's intensity, by `method`.
fn fig16_stats<'a>(method: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "stats",
        "patchboards/er1193-fig16.yaml",
        "--input",
        "I",
        "--observe",
        "BM",
        "--intensity",
        "3.14",
        "--method",
        method,
    ];
    args.extend_from_slice(extra);
    args
}

#[test]
fn long_runs_monte_carlo_and_estimators_show_progress_on_a_terminal_only() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().to_str().unwrap();
    // 3·10⁷ RK4 steps of the oscillator: about a second, so the bar is drawn.
    let run = [
        "run",
        "patchboards/damped-oscillator.yaml",
        "--out",
        dir,
        "--dt",
        "1e-6",
        "--until",
        "30",
        "--sample",
        "0.1",
        "--no-png",
    ];
    let Some(shown) = on_a_terminal(&run) else {
        panic!("NOT RUN: util-linux `script` is missing, so no terminal to draw on");
    };
    assert!(
        shown.contains("/30000 ms"),
        "no bar over the run's 30 s:\n{shown}"
    );
    let piped = anacomp(&run);
    assert!(piped.status.success(), "{}", text(&piped));
    assert!(
        !text(&piped).contains(" ms "),
        "a bar on a pipe:\n{}",
        text(&piped)
    );
    let mut json = run.to_vec();
    json.push("--json");
    let shown = on_a_terminal(&json).unwrap();
    assert!(!shown.contains("/30000 ms"), "a bar with --json:\n{shown}");
    let mc = fig16_stats("monte-carlo", &["--runs", "400"]);
    let shown = on_a_terminal(&mc).unwrap();
    assert!(
        shown.contains("/400 runs"),
        "no bar over the 400 paths:\n{shown}"
    );
    // An estimator of unknown length gets a spinner with the elapsed time.
    let adjoint = fig16_stats("adjoint", &["--dt", "1e-4"]);
    let shown = on_a_terminal(&adjoint).unwrap();
    assert!(
        shown.contains("adjoint to t2 = 10 s"),
        "no spinner:\n{shown}"
    );
    assert!(
        !text(&anacomp(&adjoint)).contains("adjoint to t2"),
        "a spinner on a pipe"
    );
}
