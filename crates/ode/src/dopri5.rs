//! Adaptive Dormand–Prince 5(4) with FSAL and Hairer's 4th-order dense output.
//!
//! Part of `anacomp-ode`, the numerical integrator under the engine's run loop (below
//! `anacomp-run`). This is the engine's default solver: the run loop calls [`Dopri5::step`]
//! with the next time it must stop at (an output sample, a scheduled switch, the end of the
//! run), samples recorder channels inside the step with [`Dopri5::interpolate`], and calls
//! [`Dopri5::reset`] when the patch changes mode so no derivative from before the change is
//! reused.

use crate::stepper::{EventState, Stepper, Stop};
use crate::System;

/// Accuracy and step-size limits for [`Dopri5`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance, applied to max(|y_i| before, |y_i| after) of each step.
    pub rtol: f64,
    /// Absolute tolerance; dominates where the state is near zero.
    pub atol: f64,
    /// First step size; `None` picks one with Hairer's heuristic from f(t0, y0).
    pub h_init: Option<f64>,
    /// Largest step magnitude the controller may take.
    pub h_max: f64,
    /// Smallest step magnitude tried before giving up with [`StepError::StepTooSmall`]
    /// (a final step shortened to land on `t_limit` may be smaller).
    pub h_min: f64,
    /// Runaway guard: step attempts (accepted + rejected) allowed since construction or the
    /// last [`Dopri5::reset_stats`].
    pub max_steps: usize,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            h_init: None,
            h_max: f64::INFINITY,
            h_min: 1e-14,
            max_steps: 10_000_000,
        }
    }
}

/// Counters accumulated since construction or the last [`Dopri5::reset_stats`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected step attempts (error too large or non-finite values).
    pub rejected: usize,
    /// Right-hand-side evaluations, including failed ones.
    pub rhs_evals: usize,
}

/// What one successful [`Dopri5::step`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Start of the accepted step; the step ends at the updated `t`.
    pub t_prev: f64,
    /// Signed size of the accepted step.
    pub h: f64,
    /// Attempts rejected inside this call before the step was accepted.
    pub rejected: usize,
}

/// Why [`Dopri5::step`] failed. The solver's `t` and `y` are left at the last accepted state.
#[derive(thiserror::Error, Debug, Clone, PartialEq)]
pub enum StepError<E> {
    /// The right-hand side returned an error.
    #[error("right-hand side failed: {0}")]
    System(E),
    /// The error controller needed a step smaller than `h_min` (or below the resolution of `t`);
    /// typically a singularity or an extremely stiff patch.
    #[error("step size {h:e} too small at t = {t}")]
    StepTooSmall { t: f64, h: f64 },
    /// `max_steps` step attempts were used up.
    #[error("too many steps: {max} step attempts used up at t = {t}")]
    TooManySteps { t: f64, max: usize },
    /// The state or its derivative became NaN or infinite and shrinking the step did not help.
    #[error("non-finite state or derivative at t = {t}")]
    NonFinite { t: f64 },
    /// `t_limit` equals `t` or is NaN, or `t` is not finite: there is no step to take.
    #[error("cannot step from t = {t} towards t_limit = {t_limit}")]
    InvalidLimit { t: f64, t_limit: f64 },
    /// The dense output was asked for outside the last step.
    #[error("dense output: {0}")]
    Interpolate(InterpolateError),
}

/// Why [`Dopri5::interpolate`] failed.
#[derive(thiserror::Error, Debug, Clone, Copy, PartialEq)]
pub enum InterpolateError {
    /// No step has been accepted since construction or the last [`Dopri5::reset`].
    #[error("no accepted step to interpolate in")]
    NoStep,
    /// `t` lies outside the last accepted step.
    #[error("t = {t} is outside the last step [{t_prev}, {t_now}]")]
    OutOfRange { t: f64, t_prev: f64, t_now: f64 },
}

// Dormand–Prince 5(4) tableau (Dormand & Prince 1980; Hairer, Nørsett & Wanner, Table II.5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;

const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
// The 5th-order weights double as the last row of A, which is what makes FSAL work:
// the 7th stage is f(t + h, y_new), i.e. the first stage of the next step.
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;

// Difference between the 5th- and embedded 4th-order weights: the local error estimate.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

// Hairer's continuous extension (DOPRI5 `CONTD5`), 4th order over the whole step.
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
/// Let a step grow by up to 1% to reach `t_limit` rather than leave a sliver for a tiny
/// extra step (the same rule as Hairer's code).
const LAND_STRETCH: f64 = 1.01;

/// Adaptive Dormand–Prince 5(4) solver, stepped one accepted step at a time.
///
/// All stage vectors, the dense-output coefficients and scratch space are allocated in
/// [`Dopri5::new`]; [`Dopri5::step`] and [`Dopri5::interpolate`] never allocate.
#[derive(Debug, Clone)]
pub struct Dopri5 {
    tol: Tolerances,
    /// k1 is f(t_fsal, y_fsal) when `fsal_valid`; k7 becomes the next k1 on acceptance.
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    k5: Vec<f64>,
    k6: Vec<f64>,
    k7: Vec<f64>,
    y_stage: Vec<f64>,
    y_new: Vec<f64>,
    /// The state k1 belongs to. Compared against the caller's `(t, y)` so that a caller who
    /// edits the state between steps gets a fresh derivative instead of a stale one.
    y_fsal: Vec<f64>,
    t_fsal: f64,
    fsal_valid: bool,
    /// Dense output of the last accepted step: y(t_prev + θh) =
    /// c0 + θ(c1 + (1-θ)(c2 + θ(c3 + (1-θ)c4))).
    cont: [Vec<f64>; 5],
    /// End state of the last accepted step, so interpolating at `t_now` is exact.
    y_end: Vec<f64>,
    t_prev: f64,
    t_now: f64,
    /// The end of the last step as the caller sees it: `t_now`, or where an
    /// event cut it ([`Dopri5::truncate`]); the dense output is kept for
    /// `[t_prev, t_cut]`, on the polynomial of the whole step.
    t_cut: f64,
    has_dense: bool,
    /// Step magnitude proposed by the controller for the next attempt.
    h_next: Option<f64>,
    stats: Stats,
}

impl Dopri5 {
    /// A solver for systems with `dim` state variables.
    ///
    /// # Panics
    /// If a tolerance is negative or NaN, both tolerances are zero, `h_max` is not positive,
    /// `h_min` is negative, or `h_init` is not a positive finite number.
    pub fn new(dim: usize, tol: Tolerances) -> Self {
        assert!(
            tol.rtol >= 0.0 && tol.atol >= 0.0 && (tol.rtol > 0.0 || tol.atol > 0.0),
            "Dopri5: tolerances must be non-negative and not both zero (rtol {}, atol {})",
            tol.rtol,
            tol.atol
        );
        assert!(tol.h_max > 0.0, "Dopri5: h_max must be positive");
        assert!(tol.h_min >= 0.0, "Dopri5: h_min must be non-negative");
        if let Some(h) = tol.h_init {
            assert!(
                h.is_finite() && h > 0.0,
                "Dopri5: h_init must be positive and finite"
            );
        }
        let v = || vec![0.0; dim];
        Self {
            tol,
            k1: v(),
            k2: v(),
            k3: v(),
            k4: v(),
            k5: v(),
            k6: v(),
            k7: v(),
            y_stage: v(),
            y_new: v(),
            y_fsal: v(),
            t_fsal: f64::NAN,
            fsal_valid: false,
            cont: [v(), v(), v(), v(), v()],
            y_end: v(),
            t_prev: f64::NAN,
            t_now: f64::NAN,
            t_cut: f64::NAN,
            has_dense: false,
            h_next: None,
            stats: Stats::default(),
        }
    }

    /// Number of state variables this solver was built for.
    pub fn dim(&self) -> usize {
        self.k1.len()
    }

    /// The tolerances the solver was built with.
    pub fn tolerances(&self) -> &Tolerances {
        &self.tol
    }

    /// Forget the FSAL derivative, the dense output and the step-size history.
    ///
    /// Call after a discontinuity in the right-hand side (a comparator flipping, a mode
    /// change): the solver cannot see that f itself changed when t and y did not, and would
    /// otherwise reuse f from before the change and a step size tuned to the old dynamics.
    /// [`Stats`] are kept.
    pub fn reset(&mut self) {
        self.fsal_valid = false;
        self.has_dense = false;
        self.h_next = None;
    }

    /// Zero the [`Stats`], which also restores the full `max_steps` budget.
    pub fn reset_stats(&mut self) {
        self.stats = Stats::default();
    }

    /// `(t_prev, t_now)` of the last accepted step (NaN before the first one);
    /// `t_now` is where [`Dopri5::truncate`] cut it, if it did.
    pub fn last_step(&self) -> (f64, f64) {
        (self.t_prev, self.t_cut)
    }

    /// Ends the last accepted step at `t` inside it, where the state is `y`
    /// (its dense output there): an event was found at `t`. The dense
    /// output stays valid up to `t`; the next step starts afresh from
    /// (`t`, `y`), which the caller passes to [`Dopri5::step`].
    ///
    /// # Panics
    /// If there is no accepted step, `t` is outside it, or `y.len()` differs
    /// from [`Dopri5::dim`].
    pub fn truncate(&mut self, t: f64, y: &[f64]) {
        assert!(self.has_dense, "Dopri5::truncate: no accepted step");
        let (lo, hi) = (self.t_prev.min(self.t_now), self.t_prev.max(self.t_now));
        assert!(t >= lo && t <= hi, "Dopri5::truncate: {t} outside the step");
        self.t_cut = t;
        self.y_end.copy_from_slice(y);
        self.fsal_valid = false;
    }

    /// Counters since construction or the last [`Dopri5::reset_stats`].
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Take one accepted step from `(t, y)` towards `t_limit`, never passing it.
    ///
    /// A step that would cross `t_limit` is shortened to end exactly on it (`*t == t_limit`
    /// afterwards, bit for bit). `t_limit` may lie before `t` to integrate backwards, and may
    /// be infinite for "no limit". On success `t` and `y` hold the new state and the step's
    /// dense output is available through [`Dopri5::interpolate`]; on error they are unchanged.
    ///
    /// # Panics
    /// If `y.len()` or `sys.dim()` differs from [`Dopri5::dim`].
    pub fn step<S: System>(
        &mut self,
        sys: &mut S,
        t: &mut f64,
        y: &mut [f64],
        t_limit: f64,
    ) -> Result<StepInfo, StepError<S::Error>> {
        let n = self.dim();
        assert_eq!(
            y.len(),
            n,
            "Dopri5::step: state length does not match solver dim"
        );
        assert_eq!(
            sys.dim(),
            n,
            "Dopri5::step: system dim does not match solver dim"
        );
        let t0 = *t;
        if !t0.is_finite() || t_limit.is_nan() || t_limit == t0 {
            return Err(StepError::InvalidLimit { t: t0, t_limit });
        }
        let dir = if t_limit > t0 { 1.0 } else { -1.0 };

        if !(self.fsal_valid && self.t_fsal == t0 && self.y_fsal[..] == y[..]) {
            if !all_finite(y) {
                return Err(StepError::NonFinite { t: t0 });
            }
            self.stats.rhs_evals += 1;
            sys.rhs(t0, y, &mut self.k1).map_err(StepError::System)?;
            self.y_fsal.copy_from_slice(y);
            self.t_fsal = t0;
            self.fsal_valid = true;
        }
        // No step size can compensate for a non-finite slope at the start point.
        if !all_finite(&self.k1) {
            return Err(StepError::NonFinite { t: t0 });
        }

        let mut h_abs = match (self.h_next, self.tol.h_init) {
            (Some(h), _) | (None, Some(h)) => h,
            (None, None) => self.initial_step(sys, t0, y, dir, (t_limit - t0).abs())?,
        };
        h_abs = h_abs.min(self.tol.h_max).min(f64::MAX);

        let mut rejected_here = 0;
        let mut last_rejected = false;
        let mut last_non_finite = false;
        loop {
            if self.stats.accepted + self.stats.rejected >= self.tol.max_steps {
                return Err(StepError::TooManySteps {
                    t: t0,
                    max: self.tol.max_steps,
                });
            }
            let remaining = (t_limit - t0).abs();
            let lands = h_abs * LAND_STRETCH >= remaining;
            let h_try = if lands { remaining } else { h_abs };
            if !lands && h_try < self.tol.h_min {
                return Err(if last_non_finite {
                    StepError::NonFinite { t: t0 }
                } else {
                    StepError::StepTooSmall { t: t0, h: h_try }
                });
            }
            let t_new = if lands { t_limit } else { t0 + dir * h_try };
            if !t_new.is_finite() {
                // Only reachable with an infinite t_limit and a huge step: shrink until the
                // end point is representable; nothing was evaluated, so nothing is counted.
                h_abs *= FAC_MIN;
                continue;
            }
            if t_new == t0 {
                return Err(StepError::StepTooSmall { t: t0, h: h_try });
            }
            // Use the representable step so the stages and the end point agree exactly.
            let h = t_new - t0;

            let err = self.attempt(sys, t0, y, h, t_new)?;

            if err.is_nan() {
                // Most likely the step overshot into a region where the patch overflows:
                // shrink hard, and remember why in case we end up below h_min.
                self.stats.rejected += 1;
                rejected_here += 1;
                last_rejected = true;
                last_non_finite = true;
                h_abs = h.abs() * FAC_MIN;
                continue;
            }
            last_non_finite = false;

            if err <= 1.0 {
                self.accept(y, h);
                *t = t_new;
                self.t_prev = t0;
                self.t_now = t_new;
                self.t_cut = t_new;
                self.t_fsal = t_new;
                self.stats.accepted += 1;

                let mut fac = if err == 0.0 {
                    FAC_MAX
                } else {
                    (SAFETY * err.powf(-0.2)).clamp(FAC_MIN, FAC_MAX)
                };
                // Growing right after a rejection tends to provoke another rejection.
                if last_rejected {
                    fac = fac.min(1.0);
                }
                let mut proposal = h.abs() * fac;
                // A step cut short to hit t_limit says nothing against the step the
                // controller wanted; do not let the cut shrink the next one.
                if lands && h.abs() < h_abs {
                    proposal = proposal.max(h_abs);
                }
                self.h_next = Some(proposal.min(self.tol.h_max).min(f64::MAX));
                return Ok(StepInfo {
                    t_prev: t0,
                    h,
                    rejected: rejected_here,
                });
            }

            self.stats.rejected += 1;
            rejected_here += 1;
            last_rejected = true;
            // err > 1 here, so the factor is below SAFETY and the clamp only bounds the shrink.
            h_abs = h.abs() * (SAFETY * err.powf(-0.2)).clamp(FAC_MIN, FAC_MAX);
        }
    }

    /// Evaluate stages 2..7 for a step of size `h` from `(t0, y)` (k1 must hold f(t0, y)),
    /// leaving the candidate state in `y_new`, and return the scaled RMS error estimate
    /// (NaN when the candidate or a stage is not finite).
    fn attempt<S: System>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y: &[f64],
        h: f64,
        t_new: f64,
    ) -> Result<f64, StepError<S::Error>> {
        let k1 = &self.k1;

        for (i, ys) in self.y_stage.iter_mut().enumerate() {
            *ys = y[i] + h * (A21 * k1[i]);
        }
        self.stats.rhs_evals += 1;
        sys.rhs(t0 + C2 * h, &self.y_stage, &mut self.k2)
            .map_err(StepError::System)?;

        let k2 = &self.k2;
        for (i, ys) in self.y_stage.iter_mut().enumerate() {
            *ys = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        self.stats.rhs_evals += 1;
        sys.rhs(t0 + C3 * h, &self.y_stage, &mut self.k3)
            .map_err(StepError::System)?;

        let k3 = &self.k3;
        for (i, ys) in self.y_stage.iter_mut().enumerate() {
            *ys = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        self.stats.rhs_evals += 1;
        sys.rhs(t0 + C4 * h, &self.y_stage, &mut self.k4)
            .map_err(StepError::System)?;

        let k4 = &self.k4;
        for (i, ys) in self.y_stage.iter_mut().enumerate() {
            *ys = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        self.stats.rhs_evals += 1;
        sys.rhs(t0 + C5 * h, &self.y_stage, &mut self.k5)
            .map_err(StepError::System)?;

        let k5 = &self.k5;
        for (i, ys) in self.y_stage.iter_mut().enumerate() {
            *ys = y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        self.stats.rhs_evals += 1;
        // c6 = 1: use t_new so the stage time is the step's end point exactly.
        sys.rhs(t_new, &self.y_stage, &mut self.k6)
            .map_err(StepError::System)?;

        let k6 = &self.k6;
        for (i, yn) in self.y_new.iter_mut().enumerate() {
            *yn = y[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        if !all_finite(&self.y_new) {
            return Ok(f64::NAN);
        }
        self.stats.rhs_evals += 1;
        sys.rhs(t_new, &self.y_new, &mut self.k7)
            .map_err(StepError::System)?;

        let k7 = &self.k7;
        // k7 feeds the next step (FSAL) and the dense output, so it must be finite too.
        if !all_finite(k7) {
            return Ok(f64::NAN);
        }
        if y.is_empty() {
            return Ok(0.0);
        }
        let (atol, rtol) = (self.tol.atol, self.tol.rtol);
        let mut sum = 0.0;
        for i in 0..y.len() {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sc = atol + rtol * y[i].abs().max(self.y_new[i].abs());
            let r = e / sc;
            sum += r * r;
        }
        Ok((sum / y.len() as f64).sqrt())
    }

    /// Commit the candidate in `y_new`: build the dense output, rotate k7 into k1 and
    /// copy the state out.
    fn accept(&mut self, y: &mut [f64], h: f64) {
        let [c0, c1, c2, c3, c4] = &mut self.cont;
        for i in 0..y.len() {
            let ydiff = self.y_new[i] - y[i];
            let bspl = h * self.k1[i] - ydiff;
            c0[i] = y[i];
            c1[i] = ydiff;
            c2[i] = bspl;
            c3[i] = ydiff - h * self.k7[i] - bspl;
            c4[i] = h
                * (D1 * self.k1[i]
                    + D3 * self.k3[i]
                    + D4 * self.k4[i]
                    + D5 * self.k5[i]
                    + D6 * self.k6[i]
                    + D7 * self.k7[i]);
        }
        std::mem::swap(&mut self.k1, &mut self.k7);
        y.copy_from_slice(&self.y_new);
        self.y_fsal.copy_from_slice(&self.y_new);
        self.y_end.copy_from_slice(&self.y_new);
        self.fsal_valid = true;
        self.has_dense = true;
    }

    /// Hairer's starting-step heuristic (HNW I, II.4): make the explicit Euler step's
    /// first- and second-order terms both about 1% of the tolerance scale. Uses k1 = f(t0, y)
    /// and costs one extra rhs evaluation.
    fn initial_step<S: System>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y: &[f64],
        dir: f64,
        remaining: f64,
    ) -> Result<f64, StepError<S::Error>> {
        let n = y.len();
        if n == 0 {
            return Ok(remaining.min(self.tol.h_max));
        }
        let (atol, rtol) = (self.tol.atol, self.tol.rtol);
        let mut d0 = 0.0;
        let mut d1 = 0.0;
        for (&yi, &fi) in y.iter().zip(&self.k1) {
            let sc = atol + rtol * yi.abs();
            d0 += (yi / sc).powi(2);
            d1 += (fi / sc).powi(2);
        }
        let d0 = (d0 / n as f64).sqrt();
        let d1 = (d1 / n as f64).sqrt();
        let mut h0 = if d0 < 1e-10 || d1 < 1e-10 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        // Probing past t_limit could evaluate the patch where the caller never asked for it.
        h0 = h0.min(self.tol.h_max).min(remaining);

        for (i, ys) in self.y_stage.iter_mut().enumerate() {
            *ys = y[i] + dir * h0 * self.k1[i];
        }
        self.stats.rhs_evals += 1;
        sys.rhs(t0 + dir * h0, &self.y_stage, &mut self.k2)
            .map_err(StepError::System)?;
        let mut d2 = 0.0;
        for ((&yi, &f0), &f1) in y.iter().zip(&self.k1).zip(&self.k2) {
            let sc = atol + rtol * yi.abs();
            d2 += ((f1 - f0) / sc).powi(2);
        }
        let d2 = (d2 / n as f64).sqrt() / h0;

        if !d2.is_finite() {
            return Ok(h0);
        }
        let der = d1.max(d2);
        let h1 = if der <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / der).powf(1.0 / 5.0)
        };
        let h = (100.0 * h0).min(h1);
        // A state at a zero crossing (as after an event, where a switch
        // flipped on it) makes d0 vanish and the guess with it; a first step
        // of a few rounding errors would then fall below h_min. Start from
        // the curvature's step, at most 1e-6, instead.
        let h = if h < 1e-10 { h1.min(1e-6) } else { h };
        Ok(h.min(self.tol.h_max))
    }

    /// Dense output at `t` inside the last accepted step, written to `out`.
    ///
    /// `t` may stray outside `[t_prev, t_now]` by a few rounding errors (e.g. a sample time
    /// computed as `t0 + k·dt`); it is then clamped to the step. The end points reproduce the
    /// step's states exactly.
    ///
    /// # Panics
    /// If `out.len()` differs from [`Dopri5::dim`].
    pub fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<(), InterpolateError> {
        assert_eq!(
            out.len(),
            self.dim(),
            "Dopri5::interpolate: output length does not match solver dim"
        );
        if !self.has_dense {
            return Err(InterpolateError::NoStep);
        }
        let (t_prev, t_now) = (self.t_prev, self.t_cut);
        let lo = t_prev.min(t_now);
        let hi = t_prev.max(t_now);
        let slack = 1e-12 * (t_now - t_prev).abs() + 8.0 * f64::EPSILON * lo.abs().max(hi.abs());
        if !(t >= lo - slack && t <= hi + slack) {
            return Err(InterpolateError::OutOfRange { t, t_prev, t_now });
        }
        if t == t_now {
            out.copy_from_slice(&self.y_end);
            return Ok(());
        }
        // θ on the polynomial of the whole step, clamped to the part kept.
        let h = self.t_now - t_prev;
        let theta = ((t - t_prev) / h).clamp(0.0, (t_now - t_prev) / h);
        let theta1 = 1.0 - theta;
        let [c0, c1, c2, c3, c4] = &self.cont;
        for (i, o) in out.iter_mut().enumerate() {
            *o = c0[i] + theta * (c1[i] + theta1 * (c2[i] + theta * (c3[i] + theta1 * c4[i])));
        }
        Ok(())
    }
}

/// Dormand–Prince as a [`Stepper`]: adaptive steps that land exactly on
/// the limit, the dense output inside a step, and events found on the dense
/// output (the step ends at the dense-output state of the crossing).
#[derive(Debug, Clone)]
pub struct Dopri5Stepper {
    dp: Dopri5,
    t: f64,
    t0: f64,
    y: Vec<f64>,
    /// The slope [`System::observe`] returns at a step end (unused by the
    /// method, which keeps its own FSAL stage).
    observed: Vec<f64>,
    events: EventState,
}

impl Dopri5Stepper {
    /// A stepper for `dim` states (see [`Dopri5::new`] for the tolerances).
    pub fn new(dim: usize, tol: Tolerances) -> Self {
        Dopri5Stepper {
            dp: Dopri5::new(dim, tol),
            t: 0.0,
            t0: 0.0,
            y: vec![0.0; dim],
            observed: vec![0.0; dim],
            events: EventState::default(),
        }
    }
}

impl<S: System> Stepper<S> for Dopri5Stepper {
    fn start(&mut self, sys: &mut S, t: f64, y: &[f64]) -> Result<(), StepError<S::Error>> {
        self.t = t;
        self.t0 = t;
        self.y.copy_from_slice(y);
        Stepper::<S>::restart(self, sys)
    }

    fn restart(&mut self, sys: &mut S) -> Result<(), StepError<S::Error>> {
        sys.observe(self.t, &self.y, &mut self.observed)
            .map_err(StepError::System)?;
        self.dp.reset();
        self.events.reset(sys, self.t, &self.y)
    }

    fn step(&mut self, sys: &mut S, t_limit: f64) -> Result<Stop, StepError<S::Error>> {
        let t0 = self.t;
        let mut t = t0;
        self.dp.step(sys, &mut t, &mut self.y, t_limit)?;
        self.t0 = t0;
        self.t = t;
        let dp = &self.dp;
        let found = self.events.check(sys, t0, t, &self.y, |_, tc, out| {
            dp.interpolate(tc, out).map_err(StepError::Interpolate)
        })?;
        let stop = match found {
            Some(e) => {
                self.dp
                    .interpolate(e.t, &mut self.y)
                    .map_err(StepError::Interpolate)?;
                self.dp.truncate(e.t, &self.y);
                self.t = e.t;
                Stop::Event(e)
            }
            None if t == t_limit => Stop::Limit,
            None => Stop::Step,
        };
        sys.observe(self.t, &self.y, &mut self.observed)
            .map_err(StepError::System)?;
        Ok(stop)
    }

    fn interpolate(
        &mut self,
        _sys: &mut S,
        t: f64,
        out: &mut [f64],
    ) -> Result<(), StepError<S::Error>> {
        self.dp.interpolate(t, out).map_err(StepError::Interpolate)
    }

    fn t(&self) -> f64 {
        self.t
    }

    fn y(&self) -> &[f64] {
        &self.y
    }

    fn t_prev(&self) -> f64 {
        self.t0
    }

    fn stats(&self) -> Stats {
        self.dp.stats()
    }
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{FnSystem, Rk4};
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn oscillator() -> FnSystem<impl FnMut(f64, &[f64], &mut [f64])> {
        FnSystem::new(2, |_t, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -y[0];
        })
    }

    fn decay() -> FnSystem<impl FnMut(f64, &[f64], &mut [f64])> {
        FnSystem::new(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = -y[0])
    }

    fn tight() -> Tolerances {
        Tolerances {
            rtol: 1e-10,
            atol: 1e-12,
            ..Tolerances::default()
        }
    }

    /// Exact flow of x'' = -x over time `dt` from state `y` (a rotation).
    fn rotate(y: [f64; 2], dt: f64) -> [f64; 2] {
        let (s, c) = dt.sin_cos();
        [c * y[0] + s * y[1], -s * y[0] + c * y[1]]
    }

    #[test]
    fn exponential_decay_matches_exp() {
        let mut sys = decay();
        let mut dp = Dopri5::new(1, Tolerances::default());
        let (mut t, mut y) = (0.0, [1.0]);
        while t < 5.0 {
            dp.step(&mut sys, &mut t, &mut y, 5.0).unwrap();
            // rtol 1e-6 per step; the global error stays well below 1e-6 · |y| + 1e-8.
            let exact = (-t).exp();
            assert!(
                (y[0] - exact).abs() < 1e-6 * exact + 1e-8,
                "t={t}: {} vs {exact} (tol 1e-6 rel + 1e-8)",
                y[0]
            );
        }
        assert_eq!(t, 5.0);
    }

    #[test]
    fn backward_integration() {
        let mut sys = decay();
        let mut dp = Dopri5::new(1, tight());
        let (mut t, mut y) = (0.0, [1.0]);
        while t > -2.0 {
            let info = dp.step(&mut sys, &mut t, &mut y, -2.0).unwrap();
            assert!(info.h < 0.0, "backward steps have negative h");
        }
        let exact = 2.0f64.exp();
        assert!(
            (y[0] - exact).abs() < 1e-8 * exact,
            "y(-2) = {} vs e^2 = {exact} (tol 1e-8 rel)",
            y[0]
        );
    }

    #[test]
    fn oscillator_ten_periods_tight_tolerance() {
        let mut sys = oscillator();
        let mut dp = Dopri5::new(2, tight());
        let t_end = 20.0 * PI;
        let (mut t, mut y) = (0.0, [1.0, 0.0]);
        while t < t_end {
            dp.step(&mut sys, &mut t, &mut y, t_end).unwrap();
        }
        let err = ((y[0] - t_end.cos()).powi(2) + (y[1] + t_end.sin()).powi(2)).sqrt();
        assert!(
            err < 1e-7,
            "error {err:e} after 10 periods (tol 1e-7 of amplitude 1)"
        );
        let s = dp.stats();
        // FSAL: 6 new evaluations per attempt, plus f(t0) and the initial-step probe.
        assert_eq!(s.rhs_evals, 6 * (s.accepted + s.rejected) + 2, "{s:?}");
    }

    #[test]
    fn dense_output_matches_flow_and_endpoints() {
        let tol = Tolerances {
            rtol: 1e-8,
            atol: 1e-10,
            ..Tolerances::default()
        };
        let mut sys = oscillator();
        let mut dp = Dopri5::new(2, tol);
        let t_end = 4.0 * PI;
        let (mut t, mut y) = (0.0, [1.0, 0.0]);
        let mut out = [0.0; 2];
        let mut max_local = 0.0f64;
        let mut max_global = 0.0f64;
        let mut steps = 0;
        while t < t_end {
            let y_start = y;
            let info = dp.step(&mut sys, &mut t, &mut y, t_end).unwrap();
            steps += 1;
            assert_eq!(dp.last_step(), (info.t_prev, t));

            // End points reproduce the step's states bit for bit.
            dp.interpolate(info.t_prev, &mut out).unwrap();
            assert_eq!(out, y_start, "interpolate(t_prev) (exact)");
            dp.interpolate(t, &mut out).unwrap();
            assert_eq!(out, y, "interpolate(t_now) (exact)");

            for j in 1..20 {
                let s = info.t_prev + info.h * j as f64 / 20.0;
                dp.interpolate(s, &mut out).unwrap();
                // Local: against the exact flow from this step's start.
                let ex = rotate(y_start, s - info.t_prev);
                max_local = max_local.max((out[0] - ex[0]).abs().max((out[1] - ex[1]).abs()));
                // Global: against the analytic solution.
                max_global = max_global.max((out[0] - s.cos()).abs().max((out[1] + s.sin()).abs()));
            }
        }
        assert!(steps > 10, "want several steps to test, got {steps}");
        // ~10x the tolerance scale (rtol·|y| + atol with |y| <= 1).
        let scale = tol.rtol + tol.atol;
        assert!(
            max_local < 10.0 * scale,
            "dense output vs flow from step start: {max_local:e} (tol {:e})",
            10.0 * scale
        );
        assert!(
            max_global < 10.0 * scale,
            "dense output vs cos/sin: {max_global:e} (tol {:e})",
            10.0 * scale
        );

        let (a, b) = dp.last_step();
        assert!(matches!(
            dp.interpolate(b + 0.5 * (b - a), &mut out),
            Err(InterpolateError::OutOfRange { .. })
        ));
        assert!(matches!(
            dp.interpolate(a - 0.5 * (b - a), &mut out),
            Err(InterpolateError::OutOfRange { .. })
        ));
        // A rounding-sized miss is tolerated.
        dp.interpolate(b + 1e-15 * (b - a), &mut out).unwrap();
        assert_eq!(out, y, "clamped to t_now (exact)");
    }

    #[test]
    fn t_limit_is_hit_exactly() {
        let mut sys = oscillator();
        let mut dp = Dopri5::new(2, Tolerances::default());
        let (mut t, mut y) = (0.0, [1.0, 0.0]);
        // Sample times that are not representable sums of step sizes.
        for k in 1..=50 {
            let limit = k as f64 * 0.1 + 1e-3 / 3.0;
            while t < limit {
                let info = dp.step(&mut sys, &mut t, &mut y, limit).unwrap();
                assert!(t <= limit, "stepped past t_limit {limit}: {t}");
                assert_eq!(info.t_prev + info.h, t, "h is the exact step (exact)");
            }
            assert_eq!(t, limit, "landed on t_limit (exact)");
        }
        let here = t;
        assert!(matches!(
            dp.step(&mut sys, &mut t, &mut y, here),
            Err(StepError::InvalidLimit { .. })
        ));
    }

    #[test]
    fn infinite_limit_means_no_limit() {
        let mut sys = decay();
        let mut dp = Dopri5::new(1, Tolerances::default());
        let (mut t, mut y) = (0.0, [1.0]);
        for _ in 0..200 {
            let prev = t;
            dp.step(&mut sys, &mut t, &mut y, f64::INFINITY).unwrap();
            assert!(t.is_finite() && t > prev, "t = {t} after {prev}");
            // Absolute error bound: atol-dominated once y has decayed (tol 1e-7).
            assert!((y[0] - (-t).exp()).abs() < 1e-7, "t={t}: y = {}", y[0]);
        }
    }

    #[test]
    fn reset_after_mode_change() {
        // y' = +1 until a "comparator" flips the slope to -1 at t = 1.
        let mut slope = 1.0;
        let mut dp = Dopri5::new(1, tight());
        let (mut t, mut y) = (0.0, [0.0]);
        {
            let mut sys = FnSystem::new(1, |_t, _y: &[f64], dy: &mut [f64]| dy[0] = slope);
            while t < 1.0 {
                dp.step(&mut sys, &mut t, &mut y, 1.0).unwrap();
            }
        }
        slope = -1.0;
        dp.reset();
        let mut out = [0.0];
        assert_eq!(dp.interpolate(1.0, &mut out), Err(InterpolateError::NoStep));
        let evals_before = dp.stats().rhs_evals;
        let mut sys = FnSystem::new(1, |_t, _y: &[f64], dy: &mut [f64]| dy[0] = slope);
        let info = dp.step(&mut sys, &mut t, &mut y, 3.0).unwrap();
        // After reset: fresh f(t0) + initial-step probe + 6 stages per attempt.
        assert_eq!(
            dp.stats().rhs_evals - evals_before,
            2 + 6 * (1 + info.rejected),
            "reset must re-evaluate f at the start point"
        );
        while t < 3.0 {
            dp.step(&mut sys, &mut t, &mut y, 3.0).unwrap();
        }
        // Piecewise linear, so RK is exact up to rounding.
        assert!((y[0] - (-1.0)).abs() < 1e-12, "y(3) = {} (tol 1e-12)", y[0]);
    }

    #[test]
    fn edited_state_gets_fresh_derivative() {
        let mut sys = decay();
        let mut dp = Dopri5::new(1, tight());
        let (mut t, mut y) = (0.0, [1.0]);
        dp.step(&mut sys, &mut t, &mut y, 1.0).unwrap();
        let t_edit = t;
        // The engine may overwrite a state between steps (e.g. re-loading an initial
        // condition); the cached f(t, y) no longer applies and must not be reused.
        y[0] = 2.0;
        while t < 1.0 {
            dp.step(&mut sys, &mut t, &mut y, 1.0).unwrap();
        }
        let exact = 2.0 * (t_edit - 1.0).exp();
        assert!(
            (y[0] - exact).abs() < 1e-8,
            "y(1) = {} vs {exact} (tol 1e-8)",
            y[0]
        );
    }

    #[test]
    fn blow_up_reports_step_too_small() {
        // y' = y², y(0) = 1: y = 1/(1 - t), singular at t = 1.
        let mut sys = FnSystem::new(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = y[0] * y[0]);
        let mut dp = Dopri5::new(1, Tolerances::default());
        let (mut t, mut y) = (0.0, [1.0]);
        let err = loop {
            match dp.step(&mut sys, &mut t, &mut y, 2.0) {
                // The numerical pole sits where t + 1/y_n vanishes, shifted from t = 1 by the
                // accumulated error (~3e-7 at rtol 1e-6); 1e-5 bounds that shift.
                Ok(_) => assert!(t < 1.0 + 1e-5, "stepped past the singularity to t = {t}"),
                Err(e) => break e,
            }
        };
        match err {
            StepError::StepTooSmall { t: te, h } => {
                assert_eq!(te, t, "error reports the last accepted t (exact)");
                assert!(h < 1e-14, "h = {h:e} should be below h_min 1e-14");
                // Stalls at the numerical pole (tol 1e-5 in t, see above) with y huge.
                assert!((1.0 - te).abs() < 1e-5, "stalled at t = {te}");
                assert!(y[0] > 1e10, "y = {:e} at the stall should be huge", y[0]);
            }
            other => panic!("expected StepTooSmall, got {other:?}"),
        }
        assert!(!err.to_string().is_empty());
    }

    #[test]
    fn non_finite_rhs_is_reported() {
        // Slope 1 until y reaches 0.5, NaN beyond: no step can get past y = 0.5.
        let mut sys = FnSystem::new(1, |_t, y: &[f64], dy: &mut [f64]| {
            dy[0] = if y[0] < 0.5 { 1.0 } else { f64::NAN };
        });
        let mut dp = Dopri5::new(1, Tolerances::default());
        let (mut t, mut y) = (0.0, [0.0]);
        let err = loop {
            if let Err(e) = dp.step(&mut sys, &mut t, &mut y, 1.0) {
                break e;
            }
        };
        assert!(
            matches!(err, StepError::NonFinite { .. }),
            "expected NonFinite, got {err:?}"
        );
        // Stuck just below the NaN region (tol 1e-9).
        assert!(t < 0.5 && 0.5 - t < 1e-9, "stopped at t = {t}");
    }

    #[test]
    fn rhs_error_is_propagated() {
        #[derive(Debug, PartialEq)]
        struct Overload {
            t: f64,
        }
        impl std::fmt::Display for Overload {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "amplifier overload at t = {}", self.t)
            }
        }
        struct Sys;
        impl System for Sys {
            type Error = Overload;
            fn dim(&self) -> usize {
                1
            }
            fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), Overload> {
                if y[0] > 1.0 {
                    return Err(Overload { t });
                }
                dy[0] = 1.0;
                Ok(())
            }
        }
        let mut dp = Dopri5::new(1, Tolerances::default());
        let (mut t, mut y) = (0.0, [0.0]);
        let err = loop {
            match dp.step(&mut Sys, &mut t, &mut y, 10.0) {
                Ok(_) => assert!(y[0] <= 1.0),
                Err(e) => break e,
            }
        };
        let StepError::System(Overload { t: t_fail }) = err else {
            panic!("expected System error, got {err:?}");
        };
        assert!(
            t_fail > t,
            "the failing stage lies inside the attempted step"
        );
        assert!(
            err.to_string().contains("amplifier overload"),
            "Display includes the source: {err}"
        );
    }

    #[test]
    fn max_steps_is_enforced() {
        let tol = Tolerances {
            max_steps: 5,
            h_init: Some(1e-3),
            h_max: 1e-3,
            ..Tolerances::default()
        };
        let mut sys = decay();
        let mut dp = Dopri5::new(1, tol);
        let (mut t, mut y) = (0.0, [1.0]);
        for _ in 0..5 {
            dp.step(&mut sys, &mut t, &mut y, 1.0).unwrap();
        }
        assert!(matches!(
            dp.step(&mut sys, &mut t, &mut y, 1.0),
            Err(StepError::TooManySteps { max: 5, .. })
        ));
        dp.reset_stats();
        dp.step(&mut sys, &mut t, &mut y, 1.0).unwrap();
    }

    /// Stable 2x2 matrix: random entries shifted so every eigenvalue has real part <= -0.1.
    fn stable(a: [f64; 4]) -> [f64; 4] {
        let tr = a[0] + a[3];
        let det = a[0] * a[3] - a[1] * a[2];
        let disc = tr * tr / 4.0 - det;
        let max_re = tr / 2.0 + if disc > 0.0 { disc.sqrt() } else { 0.0 };
        let shift = (max_re + 0.1).max(0.0);
        [a[0] - shift, a[1], a[2], a[3] - shift]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn dopri5_matches_fine_rk4_on_stable_linear_systems(
            a in proptest::array::uniform4(-2.0f64..2.0),
            y0 in proptest::array::uniform2(-1.0f64..1.0),
        ) {
            let m = stable(a);
            let f = move |_t: f64, y: &[f64], dy: &mut [f64]| {
                dy[0] = m[0] * y[0] + m[1] * y[1];
                dy[1] = m[2] * y[0] + m[3] * y[1];
            };
            let t_end = 2.0;

            let mut sys = FnSystem::new(2, f);
            let mut dp = Dopri5::new(2, Tolerances { rtol: 1e-9, atol: 1e-12, ..Tolerances::default() });
            let (mut t, mut y) = (0.0, y0);
            while t < t_end {
                dp.step(&mut sys, &mut t, &mut y, t_end).unwrap();
            }

            // RK4 at dt = 1e-4: error ~ dt^4 ≈ 1e-16 per unit time, far below the 1e-6 bound.
            let mut rk = Rk4::new(2);
            let dt = 1e-4;
            let n = (t_end / dt).round() as usize;
            let mut yr = y0;
            for i in 0..n {
                rk.step(&mut sys, i as f64 * dt, &mut yr, dt).unwrap();
            }
            let err = (y[0] - yr[0]).abs().max((y[1] - yr[1]).abs());
            prop_assert!(err < 1e-6, "Dopri5 {y:?} vs RK4 {yr:?}: {err:e} (tol 1e-6), A = {m:?}");
        }
    }
}
