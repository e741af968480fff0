//! The optimization of a patch's statistics: the part of `anacomp optimize`
//! that the console's "optimise" button shares with the command line.
//!
//! A [`StudyRequest`] names what to minimize (3σ, σ or the mean square of
//! one output in white noise at one input), the constraints on other
//! outputs, the variables with their bounds and starts, and the estimator.
//! How a vector of variable values becomes a patch is the caller's
//! [`Parameters`]: the command line sets pots or, through the forward scaling
//! pass, physical coefficients; the console sets pots in place ([`Pots`]).
//! [`Study::new`] checks the request on the patch (the start must evaluate),
//! adds the stability constraint of a time-invariant patch, and then
//! [`Study::minimize_observed`] runs COBYLA, handing each iterate to the
//! caller as it is made, and [`Study::grid`] the dense grid that checks it.

use anacomp_netlist::{ElementId, Netlist, Part};
use anacomp_stats::{output_stats, Estimator, OutputStats, StatsError, StatsRequest};

use crate::spec::Quantity;
use crate::{
    grid, minimize_observed, Bound, Evaluation, Flow, OptimizeError, Outcome, Problem, Variable,
};

/// Why a patch could not be set to a point (or evaluated there).
pub type SetError = Box<dyn std::error::Error + Send + Sync>;

/// How the variables reach the patch.
pub trait Parameters: Sync {
    /// The patch with the variables at `x` (in the request's order).
    fn netlist_at(&self, x: &[f64]) -> Result<Netlist, SetError>;
}

/// Pots of a patch, set in place: a pot's setting is its variable's value.
pub struct Pots {
    base: Netlist,
    ids: Vec<ElementId>,
}

impl Pots {
    /// The pots named (by id) of `base`; an error names the first that is not one.
    pub fn new(base: Netlist, names: &[String]) -> Result<Pots, StudyError> {
        let ids = names
            .iter()
            .map(|n| match base.find(n) {
                Some(id) if matches!(base.element(id).part, Part::Pot { .. }) => Ok(id),
                _ => Err(StudyError::NotAPot(n.clone())),
            })
            .collect::<Result<_, _>>()?;
        Ok(Pots { base, ids })
    }

    /// Each pot's setting in the base patch.
    pub fn current(&self) -> Vec<f64> {
        self.ids
            .iter()
            .map(|&id| match self.base.element(id).part {
                Part::Pot { setting, .. } => setting,
                _ => unreachable!("checked to be a pot"),
            })
            .collect()
    }

    pub fn base(&self) -> &Netlist {
        &self.base
    }
}

impl Parameters for Pots {
    fn netlist_at(&self, x: &[f64]) -> Result<Netlist, SetError> {
        let mut net = self.base.clone();
        for (&id, &v) in self.ids.iter().zip(x) {
            if !(0.0..=1.0).contains(&v) {
                return Err(format!("pot setting {v} is outside [0, 1]").into());
            }
            if let Part::Pot { setting, .. } = &mut net.elements[id.index()].part {
                *setting = v;
            }
        }
        Ok(net)
    }
}

/// What to optimize, resolved (the command line's flags, the console's defaults).
#[derive(Debug, Clone)]
pub struct StudyRequest {
    /// The noise generator where the white noise enters.
    pub input: String,
    /// The input's noise intensity q (None: the patch's).
    pub intensity: Option<f64>,
    /// Observation time, problem seconds.
    pub t2: f64,
    /// Lyapunov, adjoint or statistical linearization: Monte Carlo's noise
    /// would mislead the search.
    pub estimator: Estimator,
    /// Integration step, machine seconds (None: the patch's).
    pub dt: Option<f64>,
    pub minimize: Quantity,
    pub subject_to: Vec<(Quantity, Bound)>,
    pub variables: Vec<Variable>,
    /// The most evaluations COBYLA may make (at least 2n + 2 are allowed).
    pub max_evals: usize,
    /// Let the search end on an unstable patch.
    pub allow_unstable: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error("`{0}` is not a pot of the patch")]
    NotAPot(String),
    #[error("no element `{0}` in the patch")]
    NoOutput(String),
    #[error("{0}")]
    Start(StatsError),
    #[error("at the start: {0}")]
    StartSet(SetError),
    #[error("{0}")]
    Optimize(#[from] OptimizeError),
}

/// A checked study, ready to search.
pub struct Study<'a> {
    params: &'a dyn Parameters,
    request: StudyRequest,
    stats: StatsRequest,
    outputs: Vec<String>,
    stable: bool,
    problem: Problem,
}

impl<'a> Study<'a> {
    /// Checks `request` on `net` (the patch at the start, as loaded): every
    /// output exists and the statistics at the start can be computed. On a
    /// time-invariant patch, unless `allow_unstable`, stability is one more
    /// constraint: the slowest root's real part ≤ 0 (a finite 3σ at t2 can
    /// hide a divergence).
    pub fn new(
        net: &Netlist,
        params: &'a dyn Parameters,
        request: StudyRequest,
    ) -> Result<Study<'a>, StudyError> {
        let mut outputs = vec![request.minimize.output.clone()];
        for (q, _) in &request.subject_to {
            if !outputs.contains(&q.output) {
                outputs.push(q.output.clone());
            }
        }
        if let Some(o) = outputs.iter().find(|o| net.find(o).is_none()) {
            return Err(StudyError::NoOutput(o.clone()));
        }
        let stats = StatsRequest {
            input: request.input.clone(),
            outputs: outputs.clone(),
            t2: request.t2,
            intensity: request.intensity,
            estimator: request.estimator,
            runs: 0,
            seed: 1,
            dt: request.dt,
            linearize: false,
        };
        // The start's statistics, so that an unusable request fails here, with its reason.
        output_stats(net, &stats).map_err(StudyError::Start)?;
        let time_invariant = anacomp_stats::LinearModel::tangent(net, &request.input, &outputs)
            .map(|m| m.is_time_invariant())
            .unwrap_or(false);
        let stable = time_invariant && !request.allow_unstable;
        let n = request.variables.len();
        let problem = Problem {
            variables: request.variables.clone(),
            constraints: request
                .subject_to
                .iter()
                .map(|c| c.1)
                .chain(stable.then_some(Bound::AtMost(0.0)))
                .collect(),
            max_evals: request.max_evals.max(2 * n + 2),
            rho_begin: 0.1,
            x_tol: 1e-5,
        };
        Ok(Study {
            params,
            request,
            stats,
            outputs,
            stable,
            problem,
        })
    }

    pub fn request(&self) -> &StudyRequest {
        &self.request
    }

    /// The statistics request each evaluation makes.
    pub fn stats_request(&self) -> &StatsRequest {
        &self.stats
    }

    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// True when the last constraint of each evaluation is the slowest
    /// root's real part (1/s), which must stay ≤ 0.
    pub fn stability_constrained(&self) -> bool {
        self.stable
    }

    fn pick(&self, res: &[OutputStats], q: &Quantity) -> f64 {
        let i = self
            .outputs
            .iter()
            .position(|o| o == &q.output)
            .expect("requested");
        q.stat
            .of(res[i].mean_square, res[i].sigma, res[i].three_sigma)
    }

    /// The objective and the constrained quantities at `x`.
    pub fn evaluate(&self, x: &[f64]) -> Result<(f64, Vec<f64>), SetError> {
        let n = self.params.netlist_at(x)?;
        let res = output_stats(&n, &self.stats)?;
        let mut c: Vec<f64> = self
            .request
            .subject_to
            .iter()
            .map(|(q, _)| self.pick(&res, q))
            .collect();
        if self.stable {
            c.push(
                anacomp_stats::slowest_root(&n, &self.stats.input, &self.outputs)?
                    / n.run.time_scale,
            );
        }
        Ok((self.pick(&res, &self.request.minimize), c))
    }

    /// COBYLA from the variables' starts.
    pub fn minimize(&self) -> Result<Outcome, OptimizeError> {
        self.minimize_observed(|_| Flow::Continue)
    }

    /// COBYLA, with each new evaluation handed to `observe` as it is made;
    /// [`Flow::Stop`] ends the search there.
    pub fn minimize_observed(
        &self,
        observe: impl FnMut(&Evaluation) -> Flow,
    ) -> Result<Outcome, OptimizeError> {
        minimize_observed(&self.problem, |x| self.evaluate(x), observe)
    }

    /// The dense grid of `points` values per variable over the bounds.
    pub fn grid(&self, points: usize) -> Result<Vec<Evaluation>, OptimizeError> {
        grid(&self.problem, points, |x| self.evaluate(x))
    }
}
