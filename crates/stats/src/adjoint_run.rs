//! Scaling an adjoint patch from a trial run, and reading its weighting
//! function and mean square.

use anacomp_adjoint::{adjoint, Adjoint, Request};
use anacomp_netlist::{validate, Netlist, ValidateOptions};
use anacomp_program::Program;
use anacomp_run::{run, Record, RunOptions, Solver};
use anacomp_scaling::{rescale_amplitudes, round_up_nice};

#[derive(Debug, thiserror::Error)]
pub enum StatsError {
    #[error(transparent)]
    Adjoint(#[from] anacomp_adjoint::AdjointError),
    #[error("the generated patch is invalid (a bug in anacomp): {0}")]
    Generated(String),
    #[error("running the adjoint: {0}")]
    Run(#[from] anacomp_run::RunError),
    #[error(transparent)]
    Scaling(#[from] anacomp_scaling::ScalingError),
    #[error("the scaled adjoint still overloads at {element} (peak {peak:.3} MU)")]
    StillOverloads { element: String, peak: f64 },
    #[error("no element `{name}`")]
    NotFound { name: String },
    #[error("the input `{name}` must be a noise generator (the white-noise input point)")]
    InputNotNoise { name: String },
    #[error("the input noise `{name}` has intensity 0: give its intensity in the patch or with --intensity")]
    NoIntensity { name: String },
    #[error(transparent)]
    Solver(#[from] anacomp_run::SolverError),
    #[error("the patch is nonlinear at `{element}` ({why}): the adjoint and Lyapunov methods need a linear patch; use --method statistical-linearization or --method monte-carlo, or --linearize for the tangent linearization at rest")]
    Nonlinear { element: String, why: &'static str },
    #[error("statistical linearization cannot take `{element}`: {why}")]
    UnsupportedNonlinearity { element: String, why: String },
    #[error("the white noise reaches the nonlinear element `{element}` through no integrator: its equivalent gain would need the statistics of white noise itself; put a filter (an integrator) between them")]
    NoiseIntoNonlinear { element: String },
    #[error("--linearize is for the Lyapunov method (the tangent linearization at rest); the other methods take the patch as it is")]
    LinearizeNeedsLyapunov,
    #[error("the observation times must ascend: {at} s comes after {after} s")]
    TimesNotAscending { at: f64, after: f64 },
    /// The estimate would exceed the resource budget; nothing was started.
    #[error(transparent)]
    Budget(#[from] anacomp_guard::BudgetError),
    /// A result that is not a finite number (an intensity or gain too large).
    #[error("the mean square of `{output}` by {method} is {value:e}, not a finite number: check --intensity and the gains along its path")]
    NonFinite {
        output: String,
        method: String,
        value: f64,
    },
    #[error("Monte Carlo needs at least 2 runs, got {runs}")]
    TooFewRuns { runs: usize },
    #[error("output {output} has a direct path from the input (D = {d:e}): its mean square in white noise is infinite")]
    DirectFeedthrough { output: usize, d: f64 },
    #[error("output `{output}` has a direct path from the input (D = {d:e}): its mean square in white noise is infinite; use a shaping filter before it")]
    DirectFeedthroughNamed { output: String, d: f64 },
    #[error("the exact estimator needs a time-invariant patch, and a time base feeds these outputs; use --method lyapunov or --method adjoint, which integrate")]
    TimeVarying,
}

/// An adjoint patch with its own max values.
#[derive(Debug, Clone)]
pub struct ScaledAdjoint {
    pub adjoint: Adjoint,
    /// The rescaled patch.
    pub file: anacomp_patch::PatchFile,
    pub net: Netlist,
    /// Physical W per machine unit of the W element, after rescaling.
    pub w_per_mu: f64,
    /// Physical mean square per machine unit of the mean-square integrator.
    pub ms_per_mu: f64,
    /// (element, peak in machine units) of the verification run.
    pub peaks: Vec<(String, f64)>,
}

fn netlist_of(file: &anacomp_patch::PatchFile) -> Result<Netlist, StatsError> {
    let text = anacomp_patch::to_yaml(file).map_err(StatsError::Generated)?;
    let p = anacomp_patch::load_str("adjoint.yaml", &text)
        .map_err(|e| StatsError::Generated(e.to_string()))?;
    Ok(validate(&p, ValidateOptions::default())
        .map_err(|e| StatsError::Generated(e.to_string()))?
        .0)
}

/// The adjoint of `net` for `req`, rescaled from a trial run so every
/// amplifier peaks between 40 % and 80 % of reference.
pub fn scaled_adjoint(
    net: &Netlist,
    req: &Request,
    solver: Option<Solver>,
) -> Result<ScaledAdjoint, StatsError> {
    let adj = adjoint(net, req)?;
    let raw = netlist_of(&adj.file)?;
    let prog = Program::compile(&raw).map_err(|e| StatsError::Generated(e.to_string()))?;
    let opts = RunOptions {
        solver,
        record: Record::Slots(vec![]),
        ..RunOptions::default()
    };
    let trial = run(&raw, &prog, &opts)?;
    let wanted: Vec<(String, f64)> = trial
        .peaks
        .iter()
        .filter(|p| {
            let e = raw.element(raw.find(&p.element).expect("peak of an element"));
            p.peak > 1e-12 && e.kind().is_summing()
        })
        .map(|p| {
            (
                p.element.clone(),
                1.0 / round_up_nice(p.peak / anacomp_scaling::TARGET_PEAK),
            )
        })
        .collect();
    // The adjoint variables can differ in size by more than the machine's
    // gains can bridge between neighbours. Then blend the factors towards
    // one common factor (s^α · s₀^(1−α)) until the rescaled patch can be set
    // up, as an operator would settle for some amplifiers below their best
    // range.
    let mut last_err = None;
    let mut chosen = None;
    // α = 0 is one factor for all, set by the largest peak: it changes no
    // gain, so it can always be patched.
    let uniform = wanted.iter().map(|w| w.1).fold(f64::INFINITY, f64::min);
    for alpha in [1.0, 0.75, 0.5, 0.25, 0.0] {
        let factors: Vec<(String, f64)> = wanted
            .iter()
            .map(|(n, f)| {
                (
                    n.clone(),
                    if alpha == 1.0 {
                        *f
                    } else {
                        nice_factor(f.powf(alpha) * uniform.powf(1.0 - alpha))
                    },
                )
            })
            .collect();
        let attempt = rescale_amplitudes(&adj.file, &raw, &factors)
            .map_err(StatsError::from)
            .and_then(|file| {
                let scaled = netlist_of(&file)?;
                let prog =
                    Program::compile(&scaled).map_err(|e| StatsError::Generated(e.to_string()))?;
                let check = run(&scaled, &prog, &opts)?;
                if let Some(o) = check.overloads.first() {
                    return Err(StatsError::StillOverloads {
                        element: o.element.clone(),
                        peak: o.peak,
                    });
                }
                Ok((file, scaled, check))
            });
        match attempt {
            Ok(ok) => {
                chosen = Some(ok);
                break;
            }
            Err(e) => last_err = Some(e),
        }
    }
    let Some((file, scaled, check)) = chosen else {
        return Err(last_err.expect("at least one attempt"));
    };
    let max_of = |id: &str| {
        scaled
            .find(id)
            .and_then(|i| scaled.element(i).scale.as_ref())
            .map(|s| s.max)
            .unwrap_or(1.0)
    };
    let w_per_mu = max_of(&adj.w_id);
    let ms_per_mu = adj.ms_id.as_deref().map(max_of).unwrap_or(0.0);
    Ok(ScaledAdjoint {
        peaks: check
            .peaks
            .iter()
            .map(|p| (p.element.clone(), p.peak))
            .collect(),
        adjoint: adj,
        file,
        net: scaled,
        w_per_mu,
        ms_per_mu,
    })
}

/// 1 / (an operator's round max value) nearest above 1/f: factors stay
/// reciprocals of round numbers after compression.
fn nice_factor(f: f64) -> f64 {
    1.0 / round_up_nice(1.0 / f)
}

/// A weighting function from one adjoint run: W(t2, t2 − t̄) on the t̄ grid,
/// and the running mean square ∫₀^t̄ W² when the patch computes it.
#[derive(Debug, Clone)]
pub struct WeightingFunction {
    pub tbar: Vec<f64>,
    pub w: Vec<f64>,
    pub mean_square: Option<Vec<f64>>,
}

/// Runs a scaled adjoint and reads W (and the mean square) in physical units.
pub fn weighting_function(
    sa: &ScaledAdjoint,
    solver: Option<Solver>,
    sample: Option<f64>,
) -> Result<WeightingFunction, StatsError> {
    let prog = Program::compile(&sa.net).map_err(|e| StatsError::Generated(e.to_string()))?;
    let mut slots = vec![sa.net.find(&sa.adjoint.w_id).expect("W element").0];
    if let Some(ms) = &sa.adjoint.ms_id {
        slots.push(sa.net.find(ms).expect("MS element").0);
    }
    let r = run(
        &sa.net,
        &prog,
        &RunOptions {
            solver,
            sample,
            record: Record::Slots(slots),
            ..RunOptions::default()
        },
    )?;
    Ok(WeightingFunction {
        w: r.traces[0].iter().map(|v| v * sa.w_per_mu).collect(),
        mean_square: sa
            .adjoint
            .ms_id
            .as_ref()
            .map(|_| r.traces[1].iter().map(|v| v * sa.ms_per_mu).collect()),
        tbar: r.time,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const FIRST_ORDER: &str = "title: t\nmachine: { preset: er1193 }\nelements:\n  - {id: U, kind: noise, intensity: 0, seed: 1}\n  - {id: X, kind: integrator, inputs: [{from: PA}, {from: PB}]}\n  - {id: PA, kind: pot, setting: 0.5, input: X}\n  - {id: PB, kind: pot, setting: 0.8, input: U}\nrecorder:\n  channels: [{signal: X}]\n";

    #[test]
    fn scaled_adjoint_runs_near_80_percent_and_gives_the_mean_square() {
        let p = anacomp_patch::load_str("t.yaml", FIRST_ORDER).unwrap();
        let (net, _) = validate(&p, ValidateOptions::default()).unwrap();
        let req = Request {
            input: "U".into(),
            output: "X".into(),
            t2: 6.0,
            mean_square: true,
            step_response: false,
        };
        let tight = Some(Solver::dopri5(1e-11, 1e-13).unwrap());
        let sa = scaled_adjoint(&net, &req, tight).unwrap();
        for (e, peak) in &sa.peaks {
            // Rounded up to operator values: every amplifier lands in [0.4, 0.8] of reference.
            if !e.ends_with("sq") {
                assert!((0.399..=0.801).contains(peak), "{e} peaks at {peak}");
            }
        }
        let wf = weighting_function(&sa, tight, Some(0.01)).unwrap();
        for (t, w) in wf.tbar.iter().zip(&wf.w) {
            assert!((w + 0.8 * (-0.5 * t).exp()).abs() < 1e-9, "W at {t}: {w}");
        }
        // ⟨x²(6)⟩ = ∫₀⁶ 0.64 e^{−t̄} dt̄.
        let ms = *wf.mean_square.as_ref().unwrap().last().unwrap();
        let want = 0.64 * (1.0 - (-6.0f64).exp());
        assert!(
            (ms - want).abs() < 1e-9 * want.max(1.0),
            "mean square {ms} vs {want} (tol 1e-9)"
        );
    }
}
