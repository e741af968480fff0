//! The exact statistics of a time-invariant linear patch: the covariance at
//! t₂ by Van Loan's block matrix exponential, and the weighting function at
//! sample instants by powers of e^{AΔ}. No integration step, so no step
//! error: what is left is rounding, and the estimate says how much.
//!
//! It sits beside [`crate::linear`] (the same extracted model ẋ = Ax + Bu,
//! y = Cx + Du) and serves the `exact` estimator and the operator's console,
//! which needs 3σ within 100 ms of a pot change.

use nalgebra::{DMatrix, DVector};

use crate::linear::LinearModel;
use crate::StatsError;

/// A time-invariant (A, B, C, D), checked once.
pub struct ExactModel {
    a: DMatrix<f64>,
    b: DVector<f64>,
    c: DMatrix<f64>,
}

impl ExactModel {
    /// The model of `linear` if it is time-invariant along the outputs'
    /// paths; `None` if a time base or a function generator of time feeds
    /// them (those keep the integrating estimators).
    pub fn new(linear: &mut LinearModel) -> Result<Option<Self>, StatsError> {
        if linear.time_varying() {
            return Ok(None);
        }
        let (a, b, c, d) = linear.at(0.0)?;
        for (r, dv) in d.iter().enumerate() {
            if dv.abs() > 1e-12 {
                return Err(StatsError::DirectFeedthrough { output: r, d: *dv });
            }
        }
        Ok(Some(ExactModel { a, b, c }))
    }

    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// (Φ, P) over a short interval `h`: Φ = e^{Ah} and
    /// P = ∫₀ʰ e^{Aτ} q B Bᵀ e^{Aᵀτ} dτ, both from one exponential of
    /// [[−A, qBBᵀ], [0, Aᵀ]] h (Van Loan 1978). Only for ‖A‖h small: the
    /// −A block grows like e^{|λ|h}, and over a whole record that would
    /// swamp P in cancellation.
    fn van_loan(&self, q: f64, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.n();
        let mut m = DMatrix::<f64>::zeros(2 * n, 2 * n);
        let qbb = (&self.b * self.b.transpose()) * q;
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = -self.a[(i, j)] * h;
                m[(i, n + j)] = qbb[(i, j)] * h;
                m[(n + i, n + j)] = self.a[(j, i)] * h;
            }
        }
        let e = m.exp();
        let phi = e.view((n, n), (n, n)).transpose();
        let p = &phi * e.view((0, n), (n, n));
        (phi, p)
    }

    /// (Φ, P) at machine time `t`: Van Loan over t/2^k with ‖A‖ t/2^k ≤
    /// 1/2, then k doublings P(2h) = P(h) + Φ(h) P(h) Φ(h)ᵀ, Φ(2h) = Φ(h)²,
    /// which only add positive terms for a stable A. `extra` halves the
    /// first interval that many times more (the rounding check).
    fn phi_and_p(&self, q: f64, t: f64, extra: u32) -> (DMatrix<f64>, DMatrix<f64>) {
        let norm = (0..self.n())
            .map(|i| self.a.row(i).iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let mut k = 0;
        while norm * t / f64::powi(2.0, k as i32) > 0.5 && k < 200 {
            k += 1;
        }
        let k = k + extra;
        let (mut phi, mut p) = self.van_loan(q, t / f64::powi(2.0, k as i32));
        // The doublings in place: three products a doubling into buffers
        // kept across them, not six fresh matrices.
        let n = self.n();
        let (mut phi_p, mut phi_t, mut phi2) = (
            DMatrix::<f64>::zeros(n, n),
            DMatrix::<f64>::zeros(n, n),
            DMatrix::<f64>::zeros(n, n),
        );
        for _ in 0..k {
            phi_p.gemm(1.0, &phi, &p, 0.0);
            phi.transpose_to(&mut phi_t);
            p.gemm(1.0, &phi_p, &phi_t, 1.0);
            phi2.gemm(1.0, &phi, &phi, 0.0);
            std::mem::swap(&mut phi, &mut phi2);
        }
        // P is symmetric; rounding is not: keep the mean of the two halves.
        let p = (&p + p.transpose()) * 0.5;
        (phi, p)
    }

    /// The output covariance diagonal C P(t₂) Cᵀ (machine units²) for
    /// intensity `q` at machine time `t2`, and a rounding estimate of each:
    /// the difference from the same computed with a first interval half as
    /// long (one more doubling, a different Padé argument).
    pub fn mean_square(&self, q: f64, t2: f64) -> (Vec<f64>, Vec<f64>) {
        let (_, p) = self.phi_and_p(q, t2, 0);
        let (_, p2) = self.phi_and_p(q, t2, 1);
        let quad =
            |p: &DMatrix<f64>, r: usize| (self.c.row(r) * p * self.c.row(r).transpose())[(0, 0)];
        let ms: Vec<f64> = (0..self.c.nrows()).map(|r| quad(&p, r)).collect();
        let err = (0..self.c.nrows())
            .map(|r| (quad(&p2, r) - ms[r]).abs())
            .collect();
        (ms, err)
    }

    /// The weighting function of output `r` at τ = 0, Δ, 2Δ, … (machine
    /// time), `samples` values: W(τ) = C e^{Aτ} B, the response at t₂ to an
    /// impulse at t₂ − τ, which is what the adjoint patch traces.
    pub fn weighting(&self, r: usize, delta: f64, samples: usize) -> Vec<f64> {
        let (step, _) = self.phi_and_p(0.0, delta, 0);
        let mut x = self.b.clone();
        let mut out = Vec::with_capacity(samples);
        for _ in 0..samples {
            out.push((self.c.row(r) * &x)[(0, 0)]);
            x = &step * x;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(a: &[f64], b: &[f64], c: &[f64]) -> ExactModel {
        let n = b.len();
        ExactModel {
            a: DMatrix::from_row_slice(n, n, a),
            b: DVector::from_row_slice(b),
            c: DMatrix::from_row_slice(c.len() / n, n, c),
        }
    }

    #[test]
    fn first_order_lag_has_its_closed_form() {
        // ẋ = −a x + u, q white: E x²(t) = q (1 − e^{−2at}) / (2a).
        let a = 1.7;
        let m = model(&[-a], &[1.0], &[1.0]);
        for &t in &[0.01, 0.5, 3.0, 40.0] {
            let (ms, err) = m.mean_square(2.5, t);
            let exact = 2.5 * (1.0 - (-2.0 * a * t).exp()) / (2.0 * a);
            assert!(
                (ms[0] - exact).abs() <= 1e-13 * exact,
                "t {t}: {} vs {exact}",
                ms[0]
            );
            assert!(err[0] <= 1e-12 * exact);
        }
    }

    #[test]
    fn oscillator_matches_its_closed_form_and_weighting_function() {
        // ẍ + 2ζω ẋ + ω² x = u: stationary E x² = q / (4 ζ ω³); W(τ) the
        // impulse response e^{−ζωτ} sin(ω_d τ)/ω_d.
        let (w, z) = (3.0_f64, 0.2_f64);
        let m = model(&[0.0, 1.0, -w * w, -2.0 * z * w], &[0.0, 1.0], &[1.0, 0.0]);
        let (ms, _) = m.mean_square(1.0, 200.0);
        let stationary = 1.0 / (4.0 * z * w.powi(3));
        assert!((ms[0] - stationary).abs() <= 1e-12 * stationary);
        let wd = w * (1.0 - z * z).sqrt();
        let wf = m.weighting(0, 0.01, 500);
        for (k, v) in wf.iter().enumerate() {
            let t = k as f64 * 0.01;
            let h = (-z * w * t).exp() * (wd * t).sin() / wd;
            assert!((v - h).abs() <= 1e-12, "τ {t}: {v} vs {h}");
        }
        // ∫ W² q dτ over a long record is the stationary mean square.
        let sum: f64 = wf.iter().map(|v| v * v).sum::<f64>() * 0.01;
        assert!((sum - 1.0 / (4.0 * z * w.powi(3))).abs() < 1e-3);
    }
}
