//! Golden traces: every shipped patch, run by its own settings and once with
//! RK4, must give the traces, overloads and peaks recorded in
//! `tests/golden-traces/` to 1e-12 of each column's full scale. The files were
//! recorded before the engine's redesign (element-kind enum, one solver type,
//! one stepper interface, recordings built by the run crate), so they prove
//! the redesign changed no number. Re-record with
//! `ANACOMP_BLESS=1 cargo test --release --test golden_traces` only after a
//! deliberate change of the numerics, and say why in the commit.

mod cli_support;
use cli_support::*;

use std::path::{Path, PathBuf};
use std::process::Command;

fn golden() -> PathBuf {
    root().join("tests/golden-traces")
}

/// The runs recorded per shipped patch: a name and the extra `anacomp run` arguments.
const RUNS: &[(&str, &[&str])] = &[("default", &[]), ("rk4", &["--method", "rk4"])];

/// The runs of the fixture patches in `tests/golden-traces/patches/`, which
/// reach what the shipped patches do not: held noise, the matrix path with
/// short steps, HOLD, overload latches and the overload halt.
const FIXTURE_RUNS: &[(&str, &[&str])] = &[
    ("rk4", &["--method", "rk4"]),
    ("dopri5", &["--method", "dopri5"]),
    ("rk4-halt", &["--method", "rk4", "--halt-on-overload"]),
    ("dopri5-halt", &["--method", "dopri5", "--halt-on-overload"]),
];

const TOL: f64 = 1e-12;

fn yaml_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    v.sort();
    v
}

/// Runs a patch; returns the traces CSV and the summary's stop, overloads and peaks.
fn run(patch: &Path, args: &[&str], out: &Path) -> (String, serde_json::Value) {
    let o = Command::new(env!("CARGO_BIN_EXE_anacomp"))
        .arg("run")
        .arg(patch)
        .args(args)
        .args(["--no-png", "--json", "--out"])
        .arg(out)
        .current_dir(root())
        .output()
        .expect("run anacomp");
    let halted = args.contains(&"--halt-on-overload") && o.status.code() == Some(3);
    assert!(
        o.status.success() || halted,
        "{}: {}{}",
        patch.display(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let keep = serde_json::json!({
        "stop": v["stop"],
        "overloads": v["overloads"],
        "peaks": v["peaks"].as_array().unwrap().iter().map(|p| serde_json::json!({
            "element": p["element"], "peak": p["peak"], "value": p["value"], "time": p["time"],
        })).collect::<Vec<_>>(),
    });
    let csv = std::fs::read_to_string(out.join("traces.csv")).unwrap();
    (csv, keep)
}

fn parse(csv: &str) -> (String, Vec<Vec<f64>>) {
    let mut lines = csv.lines();
    let header = lines.next().unwrap_or("").to_string();
    let rows = lines
        .map(|l| l.split(',').map(|f| f.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

/// Differences beyond the tolerance, as messages.
fn compare_csv(name: &str, got: &str, want: &str, bad: &mut Vec<String>) {
    let ((hg, rg), (hw, rw)) = (parse(got), parse(want));
    if hg != hw || rg.len() != rw.len() {
        bad.push(format!(
            "{name}: header {hg:?} / {} rows, recorded {hw:?} / {} rows",
            rg.len(),
            rw.len()
        ));
        return;
    }
    let cols = rw.first().map_or(0, |r| r.len());
    for c in 0..cols {
        let scale = rw.iter().fold(0.0f64, |m, r| m.max(r[c].abs())).max(1e-300);
        let worst = rg
            .iter()
            .zip(&rw)
            .map(|(a, b)| (a[c] - b[c]).abs())
            .fold(0.0f64, f64::max);
        if worst.is_nan() || worst > TOL * scale {
            bad.push(format!(
                "{name}: column {c} differs by {worst:e} (full scale {scale:e}, tolerance {TOL:e} of it)"
            ));
        }
    }
}

/// Numbers equal to 1e-12 relative, everything else exactly.
fn compare_json(
    name: &str,
    path: &str,
    got: &serde_json::Value,
    want: &serde_json::Value,
    bad: &mut Vec<String>,
) {
    use serde_json::Value;
    match (got, want) {
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            let d = (a - b).abs();
            // An instant is compared on the run's scale, seconds: a peak at
            // 0.02 s located 4e-14 s later by a step that rounded otherwise is
            // the same peak.
            let scale = if path.ends_with("time") {
                b.abs().max(1.0)
            } else {
                b.abs().max(1e-300)
            };
            if d.is_nan() || d > TOL * scale {
                bad.push(format!("{name}: {path} is {a:e}, recorded {b:e}"));
            }
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                compare_json(name, &format!("{path}[{i}]"), x, y, bad);
            }
        }
        (Value::Object(a), Value::Object(b)) if a.len() == b.len() => {
            for (k, y) in b {
                match a.get(k) {
                    Some(x) => compare_json(name, &format!("{path}.{k}"), x, y, bad),
                    None => bad.push(format!("{name}: {path}.{k} is missing")),
                }
            }
        }
        (a, b) if a == b => {}
        (a, b) => bad.push(format!("{name}: {path} is {a}, recorded {b}")),
    }
}

#[test]
fn every_shipped_patch_gives_its_recorded_traces() {
    let bless = std::env::var_os("ANACOMP_BLESS").is_some();
    let dir = tempfile::tempdir().unwrap();
    let mut bad = Vec::new();
    let mut checked = 0;
    let shipped = yaml_files(&root().join("patchboards"));
    assert!(shipped.len() >= 10, "{} shipped patches", shipped.len());
    let fixtures = yaml_files(&golden().join("patches"));
    let plan = shipped
        .iter()
        .map(|p| (p, RUNS))
        .chain(fixtures.iter().map(|p| (p, FIXTURE_RUNS)));
    for (patch, runs) in plan {
        let stem = patch.file_stem().unwrap().to_string_lossy().into_owned();
        for (run_name, args) in runs.iter() {
            let name = format!("{stem}.{run_name}");
            let (csv, summary) = run(patch, args, dir.path());
            let csv_path = golden().join(format!("{name}.csv"));
            let json_path = golden().join(format!("{name}.json"));
            if bless {
                std::fs::create_dir_all(golden()).unwrap();
                std::fs::write(&csv_path, &csv).unwrap();
                let mut j = serde_json::to_string_pretty(&summary).unwrap();
                j.push('\n');
                std::fs::write(&json_path, j).unwrap();
                continue;
            }
            let want_csv = std::fs::read_to_string(&csv_path).unwrap_or_else(|_| {
                panic!("no recorded traces {}; bless them", csv_path.display())
            });
            let want_json: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&json_path).unwrap()).unwrap();
            compare_csv(&name, &csv, &want_csv, &mut bad);
            compare_json(&name, "summary", &summary, &want_json, &mut bad);
            checked += 1;
        }
    }
    if !bless {
        assert!(checked >= 28, "only {checked} runs checked");
    }
    assert!(bad.is_empty(), "traces changed:\n{}", bad.join("\n"));
}
