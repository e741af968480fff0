//! The switching elements between events: their event functions, which the
//! solver watches for sign changes, and the update at an event, when their
//! held outputs flip.
//!
//! A comparator's output (±1, in its slot), a limiter's regime (−1 at its
//! lower bound, 0 between, +1 at its upper, in a slot after the elements')
//! and a track-and-hold's held value change only here, so the right-hand
//! side is smooth inside every step. Each event function is positive while
//! its element stays as it is and crosses zero where it must change:
//!
//! - a comparator, g = out·σ + h (σ its input sum, h its hysteresis);
//! - a limiter, two: g = hi − u between the bounds and u − hi at the upper
//!   one, g = u − lo between them and lo − u at the lower one (u its
//!   unclamped output).
//!
//! An event's update changes the element the solver located and every other
//! one whose g has gone negative, then evaluates again, until none is left:
//! one comparator may drive another. A track-and-hold whose comparator
//! falls keeps its input's value at that instant.

use crate::compile::Program;
use crate::eval::{lin, EvalError};
use crate::Workspace;

impl Program {
    /// How many event functions the switching elements have.
    pub fn n_events(&self) -> usize {
        self.comparators.len() + 2 * self.limiters.len()
    }

    /// Whether the patch has switching elements.
    pub fn has_switches(&self) -> bool {
        self.n_events() > 0
    }

    /// Event function `k` from the values `v` of an evaluation.
    #[inline]
    fn event(&self, v: &[f64], k: usize) -> f64 {
        let nc = self.comparators.len();
        if k < nc {
            let c = &self.comparators[k];
            let sigma = lin(&self.terms[c.start as usize..c.end as usize], v);
            return v[c.slot as usize] * sigma + c.band;
        }
        let l = &self.limiters[(k - nc) / 2];
        let u = lin(&self.terms[l.start as usize..l.end as usize], v);
        let r = v[l.regime as usize];
        match ((k - nc).is_multiple_of(2), r) {
            (true, r) if r > 0.0 => u - l.hi,
            (true, _) => l.hi - u,
            (false, r) if r < 0.0 => l.lo - u,
            (false, _) => u - l.lo,
        }
    }

    /// Changes the element of event function `k`: flips a comparator (a
    /// track-and-hold it drives down keeps its input's present value), or
    /// moves a limiter onto or off the bound.
    fn flip(&self, v: &mut [f64], k: usize) {
        let nc = self.comparators.len();
        if k < nc {
            let s = self.comparators[k].slot;
            if v[s as usize] > 0.0 {
                for th in self.track_holds.iter().filter(|th| th.ctrl == s) {
                    v[th.held as usize] = v[th.src as usize];
                }
            }
            v[s as usize] = -v[s as usize];
            return;
        }
        let l = &self.limiters[(k - nc) / 2];
        let r = &mut v[l.regime as usize];
        *r = match ((k - nc).is_multiple_of(2), *r) {
            (true, r) if r > 0.0 => 0.0,
            (true, _) => 1.0,
            (false, r) if r < 0.0 => 0.0,
            (false, _) => -1.0,
        };
    }

    /// The event functions from values computed by [`Program::eval`].
    pub fn events_of(&self, ws: &Workspace, g: &mut [f64]) {
        for (k, gk) in g.iter_mut().enumerate() {
            *gk = self.event(&ws.values, k);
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
    /// after a jump of the inputs, such as a new noise value): changes the
    /// located element and every one whose event function is negative, until
    /// the switches agree with the state. Leaves `ws` evaluated at `y`.
    /// Returns whether anything changed.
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
            let due: Vec<usize> = (0..self.n_events())
                .filter(|&k| forced == Some(k) || self.event(&ws.values, k) < 0.0)
                .collect();
            forced = None;
            if due.is_empty() {
                return Ok(changed);
            }
            for k in due {
                self.flip(&mut ws.values, k);
            }
            changed = true;
        }
        Err(self.chatter())
    }

    /// The switches' first positions, at the initial state: each comparator
    /// by the sign of its input sum (+1 at zero), each limiter by where its
    /// unclamped output lies, each track-and-hold holding its input. These
    /// may depend on one another. Leaves `ws` evaluated at `y`.
    pub(crate) fn settle_switches(&self, ws: &mut Workspace, y: &[f64]) -> Result<(), EvalError> {
        for _ in 0..=self.n_events() + self.track_holds.len() + 1 {
            self.eval(ws, y)?;
            let v = &mut ws.values;
            let mut changed = false;
            let mut set = |v: &mut [f64], s: u32, x: f64| {
                if v[s as usize].to_bits() != x.to_bits() {
                    v[s as usize] = x;
                    changed = true;
                }
            };
            for c in &self.comparators {
                let sigma = lin(&self.terms[c.start as usize..c.end as usize], v);
                set(v, c.slot, if sigma >= 0.0 { 1.0 } else { -1.0 });
            }
            for l in &self.limiters {
                let u = lin(&self.terms[l.start as usize..l.end as usize], v);
                let r = if u > l.hi {
                    1.0
                } else if u < l.lo {
                    -1.0
                } else {
                    0.0
                };
                set(v, l.regime, r);
            }
            for th in &self.track_holds {
                let x = v[th.src as usize];
                set(v, th.held, x);
            }
            if !changed {
                return Ok(());
            }
        }
        Err(self.chatter())
    }

    /// Evaluates at `y` with every switching element placed by its static
    /// characteristic, as if it had no history: each comparator by the sign
    /// of its input sum (+1 at zero), each limiter clamped where its
    /// unclamped output lies, each track-and-hold tracking. This is what an
    /// equivalent-gain rule (the statistics' linearization) takes as the
    /// element's output at a state, where [`Program::eval`] would keep the
    /// positions the last event left. Leaves `ws` evaluated at `y`.
    pub fn eval_static(&self, ws: &mut Workspace, y: &[f64]) -> Result<(), EvalError> {
        if self.has_switches() || !self.track_holds.is_empty() {
            self.settle_switches(ws, y)
        } else {
            self.eval(ws, y)
        }
    }

    /// Copies the switches' held outputs from one workspace to another.
    pub fn copy_switches(&self, from: &Workspace, to: &mut Workspace) {
        for c in &self.comparators {
            to.values[c.slot as usize] = from.values[c.slot as usize];
        }
        let held = self.n_elements + 1..self.n_values;
        to.values[held.clone()].copy_from_slice(&from.values[held]);
    }

    /// The name of the element whose event function `k` is.
    pub fn event_element(&self, k: usize) -> &str {
        let nc = self.comparators.len();
        let slot = if k < nc {
            self.comparators[k].slot
        } else {
            self.limiters[(k - nc) / 2].out
        };
        &self.names[slot as usize]
    }

    fn chatter(&self) -> EvalError {
        let names = self
            .comparators
            .iter()
            .map(|c| c.slot)
            .chain(self.limiters.iter().map(|l| l.out))
            .map(|s| self.names[s as usize].clone())
            .collect::<Vec<_>>()
            .join(", ");
        EvalError::Chatter { names }
    }
}
