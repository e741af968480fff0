//! tests/slurm.rs: `anacomp slurm` end to end (test target `slurm` of
//! anacomp-cli), as docs/cluster.md describes it.
//!
//! The same exercise runs twice:
//!
//! - on a real Slurm when one answers here (`.ci/run` starts a single-node
//!   cluster with `.ci/slurm-up` and sets `ANACOMP_SLURM=required`, which
//!   makes a missing cluster a failure; otherwise its absence is written to
//!   the test output, past cargo's capture);
//! - through `tests/slurm-shim/sbatch`, a stand-in that runs each job at once
//!   with the array variables Slurm sets (`SLURM_ARRAY_TASK_ID`,
//!   `SLURM_ARRAY_TASK_COUNT`), so the scripts are tested on any machine.
//!
//! The exercise: `anacomp slurm --submit` a Figure 16 Monte Carlo (400 paths,
//! 4 shards) and a 6 × 6 sweep (3 shards); wait; the merge job's result file,
//! summary, table and plot must be the unsharded run's bytes. Then one shard's
//! partial is deleted, that shard alone is resubmitted (`sbatch --array=2`),
//! the merge resubmitted, and the result is again the same bytes.

mod cli_support;
use cli_support::*;

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A line on the test output that cargo's capture does not swallow.
fn announce(line: &str) {
    let mut e = std::io::stderr().lock();
    let _ = writeln!(e, "{line}");
}

/// Where jobs are submitted: a real cluster or the shim.
struct Cluster {
    real: bool,
    env: Vec<(String, String)>,
}

impl Cluster {
    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.current_dir(root());
        for (k, v) in &self.env {
            c.env(k, v);
        }
        c
    }

    fn anacomp(&self, args: &[&str]) -> Output {
        self.command(env!("CARGO_BIN_EXE_anacomp"))
            .args(args)
            .output()
            .expect("run anacomp")
    }

    /// `sbatch --parsable ARGS` → the job id.
    fn sbatch(&self, args: &[&str]) -> u64 {
        let o = self
            .command("sbatch")
            .arg("--parsable")
            .args(args)
            .output()
            .expect("run sbatch");
        assert!(o.status.success(), "sbatch {args:?}: {}", text(&o));
        let s = String::from_utf8_lossy(&o.stdout);
        s.trim()
            .split(';')
            .next()
            .and_then(|i| i.parse().ok())
            .unwrap_or_else(|| panic!("sbatch printed {s}"))
    }

    /// Until none of `jobs` is queued or running (the shim ran them already).
    fn wait(&self, jobs: &[u64], logs: &Path) {
        if !self.real {
            return;
        }
        let ids: Vec<String> = jobs.iter().map(|j| j.to_string()).collect();
        let start = Instant::now();
        loop {
            let o = self
                .command("squeue")
                .args(["-h", "-o", "%i %T %r", "-j", &ids.join(",")])
                .output()
                .expect("run squeue");
            let listed = String::from_utf8_lossy(&o.stdout).to_string();
            if o.status.success() && listed.trim().is_empty() {
                return;
            }
            if start.elapsed() > Duration::from_secs(600) {
                panic!(
                    "jobs {ids:?} still queued after 600 s:\n{listed}\nlogs in {}",
                    logs.display()
                );
            }
            std::thread::sleep(Duration::from_millis(500));
        }
    }
}

/// The submit line: (array job, merge job).
fn submitted(o: &Output) -> (u64, u64) {
    let s = text(o);
    let line = s
        .lines()
        .find_map(|l| l.strip_prefix("submitted: array job "))
        .unwrap_or_else(|| panic!("no submit line in:\n{s}"));
    let array = line.split(' ').next().unwrap().parse().unwrap();
    let merge = line.rsplit(' ').next().unwrap().parse().unwrap();
    (array, merge)
}

fn logs_of(dir: &Path) -> String {
    let mut s = String::new();
    if let Ok(rd) = std::fs::read_dir(dir.join("logs")) {
        for e in rd.flatten() {
            s.push_str(&format!(
                "--- {}\n{}\n",
                e.path().display(),
                std::fs::read_to_string(e.path()).unwrap_or_default()
            ));
        }
    }
    s
}

const MC: [&str; 14] = [
    "stats",
    "patchboards/er1193-fig16.yaml",
    "--input",
    "I",
    "--observe",
    "BM",
    "--intensity",
    "3.141592653589793",
    "--method",
    "monte-carlo",
    "--runs",
    "400",
    "--seed",
    "5",
];

const SWEEP: [&str; 12] = [
    "sweep",
    "patchboards/er1193-fig16.yaml",
    "--input",
    "I",
    "--observe",
    "BM",
    "--intensity",
    "3.141592653589793",
    "--vary",
    "g2=0.016:0.043:6",
    "--vary",
    "a0=0.3:0.7:6",
];

fn exercise(c: &Cluster) {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let s = |p: &Path| p.to_str().unwrap().to_string();

    // The unsharded runs, here.
    let whole = t.join("whole.json");
    let mut a: Vec<String> = MC.iter().map(|x| x.to_string()).collect();
    a.extend(["-o".into(), s(&whole)]);
    let o = c.anacomp(&a.iter().map(|x| x.as_str()).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", text(&o));
    let summary = o.stdout;
    let (sw_whole, sw_csv, sw_png) = (t.join("sw.json"), t.join("sw.csv"), t.join("sw.png"));
    let mut a: Vec<String> = SWEEP.iter().map(|x| x.to_string()).collect();
    a.extend([
        "-o".into(),
        s(&sw_whole),
        "--csv".into(),
        s(&sw_csv),
        "--png".into(),
        s(&sw_png),
    ]);
    let o = c.anacomp(&a.iter().map(|x| x.as_str()).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", text(&o));

    // Both as job arrays, submitted together.
    let (mc_dir, sw_dir) = (t.join("mc"), t.join("sweep"));
    let submit = |dir: &Path, shards: &str, run: &[&str]| {
        let mut a = vec![
            "slurm",
            "--shards",
            shards,
            "--dir",
            dir.to_str().unwrap(),
            "--time",
            "10",
            "--cpus-per-task",
            "1",
            "--submit",
            "--",
        ];
        a.extend(run);
        let o = c.anacomp(&a);
        assert!(o.status.success(), "{}", text(&o));
        submitted(&o)
    };
    let (mc_array, mc_merge) = submit(&mc_dir, "4", &MC);
    let (sw_array, sw_merge) = submit(&sw_dir, "3", &SWEEP);
    c.wait(&[mc_array, mc_merge, sw_array, sw_merge], t);

    let result = mc_dir.join("result.json");
    assert!(result.exists(), "no result:\n{}", logs_of(&mc_dir));
    assert_eq!(read(&result), read(&whole), "Monte Carlo result file");
    assert_eq!(
        read(&mc_dir.join("logs/merge.out")),
        summary,
        "the merge job's summary"
    );
    for k in 0..4 {
        let log = String::from_utf8(read(&mc_dir.join(format!("logs/shard-{k}.out")))).unwrap();
        assert!(
            log.starts_with(&format!("shard {k}/4 of stats: paths ")),
            "{log}"
        );
    }
    assert!(sw_dir.join("result.json").exists(), "{}", logs_of(&sw_dir));
    assert_eq!(
        read(&sw_dir.join("result.json")),
        read(&sw_whole),
        "sweep result"
    );
    assert_eq!(
        read(&sw_dir.join("result.csv")),
        read(&sw_csv),
        "sweep table"
    );
    assert_eq!(
        read(&sw_dir.join("result-BM.png")),
        read(&t.join("sw-BM.png")),
        "sweep plot"
    );

    // Shard 2 lost: rerun it alone as a one-task array, then the merge.
    let part = mc_dir.join("partials/part-2.json");
    let kept = read(&part);
    std::fs::remove_file(&part).unwrap();
    std::fs::remove_file(&result).unwrap();
    let array = mc_dir.join("array.sbatch");
    let rerun = c.sbatch(&["--array=2", array.to_str().unwrap()]);
    c.wait(&[rerun], t);
    assert_eq!(read(&part), kept, "the rerun shard writes the same partial");
    let merge = c.sbatch(&[mc_dir.join("merge.sbatch").to_str().unwrap()]);
    c.wait(&[merge], t);
    assert_eq!(read(&result), read(&whole), "merged again after the rerun");
}

/// Why no usable Slurm answers here, or None if one does.
fn no_slurm() -> Option<String> {
    let o = match Command::new("sinfo").args(["-h", "-o", "%t"]).output() {
        Ok(o) => o,
        Err(e) => return Some(format!("sinfo cannot be run ({e}): Slurm is not installed")),
    };
    if !o.status.success() {
        return Some(format!(
            "sinfo failed (no controller answers; SLURM_CONF={}): {}",
            std::env::var("SLURM_CONF").unwrap_or_else(|_| "unset".into()),
            text(&o).trim()
        ));
    }
    let states = String::from_utf8_lossy(&o.stdout).to_string();
    if !states.lines().any(|l| {
        ["idle", "mix", "alloc", "comp"]
            .iter()
            .any(|s| l.starts_with(s))
    }) {
        return Some(format!("no node is up (sinfo: {})", states.trim()));
    }
    None
}

#[test]
fn job_arrays_on_a_real_slurm() {
    if let Some(why) = no_slurm() {
        let required = std::env::var("ANACOMP_SLURM").is_ok_and(|v| v == "required");
        announce(&format!(
            "tests/slurm.rs: NOT RUN against a real Slurm: {why}. Start one with `bash .ci/slurm-up DIR` and export the SLURM_CONF it prints (.ci/run does this); the shim test still runs the scripts."
        ));
        assert!(
            !required,
            "ANACOMP_SLURM=required but no Slurm answers: {why}"
        );
        return;
    }
    announce("tests/slurm.rs: running the job arrays on the Slurm cluster that answers here");
    exercise(&Cluster {
        real: true,
        env: vec![],
    });
}

#[test]
fn job_arrays_through_the_sbatch_shim() {
    let state = tempfile::tempdir().unwrap();
    let shim = root().join("tests/slurm-shim");
    let path = format!(
        "{}:{}",
        shim.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    exercise(&Cluster {
        real: false,
        env: vec![
            ("PATH".into(), path),
            (
                "SBATCH_SHIM_STATE".into(),
                state.path().to_str().unwrap().into(),
            ),
        ],
    });
}

#[test]
fn the_run_and_the_resources_are_checked_before_anything_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("job");
    let d = dir.to_str().unwrap();
    let run = |extra: &[&str], run: &[&str]| {
        let mut a = vec!["slurm", "--shards", "4", "--dir", d];
        a.extend(extra);
        a.push("--");
        a.extend(run);
        let o = Command::new(env!("CARGO_BIN_EXE_anacomp"))
            .args(&a)
            .current_dir(root())
            .output()
            .unwrap();
        (o.status.code(), text(&o))
    };
    let adjoint = &MC[..8];
    let (code, s) = run(&[], adjoint);
    assert_eq!(code, Some(2), "{s}");
    assert!(s.contains("add --method monte-carlo"), "{s}");
    let mut with_shard = MC.to_vec();
    with_shard.extend(["--shard", "0/4"]);
    let (code, s) = run(&[], &with_shard);
    assert_eq!(code, Some(2));
    assert!(s.contains("must not have --shard"), "{s}");
    let (code, s) = run(&[], &["check", "patchboards/er1193-fig16.yaml"]);
    assert_eq!(code, Some(2));
    assert!(
        s.contains("shards `stats … --method monte-carlo` or `sweep …`"),
        "{s}"
    );
    let (code, s) = run(
        &[],
        &[
            "stats",
            "nowhere.yaml",
            "--input",
            "I",
            "--output",
            "BM",
            "--method",
            "monte-carlo",
        ],
    );
    assert_eq!(code, Some(2), "{s}");
    assert!(s.contains("nowhere.yaml"), "{s}");
    assert!(!dir.exists(), "nothing written for a bad run");
    let (code, s) = run(&["--time", "1h"], &MC);
    assert_eq!(code, Some(2));
    assert!(s.contains("--time `1h`"), "{s}");
    let (code, s) = run(&["--sbatch=--array=0-9"], &MC);
    assert_eq!(code, Some(2));
    assert!(s.contains("sets this option itself"), "{s}");
    // A directory that already holds partials of some run is refused.
    let (code, s) = run(&[], &MC);
    assert_eq!(code, Some(0), "{s}");
    assert!(s.contains("submit with: bash"), "{s}");
    std::fs::write(dir.join("partials/part-0.json"), "{}").unwrap();
    let (code, s) = run(&[], &MC);
    assert_eq!(code, Some(2));
    assert!(s.contains("already holds partial results"), "{s}");
}
