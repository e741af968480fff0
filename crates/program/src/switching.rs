//! The switching elements between events: their event functions, which the
//! solver watches for sign changes, and the update at an event, when their
//! held outputs flip.
//!
//! A comparator's output is held in its slot (±1) and changes only here, so
//! the right-hand side is smooth inside every step. Its event function is
//! g = out·σ + h (σ its input sum, h its hysteresis): positive while the
//! output stands, zero where it must flip. An event's update flips the
//! element the solver located and every other one whose g has gone
//! negative, then evaluates again, until none is left to flip: one
//! comparator may drive another.

use crate::compile::Program;
use crate::eval::{lin, EvalError};
use crate::Workspace;

impl Program {
    /// How many event functions the switching elements have.
    pub fn n_events(&self) -> usize {
        self.comparators.len()
    }

    /// Whether the patch has switching elements.
    pub fn has_switches(&self) -> bool {
        self.n_events() > 0
    }

    /// The event functions from values computed by [`Program::eval`].
    pub fn events_of(&self, ws: &Workspace, g: &mut [f64]) {
        let v = &ws.values;
        for (gk, c) in g.iter_mut().zip(&self.comparators) {
            let sigma = lin(&self.terms[c.start as usize..c.end as usize], v);
            *gk = v[c.slot as usize] * sigma + c.band;
        }
    }

    /// The event functions at the state `y`, evaluating into `ws`.
    pub fn event_values(
        &self,
        ws: &mut Workspace,
        y: &[f64],
        g: &mut [f64],
    ) -> Result<(), EvalError> {
        self.eval(ws, y)?;
        self.events_of(ws, g);
        Ok(())
    }

    /// The update at an event located on event function `forced` (None:
    /// after a jump of the inputs, such as a new noise value): flips the
    /// located element and every one whose event function is negative, until
    /// the switches agree with the state. Leaves `ws` evaluated at `y`.
    /// Returns whether anything flipped.
    pub fn switch(
        &self,
        ws: &mut Workspace,
        y: &[f64],
        mut forced: Option<usize>,
    ) -> Result<bool, EvalError> {
        if !self.has_switches() {
            return Ok(false);
        }
        let mut changed = false;
        for _ in 0..=2 * self.n_events() + 1 {
            self.eval(ws, y)?;
            let mut flipped = false;
            for (k, c) in self.comparators.iter().enumerate() {
                let v = &ws.values;
                let sigma = lin(&self.terms[c.start as usize..c.end as usize], v);
                let g = v[c.slot as usize] * sigma + c.band;
                if forced == Some(k) || g < 0.0 {
                    ws.values[c.slot as usize] = -v[c.slot as usize];
                    flipped = true;
                }
            }
            forced = None;
            if !flipped {
                return Ok(changed);
            }
            changed = true;
        }
        Err(self.chatter())
    }

    /// The switches' first positions, at the initial state: each comparator
    /// by the sign of its input sum (+1 at zero), which may depend on other
    /// comparators. Leaves `ws` evaluated at `y`.
    pub(crate) fn settle_switches(&self, ws: &mut Workspace, y: &[f64]) -> Result<(), EvalError> {
        for _ in 0..=self.n_events() + 1 {
            self.eval(ws, y)?;
            let mut changed = false;
            for c in &self.comparators {
                let v = &ws.values;
                let sigma = lin(&self.terms[c.start as usize..c.end as usize], v);
                let out = if sigma >= 0.0 { 1.0 } else { -1.0 };
                if v[c.slot as usize] != out {
                    ws.values[c.slot as usize] = out;
                    changed = true;
                }
            }
            if !changed {
                return Ok(());
            }
        }
        Err(self.chatter())
    }

    /// Copies the switches' held outputs from one workspace to another.
    pub fn copy_switches(&self, from: &Workspace, to: &mut Workspace) {
        for c in &self.comparators {
            to.values[c.slot as usize] = from.values[c.slot as usize];
        }
    }

    fn chatter(&self) -> EvalError {
        let names = self
            .comparators
            .iter()
            .map(|c| self.names[c.slot as usize].clone())
            .collect::<Vec<_>>()
            .join(", ");
        EvalError::Chatter { names }
    }
}
