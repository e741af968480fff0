//! RK4 on the folded form of a nonlinear patch
//! ([`anacomp_program::FoldedRk4`]) behind the same [`Stepper`] interface as
//! the stage-wise solvers.
//!
//! Like the matrix path, it keeps two buffers laid out [y | 1, u | w |
//! other amplifiers] and swaps them, so the overload watch scans a buffer
//! and no state is copied into a workspace. Each buffer keeps the
//! derivatives at its state: the slopes of the next step's first stage and
//! of the Hermite interpolation, with no evaluation of their own.

use anacomp_ode::{fixed_step, hermite, Stats, StepError, Stepper, Stop};
use anacomp_program::{EvalError, FoldedRk4, Program, Workspace};

use crate::machine::{Check, Machine, Watched};
use crate::watch::{Layout, Watch};

pub(crate) struct FoldedStepper {
    f: FoldedRk4,
    bufs: [Vec<f64>; 2],
    /// The derivatives at each buffer's state.
    dys: [Vec<f64>; 2],
    cur: usize,
    /// The stage inputs x and the stage slopes.
    x: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    dt: f64,
    t: f64,
    t0: f64,
    stats: Stats,
}

impl FoldedStepper {
    pub fn new(f: FoldedRk4, dt: f64) -> Self {
        let n = f.n;
        let mut b = vec![0.0; f.buf_len()];
        b[f.u_at()] = 1.0;
        FoldedStepper {
            bufs: [b.clone(), b.clone()],
            dys: [vec![0.0; n], vec![0.0; n]],
            cur: 0,
            x: b[..f.x_len()].to_vec(),
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            dt,
            t: 0.0,
            t0: 0.0,
            stats: Stats::default(),
            f,
        }
    }

    /// The held noise values of `ws` into the current buffer, then its
    /// outputs and derivatives.
    fn refresh(&mut self, prog: &Program, ws: &Workspace) {
        let (f, b) = (&self.f, &mut self.bufs[self.cur]);
        prog.lti_noise(ws, &mut b[f.u_at()..f.u_at() + f.wu]);
        f.fill_nl(b);
        f.outputs(b);
        f.derivs(b, &mut self.dys[self.cur]);
    }
}

impl<'p> Stepper<Machine<'p>> for FoldedStepper {
    fn start(
        &mut self,
        m: &mut Machine<'p>,
        t: f64,
        y: &[f64],
    ) -> Result<(), StepError<EvalError>> {
        self.bufs[self.cur][..self.f.n].copy_from_slice(y);
        self.refresh(m.prog, &m.ws);
        self.t = t;
        self.t0 = t;
        Ok(())
    }

    fn restart(&mut self, m: &mut Machine<'p>) -> Result<(), StepError<EvalError>> {
        self.refresh(m.prog, &m.ws);
        Ok(())
    }

    #[inline]
    fn step(&mut self, _m: &mut Machine<'p>, limit: f64) -> Result<Stop, StepError<EvalError>> {
        let t = self.t;
        let (h, t1) = fixed_step(t, self.dt, limit);
        let f = &self.f;
        let n = f.n;
        let [b0, b1] = &mut self.bufs;
        let (from, to) = if self.cur == 0 { (b0, b1) } else { (b1, b0) };
        let [d0, d1] = &mut self.dys;
        let (k1, dy_to) = if self.cur == 0 { (d0, d1) } else { (d1, d0) };
        let x = &mut self.x[..];
        let (k1, k2, k3, k4) = (
            &k1[..n],
            &mut self.k2[..n],
            &mut self.k3[..n],
            &mut self.k4[..n],
        );
        let y = &from[..n];
        // The inputs [1, u] of the step, into the stage and the new buffer.
        let (u0, u1) = (f.u_at(), f.u_at() + f.wu);
        x[u0..u1].copy_from_slice(&from[u0..u1]);
        to[u0..u1].copy_from_slice(&from[u0..u1]);
        // The same arithmetic as the stage-wise RK4 (anacomp_ode::Rk4), on
        // local slices so that the loops vectorise.
        let stage = |x: &mut [f64], c: f64, k: &[f64]| {
            for ((xi, &yi), &ki) in x[..n].iter_mut().zip(y).zip(k) {
                *xi = yi + c * ki;
            }
        };
        let half = 0.5 * h;
        stage(x, half, k1);
        f.fill_nl(x);
        f.derivs(x, k2);
        stage(x, half, k2);
        f.fill_nl(x);
        f.derivs(x, k3);
        stage(x, h, k3);
        f.fill_nl(x);
        f.derivs(x, k4);
        let sixth = h / 6.0;
        for (i, t) in to[..n].iter_mut().enumerate() {
            *t = y[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        f.fill_nl(to);
        f.outputs(to);
        f.derivs(to, dy_to);
        self.cur ^= 1;
        self.t0 = t;
        self.t = t1;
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
        _m: &mut Machine<'p>,
        t: f64,
        out: &mut [f64],
    ) -> Result<(), StepError<EvalError>> {
        let n = self.f.n;
        let (a, b) = (self.cur ^ 1, self.cur);
        hermite(
            self.t0,
            self.t,
            &self.bufs[a][..n],
            &self.bufs[b][..n],
            &self.dys[a],
            &self.dys[b],
            t.max(self.t0),
            out,
        );
        Ok(())
    }

    fn t(&self) -> f64 {
        self.t
    }

    fn y(&self) -> &[f64] {
        &self.bufs[self.cur][..self.f.n]
    }

    fn t_prev(&self) -> f64 {
        self.t0
    }

    fn stats(&self) -> Stats {
        self.stats
    }
}

impl<'p> Watched<'p> for FoldedStepper {
    /// The states, the ops and the amplifiers with rows sit in the buffer;
    /// an inverter of one of them is read from its place, negated.
    fn layout(&self, m: &Machine<'p>) -> Option<Layout> {
        let f = &self.f;
        let places = [(&f.nl[..], f.nl_at()), (&f.extra[..], f.extra_at())];
        Some(crate::lti::buffer_layout(
            m.prog,
            &places,
            &f.mirrors,
            f.buf_len(),
        ))
    }

    #[inline]
    fn check(&mut self, _m: &Machine<'p>, w: &mut Watch, t0: f64, t: f64) -> Check {
        crate::lti::check_buffers(
            w,
            &self.bufs[self.cur ^ 1],
            &self.bufs[self.cur],
            self.f.n,
            t0,
            t,
        )
    }

    fn end_segment(&self, _m: &Machine<'p>, w: &mut Watch) {
        w.sync_prev(&self.bufs[self.cur]);
    }
}
