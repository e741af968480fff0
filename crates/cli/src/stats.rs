//! `anacomp stats`: mean square, σ and 3σ of outputs in white noise, by the
//! adjoint (default), the Lyapunov equation, or Monte Carlo — the last also
//! as one shard of its paths (`--shard K/N`), merged by `anacomp merge`.

use std::path::PathBuf;
use std::process::ExitCode;

use anacomp_recorder::{eng, Align, Table};
use anacomp_shard::Command;
use anacomp_stats::{
    monte_carlo_sums, output_stats, output_stats_along, Estimator, OutputStats, StatsRequest,
};
use clap::{Args, ValueEnum};
use serde::{Deserialize, Serialize};

use crate::common::{self, InputError};
use crate::shard::{self as sharding, ShardArgs};

/// `--method`: the estimator of the mean square.
#[derive(Clone, Copy, ValueEnum)]
pub enum EstimatorArg {
    Adjoint,
    Lyapunov,
    MonteCarlo,
    /// Matrix exponential (Van Loan), time-invariant linear patches only.
    Exact,
    /// Booton's equivalent gains for the nonlinear elements (docs/nonlinear.md).
    StatisticalLinearization,
}

impl From<EstimatorArg> for Estimator {
    fn from(m: EstimatorArg) -> Estimator {
        match m {
            EstimatorArg::Adjoint => Estimator::Adjoint,
            EstimatorArg::Lyapunov => Estimator::Lyapunov,
            EstimatorArg::MonteCarlo => Estimator::MonteCarlo,
            EstimatorArg::Exact => Estimator::Exact,
            EstimatorArg::StatisticalLinearization => Estimator::StatisticalLinearization,
        }
    }
}

/// Mean square, σ and 3σ of outputs for white noise at an input.
#[derive(Args)]
#[command(
    after_help = "Examples:\n  anacomp stats patchboards/er1193-fig16.yaml --input I --observe BM --observe Yd --t2 10 --intensity 3.141592653589793\n  anacomp stats patchboards/er1193-fig16.yaml --input I --observe BM --intensity 3.141592653589793 --method lyapunov\n  anacomp stats patchboards/er1193-fig16.yaml --input I --observe BM --intensity 3.141592653589793 --method exact\n  anacomp stats patchboards/er1193-fig16.yaml --input I --observe BM --intensity 3.141592653589793 --method monte-carlo --runs 400\n  anacomp stats patchboards/er1193-fig16.yaml --input I --observe BM --intensity 3.141592653589793 --method monte-carlo --runs 1600 --shard 1/4 -o part-1.json\n\nThe input is a noise generator; its intensity q (two-sided, MU²·s) is the patch's unless\n--intensity is given (Figure 16's is 0: its recorded runs use the impulse; the report's\nconvention, one-sided unit density, is q = π — docs/spectra.md). Results are in the outputs' physical units (their `max:`).\n\nMonte Carlo path k has seed SEED + k. With --shard K/N only shard K's slice of the paths is run and its\npartial result written to -o; `anacomp merge` adds the N partials up exactly, to the same bytes as the\nunsharded run (docs/cluster.md).\n\n--method exact is the matrix exponential (Van Loan): no step error, milliseconds, for patches whose\noutputs no time base feeds (docs/performance.md#exact-statistics)."
)]
pub struct StatsArgs {
    /// The patch file (YAML).
    pub patch: PathBuf,
    #[command(flatten)]
    pub variant: common::VariantArg,
    #[command(flatten)]
    pub query: NoiseQuery,
    #[arg(long)]
    pub json: bool,
    /// Along the run: the statistics at each of STEPS observation times from FROM to TO (problem
    /// seconds), each from rest at 0; the Lyapunov method computes them in one pass.
    #[arg(long, value_name = "FROM:TO:STEPS", conflicts_with = "t2")]
    pub along: Option<String>,
    /// With --along: write the table (t, then mean square, σ, 3σ of each output) here.
    #[arg(long, requires = "along")]
    pub csv: Option<PathBuf>,
    /// With --along: draw 3σ against t on the X-Y plotter (one sheet per output: NAME-OUTPUT.png).
    #[arg(long, requires = "along")]
    pub png: Option<PathBuf>,
    #[command(flatten)]
    pub shard: ShardArgs,
}

/// Observation times FROM:TO:STEPS (STEPS ≥ 2 points, both ends included).
pub fn parse_times(s: &str) -> Result<Vec<f64>, String> {
    let parts: Vec<&str> = s.split(':').collect();
    if parts.len() != 3 {
        return Err(format!(
            "--along {s}: expected FROM:TO:STEPS (e.g. 0:40:81), got {} field(s)",
            parts.len()
        ));
    }
    let num = |i: usize, what: &str| {
        parts[i]
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| {
                format!(
                    "--along {s}: {what} `{}` is not a time ≥ 0 (problem seconds)",
                    parts[i]
                )
            })
    };
    let (a, b) = (num(0, "FROM")?, num(1, "TO")?);
    if b <= a {
        return Err(format!("--along {s}: TO must be later than FROM"));
    }
    let n: usize = parts[2]
        .trim()
        .parse()
        .ok()
        .filter(|n| *n >= 2 && *n <= 100_000)
        .ok_or_else(|| {
            format!(
                "--along {s}: STEPS `{}` must be a whole number from 2 to 100000",
                parts[2]
            )
        })?;
    Ok((0..n)
        .map(|k| a + (b - a) * k as f64 / (n - 1) as f64)
        .collect())
}

/// What the result of `stats` depends on beyond the patch: the `request` of
/// its identity, and what its summary prints.
#[derive(Serialize, Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields)]
pub struct StatsContext {
    pub title: String,
    pub query: StatsRequest,
}

/// The `result` of a stats result file.
#[derive(Serialize)]
struct StatsResult<'a> {
    t2: f64,
    results: &'a [OutputStats],
}

/// What `stats` and `sweep` ask of a patch: outputs, for white noise at an input.
#[derive(Args, Clone)]
pub struct NoiseQuery {
    /// The noise generator where the white noise enters.
    #[arg(long)]
    pub input: String,
    /// An observed amplifier (repeatable).
    #[arg(
        long = "observe",
        alias = "output",
        value_name = "AMPLIFIER",
        required = true
    )]
    pub outputs: Vec<String>,
    /// Observation time, problem seconds (default: the patch's run length).
    #[arg(long)]
    pub t2: Option<f64>,
    /// How the mean square is estimated.
    #[arg(long = "method", value_enum, default_value = "adjoint")]
    pub estimator: EstimatorArg,
    /// Monte Carlo runs.
    #[arg(long, default_value_t = 2000)]
    pub runs: usize,
    /// Monte Carlo base seed (run k uses seed + k).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Override the input's noise intensity q.
    #[arg(long)]
    pub intensity: Option<f64>,
    /// Integration step, machine seconds (default: the patch's dt).
    #[arg(long)]
    pub dt: Option<f64>,
    /// With --method lyapunov on a nonlinear patch: use its tangent linearization at rest
    /// (the nonlinear terms' slopes at zero), which must be asked for because it drops them.
    #[arg(long)]
    pub linearize: bool,
}

impl NoiseQuery {
    pub fn request(&self, net: &anacomp_netlist::Netlist) -> StatsRequest {
        StatsRequest {
            input: self.input.clone(),
            outputs: self.outputs.clone(),
            t2: self.t2.unwrap_or_else(|| common::op_seconds(net)),
            intensity: self.intensity,
            estimator: Estimator::from(self.estimator),
            runs: self.runs,
            seed: self.seed,
            dt: self.dt,
            linearize: self.linearize,
        }
    }
}

pub fn stats_error(e: anacomp_stats::StatsError) -> anyhow::Error {
    use anacomp_stats::StatsError;
    match e {
        StatsError::Run(anacomp_run::RunError::Budget(b)) | StatsError::Budget(b) => {
            InputError(format!("error: {b}")).into()
        }
        e @ StatsError::NonFinite { .. } => anyhow::anyhow!(e),
        StatsError::Run(r) => anyhow::Error::from(r),
        other => InputError(format!("error: {other}")).into(),
    }
}

pub fn main(a: StatsArgs) -> anyhow::Result<ExitCode> {
    let bad = |m: String| anyhow::Error::from(InputError(format!("error: {m}")));
    let l = common::load_variant(&a.patch, a.variant.name(), false)?;
    if !a.json {
        common::print_warnings(&l);
    }
    let net = &l.net;
    let req = a.query.request(net);
    let monte_carlo = req.estimator == Estimator::MonteCarlo;
    // Before any path runs (the Monte Carlo and shard paths do not go
    // through `output_stats`).
    if req.linearize && req.estimator != Estimator::Lyapunov {
        return Err(stats_error(
            anacomp_stats::StatsError::LinearizeNeedsLyapunov,
        ));
    }
    anacomp_stats::check_budget(net, &req).map_err(stats_error)?;
    let ctx = StatsContext {
        title: net.title.clone(),
        query: req.clone(),
    };
    let paths = if monte_carlo { req.runs as u64 } else { 0 };
    let identity = sharding::identity(
        Command::Stats,
        &a.patch,
        &l,
        a.variant.variant.clone(),
        req.seed,
        paths,
        &ctx,
    );
    if let Some(out) = &a.shard.out {
        sharding::refuse_overwrite(out, &[&a.patch])?;
    }
    if let Some(shard) = a.shard.shard {
        if !monte_carlo {
            return Err(bad(
                "--shard cuts the Monte Carlo paths: use it with --method monte-carlo (the adjoint and Lyapunov methods are one computation each)".into(),
            ));
        }
        let Some(out) = &a.shard.out else {
            return Err(bad(
                "--shard needs -o FILE: the file the shard writes its partial result to".into(),
            ));
        };
        if a.json {
            return Err(sharding::merge_only("--json"));
        }
        if req.runs < 2 {
            return Err(stats_error(anacomp_stats::StatsError::TooFewRuns {
                runs: req.runs,
            }));
        }
        let r = shard.range(paths);
        let sums = monte_carlo_sums(net, &req, r).map_err(stats_error)?;
        sharding::write_partial(out, identity, shard, sums)?;
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(along) = &a.along {
        if a.shard.shard.is_some() || a.shard.out.is_some() {
            return Err(bad(
                "--along writes its table with --csv and --png; --shard and -o are for one t2"
                    .into(),
            ));
        }
        let times = parse_times(along).map_err(bad)?;
        for out in [&a.csv, &a.png].into_iter().flatten() {
            sharding::refuse_overwrite(out, &[&a.patch])?;
        }
        let rows = output_stats_along(net, &req, &times).map_err(stats_error)?;
        print!("{}", along_table(&ctx, &times, &rows, a.json));
        if let Some(csv) = &a.csv {
            anacomp_recorder::write_atomic(csv, along_csv(&times, &rows).as_bytes())?;
        }
        if let Some(png) = &a.png {
            along_plots(png, &ctx, &times, &rows)?;
        }
        return Ok(ExitCode::SUCCESS);
    }
    if monte_carlo {
        return monte_carlo_main(&a, net, &req, &ctx, identity);
    }
    if req.linearize && req.estimator == Estimator::Lyapunov {
        eprintln!(
            "note: --linearize: the Lyapunov estimate is of the patch's tangent linearization at rest (every integrator at 0, the input at 0)"
        );
    }
    let spin = crate::common::spinner(
        a.json,
        &format!("{} to t2 = {} s", req.estimator.name(), req.t2),
    );
    let (res, gains) = if req.estimator == Estimator::StatisticalLinearization {
        let mut r =
            anacomp_stats::statistical_linearization(net, &req, &[req.t2]).map_err(stats_error)?;
        r.remove(0)
    } else {
        (output_stats(net, &req).map_err(stats_error)?, Vec::new())
    };
    drop(spin);
    if let Some(out) = &a.shard.out {
        write_result(out, identity, &ctx, &res)?;
    }
    print!(
        "{}",
        summary(&ctx, &a.patch.display().to_string(), &res, a.json)
    );
    if !gains.is_empty() && !a.json {
        println!(
            "equivalent gains at t2 (machine units; Booton: N = E[r·y(r)]/E[r²] about the means):"
        );
        let mut t = Table::new(&[
            ("element", Align::Left),
            ("reads", Align::Left),
            ("σ (MU)", Align::Right),
            ("gain", Align::Right),
            ("mean", Align::Right),
        ])
        .indent(2);
        for g in &gains {
            t.row([
                g.element.to_string(),
                g.input.to_string(),
                eng(g.input_sigma),
                eng(g.gain),
                eng(g.mean),
            ]);
        }
        print!("{t}");
    }
    Ok(ExitCode::SUCCESS)
}

/// An unsharded Monte Carlo: its paths in parallel with a progress bar on a
/// terminal; Ctrl-C stops it and reports the paths finished, marked
/// incomplete, with exit status 130.
fn monte_carlo_main(
    a: &StatsArgs,
    net: &anacomp_netlist::Netlist,
    req: &StatsRequest,
    ctx: &StatsContext,
    identity: anacomp_shard::Identity,
) -> anyhow::Result<ExitCode> {
    if req.runs < 2 {
        return Err(stats_error(anacomp_stats::StatsError::TooFewRuns {
            runs: req.runs,
        }));
    }
    let _coop = anacomp_guard::cancel::cooperate();
    let progress = anacomp_guard::Progress::watched();
    let bar = crate::common::progress_bar(a.json, req.runs as u64, "runs", &progress);
    let r = anacomp_stats::monte_carlo_partial(net, req, 0..req.runs as u64, &progress);
    drop(bar);
    let (sums, complete) = r.map_err(stats_error)?;
    let done = sums.paths();
    if !complete && done < 2 {
        eprintln!(
            "interrupted after {done} of {} runs: too few for a result",
            req.runs
        );
        return Ok(ExitCode::from(anacomp_guard::cancel::exit_status()));
    }
    let res = sums.finish().map_err(stats_error)?;
    if complete {
        if let Some(out) = &a.shard.out {
            write_result(out, identity, ctx, &res)?;
        }
    }
    let mut text = summary(ctx, &a.patch.display().to_string(), &res, a.json);
    if !complete {
        if a.json {
            let mut v: serde_json::Value = serde_json::from_str(&text)?;
            v["complete"] = serde_json::json!(false);
            v["runs_finished"] = serde_json::json!(done);
            v["runs_requested"] = serde_json::json!(req.runs);
            text = format!("{}\n", serde_json::to_string_pretty(&v)?);
        } else {
            text.push_str(&format!(
                "INCOMPLETE: interrupted after {done} of {} runs; the results and intervals above are of those {done} runs{}\n",
                req.runs,
                if a.shard.out.is_some() { " (no result file written)" } else { "" }
            ));
        }
    }
    print!("{text}");
    Ok(if complete {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(anacomp_guard::cancel::exit_status())
    })
}

/// The result file of a stats run (unsharded, or merged from shards).
pub fn write_result(
    out: &std::path::Path,
    identity: anacomp_shard::Identity,
    ctx: &StatsContext,
    res: &[OutputStats],
) -> anyhow::Result<()> {
    sharding::write_result(
        out,
        identity,
        StatsResult {
            t2: ctx.query.t2,
            results: res,
        },
    )
}

/// What `stats` prints: the table, or with --json the results as JSON.
pub fn summary(ctx: &StatsContext, patch: &str, res: &[OutputStats], json: bool) -> String {
    let t2 = ctx.query.t2;
    if json {
        return format!(
            "{}\n",
            serde_json::to_string_pretty(
                &serde_json::json!({ "patch": patch, "t2": t2, "results": res })
            )
            .expect("results serialize")
        );
    }
    let mut s = format!(
        "{} — statistics at t2 = {t2} s for white noise at {}\n",
        ctx.title, ctx.query.input
    );
    let mut t = Table::new(&[
        ("output", Align::Left),
        ("mean square", Align::Right),
        ("σ", Align::Right),
        ("3σ", Align::Right),
        ("units", Align::Left),
        ("method (error estimate)", Align::Left),
    ]);
    for r in res {
        let extra = match r.interval_99 {
            Some((lo, hi)) => format!(
                "99 % interval of the mean square [{}, {}]",
                eng(lo),
                eng(hi)
            ),
            None => format!("±{} on the mean square", eng(r.error_estimate)),
        };
        t.row([
            r.output.clone(),
            eng(r.mean_square),
            eng(r.sigma),
            eng(r.three_sigma),
            r.units.clone(),
            format!("{} ({extra})", r.estimator.name()),
        ]);
    }
    s.push_str(&t.render());
    s
}

/// The --along table as printed (or as JSON).
fn along_table(ctx: &StatsContext, times: &[f64], rows: &[Vec<OutputStats>], json: bool) -> String {
    if json {
        let v: Vec<_> = times
            .iter()
            .zip(rows)
            .map(|(t, r)| serde_json::json!({ "t2": t, "results": r }))
            .collect();
        return format!(
            "{}\n",
            serde_json::to_string_pretty(&v).expect("results serialize")
        );
    }
    let mut s = format!(
        "{} — statistics along the run for white noise at {} ({})\n",
        ctx.title,
        ctx.query.input,
        ctx.query.estimator.name()
    );
    let mc = ctx.query.estimator == Estimator::MonteCarlo;
    let mut head = vec![("t2 (s)".to_string(), Align::Right)];
    for o in &ctx.query.outputs {
        head.push((format!("σ {o}"), Align::Right));
        head.push((format!("3σ {o}"), Align::Right));
        if mc {
            head.push((format!("99 % interval of 3σ {o}"), Align::Right));
        }
    }
    let cols: Vec<(&str, Align)> = head.iter().map(|(h, a)| (h.as_str(), *a)).collect();
    let mut t = Table::new(&cols);
    for (t2, r) in times.iter().zip(rows) {
        let mut cells = vec![eng(*t2)];
        for x in r {
            cells.push(eng(x.sigma));
            cells.push(eng(x.three_sigma));
            if let Some((lo, hi)) = x.interval_99 {
                let k = |v: f64| 3.0 * v.max(0.0).sqrt();
                cells.push(format!("[{}, {}]", eng(k(lo)), eng(k(hi))));
            }
        }
        t.row(cells);
    }
    s.push_str(&t.render());
    if let Some(r) = rows.first() {
        let units: Vec<String> = r
            .iter()
            .map(|x| format!("{} in {}", x.output, x.units))
            .collect();
        s.push_str(&format!("({})\n", units.join(", ")));
    }
    s
}

fn along_csv(times: &[f64], rows: &[Vec<OutputStats>]) -> String {
    let mut s = String::from("t2");
    if let Some(r) = rows.first() {
        for x in r {
            let o = &x.output;
            s.push_str(&format!(",{o} mean square,{o} sigma,{o} 3sigma"));
            if x.interval_99.is_some() {
                s.push_str(&format!(
                    ",{o} mean square 99% low,{o} mean square 99% high"
                ));
            }
        }
    }
    s.push('\n');
    for (t, r) in times.iter().zip(rows) {
        s.push_str(&format!("{t}"));
        for x in r {
            s.push_str(&format!(
                ",{:e},{:e},{:e}",
                x.mean_square, x.sigma, x.three_sigma
            ));
            if let Some((lo, hi)) = x.interval_99 {
                s.push_str(&format!(",{lo:e},{hi:e}"));
            }
        }
        s.push('\n');
    }
    s
}

fn along_plots(
    png: &std::path::Path,
    ctx: &StatsContext,
    times: &[f64],
    rows: &[Vec<OutputStats>],
) -> anyhow::Result<()> {
    let outputs = &ctx.query.outputs;
    for (i, o) in outputs.iter().enumerate() {
        let pts: Vec<(f64, f64)> = times
            .iter()
            .zip(rows)
            .map(|(t, r)| (*t, r[i].three_sigma))
            .collect();
        let units = rows.first().map(|r| r[i].units.clone()).unwrap_or_default();
        let path = if outputs.len() == 1 {
            png.to_path_buf()
        } else {
            let stem = png.file_stem().and_then(|s| s.to_str()).unwrap_or("along");
            png.with_file_name(format!("{stem}-{o}.png"))
        };
        let label = format!("3σ {o} ({units})");
        let title = format!(
            "3σ {o} along the run ({}) — {}",
            ctx.query.estimator.name(),
            ctx.title.split(':').next().unwrap_or(&ctx.title).trim()
        );
        anacomp_recorder::write_xy_plot(
            &path,
            &anacomp_recorder::XyPlot {
                title: &title,
                x_label: "observation time t2 (s)",
                y_label: &label,
                curves: vec![anacomp_recorder::Curve {
                    label: &label,
                    points: &pts,
                }],
            },
        )?;
    }
    Ok(())
}
