//! Fixed-step classical Runge–Kutta 4.
//!
//! Part of `anacomp-ode`, the numerical integrator under the engine's run loop (below
//! `anacomp-run`). The engine uses it when a run asks for a fixed time step, and the tests use
//! it with a tiny step as a reference for the adaptive solver.

use crate::stepper::{hermite, EventState, Stepper, Stop};
use crate::{Stats, StepError, System};

/// Classical 4-stage, 4th-order Runge–Kutta with a caller-chosen step.
///
/// All stage buffers are allocated in [`Rk4::new`]; [`Rk4::step`] never allocates.
#[derive(Debug, Clone)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4 {
    /// A solver for systems with `dim` state variables.
    pub fn new(dim: usize) -> Self {
        Self {
            k1: vec![0.0; dim],
            k2: vec![0.0; dim],
            k3: vec![0.0; dim],
            k4: vec![0.0; dim],
            tmp: vec![0.0; dim],
        }
    }

    /// Number of state variables this solver was built for.
    pub fn dim(&self) -> usize {
        self.k1.len()
    }

    /// Advance `y` from `t` to `t + h` in place.
    ///
    /// Returns the error of the first failing `rhs` call; `y` is only written after all four
    /// stages succeeded, so on error it still holds the state at `t` and the caller can retry
    /// or report it.
    ///
    /// # Panics
    /// If `y.len()` or `sys.dim()` differs from [`Rk4::dim`].
    pub fn step<S: System>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
    ) -> Result<(), S::Error> {
        let n = self.dim();
        assert_eq!(
            y.len(),
            n,
            "Rk4::step: state length does not match solver dim"
        );
        assert_eq!(
            sys.dim(),
            n,
            "Rk4::step: system dim does not match solver dim"
        );
        sys.rhs(t, y, &mut self.k1)?;
        self.stages_after_k1(sys, t, y, h)
    }

    /// Like [`Rk4::step`], with the first stage `k1 = f(t, y)` supplied by the
    /// caller. A run loop that evaluates the right-hand side at every step end
    /// anyway (to check outputs) saves one of the four evaluations this way.
    ///
    /// # Panics
    /// If `y.len()`, `k1.len()` or `sys.dim()` differs from [`Rk4::dim`].
    pub fn step_with_k1<S: System>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
        k1: &[f64],
    ) -> Result<(), S::Error> {
        let n = self.dim();
        assert_eq!(
            y.len(),
            n,
            "Rk4::step_with_k1: state length does not match solver dim"
        );
        assert_eq!(
            k1.len(),
            n,
            "Rk4::step_with_k1: k1 length does not match solver dim"
        );
        assert_eq!(
            sys.dim(),
            n,
            "Rk4::step_with_k1: system dim does not match solver dim"
        );
        self.k1.copy_from_slice(k1);
        self.stages_after_k1(sys, t, y, h)
    }

    fn stages_after_k1<S: System>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
    ) -> Result<(), S::Error> {
        let half = 0.5 * h;
        for ((x, &yi), &k) in self.tmp.iter_mut().zip(y.iter()).zip(&self.k1) {
            *x = yi + half * k;
        }
        sys.rhs(t + half, &self.tmp, &mut self.k2)?;
        for ((x, &yi), &k) in self.tmp.iter_mut().zip(y.iter()).zip(&self.k2) {
            *x = yi + half * k;
        }
        sys.rhs(t + half, &self.tmp, &mut self.k3)?;
        for ((x, &yi), &k) in self.tmp.iter_mut().zip(y.iter()).zip(&self.k3) {
            *x = yi + h * k;
        }
        sys.rhs(t + h, &self.tmp, &mut self.k4)?;

        let sixth = h / 6.0;
        for (i, yi) in y.iter_mut().enumerate() {
            *yi += sixth * (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
        Ok(())
    }
}

/// A fixed step of `dt` from `t` towards `t_limit`: (h, the step's end).
/// The last step is shortened to land on the limit, and a step that ends
/// within rounding of the limit ends on it. Every fixed-step stepper (the
/// run crate's matrix and folded steppers too) steps this way.
pub fn fixed_step(t: f64, dt: f64, t_limit: f64) -> (f64, f64) {
    let h = if t_limit - t < dt * (1.0 + 1e-9) {
        t_limit - t
    } else {
        dt
    };
    let t1 = if (t_limit - (t + h)).abs() < 1e-12 * t_limit.abs().max(1.0) {
        t_limit
    } else {
        t + h
    };
    (h, t1)
}

/// RK4 as a [`Stepper`]: steps of `dt` (shorter to land on a limit), the
/// slope at each step end from [`System::observe`] doubling as the next
/// step's first stage, cubic Hermite interpolation inside a step, and
/// events reached by stepping to them.
#[derive(Debug, Clone)]
pub struct Rk4Stepper {
    rk: Rk4,
    dt: f64,
    t: f64,
    t0: f64,
    y: Vec<f64>,
    y0: Vec<f64>,
    /// The slopes at the step's start (its first stage) and end.
    f0: Vec<f64>,
    f: Vec<f64>,
    events: EventState,
    stats: Stats,
}

impl Rk4Stepper {
    /// A stepper for `dim` states at step `dt` (positive; see [`crate::Solver`]).
    pub fn new(dim: usize, dt: f64) -> Self {
        let v = || vec![0.0; dim];
        Rk4Stepper {
            rk: Rk4::new(dim),
            dt,
            t: 0.0,
            t0: 0.0,
            y: v(),
            y0: v(),
            f0: v(),
            f: v(),
            events: EventState::default(),
            stats: Stats::default(),
        }
    }

    /// One RK4 step of `h` from the step's start into `y`, and the slope at
    /// its end.
    fn step_from_start<S: System>(&mut self, sys: &mut S, h: f64, t1: f64) -> Result<(), S::Error> {
        self.y.copy_from_slice(&self.y0);
        self.rk
            .step_with_k1(sys, self.t0, &mut self.y, h, &self.f0)?;
        sys.observe(t1, &self.y, &mut self.f)
    }
}

impl<S: System> Stepper<S> for Rk4Stepper {
    fn start(&mut self, sys: &mut S, t: f64, y: &[f64]) -> Result<(), StepError<S::Error>> {
        self.t = t;
        self.t0 = t;
        self.y.copy_from_slice(y);
        self.y0.copy_from_slice(y);
        Stepper::<S>::restart(self, sys)
    }

    fn restart(&mut self, sys: &mut S) -> Result<(), StepError<S::Error>> {
        sys.observe(self.t, &self.y, &mut self.f)
            .map_err(StepError::System)?;
        self.f0.copy_from_slice(&self.f);
        self.events.reset(sys, self.t, &self.y)
    }

    fn step(&mut self, sys: &mut S, t_limit: f64) -> Result<Stop, StepError<S::Error>> {
        let t = self.t;
        let (h, t1) = fixed_step(t, self.dt, t_limit);
        self.t0 = t;
        std::mem::swap(&mut self.y0, &mut self.y);
        std::mem::swap(&mut self.f0, &mut self.f);
        if let Err(e) = self.step_from_start(sys, h, t1) {
            std::mem::swap(&mut self.y0, &mut self.y);
            std::mem::swap(&mut self.f0, &mut self.f);
            return Err(StepError::System(e));
        }
        self.t = t1;
        self.stats.accepted += 1;
        self.stats.rhs_evals += 4;
        let mut y1 = std::mem::take(&mut self.y);
        let found = self.events.check(sys, t, t1, &y1, |sys, tc, out| {
            // RK4 steps to the event: the state at tc is an RK4 step from t.
            out.copy_from_slice(&self.y0);
            self.rk
                .step_with_k1(sys, t, out, tc - t, &self.f0)
                .map_err(StepError::System)
        });
        std::mem::swap(&mut self.y, &mut y1);
        match found? {
            Some(e) => {
                self.step_from_start(sys, e.t - t, e.t)
                    .map_err(StepError::System)?;
                self.t = e.t;
                self.stats.rhs_evals += 4;
                Ok(Stop::Event(e))
            }
            None if t1 == t_limit => Ok(Stop::Limit),
            None => Ok(Stop::Step),
        }
    }

    fn interpolate(
        &mut self,
        _sys: &mut S,
        t: f64,
        out: &mut [f64],
    ) -> Result<(), StepError<S::Error>> {
        let (y0, y1, f0, f1) = (&self.y0, &self.y, &self.f0, &self.f);
        hermite(self.t0, self.t, y0, y1, f0, f1, t.max(self.t0), out);
        Ok(())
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
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FnSystem;
    use std::f64::consts::PI;

    fn oscillator() -> FnSystem<impl FnMut(f64, &[f64], &mut [f64])> {
        FnSystem::new(2, |_t, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -y[0];
        })
    }

    /// Error (Euclidean, amplitude 1) after integrating x'' = -x from (1, 0) for ten periods
    /// with RK4 step `dt`, ending on the last whole step.
    fn oscillator_error(dt: f64) -> f64 {
        let mut sys = oscillator();
        let mut rk = Rk4::new(2);
        let n = (20.0 * PI / dt).round() as usize;
        let mut y = [1.0, 0.0];
        for i in 0..n {
            rk.step(&mut sys, i as f64 * dt, &mut y, dt).unwrap();
        }
        let t = n as f64 * dt;
        ((y[0] - t.cos()).powi(2) + (y[1] + t.sin()).powi(2)).sqrt()
    }

    #[test]
    fn step_with_k1_equals_step() {
        let mut a = oscillator();
        let mut rk = Rk4::new(2);
        let mut y1 = [0.3, -0.7];
        let mut y2 = y1;
        rk.step(&mut a, 0.0, &mut y1, 0.1).unwrap();
        let k1 = [y2[1], -y2[0]];
        rk.step_with_k1(&mut a, 0.0, &mut y2, 0.1, &k1).unwrap();
        assert_eq!(
            y1, y2,
            "supplying k1 = f(t, y) must not change the step (bitwise)"
        );
    }

    #[test]
    fn exponential_decay_matches_exp() {
        let mut sys = FnSystem::new(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = -y[0]);
        let mut rk = Rk4::new(1);
        let dt = 0.01;
        let mut y = [1.0];
        for i in 0..500 {
            rk.step(&mut sys, i as f64 * dt, &mut y, dt).unwrap();
            let t = (i + 1) as f64 * dt;
            // Global RK4 error here is ~ t·e^-t·dt^4/120 < 1e-10; 1e-9 leaves margin.
            assert!(
                (y[0] - (-t).exp()).abs() < 1e-9,
                "t={t}: rk4 {} vs exp {} (tol 1e-9)",
                y[0],
                (-t).exp()
            );
        }
    }

    #[test]
    fn oscillator_shows_fourth_order_convergence() {
        let e1 = oscillator_error(0.01);
        let e2 = oscillator_error(0.005);
        let ratio = e1 / e2;
        // A 4th-order method divides the error by 2^4 = 16 when dt halves.
        assert!(
            (14.0..=18.0).contains(&ratio),
            "error ratio {ratio} (e(0.01)={e1:e}, e(0.005)={e2:e}) should be in [14, 18]"
        );
    }

    #[test]
    fn rhs_error_is_propagated_and_state_untouched() {
        #[derive(Debug, PartialEq)]
        struct Overload(f64);
        struct Failing;
        impl System for Failing {
            type Error = Overload;
            fn dim(&self) -> usize {
                1
            }
            fn rhs(&mut self, t: f64, _y: &[f64], dy: &mut [f64]) -> Result<(), Overload> {
                if t > 0.5 {
                    return Err(Overload(t));
                }
                dy[0] = 1.0;
                Ok(())
            }
        }
        let mut rk = Rk4::new(1);
        let mut y = [3.0];
        // Stages at t = 0.4, 0.5, 0.5 succeed; the last one, at t + h = 0.6, fails.
        let err = rk.step(&mut Failing, 0.4, &mut y, 0.2).unwrap_err();
        assert_eq!(
            err,
            Overload(0.4 + 0.2),
            "the failing stage is the one at t + h"
        );
        assert_eq!(
            y,
            [3.0],
            "state must be unchanged after a failed step (exact)"
        );
    }
}
