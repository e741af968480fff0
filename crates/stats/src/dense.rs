//! Small dense square matrices for the exact estimator ([`crate::exact`]):
//! row-major buffers of n × n, kept across the work, and the few products
//! it needs. A patch's state count is tens, not thousands, so what a
//! general library spends on packing and fresh allocations is most of the
//! time at this size; these loops are the product itself.
//!
//! Every entry of a product is summed over k in order from 0.0 with one
//! rounded product and one rounded add each (Rust never fuses them), so the
//! bits are the same with SSE2's two-wide registers as with AVX's
//! four-wide ones.

/// `c = a b`, all n × n.
pub(crate) fn matmul(n: usize, a: &[f64], b: &[f64], c: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx") {
        // SAFETY: the processor has AVX, checked just above.
        return unsafe { matmul_avx(n, a, b, c) };
    }
    matmul_body(n, a, b, c)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn matmul_avx(n: usize, a: &[f64], b: &[f64], c: &mut [f64]) {
    matmul_body(n, a, b, c)
}

/// The product in tiles of 4 rows × 8 (then 4, then 1) columns whose
/// sums stay in registers: sixteen independent chains of adds where one
/// row at a time waited on its own stores.
#[inline(always)]
fn matmul_body(n: usize, a: &[f64], b: &[f64], c: &mut [f64]) {
    let (a, b, c) = (&a[..n * n], &b[..n * n], &mut c[..n * n]);
    let mut i = 0;
    while i + 4 <= n {
        columns::<4>(n, a, b, c, i);
        i += 4;
    }
    while i < n {
        columns::<1>(n, a, b, c, i);
        i += 1;
    }
}

#[inline(always)]
fn columns<const R: usize>(n: usize, a: &[f64], b: &[f64], c: &mut [f64], i0: usize) {
    let mut j = 0;
    while j + 8 <= n {
        tile::<R, 8>(n, a, b, c, i0, j);
        j += 8;
    }
    if j + 4 <= n {
        tile::<R, 4>(n, a, b, c, i0, j);
        j += 4;
    }
    while j < n {
        tile::<R, 1>(n, a, b, c, i0, j);
        j += 1;
    }
}

/// `c[i0..i0+R, j0..j0+W] = a[i0..i0+R, :] b[:, j0..j0+W]`, each entry
/// summed over k in order from 0.0.
#[inline(always)]
fn tile<const R: usize, const W: usize>(
    n: usize,
    a: &[f64],
    b: &[f64],
    c: &mut [f64],
    i0: usize,
    j0: usize,
) {
    let mut acc = [[0.0f64; W]; R];
    for k in 0..n {
        let bk: &[f64; W] = b[k * n + j0..k * n + j0 + W].try_into().unwrap();
        for (r, row) in acc.iter_mut().enumerate() {
            let x = a[(i0 + r) * n + k];
            for (s, &y) in row.iter_mut().zip(bk) {
                *s += x * y;
            }
        }
    }
    for (r, row) in acc.iter().enumerate() {
        c[(i0 + r) * n + j0..(i0 + r) * n + j0 + W].copy_from_slice(row);
    }
}

/// `p += t bᵀ` where `bt` holds bᵀ and the sum is known to be symmetric
/// (the doubling P + Φ P Φᵀ): the upper triangle of the product is added
/// and mirrored, so P stays exactly symmetric. `scratch` is n × n.
pub(crate) fn add_symmetric_product(
    n: usize,
    t: &[f64],
    bt: &[f64],
    p: &mut [f64],
    scratch: &mut [f64],
) {
    matmul(n, t, bt, scratch);
    for i in 0..n {
        for j in i..n {
            p[i * n + j] += scratch[i * n + j];
        }
        for j in 0..i {
            p[i * n + j] = p[j * n + i];
        }
    }
}

/// `out = aᵀ`.
pub(crate) fn transpose(n: usize, a: &[f64], out: &mut [f64]) {
    for i in 0..n {
        for j in 0..n {
            out[j * n + i] = a[i * n + j];
        }
    }
}

/// The largest of the 1-norm and the ∞-norm: a bound on both ‖a‖ and
/// ‖aᵀ‖ in the ∞-norm, so on the Lyapunov operator X ↦ aX + Xaᵀ as well
/// (twice it).
pub(crate) fn norm_1_inf(n: usize, a: &[f64]) -> f64 {
    let row = norm_inf(n, a);
    let col = (0..n)
        .map(|j| (0..n).map(|i| a[i * n + j].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    row.max(col)
}

/// The ∞-norm (largest row sum of magnitudes).
pub(crate) fn norm_inf(n: usize, a: &[f64]) -> f64 {
    (0..n)
        .map(|i| a[i * n..(i + 1) * n].iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Powers of two d such that D⁻¹ a D has rows and columns of like size
/// (Parlett and Reinsch's balancing, as LAPACK's dgebal without the
/// permutations): a similarity that rounds nothing, and makes the norm
/// that sets the number of doublings smaller.
pub(crate) fn balance(n: usize, a: &[f64]) -> Vec<f64> {
    let mut d = vec![1.0f64; n];
    let mut m = a.to_vec();
    for _sweep in 0..64 {
        let mut changed = false;
        for i in 0..n {
            let (mut c, mut r) = (0.0f64, 0.0f64);
            for j in 0..n {
                if j != i {
                    c += m[j * n + i].abs();
                    r += m[i * n + j].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0f64;
            let (mut cc, mut rr) = (c, r);
            while cc < rr / 2.0 {
                cc *= 2.0;
                rr /= 2.0;
                f *= 2.0;
            }
            while cc >= rr * 2.0 {
                cc /= 2.0;
                rr *= 2.0;
                f /= 2.0;
            }
            if (cc + rr) < 0.95 * s && (d[i] * f).is_normal() {
                changed = true;
                d[i] *= f;
                // m ← F⁻¹ m F with F = diag(.., f at i, ..): column i × f, row i ÷ f.
                for j in 0..n {
                    m[j * n + i] *= f;
                    m[i * n + j] /= f;
                }
            }
        }
        if !changed {
            break;
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(n: usize, a: &[f64], b: &[f64]) -> Vec<f64> {
        let mut c = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let mut s = 0.0;
                for k in 0..n {
                    s += a[i * n + k] * b[k * n + j];
                }
                c[i * n + j] = s;
            }
        }
        c
    }

    fn some(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n * n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
            })
            .collect()
    }

    #[test]
    fn products_are_the_textbook_sums_bit_for_bit() {
        for n in [1, 2, 3, 5, 12, 17] {
            let (a, b) = (some(n, 1), some(n, 2));
            let mut c = vec![0.0; n * n];
            matmul(n, &a, &b, &mut c);
            assert_eq!(c, naive(n, &a, &b), "n = {n}");
            matmul_body(n, &a, &b, &mut c);
            assert_eq!(c, naive(n, &a, &b), "n = {n}, without AVX");
        }
    }

    #[test]
    fn the_symmetric_product_adds_t_b_transpose_and_stays_symmetric() {
        for n in [1, 4, 12, 13] {
            // t = Φ S with S symmetric, so t Φᵀ is symmetric.
            let phi = some(n, 3);
            let mut s = some(n, 4);
            for i in 0..n {
                for j in 0..i {
                    s[i * n + j] = s[j * n + i];
                }
            }
            let t = naive(n, &phi, &s);
            let mut bt = vec![0.0; n * n];
            transpose(n, &phi, &mut bt);
            let want = naive(n, &t, &bt);
            let mut p = s.clone();
            let mut scratch = vec![0.0; n * n];
            add_symmetric_product(n, &t, &bt, &mut p, &mut scratch);
            for i in 0..n {
                for j in 0..n {
                    assert_eq!(p[i * n + j], p[j * n + i]);
                    // The upper triangle's entry, mirrored.
                    let w = s[i * n + j] + want[i.min(j) * n + i.max(j)];
                    assert!((p[i * n + j] - w).abs() <= 1e-15 * (1.0 + w.abs()));
                }
            }
        }
    }

    #[test]
    fn balancing_is_by_powers_of_two_and_shrinks_a_badly_scaled_norm() {
        // [[1, 1e4], [1e-4, 1]] balances to [[1, 1], [1, 1]] up to powers of two.
        let a = [1.0, 1e4, 1e-4, 1.0];
        let d = balance(2, &a);
        let mut m = a;
        for i in 0..2 {
            for j in 0..2 {
                m[i * 2 + j] *= d[j] / d[i];
            }
            assert_eq!(d[i].log2().fract(), 0.0);
        }
        assert!(norm_1_inf(2, &m) < 4.0, "{m:?}");
    }
}
