//! The bad-input catalogue: every file in `tests/bad-input/` is checked with
//! `anacomp check` and its exit status and output compared with the golden
//! `.expected` file beside it. A first line `# args: ...` adds arguments.
//! The partial-result files in `tests/bad-input/partial/` (the crashes the
//! fuzz target `partial` found) go through `anacomp merge` the same way.
//! Regenerate the golden files with `ANACOMP_BLESS=1 cargo test --test bad_input`
//! and review the diff.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn catalogue() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad-input")
}

fn run_check(dir: &Path, name: &str, args: &[&str]) -> (i32, String, Duration) {
    run_anacomp(dir, &["check"], name, args)
}

/// `anacomp COMMAND ARGS NAME` in `dir`: its exit status, its output as the
/// golden files hold it, and how long it took.
fn run_anacomp(dir: &Path, command: &[&str], name: &str, args: &[&str]) -> (i32, String, Duration) {
    let t0 = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_anacomp"))
        .args(command)
        .args(args)
        .arg(name)
        .current_dir(dir)
        .output()
        .expect("run anacomp");
    let code = out
        .status
        .code()
        .expect("exited normally, not by a signal (a panic aborts with 101)");
    let text = format!(
        "exit: {code}\n--- stderr\n{}--- stdout\n{}",
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
    (code, text, t0.elapsed())
}

#[test]
fn catalogue_matches_golden_output() {
    let dir = catalogue();
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".yaml"))
        .collect();
    names.sort();
    assert!(names.len() >= 20, "the catalogue has {} cases", names.len());
    let failures = compare_with_golden(&dir, &names, |name| {
        let first = std::fs::read(dir.join(name)).unwrap();
        let first = String::from_utf8_lossy(&first)
            .lines()
            .next()
            .unwrap_or("")
            .to_string();
        let args: Vec<&str> = first
            .strip_prefix("# args:")
            .map(|a| a.split_whitespace().collect())
            .unwrap_or_default();
        run_check(&dir, name, &args)
    });
    assert!(
        failures.is_empty(),
        "{} case(s) differ:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// Runs each case and compares its output with `NAME.expected` beside it
/// (or writes that file under ANACOMP_BLESS); returns the differences.
fn compare_with_golden(
    dir: &Path,
    names: &[String],
    run: impl Fn(&str) -> (i32, String, Duration),
) -> Vec<String> {
    let bless = std::env::var_os("ANACOMP_BLESS").is_some();
    let mut failures = Vec::new();
    for name in names {
        let (code, got, took) = run(name);
        assert!(code != 101, "{name}: anacomp panicked:\n{got}");
        assert!(took < Duration::from_secs(10), "{name}: took {took:?}");
        let expected_path = dir.join(name).with_extension("expected");
        if bless {
            std::fs::write(&expected_path, &got).unwrap();
            continue;
        }
        let want = std::fs::read_to_string(&expected_path).unwrap_or_else(|_| {
            panic!(
                "{name}: no golden file {}; run with ANACOMP_BLESS=1",
                expected_path.display()
            )
        });
        if got != want {
            failures.push(format!("== {name}\n--- expected\n{want}\n--- got\n{got}"));
        }
    }
    failures
}

#[test]
fn partial_result_files_that_once_crashed_merge_are_refused() {
    let dir = catalogue().join("partial");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".json"))
        .collect();
    names.sort();
    assert!(!names.is_empty(), "no partial cases in {}", dir.display());
    let failures = compare_with_golden(&dir, &names, |name| {
        let r = run_anacomp(&dir, &["merge", "-o", "merged.json"], name, &[]);
        assert!(
            !dir.join("merged.json").exists(),
            "{name}: merge wrote a result"
        );
        r
    });
    assert!(
        failures.is_empty(),
        "{} case(s) differ:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn every_error_case_names_file_line_and_column() {
    let dir = catalogue();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().and_then(|e| e.to_str()) != Some("expected") {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        if !text.starts_with("exit: 2") {
            continue;
        }
        let yaml = p.with_extension("yaml");
        let name = yaml.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            text.contains(&format!("--> {name}:")),
            "{name}: no file:line:col in\n{text}"
        );
        assert!(text.contains("= hint:"), "{name}: no hint in\n{text}");
    }
}

#[test]
fn oversized_file_is_refused_before_parsing() {
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("huge.yaml");
    let mut s = String::from("title: huge\nmachine: { preset: er1193 }\nelements:\n");
    while s.len() < 5 * 1024 * 1024 {
        s.push_str("  - { id: R, kind: reference, value: 1 }   # padding padding padding\n");
    }
    std::fs::write(&big, &s).unwrap();
    let (code, text, took) = run_check(dir.path(), "huge.yaml", &["--max-patch-size", "4M"]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("over the 4194304-byte limit"), "{text}");
    assert!(text.contains("raise it with --max-patch-size 6M"), "{text}");
    assert!(took < Duration::from_secs(5));
    // Past the default cap (32 MiB) without the flag, the same.
    while s.len() < 33 * 1024 * 1024 {
        s.push_str("  - { id: R, kind: reference, value: 1 }   # padding padding padding\n");
    }
    std::fs::write(&big, &s).unwrap();
    let (code, text, _) = run_check(dir.path(), "huge.yaml", &[]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("over the 33554432-byte limit"), "{text}");
    assert!(text.contains("--max-patch-size 34M"), "{text}");
}

#[test]
fn missing_file_is_a_clear_error() {
    let (code, text, _) = run_check(&catalogue(), "no-such-patch.yaml", &[]);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("cannot read patch file no-such-patch.yaml"),
        "{text}"
    );
}
