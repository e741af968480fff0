//! `anacomp-ode`: the numerical integrator under the engine's run loop.
//!
//! In the anacomp pipeline (patch → netlist → program → `anacomp-run` → recorder) this crate
//! sits below `anacomp-run`: the engine turns a checked patch into a [`System`] whose state is
//! the outputs of the patch's integrators, and drives one of the solvers here to advance it.
//!
//! Two solvers are provided:
//!
//! * [`Rk4`]: classical fixed-step Runge–Kutta 4, for runs that want a fixed time base
//!   (e.g. a "real-time" clock) or a cheap reference solution.
//! * [`Dopri5`]: adaptive Dormand–Prince 5(4) with FSAL and a 4th-order continuous extension.
//!   It is driven one accepted step at a time ([`Dopri5::step`]) with a hard limit that the step
//!   never crosses, so the engine can stop exactly at output samples, comparator switch times
//!   or the end of the run, and can sample anywhere inside a step ([`Dopri5::interpolate`])
//!   without extra right-hand-side evaluations.
//!
//! All working storage is allocated when a solver is constructed; stepping and interpolating
//! never allocate, which keeps the engine's inner loop predictable.
//!
//! ```
//! use anacomp_ode::{Dopri5, FnSystem, Tolerances};
//!
//! // y' = -y, y(0) = 1
//! let mut sys = FnSystem::new(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = -y[0]);
//! let mut solver = Dopri5::new(1, Tolerances::default());
//! let (mut t, mut y) = (0.0, [1.0]);
//! while t < 1.0 {
//!     solver.step(&mut sys, &mut t, &mut y, 1.0).unwrap();
//! }
//! assert_eq!(t, 1.0);
//! assert!((y[0] - (-1.0f64).exp()).abs() < 1e-6);
//! ```

mod dopri5;
mod rk4;
mod solver;
mod stepper;

pub use dopri5::{Dopri5, Dopri5Stepper, InterpolateError, Stats, StepError, StepInfo, Tolerances};
pub use rk4::{fixed_step, Rk4, Rk4Stepper};
pub use solver::{positive, Settings, Solver, SolverArgs, SolverError, SolverKind, SolverStepper};
pub use stepper::{hermite, locate, Event, EventState, Stepper, Stop};

/// The right-hand side dy/dt = f(t, y).
///
/// `rhs` takes `&mut self` so an implementation can keep scratch buffers or count calls
/// without interior mutability; it must still be a pure function of `(t, y)` between two
/// calls of [`Dopri5::reset`], because the adaptive solver reuses derivatives (FSAL).
pub trait System {
    /// Why an evaluation failed (e.g. a patch element reported an overload).
    type Error;

    /// Number of state variables; must match the solver's `dim`.
    fn dim(&self) -> usize;

    /// Write f(t, y) into `dy`. `y.len() == dy.len() == self.dim()`.
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), Self::Error>;

    /// f(t, y) at a point a [`Stepper`] has reached (a step's end, a start):
    /// where a system that keeps outputs for its caller computes them all,
    /// which `rhs`, called inside steps, may skip. The same derivative.
    fn observe(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), Self::Error> {
        self.rhs(t, y, dy)
    }

    /// How many event (switching) functions the system has; none by default.
    fn n_events(&self) -> usize {
        0
    }

    /// The event functions g(t, y) into `g` (`n_events` of them): an event
    /// happens where one changes sign. The system holds its switches fixed
    /// between events, so `rhs` is smooth inside a step.
    fn events(&mut self, _t: f64, _y: &[f64], _g: &mut [f64]) -> Result<(), Self::Error> {
        Ok(())
    }
}

impl<S: System + ?Sized> System for &mut S {
    type Error = S::Error;

    fn dim(&self) -> usize {
        (**self).dim()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), Self::Error> {
        (**self).rhs(t, y, dy)
    }

    fn observe(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), Self::Error> {
        (**self).observe(t, y, dy)
    }

    fn n_events(&self) -> usize {
        (**self).n_events()
    }

    fn events(&mut self, t: f64, y: &[f64], g: &mut [f64]) -> Result<(), Self::Error> {
        (**self).events(t, y, g)
    }
}

/// A [`System`] built from a closure that cannot fail; handy for tests, benches and
/// small hand-written models.
pub struct FnSystem<F> {
    dim: usize,
    f: F,
}

impl<F: FnMut(f64, &[f64], &mut [f64])> FnSystem<F> {
    /// Wrap `f(t, y, dy)` as a system of dimension `dim`.
    pub fn new(dim: usize, f: F) -> Self {
        Self { dim, f }
    }
}

impl<F: FnMut(f64, &[f64], &mut [f64])> System for FnSystem<F> {
    type Error = std::convert::Infallible;

    fn dim(&self) -> usize {
        self.dim
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), Self::Error> {
        (self.f)(t, y, dy);
        Ok(())
    }
}

#[cfg(test)]
mod alloc_tests {
    //! Checks the "no allocation while stepping" promise with a counting allocator. The counter
    //! is per thread so tests running in parallel do not disturb each other.

    use super::*;
    use std::alloc::{GlobalAlloc, Layout, System as SysAlloc};
    use std::cell::Cell;

    struct Counting;

    thread_local! {
        static ALLOCS: Cell<usize> = const { Cell::new(0) };
    }

    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            // try_with: the thread-local may already be gone while a thread shuts down.
            let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
            unsafe { SysAlloc.alloc(layout) }
        }

        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            unsafe { SysAlloc.dealloc(ptr, layout) }
        }

        unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
            let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
            unsafe { SysAlloc.realloc(ptr, layout, new_size) }
        }
    }

    #[global_allocator]
    static GLOBAL: Counting = Counting;

    fn allocs() -> usize {
        ALLOCS.with(|c| c.get())
    }

    #[test]
    fn stepping_and_interpolating_do_not_allocate() {
        let mut sys = FnSystem::new(2, |_t, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -y[0];
        });
        let mut rk4 = Rk4::new(2);
        let mut dp = Dopri5::new(2, Tolerances::default());
        let mut y = [1.0, 0.0];
        let mut t = 0.0;
        let mut out = [0.0; 2];

        let before = allocs();
        for _ in 0..100 {
            rk4.step(&mut sys, 0.0, &mut y, 0.01).unwrap();
        }
        while t < 5.0 {
            let info = dp.step(&mut sys, &mut t, &mut y, 5.0).unwrap();
            dp.interpolate(info.t_prev + 0.5 * info.h, &mut out)
                .unwrap();
        }
        dp.reset();
        dp.step(&mut sys, &mut t, &mut y, 6.0).unwrap();
        // Exact: any allocation at all in these loops breaks the crate's contract.
        assert_eq!(allocs() - before, 0, "allocations during step/interpolate");
    }

    /// Steps and interpolates to t = 5, restarts, steps once more; the
    /// allocations made meanwhile.
    fn allocations_while_stepping<S: System>(s: &mut SolverStepper, sys: &mut S) -> usize {
        let mut out = [0.0; 2];
        Stepper::<S>::start(s, sys, 0.0, &[1.0, 0.0]).unwrap_or_else(|_| panic!("start"));
        let before = allocs();
        while Stepper::<S>::t(s) < 5.0 {
            Stepper::<S>::step(s, sys, 5.0).unwrap_or_else(|_| panic!("step"));
            let t = 0.5 * (Stepper::<S>::t_prev(s) + Stepper::<S>::t(s));
            Stepper::<S>::interpolate(s, sys, t, &mut out).unwrap_or_else(|_| panic!("dense"));
        }
        Stepper::<S>::restart(s, sys).unwrap_or_else(|_| panic!("restart"));
        Stepper::<S>::step(s, sys, 6.0).unwrap_or_else(|_| panic!("step"));
        allocs() - before
    }

    #[test]
    fn steppers_do_not_allocate_after_start() {
        let mut sys = FnSystem::new(2, |_t, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -y[0];
        });
        for mut s in [
            Solver::rk4(0.01).unwrap().stepper(2),
            Solver::dopri5(1e-8, 1e-10).unwrap().stepper(2),
        ] {
            // Exact, as above.
            assert_eq!(allocations_while_stepping(&mut s, &mut sys), 0);
        }
    }
}
