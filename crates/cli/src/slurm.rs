//! `anacomp slurm`: a sharded `stats` or `sweep` as Slurm batch scripts — a
//! job array of N shards and a merge job that runs after all of them — and,
//! with `--submit`, their submission. The scripts are written by
//! `anacomp_shard::slurm`; this file checks the command and writes files.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anacomp_shard::slurm::{scripts, JobSpec, Resources};
use clap::{Args, Parser};

use crate::common::{self, InputError};
use crate::stats::EstimatorArg;
use crate::{Cli, Command};

/// Write (and with --submit, submit) a Slurm job array that runs a Monte Carlo or sweep in shards, then merges them.
#[derive(Args)]
#[command(
    after_help = "Examples:\n  anacomp slurm --shards 16 --time 30 --cpus-per-task 4 -- stats patchboards/er1193-fig16.yaml --input I --observe BM --intensity 3.141592653589793 --method monte-carlo --runs 100000\n  anacomp slurm --shards 3 --partition short --dir g2-a0 -- sweep patchboards/er1193-fig16.yaml --input I --observe BM --intensity 3.141592653589793 --vary g2=0.016:0.043:6 --vary a0=0.3:0.7:6\n\nAdd --submit to sbatch the array and the merge at once.\nAfter `--` comes the run, as you would type it without --shard, -o, --csv, --png or --json.\nDIR gets array.sbatch (array task K runs shard K/N, writing DIR/partials/part-K.json),\nmerge.sbatch (anacomp merge → DIR/result.json, and for a sweep result.csv and result.png),\nsubmit.sh (sbatch the array, then the merge with --dependency=afterok) and logs/.\nEvery job runs in the current directory, so relative paths in the run stay valid.\nRerun a failed shard K alone with `sbatch --array=K DIR/array.sbatch`, then `sbatch DIR/merge.sbatch`.\nSee docs/cluster.md."
)]
pub struct SlurmArgs {
    /// N: the run is cut into shards 0 … N−1, one array task each.
    #[arg(long)]
    pub shards: u32,
    /// Where the scripts, partials/, logs/ and the result go (created).
    #[arg(long, default_value = "slurm")]
    pub dir: PathBuf,
    /// The job name (default anacomp-stats or anacomp-sweep; the merge job adds -merge).
    #[arg(long)]
    pub job_name: Option<String>,
    /// The partition (queue) to run in.
    #[arg(long)]
    pub partition: Option<String>,
    /// The account to charge.
    #[arg(long)]
    pub account: Option<String>,
    /// The quality of service.
    #[arg(long)]
    pub qos: Option<String>,
    /// Wall-time limit of each shard and of the merge: MM, HH:MM:SS, D-HH:MM, …
    #[arg(long)]
    pub time: Option<String>,
    /// CPUs per shard; each shard runs that many threads (default 1).
    #[arg(long)]
    pub cpus_per_task: Option<u32>,
    /// Memory per shard, e.g. 2G.
    #[arg(long)]
    pub mem: Option<String>,
    /// Run at most this many shards at once.
    #[arg(long)]
    pub max_running: Option<u32>,
    /// A further sbatch option for every job, e.g. --sbatch=--constraint=avx2 (repeatable).
    #[arg(long = "sbatch", value_name = "OPTION", allow_hyphen_values = true)]
    pub extra: Vec<String>,
    /// The anacomp binary as the compute nodes see it (default: this one).
    #[arg(long)]
    pub anacomp: Option<PathBuf>,
    /// Submit at once: run DIR/submit.sh (needs sbatch on the PATH).
    #[arg(long)]
    pub submit: bool,
    /// The run: `stats PATCH … --method monte-carlo …` or `sweep PATCH …`.
    #[arg(last = true, required = true, value_name = "RUN")]
    pub run: Vec<String>,
}

fn bad(m: impl std::fmt::Display) -> anyhow::Error {
    InputError(format!("error: {m}")).into()
}

/// Checks the run as its own command would, and what the merge must add.
/// The command, its patch and the variants it reads (None: the base board),
/// and the files the merge must write.
type Run = (
    &'static str,
    PathBuf,
    Vec<Option<String>>,
    Vec<&'static str>,
);

fn check_run(run: &[String]) -> anyhow::Result<Run> {
    let argv = std::iter::once("anacomp".to_string()).chain(run.iter().cloned());
    let cli = Cli::try_parse_from(argv).map_err(|e| {
        bad(format!(
            "the run after `--` is not an anacomp command line:\n{}",
            e.render()
        ))
    })?;
    let own = |flag: &str| {
        bad(format!(
            "the run after `--` must not have {flag}: the scripts add --shard and -o themselves, and the merge job writes the result"
        ))
    };
    match cli.command {
        Command::Stats(s) => {
            if !matches!(s.query.estimator, EstimatorArg::MonteCarlo) {
                return Err(bad(
                    "only a Monte Carlo `stats` is cut into shards: add --method monte-carlo (the adjoint and Lyapunov methods are one computation each)",
                ));
            }
            if s.shard.shard.is_some() {
                return Err(own("--shard"));
            }
            if s.shard.out.is_some() {
                return Err(own("-o"));
            }
            if s.json {
                return Err(own("--json"));
            }
            Ok(("stats", s.patch, vec![s.variant.variant], vec![]))
        }
        Command::Sweep(s) => {
            for (flag, given) in [
                ("--shard", s.shard.shard.is_some()),
                ("-o", s.shard.out.is_some()),
                ("--csv", s.csv.is_some()),
                ("--png", s.png.is_some()),
                ("--json", s.json),
            ] {
                if given {
                    return Err(own(flag));
                }
            }
            let variants = if s.variants.is_empty() {
                vec![None]
            } else {
                s.variants
                    .iter()
                    .map(|v| (v != "base").then(|| v.clone()))
                    .collect()
            };
            Ok(("sweep", s.patch, variants, vec!["--csv", "--png"]))
        }
        _ => Err(bad(
            "anacomp slurm shards `stats … --method monte-carlo` or `sweep …`; the run after `--` is neither",
        )),
    }
}

pub fn main(a: SlurmArgs) -> anyhow::Result<ExitCode> {
    let (command, patch, variants, merge_files) = check_run(&a.run)?;
    // The patch (and each variant the run reads) must load here, before N
    // jobs find out on the cluster.
    for v in &variants {
        common::load_variant(&patch, v.as_deref(), false)?;
    }
    let workdir = std::env::current_dir()?;
    let dir = if a.dir.is_absolute() {
        a.dir.clone()
    } else {
        workdir.join(&a.dir)
    };
    let anacomp = match &a.anacomp {
        Some(p) => p.clone(),
        None => std::env::current_exe()?.canonicalize()?,
    };
    let merge_args: Vec<String> = merge_files
        .iter()
        .flat_map(|flag| {
            let ext = flag.trim_start_matches('-');
            [flag.to_string(), format!("{}/result.{ext}", dir.display())]
        })
        .collect();
    let spec = JobSpec {
        name: a
            .job_name
            .clone()
            .unwrap_or_else(|| format!("anacomp-{command}")),
        shards: a.shards,
        anacomp,
        workdir,
        dir: dir.clone(),
        command: a.run.clone(),
        merge_args,
        resources: Resources {
            partition: a.partition.clone(),
            account: a.account.clone(),
            qos: a.qos.clone(),
            time: a.time.clone(),
            cpus_per_task: a.cpus_per_task,
            mem: a.mem.clone(),
            max_running: a.max_running,
            extra: a.extra.clone(),
        },
    };
    // Checked before anything is written.
    let s = scripts(&spec).map_err(bad)?;
    if let Some(old) = std::fs::read_dir(dir.join("partials"))
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "json"))
    {
        return Err(bad(format!(
            "{} already holds partial results ({}); the merge would mix them with this run's: choose another --dir or remove them",
            dir.join("partials").display(),
            old.display()
        )));
    }
    // Slurm does not create the --output directory: a job writing there would fail unseen.
    for sub in ["logs", "partials"] {
        std::fs::create_dir_all(dir.join(sub))
            .map_err(|e| bad(format!("{}: {e}", dir.join(sub).display())))?;
    }
    let write = |name: &str, text: &str| -> anyhow::Result<PathBuf> {
        let p = dir.join(name);
        anacomp_recorder::write_atomic(&p, text.as_bytes())?;
        Ok(p)
    };
    write("array.sbatch", &s.array)?;
    write("merge.sbatch", &s.merge)?;
    let submit = write("submit.sh", &s.submit)?;
    println!(
        "wrote {d}/array.sbatch ({n} shards: array tasks 0-{last}), {d}/merge.sbatch and {d}/submit.sh",
        d = dir.display(),
        n = a.shards,
        last = a.shards - 1
    );
    if !a.submit {
        println!("submit with: bash {}", submit.display());
        return Ok(ExitCode::SUCCESS);
    }
    submit_now(&submit)
}

fn submit_now(submit: &Path) -> anyhow::Result<ExitCode> {
    let found = std::process::Command::new("sbatch")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        return Err(bad(format!(
            "--submit needs Slurm's sbatch on the PATH, and it is not here; the scripts are written: run `bash {}` where Slurm is",
            submit.display()
        )));
    }
    let st = std::process::Command::new("bash").arg(submit).status()?;
    if st.success() {
        Ok(ExitCode::SUCCESS)
    } else {
        anyhow::bail!("{} failed ({st})", submit.display())
    }
}
