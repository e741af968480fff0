//! `anacomp run`: run a patch, write its traces and chart, print the
//! operator's summary (overloads, peaks, stop reason).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anacomp_netlist::Netlist;
use anacomp_recorder::{eng, Align, Outputs, Table, TraceFormat};
use anacomp_run::{Record, Recording, Run, RunOptions, Solver, SolverArgs, SolverKind, StopReason};
use anyhow::Context;
use clap::Args;
use serde::Serialize;

use crate::common::{self, InputError};

/// Run a patch through its modes and record its traces.
#[derive(Args)]
#[command(
    after_help = "Examples:\n  anacomp run patchboards/er1193-fig16.yaml --out out\n  anacomp run patchboards/damped-oscillator.yaml --until 20 --method dopri5 --rtol 1e-9 --json\n  anacomp run patchboards/damped-oscillator.yaml --dt 1.5 --halt-on-overload   # a step too long for rk4: the run grows, halts at the overload, exits 3\n  anacomp run patchboards/er1193-fig1.yaml --xy V,phi\n  anacomp run patchboards/er1193-fig16.yaml --signals BM,Yd --format npz --out nb   # numpy.load('nb/traces.npz')\n  anacomp run patchboards/er1193-fig16.yaml --signals BM,Yd --units-in-header --out - > fig16.csv\n\nWrites DIR/traces.csv (column t, then one per recorder channel in physical units;\n.json or .npz with --format), DIR/manifest.json (docs/cli.md)\nand DIR/traces.png (the strip chart), and one PNG per X-Y plotter of the patch or of\n--xy X,Y (DIR/xy-N.png). Exit status 3 when halted on an overload."
)]
pub struct RunArgs {
    /// The patch file (YAML).
    pub patch: PathBuf,
    #[command(flatten)]
    pub variant: common::VariantArg,
    /// Stop at this problem time (seconds), truncating or extending the last mode.
    #[arg(long)]
    pub until: Option<f64>,
    /// Integration method (default: the patch's, else rk4).
    #[arg(long, value_parser = common::parse_solver_kind)]
    pub method: Option<SolverKind>,
    /// Fixed step for rk4, machine seconds.
    #[arg(long, conflicts_with = "rtol")]
    pub dt: Option<f64>,
    /// Relative tolerance for dopri5.
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance for dopri5, machine units.
    #[arg(long)]
    pub atol: Option<f64>,
    /// Largest step for dopri5, machine seconds.
    #[arg(long)]
    pub max_step: Option<f64>,
    /// Sampling interval, problem seconds (default: the patch's).
    #[arg(long)]
    pub sample: Option<f64>,
    /// Output directory.
    #[arg(long, short_alias = 'o', value_name = "DIR", default_value = "out")]
    pub out: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Stop at the first overload, as the hardware's overload halt did.
    #[arg(long)]
    pub halt_on_overload: bool,
    /// Treat algebraic loops as errors.
    #[arg(long)]
    pub strict: bool,
    /// Do not write the PNG chart (CSV only).
    #[arg(long)]
    pub no_png: bool,
    /// The traces to record, in this order: recorder labels or element ids,
    /// comma-separated (default: the patch's recorder channels).
    #[arg(long, value_name = "NAME,…", value_delimiter = ',')]
    pub signals: Vec<String>,
    /// The traces file: traces.csv, traces.json (column arrays with units) or
    /// traces.npz (NumPy, one f64 array per column).
    #[arg(long, default_value = "csv", value_parser = format_parser())]
    pub format: TraceFormat,
    /// CSV only: name each column with its units, `BM [N*m]`, `t [s]`.
    #[arg(long)]
    pub units_in_header: bool,
    /// Also plot Y against X on the X-Y plotter (element ids, e.g. `--xy A2,A1`); repeatable.
    #[arg(long, value_name = "X,Y")]
    pub xy: Vec<String>,
}

/// `--format`'s values, from the recorder's list of formats.
fn format_parser() -> impl clap::builder::TypedValueParser<Value = TraceFormat> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(TraceFormat::ALL.map(TraceFormat::name))
        .try_map(|s| s.parse::<TraceFormat>())
}

/// `--signals`: the recorder as asked, in order: a channel by its label or
/// its element, else an element of the patch (in its own units).
fn select_signals(net: &mut Netlist, names: &[String]) -> anyhow::Result<()> {
    let mut chosen = Vec::with_capacity(names.len());
    for name in names.iter().map(|n| n.trim()).filter(|n| !n.is_empty()) {
        let by_label = net.channels.iter().find(|c| c.label == name).cloned();
        let id = net.find(name);
        let by_signal = id.and_then(|id| net.channels.iter().find(|c| c.signal == id).cloned());
        let ch = match (by_label, by_signal, id) {
            (Some(c), _, _) | (None, Some(c), _) => c,
            (None, None, Some(id)) => {
                let e = net.element(id);
                let (units, max) = e
                    .scale
                    .as_ref()
                    .map_or(("MU".to_string(), 1.0), |s| (s.units.clone(), s.max));
                anacomp_netlist::Channel {
                    signal: id,
                    label: name.to_string(),
                    units,
                    max,
                    per_division: None,
                }
            }
            (None, None, None) => {
                let hint = net
                    .nearest_name(name)
                    .map(|n| format!("; did you mean `{n}`?"))
                    .unwrap_or_default();
                return Err(InputError(format!(
                    "error: --signals {name}: neither a recorder label nor an element of {}{hint}",
                    anacomp_guard::sanitize(&net.file.name)
                ))
                .into());
            }
        };
        chosen.push(ch);
    }
    if chosen.is_empty() {
        return Err(InputError("error: --signals: name at least one signal".into()).into());
    }
    net.channels = chosen;
    Ok(())
}

#[derive(Serialize)]
struct PeakRow<'a> {
    element: &'a str,
    kind: &'a str,
    peak: f64,
    value: f64,
    percent_of_reference: f64,
    time: f64,
    definition: Option<&'a str>,
}

#[derive(Serialize)]
struct Summary<'a> {
    title: &'a str,
    patch: String,
    method: String,
    stop: &'a StopReason,
    stats: &'a anacomp_run::RunStats,
    overloads: &'a [anacomp_run::Overload],
    peaks: Vec<PeakRow<'a>>,
    warnings: Vec<String>,
    outputs: Vec<String>,
}

pub fn main(a: RunArgs) -> anyhow::Result<ExitCode> {
    let mut l = common::load_variant(&a.patch, a.variant.name(), a.strict)?;
    if !a.json {
        common::print_warnings(&l);
    }
    add_plotters(&mut l.net, &a.xy)?;
    if !a.signals.is_empty() {
        select_signals(&mut l.net, &a.signals)?;
    }
    let to_stdout = a.out.as_os_str() == "-";
    if to_stdout && a.json {
        return Err(InputError(
            "error: --out - puts the traces on stdout; the --json summary cannot go there too (leave one out)".into(),
        )
        .into());
    }
    if a.units_in_header && !a.format.units_in_header_applies() {
        return Err(InputError(format!(
            "error: --units-in-header is for the CSV; the {} traces carry their units already",
            a.format
        ))
        .into());
    }
    let prog = common::compile(&l)?;
    let net = &l.net;
    let solver = resolve_solver(&a, net)?;
    if !a.no_png && !to_stdout {
        // The strip chart is drawn after the run: weigh it before the run starts.
        let n_chart = anacomp_run::chart_slots(net).len();
        let h = 220.0 * n_chart.max(1) as f64 + 200.0;
        anacomp_guard::Budget::current()
            .memory(
                1400.0 * h * 6.0,
                format!("a strip chart of {n_chart} channels (1400 × {h} pixels)"),
            )
            .map_err(|e| {
                InputError(format!(
                    "error: {}: {}",
                    anacomp_guard::sanitize(&a.patch.display().to_string()),
                    e.hint("give the patch a recorder: section with the channels to chart, or --no-png")
                ))
            })?;
    }
    // A bar over the problem time, in ms, on a terminal; a run shorter
    // than 65,536 steps never moves it, and ends before it is drawn.
    let progress = anacomp_guard::Progress::watched();
    let ts = net.run.time_scale;
    let modes = match a.until {
        Some(u) => anacomp_run::modes_until(&net.run.modes, u * ts),
        None => net.run.modes.clone(),
    };
    let t_end = modes.iter().map(|m| m.duration).sum::<f64>() / ts;
    let bar = common::progress_bar(a.json, (t_end * 1e3) as u64, "ms", &progress);
    let opts = RunOptions {
        solver: Some(solver),
        until: a.until,
        sample: a.sample,
        halt_on_overload: a.halt_on_overload,
        record: Record::Recorder,
        progress,
        ..RunOptions::default()
    };
    let run = anacomp_run::run(net, &prog, &opts);
    drop(bar);
    let run = run.map_err(|e| match e {
        anacomp_run::RunError::Options(e) => {
            anyhow::Error::from(InputError(format!("error: {}", common::solver_error(&e))))
        }
        ref b @ anacomp_run::RunError::Budget(_) => {
            common::run_refusal(b, &a.patch).expect("a budget error")
        }
        other => anyhow::Error::from(other).context(format!("running {}", a.patch.display())),
    })?;

    let rec = Recording::of_run(net, &run);
    let traces = a.format.bytes(&rec, a.units_in_header)?;
    if to_stdout {
        use std::io::Write;
        std::io::stdout().write_all(&traces)?;
        eprintln!(
            "{}: {}; {} (traces on stdout; no charts, no manifest)",
            a.patch.display(),
            match &run.stop {
                StopReason::Completed { time } => format!("completed at t = {time} s"),
                StopReason::HaltedOnOverload { time, element } =>
                    format!("HALTED on overload of {element} at t = {time:.6} s"),
            },
            if run.overloads.is_empty() {
                "no overloads".to_string()
            } else {
                format!("{} overloaded", run.overloads.len())
            }
        );
        return Ok(match run.stop {
            StopReason::HaltedOnOverload { .. } => ExitCode::from(3),
            StopReason::Completed { .. } => ExitCode::SUCCESS,
        });
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create output directory {}", a.out.display()))?;
    let file = a.out.join(format!("traces.{}", a.format.name()));
    anacomp_recorder::write_atomic(&file, &traces)?;
    let png = a.out.join("traces.png");
    let png = (!a.no_png).then_some(png.as_path());
    let mut written = vec![file];
    written.extend(anacomp_recorder::write_recording(
        &rec,
        &Outputs {
            csv: None,
            chart: png,
            sheets: png.map(|_| a.out.as_path()),
        },
    )?);
    let (manifest, removed) = crate::manifest::write(
        &a.out,
        &crate::manifest::Origin {
            patch: &a.patch,
            patch_text: &l.file.text,
            variant: a.variant.name(),
            seed: None,
        },
        &written,
    )?;
    for r in &removed {
        eprintln!(
            "removed {} (the previous run's, listed in its manifest)",
            r.display()
        );
    }
    let outputs: Vec<String> = written
        .iter()
        .chain([&manifest])
        .map(|p| p.display().to_string())
        .collect();

    let method = solver.to_string();
    let peaks: Vec<PeakRow> = run
        .peaks
        .iter()
        .map(|p| {
            let id = net.find(&p.element).expect("peaks name elements");
            let e = net.element(id);
            PeakRow {
                element: &p.element,
                kind: e.kind().name(),
                peak: p.peak,
                value: p.value,
                percent_of_reference: 100.0 * p.peak,
                time: p.time,
                definition: e
                    .provenance
                    .definition
                    .as_deref()
                    .or(e.provenance.equation.as_deref()),
            }
        })
        .collect();
    if a.json {
        let s = Summary {
            title: &net.title,
            patch: a.patch.display().to_string(),
            method,
            stop: &run.stop,
            stats: &run.stats,
            overloads: &run.overloads,
            peaks,
            warnings: l
                .warnings
                .iter()
                .map(|w| format!("{}: {}", w.code, w.message))
                .collect(),
            outputs,
        };
        println!("{}", serde_json::to_string_pretty(&s)?);
    } else {
        print_summary(net, &a.patch, &method, &run, &peaks, &outputs);
    }
    Ok(match run.stop {
        StopReason::HaltedOnOverload { .. } => ExitCode::from(3),
        StopReason::Completed { .. } => ExitCode::SUCCESS,
    })
}

/// The command line's solver settings over the patch's, checked once.
fn resolve_solver(a: &RunArgs, net: &Netlist) -> anyhow::Result<Solver> {
    let cli = SolverArgs {
        kind: a.method,
        dt: a.dt,
        rtol: a.rtol,
        atol: a.atol,
        max_step: a.max_step,
    };
    cli.over(&net.run.solver_args)
        .and_then(|args| Solver::new(&args))
        .map_err(|e| InputError(format!("error: {}", common::solver_error(&e))).into())
}

/// The plotters asked for with `--xy X,Y`, after the patch's own (named
/// `xy-N`, numbered on from them).
fn add_plotters(net: &mut Netlist, specs: &[String]) -> anyhow::Result<()> {
    for spec in specs {
        let bad = |m: String| anyhow::Error::from(InputError(format!("error: --xy {spec}: {m}")));
        let (x, y) = spec
            .split_once(',')
            .ok_or_else(|| bad("give two element ids, X,Y".into()))?;
        let find = |name: &str| {
            let name = name.trim();
            net.find(name).ok_or_else(|| {
                let hint = net
                    .nearest_name(name)
                    .map(|n| format!("; did you mean `{n}`?"))
                    .unwrap_or_default();
                bad(format!("no element `{name}` in {}{hint}", net.file.name))
            })
        };
        let (x, y) = (find(x)?, find(y)?);
        let mut k = net.plotters.len() + 1;
        while net.plotters.iter().any(|p| p.name == format!("xy-{k}")) {
            k += 1;
        }
        let p = anacomp_netlist::Plotter {
            x: net.axis(x),
            y: net.axis(y),
            title: net.title.clone(),
            name: format!("xy-{k}"),
        };
        net.plotters.push(p);
    }
    Ok(())
}

fn print_summary(
    net: &Netlist,
    patch: &Path,
    method: &str,
    run: &Run,
    peaks: &[PeakRow],
    outputs: &[String],
) {
    println!("{} ({})", net.title, patch.display());
    println!(
        "method {method}; {} steps, {} evaluations{}",
        run.stats.steps,
        run.stats.rhs_evals,
        if run.stats.rejected > 0 {
            format!(", {} rejected", run.stats.rejected)
        } else {
            String::new()
        }
    );
    match &run.stop {
        StopReason::Completed { time } => println!("stop: completed at t = {time} s"),
        StopReason::HaltedOnOverload { time, element } => {
            println!(
                "stop: HALTED on overload of {element} at t = {time:.6} s (--halt-on-overload)"
            )
        }
    }
    println!();
    if run.overloads.is_empty() {
        println!(
            "overloads: none (limit ±{} MU = ±{} V)",
            net.machine.overload,
            net.machine.overload * net.machine.reference_volts
        );
    } else {
        println!(
            "OVERLOADS (limit ±{} MU = ±{} V):",
            net.machine.overload,
            net.machine.overload * net.machine.reference_volts
        );
        let mut t = Table::new(&[
            ("element", Align::Left),
            ("first at (s)", Align::Right),
            ("peak (MU)", Align::Right),
        ])
        .indent(2);
        for o in &run.overloads {
            t.row([o.element.to_string(), eng(o.first_time), eng(o.peak)]);
        }
        print!("{t}");
    }
    println!();
    println!(
        "amplifier peaks (machine units; 1 MU = {} V):",
        net.machine.reference_volts
    );
    let mut t = Table::new(&[
        ("element", Align::Left),
        ("kind", Align::Left),
        ("peak (MU)", Align::Right),
        ("% ref", Align::Right),
        ("at (s)", Align::Right),
        ("represents", Align::Left),
    ])
    .indent(2);
    for p in peaks {
        let flag = if p.peak > net.machine.overload {
            "  OVERLOAD"
        } else if p.peak < 0.05 {
            "  (low: poor resolution)"
        } else {
            ""
        };
        t.row([
            p.element.to_string(),
            p.kind.to_string(),
            eng(p.peak),
            eng(p.percent_of_reference),
            eng(p.time),
            format!("{}{flag}", p.definition.unwrap_or("")),
        ]);
    }
    print!("{t}");
    println!();
    println!("wrote {}", outputs.join(", "));
}
