//! `anacomp optimize`: optimal gains. The statistics of `stats` (3σ, σ or
//! the mean square of an output in white noise) minimized over pot settings
//! or physical coefficients, subject to bounds on other outputs, by COBYLA;
//! `--grid N` checks the optimum against a dense grid. The study itself
//! (set-up, evaluation, search) is `anacomp_optimize::study`, shared with
//! the console; this file turns the flags into its request and renders the
//! result.
//!
//! The flags are small languages of their own (`3sigma:BM`,
//! `3sigma:Yd<=0.5`, `a0=0.2:1.2`): a mistake in one is reported with the
//! flag's text, a caret under the column and a hint (exit 2).

use std::path::PathBuf;
use std::process::ExitCode;

use anacomp_netlist::Netlist;
use anacomp_optimize::spec::{
    col, err, parse_assignments, parse_constraint, parse_quantity, Quantity, SpecError,
};
use anacomp_optimize::study::{Parameters, SetError, Study, StudyError, StudyRequest};
use anacomp_optimize::{best_feasible, Bound, Evaluation, Variable};
use anacomp_stats::Estimator;
use clap::{Args, ValueEnum};
use serde::Serialize;

use crate::common::{self, InputError};
use crate::knobs::Knobs;
use crate::sheets::Sheets;

/// Minimize 3σ (or σ, or the mean square) of an output over pot settings or coefficients.
#[derive(Args)]
#[command(
    after_help = "Examples:\n  anacomp optimize patchboards/er1193-fig16.yaml --input I --intensity 3.141592653589793 \\\n      --minimize 3sigma:BM --subject-to \"3sigma:Yd<=0.5\" --over P14,P18,P23\n  anacomp optimize patchboards/er1193-fig16.yaml --input I --intensity 3.141592653589793 \\\n      --minimize 3sigma:BM --subject-to \"3sigma:Yd<=0.45\" --over a0,a1,g2 \\\n      --bounds a0=0.2:1.2,a1=0.5:2.5,g2=0:0.06 --grid 4 --csv path.csv\n\nQUANTITY is 3sigma:OUTPUT, sigma:OUTPUT or ms:OUTPUT (the mean square), in the output's\nphysical units. A constraint is QUANTITY<=LIMIT or QUANTITY>=LIMIT (repeatable). --over\nnames pots (set directly; bounds default to [0, 1]) or coefficients of the sheet (g2, a0,\na1, …: set through the forward scaling pass, like `sweep`; bounds required). The search\nstarts at the patch's values (a coefficient's value on the sheet) unless --start says.\n\nThe estimator is the Lyapunov equation unless --method says (adjoint, statistical-\nlinearization for a nonlinear patch); Monte Carlo's noise would mislead the search.\n--grid N evaluates N points per variable over the bounds and checks that the optimum is\nthe grid's best feasible point or better."
)]
pub struct OptimizeArgs {
    /// The patch file (YAML).
    pub patch: PathBuf,
    #[command(flatten)]
    pub variant: common::VariantArg,
    /// The noise generator where the white noise enters.
    #[arg(long)]
    pub input: String,
    /// Override the input's noise intensity q (two-sided, MU²·s).
    #[arg(long)]
    pub intensity: Option<f64>,
    /// What to minimize: 3sigma:OUTPUT, sigma:OUTPUT or ms:OUTPUT.
    #[arg(long, value_name = "QUANTITY")]
    pub minimize: String,
    /// A constraint QUANTITY<=LIMIT or QUANTITY>=LIMIT (repeatable).
    #[arg(long = "subject-to", value_name = "CONSTRAINT")]
    pub subject_to: Vec<String>,
    /// The parameters: pot ids or sheet coefficients, comma-separated.
    #[arg(long, value_name = "NAME,NAME,…")]
    pub over: String,
    /// NAME=LO:HI, comma-separated or repeated.
    #[arg(long, value_name = "NAME=LO:HI,…")]
    pub bounds: Vec<String>,
    /// NAME=VALUE, comma-separated or repeated: where the search starts.
    #[arg(long, value_name = "NAME=VALUE,…")]
    pub start: Vec<String>,
    /// Observation time, problem seconds (default: the patch's run length).
    #[arg(long)]
    pub t2: Option<f64>,
    #[arg(long, value_enum, default_value = "lyapunov")]
    pub method: OptMethod,
    /// Integration step, machine seconds (default: the patch's dt).
    #[arg(long)]
    pub dt: Option<f64>,
    /// The most evaluations COBYLA may make.
    #[arg(long, default_value_t = 400)]
    pub max_evals: usize,
    /// Also evaluate a grid of N points per variable and compare.
    #[arg(long, value_name = "N")]
    pub grid: Option<usize>,
    /// Write the optimizer's path (every evaluation) here as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
    /// Let the search end on an unstable patch (by default a time-invariant patch must keep
    /// every root in the left half-plane: a finite 3σ at t2 can hide a divergence).
    #[arg(long)]
    pub allow_unstable: bool,
    #[command(flatten)]
    pub sheets: Sheets,
    /// The physical coefficients (default: the patch's `sheets: coefficients:`,
    /// else the built-in ER-1193 sheet).
    #[arg(long, value_name = "FILE")]
    pub coefficients: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum OptMethod {
    Lyapunov,
    Adjoint,
    StatisticalLinearization,
}

#[derive(Serialize)]
struct Report<'a> {
    patch: String,
    method: &'static str,
    t2: f64,
    minimize: &'a Quantity,
    subject_to: Vec<(&'a Quantity, Bound)>,
    variables: &'a [Variable],
    start: &'a Evaluation,
    optimum: Option<&'a Evaluation>,
    status: &'a str,
    evaluations: usize,
    grid: Option<GridReport>,
}

#[derive(Serialize)]
struct GridReport {
    points_per_variable: usize,
    points: usize,
    best: Option<Evaluation>,
    /// The optimum's objective minus the grid's best (≤ 0: the grid's best or better).
    optimum_minus_grid: Option<f64>,
}

/// The sheet's knobs on the loaded patch, as the study sets them.
struct Knobbed<'a> {
    knobs: &'a Knobs,
    net: &'a Netlist,
}

impl Parameters for Knobbed<'_> {
    fn netlist_at(&self, x: &[f64]) -> Result<Netlist, SetError> {
        Ok(self.knobs.netlist_at(self.net, x)?)
    }
}

fn spec(e: SpecError) -> anyhow::Error {
    InputError(e.to_string()).into()
}

pub fn main(a: OptimizeArgs) -> anyhow::Result<ExitCode> {
    let bad = |m: String| anyhow::Error::from(InputError(format!("error: {m}")));
    let minimize_q = parse_quantity("--minimize", &a.minimize, &a.minimize, 0).map_err(spec)?;
    let constraints: Vec<(Quantity, Bound, String)> = a
        .subject_to
        .iter()
        .map(|t| parse_constraint(t).map(|(q, b)| (q, b, t.clone())))
        .collect::<Result<_, _>>()
        .map_err(spec)?;
    let mut names: Vec<(String, usize)> = Vec::new();
    let mut off = 0;
    for n in a.over.split(',') {
        let lead = n.len() - n.trim_start().len();
        if n.trim().is_empty() {
            return Err(spec(err(
                "--over",
                &a.over,
                col(&a.over, off),
                "an empty name",
                "name pots or coefficients, comma-separated, e.g. P14,P18,P23",
            )));
        }
        if names.iter().any(|(m, _)| m == n.trim()) {
            return Err(spec(err(
                "--over",
                &a.over,
                col(&a.over, off + lead),
                format!("`{}` is named twice", n.trim()),
                "name each parameter once",
            )));
        }
        names.push((n.trim().to_string(), col(&a.over, off + lead)));
        off += n.len() + 1;
    }
    let mut bounds: Vec<(String, Vec<f64>, usize, String)> = Vec::new();
    for t in &a.bounds {
        for (n, v, c) in parse_assignments("--bounds", t, true).map_err(spec)? {
            bounds.push((n, v, c, t.clone()));
        }
    }
    let mut starts: Vec<(String, Vec<f64>, usize, String)> = Vec::new();
    for t in &a.start {
        for (n, v, c) in parse_assignments("--start", t, false).map_err(spec)? {
            starts.push((n, v, c, t.clone()));
        }
    }
    for (n, _, c, t) in bounds.iter().chain(&starts) {
        if !names.iter().any(|(m, _)| m == n) {
            let flag = if bounds.iter().any(|b| &b.3 == t && &b.0 == n) {
                "--bounds"
            } else {
                "--start"
            };
            return Err(spec(err(
                flag,
                t,
                *c,
                format!("`{n}` is not one of --over"),
                format!(
                    "--over names {}",
                    names
                        .iter()
                        .map(|x| x.0.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )));
        }
    }
    let l = common::load_variant(&a.patch, a.variant.name(), false)?;
    if !a.json {
        common::print_warnings(&l);
    }
    let net = &l.net;
    // Every output named must be an element with an output.
    for (q, flag, text) in std::iter::once((&minimize_q, "--minimize", a.minimize.as_str())).chain(
        constraints
            .iter()
            .map(|(q, _, t)| (q, "--subject-to", t.as_str())),
    ) {
        if net.find(&q.output).is_none() {
            let near: Vec<&str> = net
                .elements
                .iter()
                .map(|e| e.name.as_str())
                .filter(|n| n.eq_ignore_ascii_case(&q.output))
                .collect();
            return Err(spec(err(
                flag,
                text,
                q.at,
                format!("no element `{}` in {}", q.output, a.patch.display()),
                if near.is_empty() {
                    "name an amplifier of the patch (`anacomp check` lists them)".to_string()
                } else {
                    format!("did you mean `{}`?", near[0])
                },
            )));
        }
    }
    let over: Vec<String> = names.iter().map(|n| n.0.clone()).collect();
    let knobs = Knobs::new(
        &l,
        &over,
        &a.sheets,
        a.coefficients.as_deref(),
        "--over",
        a.variant.name(),
    )
    .map_err(|e| {
        // Point at the name Knobs complained of.
        let m = e.to_string();
        match names
            .iter()
            .find(|(n, _)| m.contains(&format!("--over {n}:")))
        {
            Some((_, c)) => spec(err(
                "--over",
                &a.over,
                *c,
                m.trim_start_matches("error: ")
                    .split_once(": ")
                    .map_or(m.clone(), |x| x.1.to_string()),
                "name pots of the patch or coefficients of the sheet",
            )),
            None => e,
        }
    })?;
    let current = knobs.current(net);
    let mut variables = Vec::new();
    for (i, (n, c)) in names.iter().enumerate() {
        let b = bounds.iter().find(|b| &b.0 == n);
        let (lo, hi) = match b {
            Some((_, v, bc, t)) => {
                if knobs.is_pot(i) && (v[0] < 0.0 || v[1] > 1.0) {
                    return Err(spec(err("--bounds", t, *bc, format!("{n} is a pot: its bounds must lie in [0, 1], not [{}, {}]", v[0], v[1]), "a pot can only attenuate; vary its coefficient instead, or change the input gain in the patch")));
                }
                (v[0], v[1])
            }
            None if knobs.is_pot(i) => (0.0, 1.0),
            None => {
                return Err(spec(err(
                    "--over",
                    &a.over,
                    *c,
                    format!("{n} is a coefficient: it needs --bounds {n}=LO:HI"),
                    format!(
                        "e.g. --bounds {n}={}:{}",
                        fmt_g(current[i] * 0.5),
                        fmt_g(current[i] * 1.5)
                    ),
                )));
            }
        };
        let start = match starts.iter().find(|s| &s.0 == n) {
            Some((_, v, sc, t)) => {
                if !(lo..=hi).contains(&v[0]) {
                    return Err(spec(err(
                        "--start",
                        t,
                        *sc,
                        format!("{n} = {} is outside its bounds [{lo}, {hi}]", v[0]),
                        "start inside the bounds",
                    )));
                }
                v[0]
            }
            None => current[i].clamp(lo, hi),
        };
        variables.push(Variable {
            name: n.clone(),
            lo,
            hi,
            start,
        });
    }
    let method = match a.method {
        OptMethod::Lyapunov => Estimator::Lyapunov,
        OptMethod::Adjoint => Estimator::Adjoint,
        OptMethod::StatisticalLinearization => Estimator::StatisticalLinearization,
    };
    let request = StudyRequest {
        input: a.input.clone(),
        intensity: a.intensity,
        t2: a.t2.unwrap_or_else(|| common::op_seconds(net)),
        estimator: method,
        dt: a.dt,
        minimize: minimize_q.clone(),
        subject_to: constraints
            .iter()
            .map(|(q, b, _)| (q.clone(), *b))
            .collect(),
        variables: variables.clone(),
        max_evals: a.max_evals,
        allow_unstable: a.allow_unstable,
    };
    let params = Knobbed { knobs: &knobs, net };
    let study = Study::new(net, &params, request).map_err(|e| match e {
        StudyError::Start(anacomp_stats::StatsError::Run(r)) => anyhow::Error::from(r),
        other => bad(other.to_string()),
    })?;
    let req = study.stats_request();
    let stable = study.stability_constrained();
    let outcome = study.minimize().map_err(|e| bad(e.to_string()))?;
    let start = &outcome.path[0];
    let grid_report = match a.grid {
        Some(n) if n >= 2 => {
            let g = study.grid(n).map_err(|e| bad(e.to_string()))?;
            let best = best_feasible(&g).cloned();
            let diff = match (&outcome.best, &best) {
                (Some(o), Some(b)) => Some(o.objective - b.objective),
                _ => None,
            };
            Some(GridReport {
                points_per_variable: n,
                points: g.len(),
                best,
                optimum_minus_grid: diff,
            })
        }
        Some(n) => {
            return Err(bad(format!(
                "--grid {n}: a grid needs at least 2 points per variable"
            )))
        }
        None => None,
    };
    if let Some(csv) = &a.csv {
        common_refuse(csv, &a.patch, &knobs)?;
        let mut s = String::from("evaluation");
        for v in &variables {
            s.push_str(&format!(",{}", v.name));
        }
        s.push_str(&format!(
            ",{} {}",
            minimize_q.stat.label(),
            minimize_q.output
        ));
        for (q, _, _) in &constraints {
            s.push_str(&format!(",{} {}", q.stat.label(), q.output));
        }
        // The stability constraint is evaluated with the others: its column too.
        if stable {
            s.push_str(",max Re λ");
        }
        s.push_str(",feasible\n");
        for (k, e) in outcome.path.iter().enumerate() {
            s.push_str(&k.to_string());
            for x in &e.x {
                s.push_str(&format!(",{x}"));
            }
            s.push_str(&format!(",{:e}", e.objective));
            for c in &e.constraints {
                s.push_str(&format!(",{c:e}"));
            }
            s.push_str(&format!(",{}\n", e.feasible));
        }
        anacomp_recorder::write_atomic(csv, s.as_bytes())?;
    }
    let method_name = match a.method {
        OptMethod::Lyapunov => "lyapunov",
        OptMethod::Adjoint => "adjoint",
        OptMethod::StatisticalLinearization => "statistical-linearization",
    };
    if a.json {
        let r = Report {
            patch: a.patch.display().to_string(),
            method: method_name,
            t2: req.t2,
            minimize: &minimize_q,
            subject_to: constraints.iter().map(|(q, b, _)| (q, *b)).collect(),
            variables: &variables,
            start,
            optimum: outcome.best.as_ref(),
            status: &outcome.status,
            evaluations: outcome.path.len(),
            grid: grid_report,
        };
        println!("{}", serde_json::to_string_pretty(&r)?);
        return Ok(ExitCode::SUCCESS);
    }
    let units = |o: &str| {
        net.find(o)
            .and_then(|i| net.element(i).scale.as_ref())
            .map(|s| s.units.clone())
            .unwrap_or_else(|| "MU".into())
    };
    let cons_text: Vec<String> = constraints
        .iter()
        .map(|(q, b, _)| match b {
            Bound::AtMost(v) => format!("{} {} ≤ {v}", q.stat.label(), q.output),
            Bound::AtLeast(v) => format!("{} {} ≥ {v}", q.stat.label(), q.output),
        })
        .collect();
    println!(
        "{} — minimize {} {} {}over {} ({method_name}, t2 = {} s)",
        net.title.split(':').next().unwrap_or(&net.title).trim(),
        minimize_q.stat.label(),
        minimize_q.output,
        if cons_text.is_empty() {
            String::new()
        } else {
            format!("subject to {} ", cons_text.join(", "))
        },
        over.join(", "),
        req.t2
    );
    let Some(best) = &outcome.best else {
        println!(
            "no feasible point found in {} evaluations (COBYLA: {}); the start:",
            outcome.path.len(),
            outcome.status
        );
        print_point(&variables, start, None, &minimize_q, &constraints, &units);
        return Ok(ExitCode::from(1));
    };
    print_point(
        &variables,
        start,
        Some(best),
        &minimize_q,
        &constraints,
        &units,
    );
    if stable {
        let k = constraints.len();
        println!(
            "{:<14} {:>14.6e} {:>14.6e}  1/s (the slowest root's real part; must stay ≤ 0)",
            "max Re λ", start.constraints[k], best.constraints[k]
        );
    }
    println!(
        "COBYLA: {} evaluations, stop: {}; the optimum lowers {} {} by {:.2} % from the start",
        outcome.path.len(),
        outcome.status,
        minimize_q.stat.label(),
        minimize_q.output,
        100.0 * (start.objective - best.objective) / start.objective
    );
    if let Some(g) = &grid_report {
        match (&g.best, g.optimum_minus_grid) {
            (Some(b), Some(d)) => {
                let at: Vec<String> = variables
                    .iter()
                    .zip(&b.x)
                    .map(|(v, x)| format!("{} = {}", v.name, fmt_g(*x)))
                    .collect();
                println!(
                    "grid {}^{} = {} points: best feasible {} {} = {:.6e} at {}; the optimum is {} ({:+.3e}, {:+.4} %)",
                    g.points_per_variable,
                    variables.len(),
                    g.points,
                    minimize_q.stat.label(),
                    minimize_q.output,
                    b.objective,
                    at.join(", "),
                    if d <= 0.0 { "the grid's best or better" } else { "WORSE than the grid's best" },
                    d,
                    100.0 * d / b.objective
                );
            }
            _ => println!("grid {} points: no feasible point", g.points),
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn common_refuse(
    out: &std::path::Path,
    patch: &std::path::Path,
    knobs: &Knobs,
) -> anyhow::Result<()> {
    let mut inputs: Vec<&std::path::Path> = vec![patch];
    inputs.extend(knobs.inputs.iter().map(|p| p.as_path()));
    crate::shard::refuse_overwrite(out, &inputs)
}

fn fmt_g(v: f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" {
        "0".into()
    } else {
        s.to_string()
    }
}

fn print_point(
    vars: &[Variable],
    start: &Evaluation,
    best: Option<&Evaluation>,
    obj: &Quantity,
    cons: &[(Quantity, Bound, String)],
    units: &dyn Fn(&str) -> String,
) {
    println!("{:<14} {:>14} {:>14}  bounds", "", "start", "optimum");
    for (i, v) in vars.iter().enumerate() {
        println!(
            "{:<14} {:>14} {:>14}  [{}, {}]",
            v.name,
            fmt_g(start.x[i]),
            best.map_or("—".into(), |b| fmt_g(b.x[i])),
            fmt_g(v.lo),
            fmt_g(v.hi)
        );
    }
    println!(
        "{:<14} {:>14.6e} {:>14}  {}",
        format!("{} {}", obj.stat.label(), obj.output),
        start.objective,
        best.map_or("—".into(), |b| format!("{:.6e}", b.objective)),
        units(&obj.output)
    );
    for (k, (q, b, _)) in cons.iter().enumerate() {
        let holds = |v: f64| if b.holds(v) { "holds" } else { "VIOLATED" };
        println!(
            "{:<14} {:>14.6e} {:>14}  {} (limit {}: {} at the start{})",
            format!("{} {}", q.stat.label(), q.output),
            start.constraints[k],
            best.map_or("—".into(), |e| format!("{:.6e}", e.constraints[k])),
            units(&q.output),
            match b {
                Bound::AtMost(v) => format!("≤ {v}"),
                Bound::AtLeast(v) => format!("≥ {v}"),
            },
            holds(start.constraints[k]),
            best.map_or(String::new(), |e| format!(
                ", {} at the optimum",
                holds(e.constraints[k])
            ))
        );
    }
}
