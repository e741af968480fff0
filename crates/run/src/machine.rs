//! The patch as the solvers see it: a [`System`] over the compiled program,
//! and what the run loop asks of a stepper besides the ODE interface: to
//! show the overload watch the outputs at the end of its last step
//! ([`Watched`]).

use anacomp_netlist::Mode;
use anacomp_ode::{SolverStepper, Stepper, System};
use anacomp_program::{EvalError, Program, Workspace};

use crate::watch::{Layout, Watch};

/// The compiled patch in a mode, with the workspace its evaluations fill.
pub(crate) struct Machine<'p> {
    pub prog: &'p Program,
    pub ws: Workspace,
    pub mode: Mode,
    /// The state and derivative of the last observation were finite.
    finite: bool,
}

impl<'p> Machine<'p> {
    pub fn new(prog: &'p Program) -> Self {
        Machine {
            prog,
            ws: prog.new_workspace(),
            mode: Mode::Op,
            finite: true,
        }
    }
}

impl System for Machine<'_> {
    type Error = EvalError;

    fn dim(&self) -> usize {
        self.prog.n_states()
    }

    /// The inner stages need only derivatives: the folded linear form when
    /// the patch has one.
    #[inline]
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), EvalError> {
        self.prog.derivs_at(&mut self.ws, self.mode, y, dy)
    }

    /// At a step end every output is evaluated: the overload watch, the
    /// samples and the next step's first stage read them.
    #[inline]
    fn observe(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), EvalError> {
        self.prog.rhs(&mut self.ws, self.mode, y, dy)?;
        self.finite = y.iter().sum::<f64>().is_finite() && dy.iter().sum::<f64>().is_finite();
        Ok(())
    }

    fn n_events(&self) -> usize {
        self.prog.n_events()
    }

    /// The switching elements' event functions. They evaluate into the
    /// machine's workspace: the steppers ask for them at a step end (the
    /// state they have just observed, so the values stay those of the step
    /// end) or inside a step they then cut and observe again.
    fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        self.prog.event_values(&mut self.ws, y, g)
    }
}

/// What the watch found at a step end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Check {
    /// False when the state, its derivative or a watched output is not finite.
    pub finite: bool,
    /// A new overload latched in the step.
    pub latched: bool,
}

/// How a stepper shows the overload watch its step ends.
pub(crate) trait Watched<'p>: Stepper<Machine<'p>> {
    /// The layout of the buffers the stepper keeps its outputs in, or None
    /// when they are the machine's values (every slot, after
    /// [`System::observe`]).
    fn layout(&self, m: &Machine<'p>) -> Option<Layout>;

    /// The watch's check of the last step, from `t0` to `t`.
    fn check(&mut self, m: &Machine<'p>, w: &mut Watch, t0: f64, t: f64) -> Check;

    /// At the end of an OP segment: the last values become the reference of
    /// the watch's next check.
    fn end_segment(&self, m: &Machine<'p>, w: &mut Watch);
}

/// A stage-wise stepper observes the machine at every step end, so the
/// watch reads the machine's values, by slot.
impl<'p> Watched<'p> for SolverStepper {
    fn layout(&self, _m: &Machine<'p>) -> Option<Layout> {
        None
    }

    #[inline]
    fn check(&mut self, m: &Machine<'p>, w: &mut Watch, t0: f64, t: f64) -> Check {
        if !m.finite {
            return Check {
                finite: false,
                latched: false,
            };
        }
        Check {
            finite: true,
            latched: w.check_slots(&m.ws.values, t0, t),
        }
    }

    fn end_segment(&self, _m: &Machine<'p>, _w: &mut Watch) {}
}
