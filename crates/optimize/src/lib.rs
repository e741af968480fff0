//! Optimal gains: the last step of a trade study, after the statistics.
//!
//! A [`Problem`] is a few bounded parameters (pot settings or physical
//! coefficients, the caller's business), one quantity to minimize and any
//! number of inequality constraints, all computed by one evaluation (for
//! anacomp, a statistics run of the patch with the parameters set).
//! [`minimize`] solves it with COBYLA (Powell's constrained optimization by
//! linear approximation, the `cobyla` crate): derivative-free, which suits
//! objectives that are themselves numerical integrations. [`grid`] evaluates
//! a dense grid of the same box, the independent check of an optimum to the
//! grid's resolution. This module knows nothing of patches; [`study`] is
//! the optimization of a patch's statistics built on it, which the command
//! line (`anacomp optimize`) and the console's "optimise" button share.

pub mod spec;
pub mod study;

/// One constraint as COBYLA calls it: positive inside.
type ConstraintFn<'a> = dyn Fn(&[f64], &mut ()) -> f64 + 'a;

use std::cell::RefCell;

use rayon::prelude::*;
use serde::Serialize;

/// One bounded parameter.
#[derive(Debug, Clone, Serialize)]
pub struct Variable {
    pub name: String,
    pub lo: f64,
    pub hi: f64,
    /// Where the search starts (inside the bounds).
    pub start: f64,
}

/// A constraint on one evaluated quantity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Bound {
    AtMost(f64),
    AtLeast(f64),
}

impl Bound {
    /// Positive inside, negative outside, relative to the limit.
    fn margin(&self, v: f64) -> f64 {
        let (lim, s) = match *self {
            Bound::AtMost(l) => (l, l - v),
            Bound::AtLeast(l) => (l, v - l),
        };
        s / lim.abs().max(f64::MIN_POSITIVE)
    }

    pub fn holds(&self, v: f64) -> bool {
        match *self {
            Bound::AtMost(l) => v <= l,
            Bound::AtLeast(l) => v >= l,
        }
    }
}

#[derive(Debug, Clone)]
pub struct Problem {
    pub variables: Vec<Variable>,
    /// One per constrained quantity, in the order the evaluation returns them.
    pub constraints: Vec<Bound>,
    /// Evaluations COBYLA may make.
    pub max_evals: usize,
    /// COBYLA's first step, as a fraction of each variable's range.
    pub rho_begin: f64,
    /// Stop when the steps fall below this fraction of each range.
    pub x_tol: f64,
}

/// What one evaluation returned: the objective and the constrained quantities.
#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    pub x: Vec<f64>,
    pub objective: f64,
    pub constraints: Vec<f64>,
    pub feasible: bool,
    /// Why the evaluation failed, if it did (then it counts as infeasible).
    pub error: Option<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    /// The best feasible evaluation of the search (None: none was feasible).
    pub best: Option<Evaluation>,
    /// Every evaluation in the order made: the optimizer's path.
    pub path: Vec<Evaluation>,
    /// COBYLA's stop reason.
    pub status: String,
    /// The observer stopped the search (the path holds what was done).
    pub cancelled: bool,
}

/// What an observer of the search says after each new evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Continue,
    /// Stop: no more evaluations are made; the best of the path so far is the outcome.
    Stop,
}

#[derive(Debug, thiserror::Error)]
pub enum OptimizeError {
    #[error("variable `{name}`: its bounds [{lo}, {hi}] are empty or not finite")]
    BadBounds { name: String, lo: f64, hi: f64 },
    #[error("variable `{name}`: the start {start} is outside its bounds [{lo}, {hi}]")]
    StartOutside {
        name: String,
        start: f64,
        lo: f64,
        hi: f64,
    },
    #[error("the evaluation at the start failed: {0}")]
    StartFailed(String),
    #[error("the objective is not a finite number at the start ({0})")]
    StartNotFinite(f64),
    #[error("COBYLA stopped: {0}")]
    Solver(String),
}

fn check(problem: &Problem) -> Result<(), OptimizeError> {
    for v in &problem.variables {
        if !(v.lo.is_finite() && v.hi.is_finite() && v.lo < v.hi) {
            return Err(OptimizeError::BadBounds {
                name: v.name.clone(),
                lo: v.lo,
                hi: v.hi,
            });
        }
        if !(v.lo..=v.hi).contains(&v.start) {
            return Err(OptimizeError::StartOutside {
                name: v.name.clone(),
                start: v.start,
                lo: v.lo,
                hi: v.hi,
            });
        }
    }
    Ok(())
}

fn evaluation<E: std::fmt::Display>(
    problem: &Problem,
    x: Vec<f64>,
    r: Result<(f64, Vec<f64>), E>,
) -> Evaluation {
    match r {
        Ok((objective, constraints)) => {
            let feasible = objective.is_finite()
                && constraints.len() == problem.constraints.len()
                && constraints
                    .iter()
                    .zip(&problem.constraints)
                    .all(|(v, b)| v.is_finite() && b.holds(*v));
            Evaluation {
                x,
                objective,
                constraints,
                feasible,
                error: None,
            }
        }
        Err(e) => Evaluation {
            x,
            objective: f64::NAN,
            constraints: vec![f64::NAN; problem.constraints.len()],
            feasible: false,
            error: Some(e.to_string()),
        },
    }
}

/// Minimizes the first value `eval` returns subject to the problem's bounds
/// and constraints, from the variables' starts. COBYLA works on the
/// variables scaled to [0, 1] and on the objective over its value at the
/// start, so the step and stopping sizes mean the same for every problem.
/// A failed or non-finite evaluation counts as infeasible (a large
/// objective, every constraint violated), except at the start, where it is
/// an error.
pub fn minimize<E: std::fmt::Display>(
    problem: &Problem,
    eval: impl Fn(&[f64]) -> Result<(f64, Vec<f64>), E>,
) -> Result<Outcome, OptimizeError> {
    minimize_observed(problem, eval, |_| Flow::Continue)
}

/// [`minimize`], calling `observe` with each new evaluation as it is made
/// (the path as it grows). When `observe` says [`Flow::Stop`], no further
/// evaluation is made: COBYLA's remaining calls are answered at once as
/// infeasible and left out of the path, and the outcome is the best of the
/// path so far, marked `cancelled`.
pub fn minimize_observed<E: std::fmt::Display>(
    problem: &Problem,
    eval: impl Fn(&[f64]) -> Result<(f64, Vec<f64>), E>,
    observe: impl FnMut(&Evaluation) -> Flow,
) -> Result<Outcome, OptimizeError> {
    check(problem)?;
    let observe = RefCell::new(observe);
    let stopped = std::cell::Cell::new(false);
    let vars = &problem.variables;
    let to_x = |u: &[f64]| -> Vec<f64> {
        u.iter()
            .zip(vars)
            .map(|(u, v)| v.lo + u.clamp(0.0, 1.0) * (v.hi - v.lo))
            .collect()
    };
    let u0: Vec<f64> = vars
        .iter()
        .map(|v| (v.start - v.lo) / (v.hi - v.lo))
        .collect();
    let path: RefCell<Vec<Evaluation>> = RefCell::new(Vec::new());
    // COBYLA asks for the objective and each constraint separately at the
    // same point: one evaluation serves them all.
    let at = |u: &[f64]| -> Evaluation {
        let x = to_x(u);
        if let Some(e) = path.borrow().iter().rev().find(|e| e.x == x) {
            return e.clone();
        }
        if stopped.get() {
            return Evaluation {
                x,
                objective: f64::NAN,
                constraints: vec![f64::NAN; problem.constraints.len()],
                feasible: false,
                error: Some("cancelled".into()),
            };
        }
        let e = evaluation(problem, x.clone(), eval(&x));
        path.borrow_mut().push(e.clone());
        if (observe.borrow_mut())(&e) == Flow::Stop {
            stopped.set(true);
        }
        e
    };
    let start = at(&u0);
    if let Some(err) = &start.error {
        return Err(OptimizeError::StartFailed(err.clone()));
    }
    if !start.objective.is_finite() {
        return Err(OptimizeError::StartNotFinite(start.objective));
    }
    let scale = start.objective.abs().max(f64::MIN_POSITIVE);
    let objective = |u: &[f64], _: &mut ()| -> f64 {
        let e = at(u);
        if e.objective.is_finite() {
            e.objective / scale
        } else {
            1e30
        }
    };
    let cons: Vec<Box<ConstraintFn<'_>>> = (0..problem.constraints.len())
        .map(|k| {
            let at = &at;
            Box::new(move |u: &[f64], _: &mut ()| -> f64 {
                let e = at(u);
                let v = e.constraints[k];
                if v.is_finite() {
                    problem.constraints[k].margin(v)
                } else {
                    -1.0
                }
            }) as Box<ConstraintFn<'_>>
        })
        .collect();
    let cons_refs: Vec<&dyn cobyla::Func<()>> =
        cons.iter().map(|c| c as &dyn cobyla::Func<()>).collect();
    let bounds = vec![(0.0, 1.0); vars.len()];
    let stop = cobyla::StopTols {
        xtol_abs: vec![problem.x_tol; vars.len()],
        ..cobyla::StopTols::default()
    };
    let status = match cobyla::minimize(
        objective,
        &u0,
        &bounds,
        &cons_refs,
        (),
        problem.max_evals,
        cobyla::RhoBeg::All(problem.rho_begin),
        Some(stop),
    ) {
        Ok((status, u, _)) => {
            at(&u);
            format!("{status:?}")
        }
        Err((status, u, _)) => {
            at(&u);
            match status {
                // Rounding at the end of a converged search is not a failure.
                cobyla::FailStatus::RoundoffLimited => format!("{status:?}"),
                // Whatever COBYLA made of the answers after a stop.
                _ if stopped.get() => format!("{status:?}"),
                other => return Err(OptimizeError::Solver(format!("{other:?}"))),
            }
        }
    };
    drop(cons_refs);
    drop(cons);
    // A search that ends against a bound stops a step tolerance short of it:
    // try the point with those variables on their bounds, kept if no worse.
    let ended = if stopped.get() {
        None
    } else {
        path.borrow().last().map(|e| e.x.clone())
    };
    if let Some(x) = ended {
        let snapped: Vec<f64> = x
            .iter()
            .zip(vars)
            .map(|(x, v)| {
                let near = 1e3 * problem.x_tol * (v.hi - v.lo);
                if (x - v.lo).abs() <= near {
                    v.lo
                } else if (v.hi - x).abs() <= near {
                    v.hi
                } else {
                    *x
                }
            })
            .collect();
        if snapped != x {
            let u: Vec<f64> = snapped
                .iter()
                .zip(vars)
                .map(|(x, v)| (x - v.lo) / (v.hi - v.lo))
                .collect();
            at(&u);
        }
    }
    let path = path.into_inner();
    let best = path
        .iter()
        .filter(|e| e.feasible)
        .min_by(|a, b| a.objective.total_cmp(&b.objective))
        .cloned();
    let cancelled = stopped.get();
    let status = if cancelled {
        "Cancelled".to_string()
    } else {
        status
    };
    Ok(Outcome {
        best,
        path,
        status,
        cancelled,
    })
}

/// Every point of a grid of `points` values per variable over the bounds
/// (both ends included), evaluated in parallel, in grid order (the first
/// variable fastest).
pub fn grid<E: std::fmt::Display + Send>(
    problem: &Problem,
    points: usize,
    eval: impl Fn(&[f64]) -> Result<(f64, Vec<f64>), E> + Sync,
) -> Result<Vec<Evaluation>, OptimizeError> {
    check(problem)?;
    let n = problem.variables.len();
    let points = points.max(2);
    let total = points.pow(n as u32);
    Ok((0..total)
        .into_par_iter()
        .map(|mut k| {
            let x: Vec<f64> = problem
                .variables
                .iter()
                .map(|v| {
                    let i = k % points;
                    k /= points;
                    v.lo + (v.hi - v.lo) * i as f64 / (points - 1) as f64
                })
                .collect();
            let r = eval(&x);
            evaluation(problem, x, r)
        })
        .collect())
}

/// The feasible point of lowest objective among `evals`.
pub fn best_feasible(evals: &[Evaluation]) -> Option<&Evaluation> {
    evals
        .iter()
        .filter(|e| e.feasible)
        .min_by(|a, b| a.objective.total_cmp(&b.objective))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem(constraints: Vec<Bound>) -> Problem {
        Problem {
            variables: vec![
                Variable {
                    name: "x".into(),
                    lo: -2.0,
                    hi: 2.0,
                    start: 1.5,
                },
                Variable {
                    name: "y".into(),
                    lo: -2.0,
                    hi: 2.0,
                    start: 1.5,
                },
            ],
            constraints,
            max_evals: 500,
            rho_begin: 0.1,
            x_tol: 1e-6,
        }
    }

    /// (x − 0.5)² + (y + 0.3)² subject to x + y ≥ 0.6: the optimum is on the
    /// constraint, at the foot of the perpendicular from the vertex, (0.7, −0.1).
    #[test]
    fn finds_the_constrained_optimum_of_a_paraboloid() {
        let f = |x: &[f64]| -> Result<(f64, Vec<f64>), String> {
            Ok((
                (x[0] - 0.5).powi(2) + (x[1] + 0.3).powi(2),
                vec![x[0] + x[1]],
            ))
        };
        let out = minimize(&problem(vec![Bound::AtLeast(0.6)]), f).unwrap();
        let b = out.best.unwrap();
        assert!(
            (b.x[0] - 0.7).abs() < 1e-3 && (b.x[1] + 0.1).abs() < 1e-3,
            "{:?}",
            b.x
        );
        assert!(b.constraints[0] >= 0.6);
        // Unconstrained, the optimum is the paraboloid's vertex; the bounds hold.
        let free = |x: &[f64]| f(x).map(|(v, _)| (v, vec![]));
        let out = minimize(&problem(vec![]), free).unwrap();
        let b = out.best.unwrap();
        assert!(
            (b.x[0] - 0.5).abs() < 1e-3 && (b.x[1] + 0.3).abs() < 1e-3,
            "{:?}",
            b.x
        );
        // The path starts at the start and records each point once.
        assert_eq!(out.path[0].x, vec![1.5, 1.5]);
        // And the dense grid's best is no better than the optimum.
        let g = grid(&problem(vec![Bound::AtLeast(0.6)]), 41, f).unwrap();
        let gb = best_feasible(&g).unwrap();
        let ob = minimize(&problem(vec![Bound::AtLeast(0.6)]), f)
            .unwrap()
            .best
            .unwrap();
        assert!(
            ob.objective <= gb.objective + 1e-9,
            "{} vs grid {}",
            ob.objective,
            gb.objective
        );
    }

    /// The observer sees every evaluation of the path, in order, and a stop
    /// ends the search there: no evaluation after it.
    #[test]
    fn an_observer_sees_the_path_and_can_stop_it() {
        let calls = std::cell::Cell::new(0usize);
        let f = |x: &[f64]| -> Result<(f64, Vec<f64>), String> {
            calls.set(calls.get() + 1);
            Ok(((x[0] - 0.5).powi(2) + (x[1] + 0.3).powi(2), vec![]))
        };
        let mut seen = Vec::new();
        let full = minimize_observed(&problem(vec![]), f, |e| {
            seen.push(e.x.clone());
            Flow::Continue
        })
        .unwrap();
        assert!(!full.cancelled);
        assert_eq!(
            seen,
            full.path.iter().map(|e| e.x.clone()).collect::<Vec<_>>()
        );
        calls.set(0);
        let mut n = 0;
        let cut = minimize_observed(&problem(vec![]), f, |_| {
            n += 1;
            if n == 5 {
                Flow::Stop
            } else {
                Flow::Continue
            }
        })
        .unwrap();
        assert!(cut.cancelled);
        assert_eq!(cut.status, "Cancelled");
        assert_eq!(cut.path.len(), 5);
        assert_eq!(calls.get(), 5, "an evaluation after the stop");
        let best = cut.best.unwrap();
        assert!(cut.path.iter().all(|e| e.objective >= best.objective));
    }

    #[test]
    fn failures_are_infeasible_but_not_at_the_start() {
        let f = |x: &[f64]| -> Result<(f64, Vec<f64>), String> {
            if x[0] < 0.0 {
                Err("no".into())
            } else {
                Ok((x[0] * x[0] + x[1] * x[1], vec![]))
            }
        };
        let out = minimize(&problem(vec![]), f).unwrap();
        let b = out.best.unwrap();
        assert!(b.x[0] >= 0.0 && b.objective < 1e-4, "{:?}", b);
        let mut p = problem(vec![]);
        p.variables[0].start = -1.0;
        assert!(matches!(
            minimize(&p, f),
            Err(OptimizeError::StartFailed(_))
        ));
        p.variables[0].start = 3.0;
        assert!(matches!(
            minimize(&p, f),
            Err(OptimizeError::StartOutside { .. })
        ));
        p.variables[0].lo = 1.0;
        p.variables[0].hi = 1.0;
        assert!(matches!(
            minimize(&p, f),
            Err(OptimizeError::BadBounds { .. })
        ));
    }
}
