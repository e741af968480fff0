//! The exact statistics of a time-invariant linear patch: the covariance at
//! t₂ by the series of Van Loan's block matrix exponential over a short
//! interval and doublings, and the weighting function at sample instants by
//! powers of e^{AΔ}. No integration step, so no step
//! error: what is left is rounding, and the estimate says how much.
//!
//! It sits beside [`crate::linear`] (the same extracted model ẋ = Ax + Bu,
//! y = Cx + Du) and serves the `exact` estimator and the operator's console,
//! which needs 3σ within 100 ms of a pot change.

use crate::dense;
use crate::linear::LinearModel;
use crate::StatsError;

/// The bound on ‖A h‖ (the larger of the 1- and ∞-norms, after balancing)
/// for the first interval h = t/2^k: the series below then lose at most a
/// factor e^{1/2} to cancellation, and each term is at most a quarter of
/// the one before.
const THETA: f64 = 0.25;

/// The series are cut where the bound on what is left of them falls below
/// this (relative to Φ, whose norm is at least e^{−1/4}, and to B).
const TAIL: f64 = 1.0 / (1u64 << 56) as f64;

/// A time-invariant (A, B, C, D), checked once, kept balanced: with D the
/// powers of two of [`dense::balance`], `a` = D⁻¹ A D, `b` = D⁻¹ B and the
/// rows of `c` = C D, which leaves every mean square and weighting function
/// as it was and rounds nothing.
pub struct ExactModel {
    n: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<Vec<f64>>,
}

/// Φ and P over an interval, row-major n × n.
struct PhiP {
    phi: Vec<f64>,
    p: Vec<f64>,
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
        let n = a.nrows();
        let a: Vec<f64> = (0..n * n).map(|k| a[(k / n, k % n)]).collect();
        let b: Vec<f64> = b.iter().copied().collect();
        let c: Vec<Vec<f64>> = (0..c.nrows())
            .map(|r| c.row(r).iter().copied().collect())
            .collect();
        Ok(Some(Self::balanced(a, b, c)))
    }

    fn balanced(mut a: Vec<f64>, mut b: Vec<f64>, mut c: Vec<Vec<f64>>) -> Self {
        let n = b.len();
        let d = dense::balance(n, &a);
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] *= d[j] / d[i];
            }
            b[i] /= d[i];
        }
        for row in &mut c {
            for (v, di) in row.iter_mut().zip(&d) {
                *v *= di;
            }
        }
        ExactModel { n, a, b, c }
    }

    pub fn n(&self) -> usize {
        self.n
    }

    /// (Φ, P) over a short interval `h` (‖A h‖ ≤ [`THETA`]) by their
    /// Taylor series, both cut at the same degree J, where the bound
    /// ‖Ah‖ʲ⁺¹/(j+1)! on what is left falls below [`TAIL`]:
    /// - Φ = Σ (Ah)ʲ/j!, by Paterson and Stockmeyer's scheme (the powers up
    ///   to (Ah)ˢ, then Horner in (Ah)ˢ): about 2√J products, not J;
    /// - P = ∫₀ʰ e^{Aτ} q B Bᵀ e^{Aᵀτ} dτ. The input is one noise
    ///   generator, so B is one column and e^{Aτ}B = Σ (τ/h)ʲ gⱼ with
    ///   gⱼ = (Ah)ʲ B / j!, and the integral is P = q h Σᵢⱼ gᵢ gⱼᵀ/(i+j+1):
    ///   J products of A with a vector and two thin ones, no n × n product.
    ///   (This is the top right block of Van Loan's exponential of
    ///   [[−A, qBBᵀ], [0, Aᵀ]] h multiplied out, without forming the −A
    ///   block, whose growth is what limits h there.)
    ///
    /// With `q` = 0 only Φ is computed.
    fn series(&self, q: f64, h: f64) -> PhiP {
        let n = self.n;
        let ah: Vec<f64> = self.a.iter().map(|v| v * h).collect();
        let norm = dense::norm_inf(n, &ah);
        // The degree: the first J with ‖Ah‖^(J+1)/(J+1)! ≤ TAIL.
        let mut degree = 0;
        let mut bound = norm;
        while bound > TAIL && degree < 40 {
            degree += 1;
            bound *= norm / (degree + 1) as f64;
        }
        let phi = paterson_stockmeyer(n, &ah, degree);
        let mut p = vec![0.0; n * n];
        if q != 0.0 {
            // g: (degree + 1) columns of n, column j = (Ah)ʲ B / j!.
            let cols = degree + 1;
            let mut g = vec![0.0; n * cols];
            g[..n].copy_from_slice(&self.b);
            for j in 1..cols {
                let (done, next) = g.split_at_mut(j * n);
                let prev = &done[(j - 1) * n..];
                let inv = 1.0 / j as f64;
                for (r, out) in next[..n].iter_mut().enumerate() {
                    let dot: f64 = ah[r * n..(r + 1) * n]
                        .iter()
                        .zip(prev)
                        .map(|(x, y)| x * y)
                        .sum();
                    *out = dot * inv;
                }
            }
            // m = G H with H the Hilbert matrix 1/(i+j+1); P = q h m Gᵀ.
            let mut m = vec![0.0; n * cols];
            for r in 0..n {
                for j in 0..cols {
                    m[r * cols + j] = (0..cols).map(|i| g[i * n + r] / (i + j + 1) as f64).sum();
                }
            }
            let qh = q * h;
            for r in 0..n {
                for c in r..n {
                    let v: f64 = (0..cols).map(|j| m[r * cols + j] * g[j * n + c]).sum();
                    p[r * n + c] = qh * v;
                    p[c * n + r] = qh * v;
                }
            }
        }
        PhiP { phi, p }
    }

    /// (Φ, P) at machine time `t`: the series over t/2^k with ‖A‖ t/2^k ≤
    /// [`THETA`], then k doublings P(2h) = P(h) + Φ(h) P(h) Φ(h)ᵀ, Φ(2h) =
    /// Φ(h)², which only add positive terms for a stable A. `extra` halves
    /// the first interval that many times more (the rounding check).
    fn phi_and_p(&self, q: f64, t: f64, extra: u32) -> PhiP {
        let n = self.n;
        let norm = dense::norm_1_inf(n, &self.a);
        let mut k = 0;
        while norm * t / f64::powi(2.0, k as i32) > THETA && k < 200 {
            k += 1;
        }
        let k = k + extra;
        let PhiP { mut phi, mut p } = self.series(q, t / f64::powi(2.0, k as i32));
        let mut phi_p = vec![0.0; n * n];
        let mut phi_t = vec![0.0; n * n];
        let mut phi2 = vec![0.0; n * n];
        let mut scratch = vec![0.0; n * n];
        for _ in 0..k {
            if q != 0.0 {
                dense::matmul(n, &phi, &p, &mut phi_p);
                dense::transpose(n, &phi, &mut phi_t);
                dense::add_symmetric_product(n, &phi_p, &phi_t, &mut p, &mut scratch);
            }
            dense::matmul(n, &phi, &phi, &mut phi2);
            std::mem::swap(&mut phi, &mut phi2);
        }
        PhiP { phi, p }
    }

    /// c P cᵀ for one output row.
    fn quad(&self, p: &[f64], r: usize) -> f64 {
        let n = self.n;
        let c = &self.c[r];
        (0..n)
            .map(|i| c[i] * (0..n).map(|j| p[i * n + j] * c[j]).sum::<f64>())
            .sum()
    }

    /// The output covariance diagonal C P(t₂) Cᵀ (machine units²) for
    /// intensity `q` at machine time `t2`, and a rounding estimate of each:
    /// the difference from the same computed with a first interval half as
    /// long (one more doubling, a different series argument).
    pub fn mean_square(&self, q: f64, t2: f64) -> (Vec<f64>, Vec<f64>) {
        let p = self.phi_and_p(q, t2, 0).p;
        let p2 = self.phi_and_p(q, t2, 1).p;
        let ms: Vec<f64> = (0..self.c.len()).map(|r| self.quad(&p, r)).collect();
        let err = (0..self.c.len())
            .map(|r| (self.quad(&p2, r) - ms[r]).abs())
            .collect();
        (ms, err)
    }

    /// [`ExactModel::mean_square`]'s mean squares alone, the same bits,
    /// without the second computation its rounding estimate costs.
    pub fn mean_square_alone(&self, q: f64, t2: f64) -> Vec<f64> {
        let p = self.phi_and_p(q, t2, 0).p;
        (0..self.c.len()).map(|r| self.quad(&p, r)).collect()
    }

    /// The weighting function of output `r` at τ = 0, Δ, 2Δ, … (machine
    /// time), `samples` values: W(τ) = C e^{Aτ} B, the response at t₂ to an
    /// impulse at t₂ − τ, which is what the adjoint patch traces.
    pub fn weighting(&self, r: usize, delta: f64, samples: usize) -> Vec<f64> {
        let n = self.n;
        let step = self.phi_and_p(0.0, delta, 0).phi;
        let mut x = self.b.clone();
        let mut y = vec![0.0; n];
        let c = &self.c[r];
        let mut out = Vec::with_capacity(samples);
        for _ in 0..samples {
            out.push(c.iter().zip(&x).map(|(a, b)| a * b).sum());
            for (i, yi) in y.iter_mut().enumerate() {
                *yi = step[i * n..(i + 1) * n]
                    .iter()
                    .zip(&x)
                    .map(|(a, b)| a * b)
                    .sum();
            }
            std::mem::swap(&mut x, &mut y);
        }
        out
    }
}

/// Σⱼ₌₀..J Xʲ/j! for n × n `x`, by Paterson and Stockmeyer: with s ≈ √J,
/// the powers X², …, Xˢ, then Horner in Xˢ over blocks of s terms, each
/// block a sum of the powers already made (s − 1 + ⌊J/s⌋ products).
fn paterson_stockmeyer(n: usize, x: &[f64], degree: usize) -> Vec<f64> {
    let nn = n * n;
    let s = ((degree as f64).sqrt().ceil() as usize).max(1);
    // powers[k] = Xᵏ for k = 0..=s.
    let mut powers: Vec<Vec<f64>> = Vec::with_capacity(s + 1);
    let mut eye = vec![0.0; nn];
    for i in 0..n {
        eye[i * n + i] = 1.0;
    }
    powers.push(eye);
    powers.push(x.to_vec());
    for k in 2..=s {
        let mut next = vec![0.0; nn];
        dense::matmul(n, &powers[k - 1], x, &mut next);
        powers.push(next);
    }
    // 1/j! for j = 0..=degree.
    let mut coef = vec![1.0f64; degree + 1];
    for j in 1..=degree {
        coef[j] = coef[j - 1] / j as f64;
    }
    // The block of terms j = k s .. k s + s − 1 (those ≤ degree), divided by
    // X^{k s}: Σᵢ coef[k s + i] Xⁱ.
    let block = |k: usize, out: &mut [f64]| {
        out.fill(0.0);
        for (i, power) in powers.iter().enumerate().take(s) {
            let j = k * s + i;
            if j > degree {
                break;
            }
            for (o, p) in out.iter_mut().zip(power) {
                *o += coef[j] * p;
            }
        }
    };
    let blocks = degree / s;
    let mut acc = vec![0.0; nn];
    block(blocks, &mut acc);
    let mut prod = vec![0.0; nn];
    let mut b = vec![0.0; nn];
    for k in (0..blocks).rev() {
        dense::matmul(n, &acc, &powers[s], &mut prod);
        block(k, &mut b);
        for ((a, p), c) in acc.iter_mut().zip(&prod).zip(&b) {
            *a = p + c;
        }
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(a: &[f64], b: &[f64], c: &[f64]) -> ExactModel {
        let n = b.len();
        ExactModel::balanced(
            a.to_vec(),
            b.to_vec(),
            c.chunks(n).map(|r| r.to_vec()).collect(),
        )
    }

    #[test]
    fn paterson_stockmeyer_is_the_taylor_sum() {
        // A 5 × 5 matrix of ∞-norm 1/4, each degree against the sum term by term.
        let n = 5;
        let x: Vec<f64> = (0..n * n)
            .map(|k| ((k * 37 % 11) as f64 - 5.0) / (5.0 * 5.0 * 4.0))
            .collect();
        for degree in [0, 1, 2, 3, 7, 13, 20] {
            let mut want = vec![0.0; n * n];
            let mut term = vec![0.0; n * n];
            for i in 0..n {
                term[i * n + i] = 1.0;
            }
            for j in 0..=degree {
                if j > 0 {
                    let mut next = vec![0.0; n * n];
                    dense::matmul(n, &term, &x, &mut next);
                    term = next.iter().map(|v| v / j as f64).collect();
                }
                for (w, t) in want.iter_mut().zip(&term) {
                    *w += t;
                }
            }
            let got = paterson_stockmeyer(n, &x, degree);
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).abs() <= 1e-15, "degree {degree}: {g} vs {w}");
            }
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
