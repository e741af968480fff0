//! tests/shard.rs: Monte Carlo and sweeps cut into shards and merged (test
//! target `shard` of anacomp-cli), as docs/cluster.md describes them.
//!
//! - 4 shards of the Figure 16 Monte Carlo, N = 4000 paths, merge to the
//!   bytes of the unsharded N = 4000 run with the same seed (result file and
//!   summary), with shards on 1 and 2 threads;
//! - any shard count (1, 2, 3, 7 of 301 paths) gives the same bytes;
//! - a 6 × 6 Figure 16 sweep in 3 shards merges to the unsharded table,
//!   plot, result file and summary;
//! - the merge names a missing shard and the command that reruns it, and
//!   that command completes the set; it refuses duplicates, mixed runs and
//!   files that are not partials; the flags are checked.

mod cli_support;
use cli_support::*;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn run_with(args: &[&str], threads: Option<&str>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_anacomp"));
    c.args(args).current_dir(root());
    if let Some(t) = threads {
        c.env("RAYON_NUM_THREADS", t);
    }
    c.output().expect("run anacomp")
}

fn anacomp(args: &[&str]) -> Output {
    run_with(args, None)
}

fn ok(o: Output) -> Output {
    assert!(o.status.success(), "{}", text(&o));
    o
}

fn fails(o: Output, needle: &str) -> String {
    let s = text(&o);
    assert_eq!(o.status.code(), Some(2), "expected exit 2 ({needle}):\n{s}");
    assert!(s.contains(needle), "no `{needle}` in:\n{s}");
    s
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

const FIG16: &str = "patchboards/er1193-fig16.yaml";
const PI: &str = "3.141592653589793";

/// The same Monte Carlo as a list of arguments.
fn fig16_mc(runs: &str) -> Vec<&str> {
    vec![
        "stats",
        FIG16,
        "--input",
        "I",
        "--output",
        "BM",
        "--output",
        "Yd",
        "--intensity",
        PI,
        "--method",
        "monte-carlo",
        "--runs",
        runs,
        "--seed",
        "1",
    ]
}

/// Runs shards 0 … n−1 of `args` into `dir`/part-K.json, alternating 1 and
/// 2 threads, and returns their paths in reverse order (the merge sorts them).
fn shards(args: &[&str], n: u32, dir: &Path) -> Vec<PathBuf> {
    let mut parts = Vec::new();
    for k in 0..n {
        let part = dir.join(format!("part-{k}.json"));
        let shard = format!("{k}/{n}");
        let mut a = args.to_vec();
        a.extend(["--shard", &shard, "-o", p(&part)]);
        let o = ok(run_with(&a, Some(if k % 2 == 0 { "1" } else { "2" })));
        assert!(
            text(&o).starts_with(&format!("shard {k}/{n} of ")),
            "{}",
            text(&o)
        );
        parts.push(part);
    }
    parts.reverse();
    parts
}

fn merge(parts: &[PathBuf], out: &Path, extra: &[&str]) -> Output {
    let mut a = vec!["merge"];
    a.extend(parts.iter().map(|x| p(x)));
    a.extend(["-o", p(out)]);
    a.extend(extra);
    anacomp(&a)
}

#[test]
fn fig16_monte_carlo_4000_paths_in_4_shards_merge_to_the_unsharded_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let whole = d.join("whole.json");
    let mut a = fig16_mc("4000");
    a.extend(["-o", p(&whole)]);
    let unsharded = ok(anacomp(&a));
    let parts = shards(&fig16_mc("4000"), 4, d);
    let merged_file = d.join("merged.json");
    let merged = ok(merge(&parts, &merged_file, &[]));
    assert_eq!(
        read(&merged_file),
        read(&whole),
        "the merged result file is the unsharded one, byte for byte"
    );
    assert_eq!(
        String::from_utf8_lossy(&merged.stdout),
        String::from_utf8_lossy(&unsharded.stdout),
        "the summary too"
    );
    // What was merged is the run asked for: 4000 paths from seed 1, and a
    // mean square of BM inside its own 99 % interval (not a stub).
    let v: serde_json::Value = serde_json::from_slice(&read(&whole)).unwrap();
    assert_eq!(v["identity"]["items"], 4000);
    assert_eq!(v["identity"]["seed"], 1);
    let bm = &v["result"]["results"][0];
    let (ms, lo, hi) = (
        bm["mean_square"].as_f64().unwrap(),
        bm["interval_99"][0].as_f64().unwrap(),
        bm["interval_99"][1].as_f64().unwrap(),
    );
    assert!(lo < ms && ms < hi && hi - lo < 0.2 * ms, "{bm}");
    let s = String::from_utf8_lossy(&merged.stdout);
    assert!(s.contains("BM ") && s.contains("Yd "), "{s}");
}

const TIME_VARYING: &str = "title: time-varying\nmachine: { preset: er1193 }\nelements:\n  - {id: U, kind: noise, intensity: 1, seed: 1}\n  - {id: T, kind: timebase, rate: 0.1}\n  - {id: F, kind: function, input: T, table: [[0, 0.4], [0.5, 0.9], [1, 0.6]]}\n  - {id: MF, kind: multiplier, inputs: [{from: F}, {from: X}]}\n  - {id: V, kind: integrator, inputs: [{from: MF, gain: 4}, {from: PD}, {from: U, gain: 4}], max: 2, units: m/s}\n  - {id: PD, kind: pot, setting: 0.6, input: V}\n  - {id: N, kind: inverter, inputs: [{from: V}]}\n  - {id: X, kind: integrator, inputs: [{from: N}], max: 5, units: m}\nrecorder:\n  channels: [{signal: X}, {signal: V}]\n";

/// A small time-varying patch's Monte Carlo, 301 paths (not a multiple of any shard count).
fn small_mc(patch: &str) -> Vec<&str> {
    small_mc_seeded(patch, "77")
}

fn small_mc_seeded<'a>(patch: &'a str, seed: &'a str) -> Vec<&'a str> {
    vec![
        "stats",
        patch,
        "--input",
        "U",
        "--output",
        "X",
        "--output",
        "V",
        "--t2",
        "3",
        "--method",
        "monte-carlo",
        "--runs",
        "301",
        "--seed",
        seed,
    ]
}

#[test]
fn any_shard_count_merges_to_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let patch = d.join("tv.yaml");
    std::fs::write(&patch, TIME_VARYING).unwrap();
    let whole = d.join("whole.json");
    let mut a = small_mc(p(&patch));
    a.extend(["-o", p(&whole)]);
    let text_out = ok(anacomp(&a)).stdout;
    a.push("--json");
    let json_out = ok(anacomp(&a)).stdout;
    for n in [1, 2, 3, 7] {
        let sub = d.join(format!("n{n}"));
        std::fs::create_dir(&sub).unwrap();
        let parts = shards(&small_mc(p(&patch)), n, &sub);
        let out = sub.join("merged.json");
        assert_eq!(ok(merge(&parts, &out, &[])).stdout, text_out, "{n} shards");
        assert_eq!(read(&out), read(&whole), "{n} shards");
        assert_eq!(
            ok(merge(&parts, &out, &["--json"])).stdout,
            json_out,
            "{n} shards, --json"
        );
    }
}

#[test]
fn fig16_sweep_6_by_6_in_3_shards_merges_to_the_unsharded_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sweep = vec![
        "sweep",
        FIG16,
        "--input",
        "I",
        "--output",
        "BM",
        "--intensity",
        PI,
        "--vary",
        "g2=0.016:0.043:6",
        "--vary",
        "a0=0.3:0.7:6",
    ];
    let mut a = sweep.clone();
    let (whole, csv, png) = (
        d.join("whole.json"),
        d.join("whole.csv"),
        d.join("whole.png"),
    );
    a.extend(["-o", p(&whole), "--csv", p(&csv), "--png", p(&png)]);
    let unsharded = ok(anacomp(&a));
    let parts = shards(&sweep, 3, d);
    let (out, mcsv, mpng) = (d.join("merged.json"), d.join("m.csv"), d.join("m.png"));
    let merged = ok(merge(&parts, &out, &["--csv", p(&mcsv), "--png", p(&mpng)]));
    assert_eq!(read(&out), read(&whole), "result file");
    assert_eq!(read(&mcsv), read(&csv), "table");
    // Two --vary: one X-Y sheet per output, NAME-OUTPUT.png.
    assert_eq!(
        read(&d.join("m-BM.png")),
        read(&d.join("whole-BM.png")),
        "plot"
    );
    assert_eq!(merged.stdout, unsharded.stdout, "printed table");
    let csv = String::from_utf8(read(&csv)).unwrap();
    assert_eq!(csv.lines().count(), 1 + 36, "{csv}");
    // Grid order: the first --vary fastest.
    let second: Vec<&str> = csv.lines().nth(2).unwrap().split(',').collect();
    assert_eq!(&second[..2], &["0.0214", "0.3"], "{csv}");
    let v: serde_json::Value = serde_json::from_slice(&read(&parts[0])).unwrap();
    assert_eq!(v["identity"]["command"], "sweep");
    assert_eq!(v["identity"]["items"], 36);
    assert_eq!(v["covers"]["start"], 24, "parts[0] is shard 2 of 3");
    assert_eq!(v["payload"]["points"][0]["index"], 24);
}

#[test]
fn a_missing_shard_is_named_and_its_rerun_completes_the_merge() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let patch = d.join("tv.yaml");
    std::fs::write(&patch, TIME_VARYING).unwrap();
    let whole = d.join("whole.json");
    let mut a = small_mc(p(&patch));
    a.extend(["-o", p(&whole)]);
    ok(anacomp(&a));
    let parts = shards(&small_mc(p(&patch)), 4, d);
    std::fs::remove_file(&parts[2]).unwrap(); // part-1.json
    let have: Vec<PathBuf> = parts.iter().filter(|x| x.exists()).cloned().collect();
    let out = d.join("merged.json");
    let s = fails(
        merge(&have, &out, &[]),
        "1 of 4 shards missing: 1 (paths 75..150)",
    );
    assert!(s.contains("missing shard indices: 1"), "{s}");
    assert!(!out.exists(), "no result from an incomplete set");
    let rerun = s
        .lines()
        .find_map(|l| l.trim().strip_prefix("rerun one alone with: "))
        .unwrap_or_else(|| panic!("no rerun line in {s}"));
    assert!(
        rerun.contains("--shard 1/4") && rerun.contains("part-1.json"),
        "{rerun}"
    );
    let o = Command::new("bash")
        .args(["-c", rerun])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    ok(merge(&parts, &out, &[]));
    assert_eq!(read(&out), read(&whole));
}

#[test]
fn the_merge_refuses_duplicates_mixed_runs_and_other_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let patch = d.join("tv.yaml");
    std::fs::write(&patch, TIME_VARYING).unwrap();
    let parts = shards(&small_mc(p(&patch)), 2, d); // [part-1, part-0]
    let out = d.join("merged.json");
    // The same shard twice, also under another name.
    let copy = d.join("copy.json");
    std::fs::copy(&parts[0], &copy).unwrap();
    fails(
        merge(&[parts[1].clone(), parts[0].clone(), copy], &out, &[]),
        "are both shard 1/2: each shard must be given once",
    );
    // Another seed is another run.
    let other = d.join("seed2.json");
    let mut a = small_mc_seeded(p(&patch), "2");
    a.extend(["--shard", "1/2", "-o", p(&other)]);
    ok(anacomp(&a));
    let s = fails(
        merge(&[parts[1].clone(), other], &out, &[]),
        "is not from the same run",
    );
    assert!(s.contains("seed is 77 there but 2 here"), "{s}");
    // An edited patch is another run, though the path is the same.
    let edited = d.join("edited.json");
    std::fs::write(
        &patch,
        TIME_VARYING.replace("setting: 0.6", "setting: 0.61"),
    )
    .unwrap();
    let mut a = small_mc(p(&patch));
    a.extend(["--shard", "1/2", "-o", p(&edited)]);
    ok(anacomp(&a));
    fails(
        merge(&[parts[1].clone(), edited], &out, &[]),
        "patch_sha256",
    );
    // Other shard counts do not mix.
    let third = d.join("third.json");
    std::fs::write(&patch, TIME_VARYING).unwrap();
    let mut a = small_mc(p(&patch));
    a.extend(["--shard", "2/3", "-o", p(&third)]);
    ok(anacomp(&a));
    fails(
        merge(&[parts[1].clone(), third], &out, &[]),
        "shard count is 2 there but 3 here",
    );
    // A sweep's partial among Monte Carlo ones.
    let sw = d.join("sweep.json");
    ok(anacomp(&[
        "sweep",
        p(&patch),
        "--input",
        "U",
        "--output",
        "X",
        "--vary",
        "PD=0.3:0.9:2",
        "--shard",
        "1/2",
        "-o",
        p(&sw),
    ]));
    fails(
        merge(&[parts[1].clone(), sw], &out, &[]),
        "command is stats there but sweep here",
    );
    // A result file, a patch, a missing file: not partials.
    let whole = d.join("whole.json");
    let mut a = small_mc(p(&patch));
    a.extend(["-o", p(&whole)]);
    ok(anacomp(&a));
    fails(
        merge(&[whole], &out, &[]),
        "a anacomp-result/1 file, not a partial result",
    );
    fails(
        merge(std::slice::from_ref(&patch), &out, &[]),
        "not a partial-result file",
    );
    fails(merge(&[d.join("none.json")], &out, &[]), "none.json");
    // The output is never one of the inputs; sweep outputs are for sweeps.
    fails(merge(&parts, &parts[0], &[]), "is an input of this command");
    fails(
        merge(&parts, &out, &["--csv", p(&d.join("t.csv"))]),
        "--csv is for sweeps",
    );
    ok(merge(&parts, &out, &[]));
}

#[test]
fn shard_flags_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let part = d.join("p.json");
    let mut a = fig16_mc("100");
    a.extend(["--shard", "4/4", "-o", p(&part)]);
    let o = anacomp(&a);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("shards count from 0, so K must be below N (0/4 … 3/4)"),
        "{}",
        text(&o)
    );
    let mut a = fig16_mc("100");
    a.extend(["--shard", "1/4"]);
    fails(anacomp(&a), "--shard needs -o FILE");
    fails(
        anacomp(&[
            "stats",
            FIG16,
            "--input",
            "I",
            "--output",
            "BM",
            "--intensity",
            PI,
            "--shard",
            "0/2",
            "-o",
            p(&part),
        ]),
        "use it with --method monte-carlo",
    );
    let mut a = fig16_mc("100");
    a.extend(["--shard", "0/2", "-o", FIG16]);
    fails(anacomp(&a), "is an input of this command");
    let mut a = fig16_mc("100");
    a.extend(["--shard", "0/2", "-o", p(&part), "--json"]);
    fails(anacomp(&a), "--json cannot be used with --shard");
    fails(
        anacomp(&[
            "sweep",
            FIG16,
            "--input",
            "I",
            "--output",
            "BM",
            "--intensity",
            PI,
            "--vary",
            "g2=0.02,0.03",
            "--shard",
            "0/2",
            "-o",
            p(&part),
            "--csv",
            "t.csv",
        ]),
        "--csv cannot be used with --shard",
    );
    assert!(!part.exists());
}
