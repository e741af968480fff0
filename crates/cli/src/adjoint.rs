//! `anacomp adjoint`: write the modified adjoint patch of a linear patch.

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anacomp_adjoint::Request;
use anacomp_recorder::{eng, Align, Table};
use clap::Args;

use crate::common::{self, InputError};
use crate::scale::write_patch;

/// Build the modified adjoint patch by the report's six reversal rules.
#[derive(Args)]
#[command(
    after_help = "Examples:\n  anacomp adjoint patchboards/er1193-fig1.yaml --input Vw_n --observe BM --t2 10 -o fig2.yaml\n  anacomp adjoint patchboards/er1193-fig16.yaml --input I --observe BM --mean-square -o fig16-bm.yaml\n  anacomp adjoint patchboards/er1193-fig16.yaml --input I --observe BM --step-response -o fig16-step.yaml\n  anacomp adjoint patchboards/er1193-fig16.yaml --input I --observe BM --t2 5 --direct 0,2.5,4.5 -o fig16-w.yaml\n  anacomp run fig2.yaml                  # its W channel is W(t2, t2 − t̄) against t̄\n\nThe generated patch is an ordinary patch: it loads, runs, prints its pots and can be fed to\nevery command. Every element records the original element and the rule that produced it."
)]
pub struct AdjointArgs {
    /// The patch file (YAML).
    pub patch: PathBuf,
    #[command(flatten)]
    pub variant: common::VariantArg,
    /// The element where the input enters (a noise generator or reference).
    #[arg(long)]
    pub input: String,
    /// The observed amplifier: the one whose output is of interest.
    #[arg(long = "observe", alias = "output", value_name = "AMPLIFIER")]
    pub output: String,
    /// Observation time t2, problem seconds (default: the patch's run length).
    #[arg(long)]
    pub t2: Option<f64>,
    /// Also square and integrate W, so one run gives the mean square at t2 (eq. 12).
    #[arg(long)]
    pub mean_square: bool,
    /// Also integrate W, so one run gives the step response: ∫₀^t̄ W is the output at t2 for a unit step at the input from t2 − t̄ on (docs/recipes.md).
    #[arg(long)]
    pub step_response: bool,
    /// Check W against direct runs of the original patch: for each t1 (problem seconds, comma-separated), a unit impulse at the input at t1 and a run to t2, no patch per t1 (docs/recipes.md).
    #[arg(long, value_name = "T1,…", value_delimiter = ',')]
    pub direct: Vec<f64>,
    /// Keep the original amplitudes (no trial run and rescaling).
    #[arg(long)]
    pub raw: bool,
    /// Where to write the adjoint patch.
    #[arg(short = 'o', long = "output-file", value_name = "ADJOINT.yaml")]
    pub out: PathBuf,
}

pub fn main(a: AdjointArgs) -> anyhow::Result<ExitCode> {
    let l = common::load_variant(&a.patch, a.variant.name(), false)?;
    // Refused before the work, not after it.
    anacomp_guard::check_output(&a.out).map_err(|e| InputError(format!("error: {e}")))?;
    common::print_warnings(&l);
    let net = &l.net;
    let t2 = a.t2.unwrap_or_else(|| common::op_seconds(net));
    let req = Request {
        input: a.input.clone(),
        output: a.output.clone(),
        t2,
        mean_square: a.mean_square,
        step_response: a.step_response,
    };
    let bad = |e: String| anyhow::Error::from(InputError(format!("error: {e}")));
    let stats_err = |e| match e {
        anacomp_stats::StatsError::Adjoint(e) => bad(e.to_string()),
        other => crate::stats::stats_error(other),
    };
    let (file, adj, w_per_mu, peaks) = if a.raw {
        let adj = anacomp_adjoint::adjoint(net, &req).map_err(|e| bad(e.to_string()))?;
        (adj.file.clone(), adj.clone(), adj.w_per_mu, Vec::new())
    } else {
        let sa = anacomp_stats::scaled_adjoint(net, &req, None).map_err(stats_err)?;
        (sa.file, sa.adjoint, sa.w_per_mu, sa.peaks)
    };
    write_patch(&file, &a.out)?;
    let mut w = crate::scale::report_stream(&a.out);
    writeln!(
        w,
        "wrote {} — the modified adjoint of {} for output {} and input {}, t2 = {t2} s",
        a.out.display(),
        a.patch.display(),
        a.output,
        a.input
    )?;
    writeln!(
        w,
        "  weighting function W(t2, t2 − t̄) on {} ({} per machine unit)",
        adj.w_id, w_per_mu
    )?;
    if let Some(ms) = &adj.ms_id {
        writeln!(w, "  mean square ∫W² dt̄ on {ms}")?;
    }
    if let Some(step) = &adj.step_id {
        writeln!(w, "  step response ∫W dt̄ on {step}")?;
    }
    writeln!(w, "  rule 5 impulse ×{} (as ICs):", adj.impulse_scale)?;
    let mut t = Table::new(&[("element", Align::Left), ("IC (MU)", Align::Right)]).indent(4);
    for (id, ic) in adj.ics.iter().filter(|x| x.1 != 0.0) {
        t.row([id.to_string(), eng(*ic)]);
    }
    write!(w, "{t}")?;
    if adj.direct != 0.0 {
        writeln!(w, "  note: W also has a direct impulse {}·δ(t2 − t1) (input straight to output), not recordable", eng(adj.direct / adj.impulse_scale))?;
    }
    if !peaks.is_empty() {
        let worst = peaks.iter().fold(0.0f64, |m, p| m.max(p.1));
        writeln!(w, "  rescaled from a trial run: {} amplifiers, largest peak {} % of reference, no overload", peaks.len(), eng(100.0 * worst))?;
    }
    if !a.direct.is_empty() {
        direct_check(net, &req, &a.direct, &mut w).map_err(stats_err)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// `--direct`: W(t2, t1) from one adjoint run, read at t̄ = t2 − t1, beside
/// one direct run of the original patch per t1.
fn direct_check(
    net: &anacomp_netlist::Netlist,
    req: &Request,
    t1s: &[f64],
    w: &mut impl std::io::Write,
) -> Result<(), anacomp_stats::StatsError> {
    // Tight enough that the difference is the interpolation of the adjoint's
    // 1 ms samples (second order: ≈ 1e-7 of W's scale), not the solvers'.
    let solver = anacomp_run::Solver::dopri5(1e-10, 1e-12)?;
    let sa = anacomp_stats::scaled_adjoint(net, req, Some(solver))?;
    let wf = anacomp_stats::weighting_function(&sa, Some(solver), Some(1e-3))?;
    let at = |tbar: f64| {
        let k = wf
            .tbar
            .partition_point(|&t| t < tbar)
            .clamp(1, wf.tbar.len() - 1);
        let (t0, t1) = (wf.tbar[k - 1], wf.tbar[k]);
        let f = if t1 > t0 {
            (tbar - t0) / (t1 - t0)
        } else {
            0.0
        };
        wf.w[k - 1] + f * (wf.w[k] - wf.w[k - 1])
    };
    let _ = writeln!(
        w,
        "  direct check: a unit impulse at {} at t1, the patch run to t2 = {} s",
        req.input, req.t2
    );
    let mut table = Table::new(&[
        ("t1 (s)", Align::Right),
        ("t̄ (s)", Align::Right),
        ("W direct", Align::Right),
        ("W adjoint", Align::Right),
        ("difference", Align::Right),
    ])
    .indent(4);
    for &t1 in t1s {
        let d = anacomp_stats::direct_weighting(net, &req.input, &req.output, t1, req.t2, solver)?;
        let adj = at(req.t2 - t1);
        // The two W values to 7 digits, so their agreement shows.
        table.row([
            eng(t1),
            eng(req.t2 - t1),
            format!("{d:.6e}"),
            format!("{adj:.6e}"),
            eng((d - adj).abs()),
        ]);
    }
    let _ = write!(w, "{table}");
    Ok(())
}
