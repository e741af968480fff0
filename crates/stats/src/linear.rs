//! The linear time-varying state-space model of a compiled patch, and the
//! Lyapunov equation for its covariance.
//!
//! For a patch that is linear in its integrator outputs and its input (its
//! multipliers scale signals by coefficients from time bases and function
//! generators), the derivatives are affine in the state for a fixed time, so
//! unit perturbations of the state and the input give A(t), B(t), C(t),
//! D(t) exactly (up to rounding): no symbolic manipulation is needed.

use anacomp_netlist::{ElementKind, Mode, Netlist};
use anacomp_program::{Program, StateKind, Workspace};
use nalgebra::{DMatrix, DVector};

use crate::nonlinear::first_nonlinear;
use crate::StatsError;

/// (A, B, C, D) of ẋ = A x + B u, y = C x + D u at one instant.
pub type StateSpace = (DMatrix<f64>, DVector<f64>, DMatrix<f64>, DVector<f64>);

/// (A, B, C, D, f₀, y₀) of ẋ = A x + B u + f₀, y = C x + D u + y₀.
pub type AffineStateSpace = (
    DMatrix<f64>,
    DVector<f64>,
    DMatrix<f64>,
    DVector<f64>,
    DVector<f64>,
    DVector<f64>,
);

/// ẋ = A(t) x + B(t) u, y = C(t) x + D(t) u, in machine units and machine time,
/// over the integrators of the patch (time bases are the clock, not states).
pub struct LinearModel {
    prog: Program,
    /// Integrator state indices in the program's state vector.
    pub states: Vec<usize>,
    clocks: Vec<(usize, f64, f64)>,
    /// Every noise generator's slot: all but the input are held at zero.
    noises: Vec<usize>,
    input_slot: usize,
    output_slots: Vec<usize>,
    /// Perturbation: 1 MU one-sided (exact for a linear patch), or a small
    /// central difference for the tangent linearization of a nonlinear one.
    step: Option<f64>,
    ws: Workspace,
    /// A time base lies on the outputs' paths: A(t), B(t), C(t) may change.
    time_varying: bool,
}

impl LinearModel {
    /// The model of a linear patch; a patch with a nonlinear element on the
    /// way from the input to an output is refused, naming it.
    pub fn new(net: &Netlist, input: &str, outputs: &[String]) -> Result<Self, StatsError> {
        Self::build(net, input, outputs, false)
    }

    /// The tangent linearization at rest (x = 0, u = 0) of any patch: the
    /// Jacobian by central differences. For a linear patch it is [`new`](Self::new)'s model.
    pub fn tangent(net: &Netlist, input: &str, outputs: &[String]) -> Result<Self, StatsError> {
        Self::build(net, input, outputs, true)
    }

    fn build(
        net: &Netlist,
        input: &str,
        outputs: &[String],
        tangent: bool,
    ) -> Result<Self, StatsError> {
        let prog = Program::compile(net).map_err(|e| StatsError::Generated(e.to_string()))?;
        let input_slot = net
            .find(input)
            .ok_or_else(|| StatsError::NotFound { name: input.into() })?;
        if net.element(input_slot).kind() != ElementKind::Noise {
            return Err(StatsError::InputNotNoise { name: input.into() });
        }
        let output_ids = outputs
            .iter()
            .map(|o| {
                net.find(o)
                    .ok_or_else(|| StatsError::NotFound { name: o.clone() })
            })
            .collect::<Result<Vec<_>, _>>()?;
        if !tangent {
            if let Some((element, why)) = first_nonlinear(net, input_slot, &output_ids) {
                return Err(StatsError::Nonlinear { element, why });
            }
        }
        let output_slots: Vec<usize> = output_ids.iter().map(|i| i.index()).collect();
        // Only integrators the outputs depend on: the rest (a mean-square
        // circuit downstream, say) may be nonlinear and does not matter.
        let mut needed = vec![false; net.elements.len()];
        let mut stack: Vec<usize> = output_slots.clone();
        while let Some(v) = stack.pop() {
            if std::mem::replace(&mut needed[v], true) {
                continue;
            }
            stack.extend(net.elements[v].part.sources().iter().map(|x| x.index()));
        }
        let slots: Vec<u32> = prog.state_slots().collect();
        let mut states = Vec::new();
        let mut clocks = Vec::new();
        let mut time_varying = false;
        for k in 0..prog.n_states() {
            match prog.state_kind(k) {
                StateKind::Integrator { .. } if needed[slots[k] as usize] => states.push(k),
                StateKind::Integrator { .. } => {}
                StateKind::TimeBase { start, rate } => {
                    time_varying |= needed[slots[k] as usize];
                    clocks.push((k, start, rate));
                }
            }
        }
        let noises = net
            .elements
            .iter()
            .enumerate()
            .filter(|(_, e)| e.kind() == ElementKind::Noise)
            .map(|(i, _)| i)
            .collect();
        let ws = prog.new_workspace();
        Ok(LinearModel {
            prog,
            states,
            clocks,
            noises,
            input_slot: input_slot.index(),
            output_slots,
            // Small enough that a kink at rest (α|α|: an O(h) error) stays below 1e-8, large
            // enough that rounding does too.
            step: tangent.then_some(1e-8),
            ws,
            time_varying,
        })
    }

    pub fn n(&self) -> usize {
        self.states.len()
    }

    /// Whether a time base feeds the outputs, so the model depends on t.
    /// Everything else in a linear patch is constant in time.
    pub fn time_varying(&self) -> bool {
        self.time_varying
    }

    /// True when no time base drives the patch: A, B, C, D are constant.
    pub fn is_time_invariant(&self) -> bool {
        self.clocks.is_empty()
    }

    /// (A, B, C, D) at machine time `t`.
    pub fn at(&mut self, t: f64) -> Result<StateSpace, StatsError> {
        let (a, b, c, d, _, _) = self.at_affine(t, &[])?;
        Ok((a, b, c, d))
    }

    /// (A, B, C, D, f₀, y₀) at machine time `t`, with the values of some
    /// noise slots set (`overrides`: the carriers of statistical
    /// linearization's equivalent gains).
    pub fn at_affine(
        &mut self,
        t: f64,
        overrides: &[(usize, f64)],
    ) -> Result<AffineStateSpace, StatsError> {
        let n = self.n();
        let ns = self.prog.n_states();
        let mut y = vec![0.0; ns];
        for &(k, start, rate) in &self.clocks {
            y[k] = start + rate * t;
        }
        let no = self.output_slots.len();
        let mut dy0 = vec![0.0; ns];
        let mut dy = vec![0.0; ns];
        let mut dyb = vec![0.0; ns];
        let eval =
            |me: &mut Self, y: &[f64], u: f64, dy: &mut [f64]| -> Result<Vec<f64>, StatsError> {
                // Other noise generators are held at zero: the model is the map from this input.
                for &i in &me.noises {
                    me.ws.values[i] = 0.0;
                }
                for &(i, v) in overrides {
                    me.ws.values[i] = v;
                }
                me.ws.values[me.input_slot] = u;
                // Switching elements by their static characteristic: a
                // comparator of a time base is where the time puts it, a
                // limiter clamps (plain evaluation keeps the last event's positions).
                me.prog
                    .eval_static(&mut me.ws, y)
                    .map_err(|e| StatsError::Generated(e.to_string()))?;
                me.prog.derivs(&me.ws, Mode::Op, dy);
                Ok(me.output_slots.iter().map(|&s| me.ws.values[s]).collect())
            };
        let out0 = eval(self, &y, 0.0, &mut dy0)?;
        let mut a = DMatrix::zeros(n, n);
        let mut c = DMatrix::zeros(no, n);
        let (b, d) = match self.step {
            None => {
                for (j, &kj) in self.states.clone().iter().enumerate() {
                    y[kj] = 1.0;
                    let out = eval(self, &y, 0.0, &mut dy)?;
                    y[kj] = 0.0;
                    for (i, &ki) in self.states.iter().enumerate() {
                        a[(i, j)] = dy[ki] - dy0[ki];
                    }
                    for r in 0..no {
                        c[(r, j)] = out[r] - out0[r];
                    }
                }
                let out = eval(self, &y, 1.0, &mut dy)?;
                (
                    DVector::from_iterator(n, self.states.iter().map(|&k| dy[k] - dy0[k])),
                    DVector::from_iterator(no, (0..no).map(|r| out[r] - out0[r])),
                )
            }
            Some(h) => {
                for (j, &kj) in self.states.clone().iter().enumerate() {
                    y[kj] = h;
                    let up = eval(self, &y, 0.0, &mut dy)?;
                    y[kj] = -h;
                    let down = eval(self, &y, 0.0, &mut dyb)?;
                    y[kj] = 0.0;
                    for (i, &ki) in self.states.iter().enumerate() {
                        a[(i, j)] = (dy[ki] - dyb[ki]) / (2.0 * h);
                    }
                    for r in 0..no {
                        c[(r, j)] = (up[r] - down[r]) / (2.0 * h);
                    }
                }
                let up = eval(self, &y, h, &mut dy)?;
                let down = eval(self, &y, -h, &mut dyb)?;
                (
                    DVector::from_iterator(
                        n,
                        self.states.iter().map(|&k| (dy[k] - dyb[k]) / (2.0 * h)),
                    ),
                    DVector::from_iterator(no, (0..no).map(|r| (up[r] - down[r]) / (2.0 * h))),
                )
            }
        };
        let f0 = DVector::from_iterator(n, self.states.iter().map(|&k| dy0[k]));
        let y0 = DVector::from_vec(out0);
        Ok((a, b, c, d, f0, y0))
    }
}

/// Integrates dP/dt = A P + P Aᵀ + q B Bᵀ from P(0) = 0 to machine time `t2`
/// with RK4 at step `dt`, and returns the output covariance diagonal
/// C P Cᵀ (machine units²) for each output.
pub fn lyapunov(model: &mut LinearModel, q: f64, t2: f64, dt: f64) -> Result<Vec<f64>, StatsError> {
    Ok(lyapunov_along(model, q, &[t2], dt)?.remove(0))
}

/// [`lyapunov`] read at every machine time of `times` (ascending, ≥ 0) in one
/// integration: each stretch between two times is cut into RK4 steps of at
/// most `dt`, so every time is a step end. One row of C P Cᵀ per time.
pub fn lyapunov_along(
    model: &mut LinearModel,
    q: f64,
    times: &[f64],
    dt: f64,
) -> Result<Vec<Vec<f64>>, StatsError> {
    let n = model.n();
    let mut p = DMatrix::<f64>::zeros(n, n);
    // Without a clock the coefficients are constant: extract them once.
    let fixed = if model.is_time_invariant() {
        let (a, b, _, _) = model.at(0.0)?;
        let bb = (&b * b.transpose()) * q;
        Some((a, bb))
    } else {
        None
    };
    let f =
        |t: f64, p: &DMatrix<f64>, model: &mut LinearModel| -> Result<DMatrix<f64>, StatsError> {
            if let Some((a, bb)) = &fixed {
                let ap = a * p;
                return Ok(&ap + ap.transpose() + bb);
            }
            let (a, b, _, _) = model.at(t)?;
            let ap = &a * p;
            Ok(&ap + ap.transpose() + (&b * b.transpose()) * q)
        };
    let mut rows = Vec::with_capacity(times.len());
    let mut t0 = 0.0;
    for &t1 in times {
        let span = (t1 - t0).max(0.0);
        // Rounding of span/dt (10/0.001 = 10000.000000000002) must not add a step.
        let steps = (span / dt - 1e-9).ceil().max(1.0) as usize;
        let h = span / steps as f64;
        if span > 0.0 {
            for k in 0..steps {
                let t = t0 + k as f64 * h;
                let k1 = f(t, &p, model)?;
                let k2 = f(t + h / 2.0, &(&p + &k1 * (h / 2.0)), model)?;
                let k3 = f(t + h / 2.0, &(&p + &k2 * (h / 2.0)), model)?;
                let k4 = f(t + h, &(&p + &k3 * h), model)?;
                p += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            }
            t0 = t1;
        }
        let (_, _, c, d) = model.at(t1)?;
        for (r, dv) in d.iter().enumerate() {
            if dv.abs() > 1e-12 {
                return Err(StatsError::DirectFeedthrough { output: r, d: *dv });
            }
        }
        rows.push(
            (0..c.nrows())
                .map(|r| (c.row(r) * &p * c.row(r).transpose())[(0, 0)])
                .collect(),
        );
    }
    Ok(rows)
}

/// The largest real part of the roots (eigenvalues of A) of the model from
/// `input` to `outputs` at machine time 0, s⁻¹ of machine time: below zero
/// when the patch is stable. A nonlinear patch is taken at its tangent
/// linearization at rest. Roots at zero (|λ| < 1e-9, a pure integration such
/// as the Press filter's ∫i, which its zero cancels at the outputs) are not
/// counted: their real part is rounding.
pub fn slowest_root(net: &Netlist, input: &str, outputs: &[String]) -> Result<f64, StatsError> {
    let mut m = LinearModel::tangent(net, input, outputs)?;
    let (a, _, _, _) = m.at(0.0)?;
    Ok(a.complex_eigenvalues()
        .iter()
        .filter(|z| z.norm() >= 1e-9)
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max))
}
