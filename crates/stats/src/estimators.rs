//! Mean square, σ and 3σ of patch outputs in white noise, three independent
//! ways: the adjoint patch (one run per output), the Lyapunov equation of the
//! extracted state-space model, and Monte Carlo runs of the patch itself.

use anacomp_adjoint::Request;
use anacomp_netlist::{Netlist, Part};
use anacomp_run::Solver;
use anacomp_shard::{Moments, Payload};
use serde::{Deserialize, Serialize};

use crate::adjoint_run::{scaled_adjoint, weighting_function, WeightingFunction};
use crate::exact::ExactModel;
use crate::linear::{lyapunov, lyapunov_along, LinearModel};
use crate::montecarlo::{PathRun, Study};
use crate::nonlinear::{EquivalentGain, StatLin};
use crate::StatsError;

/// How a mean square is estimated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Estimator {
    Adjoint,
    Lyapunov,
    MonteCarlo,
    /// Van Loan's matrix exponential on a time-invariant linear patch: no
    /// step, so no step error ([`crate::ExactModel`]).
    Exact,
    /// Booton's equivalent gains for the nonlinear elements, with the
    /// Lyapunov equation of the equivalent linear patch (`StatLin`).
    StatisticalLinearization,
}

impl Estimator {
    /// The name `--method` takes.
    pub fn name(self) -> &'static str {
        match self {
            Estimator::Adjoint => "adjoint",
            Estimator::Lyapunov => "lyapunov",
            Estimator::MonteCarlo => "monte-carlo",
            Estimator::Exact => "exact",
            Estimator::StatisticalLinearization => "statistical-linearization",
        }
    }
}

/// What `output_stats` computes; serialized, it is the `request` of a
/// sharded run's identity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StatsRequest {
    pub input: String,
    pub outputs: Vec<String>,
    /// Problem seconds.
    pub t2: f64,
    /// Two-sided intensity q of the input white noise (MU²·s); None: the patch's.
    pub intensity: Option<f64>,
    #[serde(rename = "method")]
    pub estimator: Estimator,
    /// Monte Carlo runs.
    pub runs: usize,
    /// Monte Carlo base seed; run k uses seed + k.
    pub seed: u64,
    /// RK4 step for the Lyapunov integration and Monte Carlo runs (machine s); None: the patch's.
    pub dt: Option<f64>,
    /// Lyapunov on a nonlinear patch: use its tangent linearization at rest
    /// (asked for explicitly, as it drops the nonlinearity).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub linearize: bool,
}

/// One output's statistics, in physical units.
#[derive(Debug, Clone, Serialize)]
pub struct OutputStats {
    pub output: String,
    pub units: String,
    #[serde(rename = "method")]
    pub estimator: Estimator,
    pub mean_square: f64,
    pub sigma: f64,
    pub three_sigma: f64,
    /// An estimate of the method's error on the mean square (absolute).
    pub error_estimate: f64,
    /// Monte Carlo: the 99 % confidence interval of the mean square.
    pub interval_99: Option<(f64, f64)>,
}

fn physical(net: &Netlist, name: &str) -> (f64, String) {
    net.find(name)
        .and_then(|i| net.element(i).scale.as_ref())
        .map(|s| (s.max, s.units.clone()))
        .unwrap_or((1.0, "MU".into()))
}

fn intensity(net: &Netlist, req: &StatsRequest) -> Result<f64, StatsError> {
    let id = net.find(&req.input).ok_or_else(|| StatsError::NotFound {
        name: req.input.clone(),
    })?;
    let Part::Noise { intensity, .. } = net.element(id).part else {
        return Err(StatsError::InputNotNoise {
            name: req.input.clone(),
        });
    };
    let q = req.intensity.unwrap_or(intensity);
    if !(q > 0.0 && q.is_finite()) {
        return Err(StatsError::NoIntensity {
            name: req.input.clone(),
        });
    }
    Ok(q)
}

fn finish(
    net: &Netlist,
    output: &str,
    estimator: Estimator,
    ms_mu: f64,
    err_mu: f64,
    ci: Option<(f64, f64)>,
) -> OutputStats {
    let (ymax, units) = physical(net, output);
    finish_physical(ymax, &units, output, estimator, ms_mu, err_mu, ci)
}

/// An output's statistics in physical units from its machine-unit ones
/// (`ymax` physical units per MU).
fn finish_physical(
    ymax: f64,
    units: &str,
    output: &str,
    estimator: Estimator,
    ms_mu: f64,
    err_mu: f64,
    ci: Option<(f64, f64)>,
) -> OutputStats {
    let units = units.to_string();
    let k = ymax * ymax;
    let ms = ms_mu * k;
    OutputStats {
        output: output.to_string(),
        units,
        estimator,
        mean_square: ms,
        sigma: ms.max(0.0).sqrt(),
        three_sigma: 3.0 * ms.max(0.0).sqrt(),
        error_estimate: err_mu * k,
        interval_99: ci.map(|(a, b)| (a * k, b * k)),
    }
}

/// Checks the work of `req` against the resource budget before any starts:
/// its integration steps over every run (Monte Carlo: runs × t2/dt; the
/// Lyapunov equation and statistical linearization: their fine and coarse
/// passes; the exact estimator takes no steps).
pub fn check_budget(net: &Netlist, req: &StatsRequest) -> Result<(), StatsError> {
    let ts = net.run.time_scale;
    let t2m = req.t2 * ts;
    let dt = anacomp_run::positive("dt", req.dt.unwrap_or(net.run.dt()))?;
    let per_run = t2m / dt;
    let (steps, what) = match req.estimator {
        Estimator::Adjoint => (
            3.0 * per_run * req.outputs.len() as f64,
            format!("the adjoint runs to t2 = {} s at dt = {dt:e} s", req.t2),
        ),
        Estimator::Lyapunov | Estimator::StatisticalLinearization => (
            1.5 * per_run,
            format!(
                "the Lyapunov equation to t2 = {} s at dt = {dt:e} s",
                req.t2
            ),
        ),
        Estimator::MonteCarlo => (
            req.runs as f64 * per_run,
            format!(
                "{} Monte Carlo runs to t2 = {} s at dt = {dt:e} s",
                req.runs, req.t2
            ),
        ),
        Estimator::Exact => (0.0, "the exact estimate".to_string()),
    };
    anacomp_guard::Budget::current()
        .steps(steps, what)
        .map_err(|e| {
            e.hint("use a larger --dt, a shorter --t2 or fewer --runs")
                .into()
        })
}

/// `res`, or the first output whose mean square is not a finite number.
fn finite(res: Vec<OutputStats>) -> Result<Vec<OutputStats>, StatsError> {
    match res.iter().find(|r| !r.mean_square.is_finite()) {
        Some(r) => Err(StatsError::NonFinite {
            output: r.output.clone(),
            method: r.estimator.name().to_string(),
            value: r.mean_square,
        }),
        None => Ok(res),
    }
}

/// The statistics of every requested output: the budget checked before
/// the work, and a result that is not a finite number refused.
pub fn output_stats(net: &Netlist, req: &StatsRequest) -> Result<Vec<OutputStats>, StatsError> {
    check_budget(net, req)?;
    let res = output_stats_unchecked(net, req)?;
    finite(res)
}

/// [`output_stats`] without the error estimates that cost work of their
/// own, for a caller that reports none (a sweep's table): the exact
/// estimator's second computation, the Lyapunov equation's and the
/// adjoint's runs at twice the step are not made, and `error_estimate` is
/// NaN. The mean squares, σ and 3σ are those of [`output_stats`], bit for
/// bit. Monte Carlo and statistical linearization get their estimates from
/// the same work and keep them.
pub fn output_stats_fine(
    net: &Netlist,
    req: &StatsRequest,
) -> Result<Vec<OutputStats>, StatsError> {
    check_budget(net, req)?;
    let q = intensity(net, req)?;
    let t2m = req.t2 * net.run.time_scale;
    let dt = anacomp_run::positive("dt", req.dt.unwrap_or(net.run.dt()))?;
    let res = match req.estimator {
        Estimator::Exact => {
            let exact = exact_model(net, req)?;
            let ms = exact.mean_square_alone(q, t2m);
            req.outputs
                .iter()
                .zip(ms)
                .map(|(o, m)| finish(net, o, Estimator::Exact, m, f64::NAN, None))
                .collect()
        }
        Estimator::Lyapunov if !req.linearize => {
            let mut model = linear_model(net, req)?;
            let fine =
                lyapunov(&mut model, q, t2m, dt).map_err(|e| name_output(e, &req.outputs))?;
            req.outputs
                .iter()
                .zip(fine)
                .map(|(o, m)| finish(net, o, Estimator::Lyapunov, m, f64::NAN, None))
                .collect()
        }
        Estimator::Adjoint => req
            .outputs
            .iter()
            .map(|o| adjoint_output_stats_fine(net, req, o).map(|(st, _)| st))
            .collect::<Result<Vec<_>, _>>()?,
        Estimator::Lyapunov | Estimator::MonteCarlo | Estimator::StatisticalLinearization => {
            return output_stats(net, req)
        }
    };
    finite(res)
}

fn output_stats_unchecked(
    net: &Netlist,
    req: &StatsRequest,
) -> Result<Vec<OutputStats>, StatsError> {
    let q = intensity(net, req)?;
    let ts = net.run.time_scale;
    let t2m = req.t2 * ts;
    let dt = anacomp_run::positive("dt", req.dt.unwrap_or(net.run.dt()))?;
    if req.linearize && req.estimator != Estimator::Lyapunov {
        return Err(StatsError::LinearizeNeedsLyapunov);
    }
    match req.estimator {
        Estimator::StatisticalLinearization => {
            Ok(statistical_linearization(net, req, &[req.t2])?.remove(0).0)
        }
        Estimator::Adjoint => req
            .outputs
            .iter()
            .map(|o| adjoint_output_stats(net, req, o).map(|(st, _)| st))
            .collect(),
        Estimator::Lyapunov => {
            let mut model = linear_model(net, req)?;
            let fine =
                lyapunov(&mut model, q, t2m, dt).map_err(|e| name_output(e, &req.outputs))?;
            let coarse =
                lyapunov(&mut model, q, t2m, 2.0 * dt).map_err(|e| name_output(e, &req.outputs))?;
            Ok(step_doubled(
                net,
                &req.outputs,
                Estimator::Lyapunov,
                &fine,
                &coarse,
            ))
        }
        Estimator::Exact => exact_output_stats(net, req, q, t2m),
        Estimator::MonteCarlo => {
            if req.runs < 2 {
                return Err(StatsError::TooFewRuns { runs: req.runs });
            }
            monte_carlo_sums(net, req, 0..req.runs as u64)?.finish()
        }
    }
}

/// The exact model of the outputs' paths, or why there is none.
fn exact_model(net: &Netlist, req: &StatsRequest) -> Result<ExactModel, StatsError> {
    let mut linear = LinearModel::new(net, &req.input, &req.outputs)?;
    ExactModel::new(&mut linear)
        .map_err(|e| name_output(e, &req.outputs))?
        .ok_or(StatsError::TimeVarying)
}

/// The exact estimator's answer for every requested output.
fn exact_output_stats(
    net: &Netlist,
    req: &StatsRequest,
    q: f64,
    t2m: f64,
) -> Result<Vec<OutputStats>, StatsError> {
    let exact = exact_model(net, req)?;
    let (ms, err) = exact.mean_square(q, t2m);
    Ok(req
        .outputs
        .iter()
        .enumerate()
        .map(|(i, o)| finish(net, o, Estimator::Exact, ms[i], err[i], None))
        .collect())
}

/// Each output's statistics from RK4 at the step (`fine`) and at twice it
/// (`coarse`), machine units: the fine mean square, with RK4's error
/// estimated by step doubling as |coarse − fine| / 15.
fn step_doubled(
    net: &Netlist,
    outputs: &[String],
    estimator: Estimator,
    fine: &[f64],
    coarse: &[f64],
) -> Vec<OutputStats> {
    outputs
        .iter()
        .enumerate()
        .map(|(i, o)| {
            finish(
                net,
                o,
                estimator,
                fine[i],
                (coarse[i] - fine[i]).abs() / 15.0,
                None,
            )
        })
        .collect()
}

/// The statistics of every requested output at each problem time of
/// `times` (ascending): one row per time. The Lyapunov method integrates once
/// and reads the covariance at every time; the adjoint and Monte Carlo
/// methods are one computation per time (each from rest, as for one t2);
/// Monte Carlo runs each path once and reads it at every time.
pub fn output_stats_along(
    net: &Netlist,
    req: &StatsRequest,
    times: &[f64],
) -> Result<Vec<Vec<OutputStats>>, StatsError> {
    if let Some(w) = times.windows(2).find(|w| w[1] < w[0]) {
        return Err(StatsError::TimesNotAscending {
            at: w[1],
            after: w[0],
        });
    }
    if let Some(&t2) = times.last() {
        check_budget(net, &StatsRequest { t2, ..req.clone() })?;
    }
    match req.estimator {
        Estimator::Lyapunov => {
            let q = intensity(net, req)?;
            let ts = net.run.time_scale;
            let dt = req.dt.unwrap_or(net.run.dt());
            let tm: Vec<f64> = times.iter().map(|t| t * ts).collect();
            let mut model = linear_model(net, req)?;
            let fine =
                lyapunov_along(&mut model, q, &tm, dt).map_err(|e| name_output(e, &req.outputs))?;
            let coarse = lyapunov_along(&mut model, q, &tm, 2.0 * dt)
                .map_err(|e| name_output(e, &req.outputs))?;
            Ok(fine
                .iter()
                .zip(&coarse)
                .map(|(f, c)| step_doubled(net, &req.outputs, Estimator::Lyapunov, f, c))
                .collect())
        }
        Estimator::MonteCarlo => {
            if req.runs < 2 {
                return Err(StatsError::TooFewRuns { runs: req.runs });
            }
            monte_carlo_sums_at(net, req, 0..req.runs as u64, times)?
                .iter()
                .map(MonteCarloSums::finish)
                .collect()
        }
        Estimator::StatisticalLinearization => Ok(statistical_linearization(net, req, times)?
            .into_iter()
            .map(|r| r.0)
            .collect()),
        // One closed form (exact) or one adjoint patch per time.
        Estimator::Adjoint | Estimator::Exact => times
            .iter()
            .map(|&t2| output_stats(net, &StatsRequest { t2, ..req.clone() }))
            .collect(),
    }
}

fn linear_model(net: &Netlist, req: &StatsRequest) -> Result<LinearModel, StatsError> {
    if req.linearize {
        LinearModel::tangent(net, &req.input, &req.outputs)
    } else {
        LinearModel::new(net, &req.input, &req.outputs)
    }
}

/// The outputs' statistics and every equivalent gain at one observation time.
pub type StatLinAt = (Vec<OutputStats>, Vec<EquivalentGain>);

/// Statistical linearization at each problem time of `times` (ascending):
/// the outputs' statistics and the equivalent gain of every nonlinear
/// element there. The error estimate is RK4's, by step doubling (the
/// method's own error, the Gaussian closure, is not in it: docs/nonlinear.md).
pub fn statistical_linearization(
    net: &Netlist,
    req: &StatsRequest,
    times: &[f64],
) -> Result<Vec<StatLinAt>, StatsError> {
    let q = intensity(net, req)?;
    let ts = net.run.time_scale;
    let dt = req.dt.unwrap_or(net.run.dt());
    let tm: Vec<f64> = times.iter().map(|t| t * ts).collect();
    let mut sl = StatLin::new(net, &req.input, &req.outputs)?;
    let fine = sl
        .along(q, &tm, dt)
        .map_err(|e| name_output(e, &req.outputs))?;
    let coarse = sl
        .along(q, &tm, 2.0 * dt)
        .map_err(|e| name_output(e, &req.outputs))?;
    Ok(fine
        .into_iter()
        .zip(coarse)
        .map(|((f, gains), (c, _))| {
            let stats = step_doubled(
                net,
                &req.outputs,
                Estimator::StatisticalLinearization,
                &f,
                &c,
            );
            (stats, gains)
        })
        .collect())
}

/// One output's statistics by the adjoint (what [`output_stats`] gives for
/// [`Estimator::Adjoint`]), with the weighting function of the run they came
/// from: the operator's console draws it beside the traces.
pub fn adjoint_output_stats(
    net: &Netlist,
    req: &StatsRequest,
    output: &str,
) -> Result<(OutputStats, WeightingFunction), StatsError> {
    let q = intensity(net, req)?;
    let dt = anacomp_run::positive("dt", req.dt.unwrap_or(net.run.dt()))?;
    let (fine, wf) = adjoint_mean_square(net, req, output, dt)?;
    // Step doubling: RK4's error at dt is about (coarse − fine)/15.
    let (coarse, _) = adjoint_mean_square(net, req, output, 2.0 * dt)?;
    Ok((
        finish(
            net,
            output,
            Estimator::Adjoint,
            q * fine,
            q * (coarse - fine).abs() / 15.0,
            None,
        ),
        wf,
    ))
}

/// [`adjoint_output_stats`] without its step-doubling error estimate (the
/// second, coarser run): the same mean square, σ and 3σ, for about two
/// thirds of the time, and `error_estimate` NaN. A live display shows
/// this first and the full result when it comes.
pub fn adjoint_output_stats_fine(
    net: &Netlist,
    req: &StatsRequest,
    output: &str,
) -> Result<(OutputStats, WeightingFunction), StatsError> {
    let q = intensity(net, req)?;
    let dt = anacomp_run::positive("dt", req.dt.unwrap_or(net.run.dt()))?;
    let (fine, wf) = adjoint_mean_square(net, req, output, dt)?;
    Ok((
        finish(net, output, Estimator::Adjoint, q * fine, f64::NAN, None),
        wf,
    ))
}

/// The mean square of `output` in its machine units per unit intensity of
/// the input, from the scaled adjoint run at RK4 step `step`, and that run's
/// weighting function.
fn adjoint_mean_square(
    net: &Netlist,
    req: &StatsRequest,
    output: &str,
    step: f64,
) -> Result<(f64, WeightingFunction), StatsError> {
    let ar = Request {
        input: req.input.clone(),
        output: output.to_string(),
        t2: req.t2,
        mean_square: true,
        step_response: false,
    };
    let sa = scaled_adjoint(net, &ar, Some(Solver::rk4(step)?))?;
    if sa.adjoint.direct.abs() > 1e-12 {
        return Err(StatsError::DirectFeedthrough {
            output: 0,
            d: sa.adjoint.direct / sa.adjoint.impulse_scale,
        });
    }
    let wf = weighting_function(&sa, Some(Solver::rk4(step)?), None)?;
    // The adjoint's W is per physical unit of the input; the intensity
    // q is per machine unit of it (as the noise element defines it),
    // so the mean square in output machine units takes u_max².
    let (ymax, _) = physical(net, output);
    let (umax, _) = physical(net, &req.input);
    let ms = *wf
        .mean_square
        .as_ref()
        .expect("mean-square patch")
        .last()
        .expect("samples")
        * (umax * umax)
        / (ymax * ymax);
    Ok((ms, wf))
}

/// The Monte Carlo sums of paths `paths` (path k has seed `req.seed + k`):
/// the whole run is `0..req.runs`, a shard its slice. Each path is one run of
/// the patch from rest to t2 with the input's noise alone; the sums of the
/// squared outputs are exact, so they come out the same however the paths
/// are split among threads, batches or shards.
pub fn monte_carlo_sums(
    net: &Netlist,
    req: &StatsRequest,
    paths: std::ops::Range<u64>,
) -> Result<MonteCarloSums, StatsError> {
    Ok(monte_carlo_sums_at(net, req, paths, &[req.t2])?.remove(0))
}

/// [`monte_carlo_sums`] that an interrupt (`anacomp_guard::cancel`) stops
/// early: the sums of the paths finished by then, and false. Each finished
/// path adds 1 to `progress`.
pub fn monte_carlo_partial(
    net: &Netlist,
    req: &StatsRequest,
    paths: std::ops::Range<u64>,
    progress: &anacomp_guard::Progress,
) -> Result<(MonteCarloSums, bool), StatsError> {
    let (mut sums, done) = monte_carlo_partial_at(net, req, paths, &[req.t2], progress)?;
    Ok((sums.remove(0), done))
}

/// [`monte_carlo_sums`] at several problem times (ascending, the last one
/// ending the runs): every path is run once and read at each time (at the
/// sample nearest it, the samples one RK4 step apart), one sums per time.
pub fn monte_carlo_sums_at(
    net: &Netlist,
    req: &StatsRequest,
    paths: std::ops::Range<u64>,
    times: &[f64],
) -> Result<Vec<MonteCarloSums>, StatsError> {
    let (sums, complete) =
        monte_carlo_partial_at(net, req, paths, times, &anacomp_guard::Progress::none())?;
    if !complete {
        return Err(StatsError::Run(anacomp_run::RunError::Interrupted {
            time: 0.0,
        }));
    }
    Ok(sums)
}

/// [`monte_carlo_sums_at`] that an interrupt stops early: the sums of the
/// paths finished by then, and whether every path was.
fn monte_carlo_partial_at(
    net: &Netlist,
    req: &StatsRequest,
    paths: std::ops::Range<u64>,
    times: &[f64],
    progress: &anacomp_guard::Progress,
) -> Result<(Vec<MonteCarloSums>, bool), StatsError> {
    monte_carlo_partial_by(net, req, paths, times, progress, PathRun::default())
}

/// [`monte_carlo_sums_at`] with the paths run as `how` says: every way
/// gives the same sums (to 1e-12 relative between the batched and the
/// per-path runs; bit for bit across batch sizes and threads). For tests
/// and benches; the estimators batch.
pub fn monte_carlo_sums_by(
    net: &Netlist,
    req: &StatsRequest,
    paths: std::ops::Range<u64>,
    times: &[f64],
    how: PathRun,
) -> Result<Vec<MonteCarloSums>, StatsError> {
    let (sums, complete) = monte_carlo_partial_by(
        net,
        req,
        paths,
        times,
        &anacomp_guard::Progress::none(),
        how,
    )?;
    if !complete {
        return Err(StatsError::Run(anacomp_run::RunError::Interrupted {
            time: 0.0,
        }));
    }
    Ok(sums)
}

fn monte_carlo_partial_by(
    net: &Netlist,
    req: &StatsRequest,
    paths: std::ops::Range<u64>,
    times: &[f64],
    progress: &anacomp_guard::Progress,
    how: PathRun,
) -> Result<(Vec<MonteCarloSums>, bool), StatsError> {
    let q = intensity(net, req)?;
    let empty = MonteCarloSums {
        outputs: req
            .outputs
            .iter()
            .map(|o| {
                let (max, units) = physical(net, o);
                OutputSums {
                    output: o.clone(),
                    units,
                    max,
                    squares: Moments::new(),
                }
            })
            .collect(),
    };
    let empty = vec![empty; times.len()];
    Study::new(net, req, q, times)?.sums(paths, how, &empty, progress)
}

/// One output's Monte Carlo sums: n, Σ, Σ² of its paths' squared values at t2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSums {
    pub output: String,
    pub units: String,
    /// Physical units per machine unit (the output's `max:`).
    pub max: f64,
    /// Of y(t2)² in machine units², one observation per path.
    pub squares: Moments,
}

/// The Monte Carlo payload of a shard: the sums of each output, in the
/// order of the request's outputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarloSums {
    pub outputs: Vec<OutputSums>,
}

impl MonteCarloSums {
    /// Adds one path's outputs y(t2) (machine units).
    pub(crate) fn push(&mut self, y: &[f64]) {
        for (o, &v) in self.outputs.iter_mut().zip(y) {
            // The observation is the rounded square: the same f64 on every
            // machine, so the exact sums of it are too.
            o.squares.push(v * v);
        }
    }

    pub(crate) fn merge(&mut self, other: &MonteCarloSums) {
        for (a, b) in self.outputs.iter_mut().zip(&other.outputs) {
            a.squares.merge(&b.squares);
        }
    }

    /// Paths summed.
    pub fn paths(&self) -> u64 {
        self.outputs.first().map_or(0, |o| o.squares.count())
    }

    /// Mean square, σ, 3σ and the 99 % interval of each output, in physical units.
    pub fn finish(&self) -> Result<Vec<OutputStats>, StatsError> {
        let n = self.paths();
        if n < 2 {
            return Err(StatsError::TooFewRuns { runs: n as usize });
        }
        Ok(self
            .outputs
            .iter()
            .map(|o| {
                let mean = o.squares.mean();
                let var = o.squares.variance();
                let se = (var / n as f64).sqrt();
                // 99 %: z = 2.576 (the sample mean of N ≥ 1000 squares is close to normal).
                finish_physical(
                    o.max,
                    &o.units,
                    &o.output,
                    Estimator::MonteCarlo,
                    mean,
                    se,
                    Some((mean - 2.576 * se, mean + 2.576 * se)),
                )
            })
            .collect())
    }
}

impl Payload for MonteCarloSums {
    fn items(&self) -> Result<u64, String> {
        let n = self.paths();
        if self.outputs.iter().any(|o| o.squares.count() != n) {
            return Err("its outputs count different numbers of paths".into());
        }
        Ok(n)
    }

    fn combine(parts: Vec<Self>) -> Result<Self, String> {
        let mut it = parts.into_iter();
        let Some(mut total) = it.next() else {
            return Err("no shards".into());
        };
        for p in it {
            let names = |s: &MonteCarloSums| {
                s.outputs
                    .iter()
                    .map(|o| format!("{} ({} per MU: {})", o.output, o.units, o.max))
                    .collect::<Vec<_>>()
            };
            if names(&p) != names(&total) {
                return Err(format!(
                    "the shards summed different outputs: {:?} and {:?}",
                    names(&total),
                    names(&p)
                ));
            }
            total.merge(&p);
        }
        Ok(total)
    }
}

fn name_output(e: StatsError, outputs: &[String]) -> StatsError {
    match e {
        StatsError::DirectFeedthrough { output, d } => StatsError::DirectFeedthroughNamed {
            output: outputs.get(output).cloned().unwrap_or_default(),
            d,
        },
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use anacomp_netlist::{validate, ValidateOptions};

    /// dX/dt = −0.5 X − 0.8 U, X in metres with max 2.
    const FIRST_ORDER: &str = "title: t\nmachine: { preset: er1193 }\nelements:\n  - {id: U, kind: noise, intensity: 0, seed: 1}\n  - {id: X, kind: integrator, inputs: [{from: PA}, {from: PB}], max: 2, units: m}\n  - {id: PA, kind: pot, setting: 0.5, input: X}\n  - {id: PB, kind: pot, setting: 0.8, input: U}\nrecorder:\n  channels: [{signal: X}]\n";

    fn req(runs: usize) -> StatsRequest {
        StatsRequest {
            input: "U".into(),
            outputs: vec!["X".into()],
            t2: 3.0,
            intensity: Some(1.0),
            estimator: Estimator::MonteCarlo,
            runs,
            seed: 11,
            dt: Some(0.01),
            linearize: false,
        }
    }

    /// Paths cut into slices, summed and merged in any order (and through
    /// the partial file's JSON) give the unsharded statistics bit for bit.
    #[test]
    fn slices_merge_to_the_unsharded_run_bit_for_bit() {
        let p = anacomp_patch::load_str("t.yaml", FIRST_ORDER).unwrap();
        let (net, _) = validate(&p, ValidateOptions::default()).unwrap();
        let whole = output_stats(&net, &req(97)).unwrap();
        for cuts in [
            vec![0, 97],
            vec![0, 1, 50, 97],
            vec![0, 10, 10, 33, 70, 96, 97],
        ] {
            let mut parts: Vec<MonteCarloSums> = cuts
                .windows(2)
                .map(|w| monte_carlo_sums(&net, &req(97), w[0]..w[1]).unwrap())
                .map(|s| serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap())
                .collect();
            parts.reverse();
            let merged = MonteCarloSums::combine(parts).unwrap().finish().unwrap();
            for (a, b) in merged.iter().zip(&whole) {
                assert_eq!(a.mean_square.to_bits(), b.mean_square.to_bits(), "{cuts:?}");
                assert_eq!(a.error_estimate.to_bits(), b.error_estimate.to_bits());
                assert_eq!(a.interval_99, b.interval_99);
                assert_eq!(a.units, "m");
            }
        }
        // The mean square is physical (× 2² m² per MU²) and near the analytic
        // 0.64 (1 − e^{−3}) MU² · 4 m²/MU² = 2.432 m²: 97 paths, a ±30 % band.
        let ms = whole[0].mean_square;
        assert!((ms - 2.432).abs() < 0.3 * 2.432, "mean square {ms}");
        let e = MonteCarloSums::combine(vec![
            monte_carlo_sums(&net, &req(97), 0..1).unwrap(),
            MonteCarloSums { outputs: vec![] },
        ])
        .unwrap_err();
        assert!(e.contains("different outputs"), "{e}");
    }

    /// A partial-result file mangled anywhere reads as an error or as a
    /// partial that merges and finishes, never a panic (the fuzz target
    /// `partial` does the same with any bytes).
    #[test]
    fn mangled_partials_never_panic() {
        use anacomp_shard::{merge, parse_partial, Identity, Partial, Shard};
        use proptest::prelude::*;
        let p = anacomp_patch::load_str("t.yaml", FIRST_ORDER).unwrap();
        let (net, _) = validate(&p, ValidateOptions::default()).unwrap();
        let sums = monte_carlo_sums(&net, &req(8), 4..8).unwrap();
        let id = Identity {
            command: anacomp_shard::Command::Stats,
            anacomp: "0".into(),
            patch: "t.yaml".into(),
            patch_sha256: "00".into(),
            variant: None,
            seed: 11,
            items: 8,
            request: serde_json::json!({}),
        };
        let text = Partial::new(id, Shard::new(1, 2).unwrap(), vec![], sums).to_json();
        let path = std::path::Path::new("p.json");
        let mut runner = proptest::test_runner::TestRunner::default();
        runner
            .run(
                &(0..text.len(), any::<u8>(), 0usize..3),
                |(at, byte, how)| {
                    let mut b = text.clone().into_bytes();
                    match how {
                        0 => b[at] = byte,
                        1 => b.truncate(at),
                        _ => b.insert(at, byte),
                    }
                    if let Ok(raw) = parse_partial(&b, path) {
                        if let Ok(t) = raw.typed::<MonteCarloSums>(path) {
                            // As the whole run, so that most mangled sums reach finish().
                            let mut one = t.clone();
                            let n = t.payload.paths();
                            one.shard = Shard::WHOLE;
                            one.identity.items = n;
                            one.covers = anacomp_shard::Span { start: 0, end: n };
                            let _ = t.payload.finish();
                            if let Ok(m) = merge(vec![(path.into(), one)]) {
                                let _ = m.payload.finish();
                            }
                        }
                    }
                    Ok(())
                },
            )
            .unwrap();
    }
}
