//! Counter-based Gaussian numbers for the noise generators.
//!
//! Each noise value is a pure function of (seed, tick), so a run is
//! reproducible whatever the integration method or step, and a Monte Carlo
//! sweep gives the same samples however it is split across threads.
//!
//! The values are also the same bits on every machine: Box–Muller's
//! logarithm and cosine are written here in plain IEEE double arithmetic
//! (additions, multiplications, one division and one square root, no fused
//! multiply-add, no C library), and Rust never contracts `a * b + c` into a
//! fused multiply-add, so any x86-64 or aarch64 processor, with or without
//! AVX, computes the same numbers. The platform's `ln` and `cos`, used until
//! December 2026, are not specified to the last bit and differ between C
//! libraries; the values here are within a few units in the last place of
//! what glibc's gave (docs/performance.md, "Monte Carlo, batched").

/// SplitMix64: a well-mixed 64-bit hash; two rounds decorrelate nearby counters.
#[inline(always)]
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[inline(always)]
fn unit_open(bits: u64) -> f64 {
    // 53 random bits v, as (v + 0.5)/2⁵³ ∈ (0, 1]: never 0, so ln() is
    // finite. (The top values, v + 0.5 for v ≥ 2⁵², round to even, so 1
    // itself occurs.) v as a double is v = 2t + b with t = v >> 1 by the 2⁵²
    // trick and b its last bit, then one rounded sum, so the same bits as
    // `(v as f64 + 0.5) / 2⁵³` but with no 64-bit integer conversion, which
    // neither SSE2 nor AVX2 has in vector form.
    const TWO52: f64 = 4_503_599_627_370_496.0;
    let t = f64::from_bits(0x4330_0000_0000_0000 | (bits >> 12)) - TWO52;
    let b = (bits >> 11) & 1;
    // b + 0.5: 0.5 or 1.5.
    let half = f64::from_bits(0x3FE0_0000_0000_0000 | (b.wrapping_neg() & 0x0018_0000_0000_0000));
    (2.0 * t + half) * (1.0 / (1u64 << 53) as f64)
}

/// `x` with its low `CUT` mantissa bits cleared (the sign, the exponent
/// and 52 − `CUT` stored bits kept); x − `high_bits(x)` is exact. Products
/// of such cut numbers are exact when their significant bits add up to 53
/// or fewer: Dekker's exact product, with a mask and a subtraction for
/// each split.
#[inline(always)]
fn high_bits<const CUT: u32>(x: f64) -> f64 {
    f64::from_bits(x.to_bits() & (u64::MAX << CUT))
}

/// 1.5·2⁵²: adding it rounds a number of magnitude < 2⁵¹ to an integer,
/// which its low mantissa bits then hold.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// ln 2 in two parts: `LN2_HI` has 41 significant bits, so k·`LN2_HI` is
/// exact for |k| < 2¹²; `LN2_LO` = ln 2 − `LN2_HI` rounded.
const LN2_HI: f64 = f64::from_bits(0x3FE6_2E42_FEFA_3000);
const LN2_LO: f64 = 2.823_529_056_303_157_7e-13;
/// The bits of √½ rounded: the mantissa is reduced to [√½, √2).
const SQRT_HALF_BITS: u64 = 0x3FE6_A09E_667F_3BCD;
/// ln(1 + f) = 2 atanh s with s = f/(2 + f), = 2s + s·z·P(z), z = s²,
/// P(z) = Σ 2zʲ⁻¹/(2j + 1); |s| ≤ 0.1716, so z ≤ 0.0295. These are the
/// coefficients of P's Chebyshev fit on [0, 0.0295] (mpmath's `chebyfit`,
/// 120 bits, rounded to doubles): 2·10⁻¹⁸ from P, 6·10⁻²⁰ of the result,
/// where the Taylor series would need ten terms for the same.
const LN_SERIES: [f64; 8] = [
    0.6666666666666666,
    0.4000000000000089,
    0.2857142857079543,
    0.2222222239356661,
    0.18181795442371984,
    0.1538625044794019,
    0.13268485680654427,
    0.13089629160674623,
];

/// Horner's rule, highest coefficient last in `c`.
#[inline(always)]
fn horner<const N: usize>(z: f64, c: &[f64; N]) -> f64 {
    let mut p = c[N - 1];
    for &a in c[..N - 1].iter().rev() {
        p = a + z * p;
    }
    p
}

/// ln u for positive normal u (Box–Muller's u₁ ∈ [2⁻⁵⁴, 1]), to within
/// 0.62 units in the last place of the exact value (measured there, see the
/// tests; the nearest double in 99.7 % of cases), with no branch, so a
/// block of them vectorises. u = 2ᵏ·m with m ∈ [√½, √2) by bit operations;
/// ln u = k·ln 2 + ln(1 + f), f = m − 1 (exact); ln(1 + f) = f − f²/2 +
/// s·(f²/2 + R(s²)) with s = f/(2 + f), which is the atanh series. The
/// leading terms k·ln 2 + f − f²/2 are summed exactly (f² by an exact
/// product, then two error-free sums), so the only large rounding is the
/// last one.
#[inline(always)]
pub(crate) fn ln_positive(u: f64) -> f64 {
    let ix = u.to_bits().wrapping_sub(SQRT_HALF_BITS);
    // k in 12-bit two's complement, biased to k + 2048, then made a double
    // by the 2⁵² trick (no 64-bit integer conversion, which SSE2 and AVX2
    // lack).
    let kb = ((ix >> 52) ^ 0x800) & 0xFFF;
    let k = f64::from_bits(0x4330_0000_0000_0000 | kb) - (4_503_599_627_370_496.0 + 2048.0);
    let m = f64::from_bits((ix & 0x000F_FFFF_FFFF_FFFF).wrapping_add(SQRT_HALF_BITS));
    let f = m - 1.0;
    let s = f / (2.0 + f);
    let z = s * s;
    let r = z * horner(z, &LN_SERIES);
    // f²/2 = hh + hl with hh = fh²/2 exact: fh is f cut to 26 significant
    // bits, so fh² fits in a double; hl = fl·(fh + fl/2) is 2⁻²⁵ of it.
    let fh = high_bits::<27>(f);
    let fl = f - fh;
    let hh = 0.5 * (fh * fh);
    let hl = fl * (fh + 0.5 * fl);
    // f − hh, exactly (|f| > |hh|).
    let s1 = f - hh;
    let e1 = (f - s1) - hh;
    // k·ln2_hi + s1, exactly (|k·ln2_hi| ≥ |s1| or k = 0).
    let a = k * LN2_HI;
    let s2 = a + s1;
    let e2 = (a - s2) + s1;
    s2 + (e2 + ((e1 - hl) + (s * ((hh + hl) + r) + k * LN2_LO)))
}

/// π/2 = `S1_HI` + `S1_LO`, `S1_HI` cut to 26 significant bits (so that
/// its product with a 13-bit number is exact), and sin(πr/2) = (π/2)·r +
/// r·z·P(z), z = r² ≤ ¼: P's Chebyshev fit on [0, ¼] (as for the
/// logarithm), within 4.5·10⁻²⁰ of P, below 10⁻²⁰ of the result.
const S1_HI: f64 = f64::from_bits(0x3FF9_21FB_5000_0000);
const S1_LO: f64 = 1.589_325_477_352_819_6e-8;
const SIN_SERIES: [f64; 7] = [
    -0.6459640975062463,
    0.07969262624616703,
    -0.004681754135317561,
    0.00016044118476030617,
    -3.598842925925207e-06,
    5.691991364926124e-08,
    -6.635152387230837e-10,
];
/// (π/2)²/2 = `C2_HI` + `C2_LO`, `C2_HI` cut to 27 significant bits (its
/// product with a 26-bit number is exact), and cos(πr/2) = 1 − C2·z +
/// z²·Q(z): Q's Chebyshev fit on [0, ¼], within 4·10⁻²¹ of Q.
const C2_HI: f64 = f64::from_bits(0x3FF3_BD3C_C800_0000);
const C2_LO: f64 = 6.494_125_759_971_499e-9;
const COS_SERIES: [f64; 7] = [
    0.25366950790104803,
    -0.02086348076335296,
    0.0009192602748393281,
    -2.520204237069831e-05,
    4.710874508761051e-07,
    -6.3864445648435074e-09,
    6.519796557266745e-11,
];

/// (cos 2πu, sin 2πu) for |u| ≤ 2⁵⁰ (Box–Muller's u₂ ∈ (0, 1]), each to
/// within 0.75 units in the last place of the exact value (measured on
/// (0, 1]; the nearest double in 99 % of cases), with no branch. The angle
/// is reduced by quarter turns exactly, in u, not in radians: 4u = q + r
/// with q an integer and |r| ≤ ½ (both exact); then cos 2πu is ±cos(πr/2)
/// or ±sin(πr/2) by q mod 4, and sin 2πu the other one, each a polynomial
/// in r whose leading terms are summed exactly (the polynomials:
/// `SIN_SERIES`, `COS_SERIES`). So both are accurate even near their
/// zeros, unlike the cosine and sine of the rounded angle 2π·u, and the
/// second costs a selection.
#[inline(always)]
pub(crate) fn cos_sin_turns(u: f64) -> (f64, f64) {
    let v = 4.0 * u;
    let t = v + ROUND_MAGIC;
    let q = t.to_bits();
    let r = v - (t - ROUND_MAGIC);
    // r = rh + rl with rh cut to 13 significant bits: rh² (26 bits),
    // S1_HI·rh (39) and C2_HI·rh² (53) are exact, and what involves rl is
    // 2⁻¹² of the whole or less, so its rounding does not show.
    let rh = high_bits::<40>(r);
    let rl = r - rh;
    let zh = rh * rh;
    let d = rl * (rh + r);
    let z = zh + d;
    // sin(πr/2) = (π/2)·r + r·z·P(z)
    let sin = S1_HI * rh + ((S1_HI * rl + S1_LO * r) + r * z * horner(z, &SIN_SERIES));
    // cos(πr/2) = 1 − C2·z + z²·Q(z)
    let th = C2_HI * zh;
    let c1 = 1.0 - th;
    let e = (1.0 - c1) - th;
    let cos = c1 + ((e - (C2_HI * d + C2_LO * z)) + z * z * horner(z, &COS_SERIES));
    // q mod 4 = 0: (cos, sin), 1: (−sin, cos), 2: (−cos, −sin),
    // 3: (sin, −cos); selected and signed with masks.
    let odd = (q & 1).wrapping_neg();
    let (sb, cb) = (sin.to_bits(), cos.to_bits());
    let first = (sb & odd) | (cb & !odd);
    let second = (cb & odd) | (sb & !odd);
    let neg_cos = ((q.wrapping_add(1) >> 1) & 1) << 63;
    let neg_sin = ((q >> 1) & 1) << 63;
    (
        f64::from_bits(first ^ neg_cos),
        f64::from_bits(second ^ neg_sin),
    )
}

/// cos 2πu alone ([`cos_sin_turns`]).
#[cfg(test)]
fn cos_turns(u: f64) -> f64 {
    cos_sin_turns(u).0
}

/// sin 2πu alone ([`cos_sin_turns`]).
#[cfg(test)]
fn sin_turns(u: f64) -> f64 {
    cos_sin_turns(u).1
}

/// Ticks 2m and 2m + 1 of a generator share one Box–Muller pair: the
/// radius √(−2 ln u₁) times cos 2πu₂ and times sin 2πu₂, two independent
/// standard normal numbers from one hash, one logarithm, one square root
/// and one reduced angle.
#[inline(always)]
fn pair_hash(tick: u64) -> u64 {
    mix(tick >> 1)
}

/// Box–Muller's two uniforms (u₁, u₂) from the key of a pair: a seed xor
/// its pair's hash ([`pair_hash`]).
#[inline(always)]
fn uniforms(key: u64) -> (f64, f64) {
    let h = mix(key);
    (unit_open(h), unit_open(mix(h)))
}

/// The pair itself: √(−2 ln u₁) times (cos 2πu₂, sin 2πu₂).
#[inline(always)]
fn box_muller(u1: f64, u2: f64) -> (f64, f64) {
    let radius = (-2.0 * ln_positive(u1)).sqrt();
    let (c, s) = cos_sin_turns(u2);
    (radius * c, radius * s)
}

/// A standard normal number for (seed, tick), by Box–Muller: the cosine
/// half of the pair of ticks 2m, 2m + 1 (m = tick / 2) for an even tick,
/// the sine half for an odd one.
pub fn gaussian(seed: u64, tick: u64) -> f64 {
    let (u1, u2) = uniforms(seed ^ pair_hash(tick));
    let (c, s) = box_muller(u1, u2);
    if tick & 1 == 0 {
        c
    } else {
        s
    }
}

/// Pairs per chunk: the hashes of a chunk, then its logarithms, angles,
/// square roots and products, from arrays on the stack.
const CHUNK: usize = 64;

/// Box–Muller on up to [`CHUNK`] keys: `c[i]` and `s[i]` = `scale` × the
/// cosine and sine halves of the pair of `keys[i]`, the same bits as
/// [`gaussian`] times `scale` (a `scale` of 1 changes no bit). Each step
/// runs over the chunk before the next, and all of it is branch-free, so
/// it vectorises: two pairs at a time with SSE2, four with AVX2 where the
/// processor has it, the same bits either way (nothing but IEEE
/// operations, none fused; docs/performance.md, "Monte Carlo, batched").
#[inline(always)]
fn pairs(keys: &[u64], scale: f64, c: &mut [f64], s: &mut [f64]) {
    let len = keys.len();
    debug_assert!(len <= CHUNK);
    let (c, s) = (&mut c[..len], &mut s[..len]);
    let mut u1 = [0.0f64; CHUNK];
    let mut u2 = [0.0f64; CHUNK];
    let (u1, u2) = (&mut u1[..len], &mut u2[..len]);
    for ((a, b), &key) in u1.iter_mut().zip(u2.iter_mut()).zip(keys) {
        (*a, *b) = uniforms(key);
    }
    for (((co, si), &a), &b) in c.iter_mut().zip(s.iter_mut()).zip(u1.iter()).zip(u2.iter()) {
        let (x, y) = box_muller(a, b);
        *co = scale * x;
        *si = scale * y;
    }
}

/// `out[i] = gaussian(seed, tick0 + i)`: a block of one generator's
/// numbers, the same values as drawn one by one, a Box–Muller pair for
/// each two ticks ([`pairs`]).
pub fn gaussian_block(seed: u64, tick0: u64, out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above.
        return unsafe { gaussian_block_avx2(seed, tick0, out) };
    }
    gaussian_block_portable(seed, tick0, out)
}

/// [`gaussian_block`] compiled for AVX2 (four-wide registers and 64-bit
/// integer lanes for the hashes).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn gaussian_block_avx2(seed: u64, tick0: u64, out: &mut [f64]) {
    gaussian_block_portable(seed, tick0, out)
}

#[inline(always)]
fn gaussian_block_portable(seed: u64, tick0: u64, out: &mut [f64]) {
    // An odd first tick is the second half of a pair begun before the
    // block, an odd last one the first half of a pair it ends in: drawn
    // alone.
    let (mut out, mut tick) = (out, tick0);
    if tick & 1 == 1 {
        let Some((first, rest)) = out.split_first_mut() else {
            return;
        };
        *first = gaussian(seed, tick);
        (out, tick) = (rest, tick.wrapping_add(1));
    }
    let whole = out.len() / 2;
    let (body, last) = out.split_at_mut(2 * whole);
    let mut k = [0u64; CHUNK];
    let (mut c, mut s) = ([0.0f64; CHUNK], [0.0f64; CHUNK]);
    for (j, block) in body.chunks_mut(2 * CHUNK).enumerate() {
        let len = block.len() / 2;
        let t = tick.wrapping_add((2 * CHUNK * j) as u64);
        for (i, key) in k[..len].iter_mut().enumerate() {
            *key = seed ^ pair_hash(t.wrapping_add(2 * i as u64));
        }
        pairs(&k[..len], 1.0, &mut c, &mut s);
        for (two, (&x, &y)) in block.chunks_exact_mut(2).zip(c.iter().zip(&s)) {
            two[0] = x;
            two[1] = y;
        }
    }
    if let Some(v) = last.first_mut() {
        *v = gaussian(seed, tick.wrapping_add(2 * whole as u64));
    }
}

/// The seed-free half of the hash of the pairs of ticks from the one that
/// holds `tick0` on: `out[j]` is that of ticks 2(m + j) and 2(m + j) + 1,
/// m = `tick0` / 2, the same for every generator, so that paths drawn side
/// by side hash each pair once ([`gaussian_grid`]). Pair numbers wrap as
/// the ticks do.
pub fn pair_hashes(tick0: u64, out: &mut [u64]) {
    for (j, h) in out.iter_mut().enumerate() {
        *h = pair_hash((tick0 & !1).wrapping_add(2 * j as u64));
    }
}

/// Some ticks of many generators: with `pair_hashes(tick0, ph)`,
/// `out[t·g + p] = scale · gaussian(seeds[p], 2m + t)` for g =
/// `seeds.len()` generators, m = `tick0` / 2 and the 2·`ph.len()` ticks
/// from 2m on, the same bits as drawn one by one and then scaled. Paths
/// stepped side by side draw their noise this way, each step's values
/// contiguous, with nothing to transpose. `out` is 2·`ph.len()` ×
/// `seeds.len()` long.
pub fn gaussian_grid(seeds: &[u64], ph: &[u64], scale: f64, out: &mut [f64]) {
    assert_eq!(
        out.len(),
        2 * seeds.len() * ph.len(),
        "a grid of ticks × generators"
    );
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above.
        return unsafe { gaussian_grid_avx2(seeds, ph, scale, out) };
    }
    gaussian_grid_portable(seeds, ph, scale, out)
}

/// [`gaussian_grid`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn gaussian_grid_avx2(seeds: &[u64], ph: &[u64], scale: f64, out: &mut [f64]) {
    gaussian_grid_portable(seeds, ph, scale, out)
}

#[inline(always)]
fn gaussian_grid_portable(seeds: &[u64], ph: &[u64], scale: f64, out: &mut [f64]) {
    let g = seeds.len();
    if g == 0 {
        return;
    }
    let mut k = [0u64; CHUNK];
    for (rows, &h) in out.chunks_exact_mut(2 * g).zip(ph) {
        let (even, odd) = rows.split_at_mut(g);
        for ((c, s), sd) in even
            .chunks_mut(CHUNK)
            .zip(odd.chunks_mut(CHUNK))
            .zip(seeds.chunks(CHUNK))
        {
            let k = &mut k[..sd.len()];
            for (key, &seed) in k.iter_mut().zip(sd) {
                *key = seed ^ h;
            }
            pairs(k, scale, c, s);
        }
    }
}

impl crate::Program {
    /// The noise generators as (slot, √q, seed), in the order of the noise
    /// columns of [`crate::LtiRk4`]'s u = [1, noise…]; a generator holds
    /// √q / √clock · gaussian(seed, tick) over each period (see
    /// [`crate::Program::set_noise`]).
    pub fn noise_sources(&self) -> &[(u32, f64, u64)] {
        &self.noises
    }

    /// Gives the noise generator at `slot` the seed `seed`: a Monte Carlo
    /// study compiles once and reseeds per path. False when `slot` is not a
    /// noise generator.
    pub fn set_noise_seed(&mut self, slot: u32, seed: u64) -> bool {
        match self.noises.iter_mut().find(|n| n.0 == slot) {
            Some(n) => {
                n.2 = seed;
                true
            }
            None => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A double-double number hi + lo, |lo| ≤ ulp(hi)/2: the tests'
    /// reference arithmetic, about 2⁻¹⁰⁴ relative.
    #[derive(Clone, Copy, Debug)]
    struct Dd(f64, f64);

    fn two_sum(a: f64, b: f64) -> (f64, f64) {
        let s = a + b;
        let bb = s - a;
        (s, (a - (s - bb)) + (b - bb))
    }

    fn norm(h: f64, l: f64) -> Dd {
        let s = h + l;
        Dd(s, l - (s - h))
    }

    fn add(x: Dd, y: Dd) -> Dd {
        let (s, e) = two_sum(x.0, y.0);
        let (t, f) = two_sum(x.1, y.1);
        let (s, e) = {
            let d = norm(s, e + t);
            (d.0, d.1)
        };
        norm(s, e + f)
    }

    fn mul(x: Dd, y: Dd) -> Dd {
        let (p, e) = two_prod(x.0, y.0);
        norm(p, e + (x.0 * y.1 + x.1 * y.0))
    }

    fn div(x: Dd, y: Dd) -> Dd {
        let q1 = x.0 / y.0;
        let r = add(x, mul(Dd(-q1, 0.0), y));
        let q2 = r.0 / y.0;
        let r = add(r, mul(Dd(-q2, 0.0), y));
        let q3 = r.0 / y.0;
        add(norm(q1, q2), Dd(q3, 0.0))
    }

    /// (a·b rounded, the rounding error): Dekker's exact product, with
    /// Veltkamp's split instead of a fused multiply-add (which would differ
    /// between machines that have one and machines that do not).
    fn two_prod(a: f64, b: f64) -> (f64, f64) {
        const SPLIT: f64 = 134_217_729.0; // 2²⁷ + 1
        let split = |x: f64| {
            let c = SPLIT * x;
            let hi = c - (c - x);
            (hi, x - hi)
        };
        let p = a * b;
        let ((ah, al), (bh, bl)) = (split(a), split(b));
        (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
    }

    const LN2: Dd = Dd(std::f64::consts::LN_2, 2.319_046_813_846_299_6e-17);
    const HALF_PI: Dd = Dd(std::f64::consts::FRAC_PI_2, 6.123_233_995_736_766e-17);

    /// ln u in double-double: u = 2ᵉ·m, m ∈ [√½, √2) found by
    /// comparison, then 2 atanh(f/(2+f)) summed to 17 terms.
    fn ref_ln(u: f64) -> Dd {
        let b = u.to_bits();
        let mut e = ((b >> 52) as i64) - 1023;
        let mut m = f64::from_bits((b & 0x000F_FFFF_FFFF_FFFF) | 0x3FF0_0000_0000_0000);
        if m > std::f64::consts::SQRT_2 {
            m *= 0.5;
            e += 1;
        }
        let f = Dd(m - 1.0, 0.0);
        let (h, l) = two_sum(2.0, f.0);
        let s = div(f, Dd(h, l));
        let z = mul(s, s);
        // Σ z^j/(2j + 1) by Horner, j ≤ 16: z ≤ 0.0295, so the first
        // omitted term is below 2⁻⁸⁰ of the sum.
        static INV_ODD: std::sync::OnceLock<Vec<Dd>> = std::sync::OnceLock::new();
        let inv = INV_ODD.get_or_init(|| {
            (0..=16)
                .map(|j| div(Dd(1.0, 0.0), Dd((2 * j + 1) as f64, 0.0)))
                .collect()
        });
        let mut sum = Dd(0.0, 0.0);
        for &c in inv.iter().rev() {
            sum = add(mul(sum, z), c);
        }
        add(
            mul(Dd(e as f64, 0.0), LN2),
            mul(Dd(2.0 * s.0, 2.0 * s.1), sum),
        )
    }

    /// (cos 2πu, sin 2πu) in double-double: 4u = q + r by `round`, then
    /// the Taylor series of sin and cos at πr/2 to 12 terms each (the first
    /// omitted is below 2⁻⁷⁸).
    fn ref_turns(u: f64) -> (Dd, Dd) {
        let v = 4.0 * u;
        let q = v.round();
        let r = v - q;
        let x = mul(HALF_PI, Dd(r, 0.0));
        let x2 = mul(x, x);
        // 1/(−n(n+1)) and 1/(−n(n−1)), n = 2j: the ratios of the terms.
        static RATIOS: std::sync::OnceLock<Vec<(Dd, Dd)>> = std::sync::OnceLock::new();
        let ratios = RATIOS.get_or_init(|| {
            (1..12)
                .map(|j| {
                    let n = (2 * j) as f64;
                    let one = Dd(1.0, 0.0);
                    (
                        div(one, Dd(-n * (n + 1.0), 0.0)),
                        div(one, Dd(-n * (n - 1.0), 0.0)),
                    )
                })
                .collect()
        });
        let (mut s, mut st) = (Dd(1.0, 0.0), Dd(1.0, 0.0));
        let (mut c, mut ct) = (Dd(1.0, 0.0), Dd(1.0, 0.0));
        for &(rs, rc) in ratios {
            st = mul(mul(st, x2), rs);
            ct = mul(mul(ct, x2), rc);
            s = add(s, st);
            c = add(c, ct);
        }
        let s = mul(x, s);
        let neg = |d: Dd| Dd(-d.0, -d.1);
        match (q as i64).rem_euclid(4) {
            0 => (c, s),
            1 => (neg(s), c),
            2 => (neg(c), neg(s)),
            _ => (s, neg(c)),
        }
    }

    fn ref_cos_turns(u: f64) -> Dd {
        ref_turns(u).0
    }

    fn ref_sin_turns(u: f64) -> Dd {
        ref_turns(u).1
    }

    /// |got − exact| in units in the last place of the exact value.
    fn ulps(got: f64, exact: Dd) -> f64 {
        if exact.0 == 0.0 {
            return if got == 0.0 { 0.0 } else { f64::INFINITY };
        }
        let e = ((exact.0.abs().to_bits() >> 52) as i32) - 1023 - 52;
        (((got - exact.0) - exact.1) / 2f64.powi(e)).abs()
    }

    /// The points: the generator's own u (2¹⁹ of them), 2¹⁹ spread
    /// evenly in log₂ u over [2⁻⁵⁴, 1], 2¹³ on either side of each
    /// eighth turn (2⁻⁵³ to 2⁻⁴ away), and the ends and the reduction's
    /// edges.
    fn points() -> Vec<f64> {
        let mut p: Vec<f64> = (0..1u64 << 19).map(|i| unit_open(mix(i))).collect();
        let n = 1 << 19;
        p.extend((0..n).map(|i| (-54.0 * (i as f64 + 0.5) / n as f64).exp2()));
        for j in 1..8 {
            for i in 0..1 << 13 {
                let d = (-4.0 - 49.0 * (i as f64 + 0.5) / 8192.0).exp2();
                p.push(j as f64 / 8.0 + d);
                p.push(j as f64 / 8.0 - d);
            }
        }
        let tiny = 2f64.powi(-54);
        p.extend([tiny, 2.0 * tiny, 2.0 * tiny * (1.0 + f64::EPSILON)]);
        p.extend([0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0]);
        for x in [0.125, 0.25, 0.5, 0.75, 1.0, std::f64::consts::FRAC_1_SQRT_2] {
            let b = f64::to_bits(x);
            p.extend((1..4).map(|k| f64::from_bits(b - k)));
            if x < 1.0 {
                p.extend((1..4).map(|k| f64::from_bits(b + k)));
            }
        }
        assert!(p.iter().all(|&u| (tiny..=1.0).contains(&u)));
        p
    }

    struct Errors {
        max: f64,
        at: f64,
        not_nearest: usize,
    }

    fn errors(points: &[f64], f: impl Fn(f64) -> f64, exact: impl Fn(f64) -> Dd) -> Errors {
        let mut e = Errors {
            max: 0.0,
            at: 0.0,
            not_nearest: 0,
        };
        for &u in points {
            let (x, r) = (f(u), exact(u));
            let d = ulps(x, r);
            if d > e.max {
                (e.max, e.at) = (d, u);
            }
            e.not_nearest += usize::from(x != r.0);
        }
        e
    }

    #[test]
    fn ln_is_within_0_62_ulp_over_the_unit_interval() {
        let p = points();
        assert!(p.len() > 1_000_000);
        // The reference is checked against std's logarithm, which any good
        // C library gives to within 1 ulp.
        let ours = errors(&p, ln_positive, ref_ln);
        let std = errors(&p, f64::ln, ref_ln);
        println!(
            "ln over {} points: ours max {:.4} ulp at u = {:e}, {} not the nearest double; \
             std max {:.4} ulp, {} not the nearest",
            p.len(),
            ours.max,
            ours.at,
            ours.not_nearest,
            std.max,
            std.not_nearest
        );
        assert!(
            std.max < 1.0,
            "the reference disagrees with std: {}",
            std.max
        );
        assert!(
            ours.max <= 0.62,
            "ln: {} ulp at u = {:e}",
            ours.max,
            ours.at
        );
    }

    /// One of the quarter-turn functions (`name`, ours and the
    /// double-double reference) against the bound of 0.75 ulp on
    /// [`points`], with std's function of the rounded angle 2π·u as a check
    /// of the reference away from the function's zeros, the points whose
    /// nearest quarter turn has the parity `away` (0: cos, 1: sin). There
    /// std is within half an ulp plus the angle's errors, 2⁻⁵¹·|the other
    /// function| for its rounding and 2.45·10⁻¹⁶·|…| for 2π's: at most 4.9
    /// ulp. Near the zeros std's value is not the function of 2πu at all.
    fn check_turns(
        name: &str,
        ours: fn(f64) -> f64,
        reference: fn(f64) -> Dd,
        std: fn(f64) -> f64,
        away: f64,
    ) {
        let p = points();
        let e = errors(&p, ours, reference);
        let far: Vec<f64> = p
            .iter()
            .copied()
            .filter(|u| (4.0 * u).round() % 2.0 == away)
            .collect();
        let s = errors(&far, |u| std(std::f64::consts::TAU * u), reference);
        println!(
            "{name} 2πu over {} points: ours max {:.4} ulp at u = {:e}, {} not the nearest double; \
             std's {name}(2π·u) away from the zeros, {} points: max {:.4} ulp, {} not the nearest",
            p.len(),
            e.max,
            e.at,
            e.not_nearest,
            far.len(),
            s.max,
            s.not_nearest
        );
        assert!(s.max < 5.0, "the reference disagrees with std: {}", s.max);
        assert!(e.max <= 0.75, "{name}: {} ulp at u = {:e}", e.max, e.at);
    }

    #[test]
    fn cos_of_turns_is_within_0_75_ulp_over_the_unit_interval() {
        check_turns("cos", cos_turns, ref_cos_turns, f64::cos, 0.0);
    }

    #[test]
    fn sin_of_turns_is_within_0_75_ulp_over_the_unit_interval() {
        check_turns("sin", sin_turns, ref_sin_turns, f64::sin, 1.0);
    }

    #[test]
    fn unit_open_is_the_plain_conversion() {
        let edges = [
            0,
            1,
            0x7FF,
            0x800,
            0xFFF,
            1 << 63,
            u64::MAX,
            u64::MAX - 0x800,
        ];
        for bits in edges.into_iter().chain((0..100_000).map(mix)) {
            let plain = ((bits >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64);
            assert_eq!(unit_open(bits).to_bits(), plain.to_bits(), "{bits:#x}");
        }
        assert_eq!(unit_open(u64::MAX), 1.0);
        assert_eq!(unit_open(0), 2f64.powi(-54));
    }

    #[test]
    fn the_vector_paths_give_the_same_bits() {
        // gaussian_block and gaussian_grid take AVX2 where there is one; the
        // portable paths (SSE2 on x86-64) must give the same numbers, for
        // blocks that begin and end on either half of a pair.
        for (tick0, len) in [(1u64 << 40, 300usize), (7, 129), (0, 1), (3, 2)] {
            let mut a = vec![0.0; len];
            let mut b = vec![0.0; len];
            gaussian_block(5, tick0, &mut a);
            gaussian_block_portable(5, tick0, &mut b);
            assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
        }
    }

    /// Ticks of many generators, scaled: each is its generator's number
    /// drawn alone times the scale, on the AVX2 path and the portable one,
    /// for grids within a chunk, across chunks, from an odd tick and across
    /// the counter's wrap.
    #[test]
    fn a_grid_of_ticks_and_generators_is_each_drawn_alone_and_scaled() {
        let seeds: Vec<u64> = (0..150).map(|k| mix(k ^ 0x5eed)).collect();
        for (tick0, pairs, gens, scale) in [
            (0u64, 1usize, 1usize, 1.0),
            (77, 3, 32, -0.37),
            (u64::MAX - 3, 4, 150, 3e5),
            (8, 4, 7, 0.5),
        ] {
            let mut ph = vec![0; pairs];
            pair_hashes(tick0, &mut ph);
            let seeds = &seeds[..gens];
            let mut a = vec![f64::NAN; 2 * pairs * gens];
            gaussian_grid(seeds, &ph, scale, &mut a);
            let mut b = vec![f64::NAN; 2 * pairs * gens];
            gaussian_grid_portable(seeds, &ph, scale, &mut b);
            for (i, (x, y)) in a.iter().zip(&b).enumerate() {
                let (t, p) = (i / gens, i % gens);
                let tick = (tick0 & !1).wrapping_add(t as u64);
                let one = scale * gaussian(seeds[p], tick);
                assert_eq!(x.to_bits(), one.to_bits(), "tick {tick} generator {p}");
                assert_eq!(
                    y.to_bits(),
                    one.to_bits(),
                    "portable, tick {tick} generator {p}"
                );
            }
        }
    }

    /// The two halves of a pair are the radius times the cosine and the
    /// sine of one angle.
    #[test]
    fn the_two_ticks_of_a_pair_share_radius_and_angle() {
        for (seed, m) in [(1u64, 0u64), (42, 12345), (u64::MAX, u64::MAX >> 1)] {
            let (a, b) = (gaussian(seed, 2 * m), gaussian(seed, 2 * m + 1));
            let (u1, u2) = uniforms(seed ^ mix(m));
            let radius = (-2.0 * ln_positive(u1)).sqrt();
            assert_eq!(a.to_bits(), (radius * cos_turns(u2)).to_bits());
            assert_eq!(b.to_bits(), (radius * sin_turns(u2)).to_bits());
            assert!(((a * a + b * b) / (radius * radius) - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn blocks_are_the_numbers_drawn_one_by_one() {
        for (seed, tick0, len) in [
            (3u64, 0u64, 1usize),
            (11, 5, 64),
            (u64::MAX, u64::MAX - 70, 200),
        ] {
            let mut b = vec![0.0; len];
            gaussian_block(seed, tick0, &mut b);
            for (i, v) in b.iter().enumerate() {
                let one = gaussian(seed, tick0.wrapping_add(i as u64));
                assert_eq!(
                    v.to_bits(),
                    one.to_bits(),
                    "seed {seed} tick {}",
                    tick0 + i as u64
                );
            }
        }
    }

    #[test]
    fn the_numbers_are_within_a_few_ulps_of_the_c_librarys_box_muller() {
        // Box–Muller on std's ln, cos and sin of the rounded angle. The
        // angle's rounding alone moves the cosine and the sine by up to
        // π·2⁻⁵² (absolute), so the bound is in units of ε·√(−2 ln u₁), the
        // size of the number's scale.
        let n = 200_000u64;
        let (mut worst, mut same, mut ulp_worst_far) = (0.0f64, 0u64, 0u64);
        for k in 0..n {
            let h = mix(42 ^ mix(k >> 1));
            let (u1, u2) = (unit_open(h), unit_open(mix(h)));
            let radius = (-2.0 * u1.ln()).sqrt();
            let angle = std::f64::consts::TAU * u2;
            let old = radius * if k & 1 == 0 { angle.cos() } else { angle.sin() };
            let new = gaussian(42, k);
            worst = worst.max((new - old).abs() / (radius * f64::EPSILON));
            same += u64::from(new.to_bits() == old.to_bits());
            if old.abs() > 0.5 * radius {
                ulp_worst_far = ulp_worst_far.max(new.to_bits().abs_diff(old.to_bits()));
            }
        }
        println!(
            "{n} numbers: {same} the same bits as std's Box–Muller; max |new − old| = \
             {worst:.3} ε·√(−2 ln u₁); where |cos| or |sin| > ½, at most {ulp_worst_far} ulp apart"
        );
        assert!(worst < 5.0, "{worst}");
        assert!(ulp_worst_far <= 12, "{ulp_worst_far}");
    }

    #[test]
    fn moments_are_standard_normal() {
        // 200k samples: the standard error of the mean is 0.0022 and of the variance 0.0032,
        // so 5-sigma bounds are 0.011 and 0.016.
        let n = 200_000u64;
        let (mut s1, mut s2, mut s4) = (0.0, 0.0, 0.0);
        for k in 0..n {
            let x = gaussian(42, k);
            s1 += x;
            s2 += x * x;
            s4 += x * x * x * x;
        }
        let m = s1 / n as f64;
        let v = s2 / n as f64 - m * m;
        assert!(m.abs() < 0.011, "mean {m}");
        assert!((v - 1.0).abs() < 0.016, "variance {v}");
        let kurt = s4 / n as f64;
        assert!((kurt - 3.0).abs() < 0.1, "fourth moment {kurt}");
    }

    #[test]
    fn neighbouring_ticks_are_uncorrelated() {
        let n = 100_000u64;
        let mut c = 0.0;
        for k in 0..n {
            c += gaussian(7, k) * gaussian(7, k + 1);
        }
        assert!(
            (c / n as f64).abs() < 0.02,
            "lag-1 correlation {}",
            c / n as f64
        );
    }

    #[test]
    fn seeds_differ() {
        assert_ne!(gaussian(1, 0), gaussian(2, 0));
        assert_eq!(gaussian(1, 5), gaussian(1, 5));
    }
}
