//! RK4 on a linear time-invariant patch as one matrix product per step
//! ([`anacomp_program::LtiRk4`]), behind the same [`Stepper`] interface as
//! the stage-wise solvers.
//!
//! The product writes into the other of two buffers laid out
//! [y | u | other amplifiers] and the two are swapped, so no vector is
//! copied per step, and the buffers are what the overload watch scans. A
//! step shorter than the matrix's (a segment end or a noise tick off the
//! step grid) takes the four stages instead. The slopes for Hermite
//! interpolation are computed only when a sample falls strictly inside a
//! step.

use anacomp_netlist::Mode;
use anacomp_ode::{fixed_step, hermite, Rk4, Stats, StepError, Stepper, Stop};
use anacomp_program::{EvalError, LtiRk4, Program, Workspace};

use crate::machine::{Check, Machine, Watched};
use crate::watch::{Layout, Watch};

pub(crate) struct LtiStepper {
    l: LtiRk4,
    bufs: [Vec<f64>; 2],
    cur: usize,
    /// The four stages, for short steps.
    rk: Rk4,
    dt: f64,
    t: f64,
    t0: f64,
    /// Hermite data of the last step, filled on demand.
    slopes: bool,
    y0: Vec<f64>,
    y1: Vec<f64>,
    f0: Vec<f64>,
    f1: Vec<f64>,
    stats: Stats,
}

impl LtiStepper {
    pub fn new(l: LtiRk4, dt: f64) -> Self {
        let n = l.n;
        let mut b = vec![0.0; l.buf_len()];
        b[l.u_at()] = 1.0;
        LtiStepper {
            bufs: [b.clone(), b],
            cur: 0,
            rk: Rk4::new(n),
            dt,
            t: 0.0,
            t0: 0.0,
            slopes: false,
            y0: vec![0.0; n],
            y1: vec![0.0; n],
            f0: vec![0.0; n],
            f1: vec![0.0; n],
            stats: Stats::default(),
            l,
        }
    }

    /// New held noise values, into both buffers.
    fn set_inputs(&mut self, prog: &Program, ws: &Workspace) {
        let (u0, u1) = (self.l.u_at(), self.l.u_at() + self.l.wu);
        for b in &mut self.bufs {
            prog.lti_noise(ws, &mut b[u0..u1]);
        }
    }

    /// Writes the amplifier outputs of `ws` into the buffer `b`.
    fn store_outputs(l: &LtiRk4, ws: &Workspace, b: &mut [f64]) {
        l.store_outputs(&ws.values, b);
    }

    /// A step of `h` other than the matrix's: the four stages from `from`,
    /// then every output, into `to`.
    fn short_step(
        &mut self,
        m: &mut Machine,
        h: f64,
        from: usize,
    ) -> Result<(), StepError<EvalError>> {
        let n = self.l.n;
        let to = from ^ 1;
        let y = &mut self.y1;
        y.copy_from_slice(&self.bufs[from][..n]);
        let t = self.t;
        m.prog
            .derivs_at(&mut m.ws, Mode::Op, y, &mut self.f0)
            .map_err(StepError::System)?;
        self.rk
            .step_with_k1(m, t, y, h, &self.f0)
            .map_err(StepError::System)?;
        m.prog.eval(&mut m.ws, y).map_err(StepError::System)?;
        self.bufs[to][..n].copy_from_slice(y);
        Self::store_outputs(&self.l, &m.ws, &mut self.bufs[to]);
        Ok(())
    }
}

impl<'p> Stepper<Machine<'p>> for LtiStepper {
    fn start(
        &mut self,
        m: &mut Machine<'p>,
        t: f64,
        y: &[f64],
    ) -> Result<(), StepError<EvalError>> {
        m.prog.eval(&mut m.ws, y).map_err(StepError::System)?;
        let b = &mut self.bufs[self.cur];
        b[..self.l.n].copy_from_slice(y);
        Self::store_outputs(&self.l, &m.ws, b);
        self.set_inputs(m.prog, &m.ws);
        self.t = t;
        self.t0 = t;
        self.slopes = false;
        Ok(())
    }

    fn restart(&mut self, m: &mut Machine<'p>) -> Result<(), StepError<EvalError>> {
        self.set_inputs(m.prog, &m.ws);
        Ok(())
    }

    #[inline]
    fn step(&mut self, m: &mut Machine<'p>, limit: f64) -> Result<Stop, StepError<EvalError>> {
        let t = self.t;
        let (h, t1) = fixed_step(t, self.dt, limit);
        // A step ending on a noise tick is (k+1)·clock − t: the same step as
        // the matrix's up to the rounding of t itself.
        let tol = 1e-12 * self.l.h + 4.0 * f64::EPSILON * t.abs();
        if (h - self.l.h).abs() <= tol {
            let [b0, b1] = &mut self.bufs;
            let (from, to) = if self.cur == 0 { (b0, b1) } else { (b1, b0) };
            self.l.step(from, to);
        } else {
            self.short_step(m, h, self.cur)?;
        }
        self.cur ^= 1;
        self.t0 = t;
        self.t = t1;
        self.slopes = false;
        self.stats.accepted += 1;
        self.stats.rhs_evals += 4;
        Ok(if self.t == limit {
            Stop::Limit
        } else {
            Stop::Step
        })
    }

    fn interpolate(
        &mut self,
        m: &mut Machine<'p>,
        t: f64,
        out: &mut [f64],
    ) -> Result<(), StepError<EvalError>> {
        if !self.slopes {
            let n = self.l.n;
            self.y0.copy_from_slice(&self.bufs[self.cur ^ 1][..n]);
            self.y1.copy_from_slice(&self.bufs[self.cur][..n]);
            let ws = &mut m.ws;
            m.prog
                .derivs_at(ws, Mode::Op, &self.y0, &mut self.f0)
                .map_err(StepError::System)?;
            m.prog
                .derivs_at(ws, Mode::Op, &self.y1, &mut self.f1)
                .map_err(StepError::System)?;
            self.slopes = true;
        }
        let (y0, y1, f0, f1) = (&self.y0, &self.y1, &self.f0, &self.f1);
        hermite(self.t0, self.t, y0, y1, f0, f1, t.max(self.t0), out);
        Ok(())
    }

    fn t(&self) -> f64 {
        self.t
    }

    fn y(&self) -> &[f64] {
        &self.bufs[self.cur][..self.l.n]
    }

    fn t_prev(&self) -> f64 {
        self.t0
    }

    fn stats(&self) -> Stats {
        self.stats
    }
}

impl<'p> Watched<'p> for LtiStepper {
    /// The states and the amplifiers with rows sit in the buffer; an
    /// inverter of an amplifier is read from its source's place, negated.
    fn layout(&self, m: &Machine<'p>) -> Option<Layout> {
        let l = &self.l;
        let places = [(&l.extra[..], l.extra_at()), (&l.nl[..], l.nl_at())];
        Some(buffer_layout(m.prog, &places, &l.mirrors, l.buf_len()))
    }

    /// An output can only pass the limit by passing its peak, and NaN fails
    /// every comparison: one branch-free scan of the buffer decides whether
    /// the step needs any bookkeeping at all.
    #[inline]
    fn check(&mut self, _m: &Machine<'p>, w: &mut Watch, t0: f64, t: f64) -> Check {
        check_buffers(
            w,
            &self.bufs[self.cur ^ 1],
            &self.bufs[self.cur],
            self.l.n,
            t0,
            t,
        )
    }

    fn end_segment(&self, _m: &Machine<'p>, w: &mut Watch) {
        w.sync_prev(&self.bufs[self.cur]);
    }
}

/// The watch's layout of a buffer of `len` values that starts with the
/// states: each run of `places` is slots placed side by side from a
/// position, and an inverter of a placed amplifier is read at its source's
/// place, negated.
pub(crate) fn buffer_layout(
    prog: &Program,
    places: &[(&[u32], usize)],
    mirrors: &[(u32, u32)],
    len: usize,
) -> Layout {
    let mut at = vec![usize::MAX; prog.n_slots() + 1];
    for (k, s) in prog.state_slots().enumerate() {
        at[s as usize] = k;
    }
    for &(slots, start) in places {
        for (j, &s) in slots.iter().enumerate() {
            at[s as usize] = start + j;
        }
    }
    // The mirror of each slot, by slot: a search of the list per amplifier
    // would be quadratic in the patch's size.
    let mut mirror_of = vec![None; prog.n_slots() + 1];
    for &(m, src) in mirrors {
        mirror_of[m as usize] = Some(src);
    }
    let slots = prog.amplifier_slots();
    let mut sign = vec![1.0; slots.len()];
    let mut pos = Vec::with_capacity(slots.len());
    for (i, &s) in slots.iter().enumerate() {
        match mirror_of[s as usize] {
            Some(src) => {
                pos.push(at[src as usize]);
                sign[i] = -1.0;
            }
            None => pos.push(at[s as usize]),
        }
    }
    Layout { len, pos, sign }
}

/// An output can only pass the limit by passing its peak, and NaN fails
/// every comparison: one branch-free scan of the buffer decides whether
/// the step needs any bookkeeping at all. Only a state that is not finite
/// ends the run (its first `n` values); another amplifier's is kept by the
/// watch and reported when the run ends, as on the stage-wise path.
#[inline]
pub(crate) fn check_buffers(
    w: &mut Watch,
    prev: &[f64],
    now: &[f64],
    n: usize,
    t0: f64,
    t: f64,
) -> Check {
    if !w.grew(now) {
        return Check {
            finite: true,
            latched: false,
        };
    }
    if !now[..n].iter().all(|v| v.is_finite()) {
        return Check {
            finite: false,
            latched: false,
        };
    }
    Check {
        finite: true,
        latched: w.update(prev, now, t0, t),
    }
}
