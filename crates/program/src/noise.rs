//! Counter-based Gaussian numbers for the noise generators.
//!
//! Each noise value is a pure function of (seed, tick), so a run is
//! reproducible whatever the integration method or step, and a Monte Carlo
//! sweep gives the same samples however it is split across threads.

/// SplitMix64: a well-mixed 64-bit hash; two rounds decorrelate nearby counters.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn unit_open(bits: u64) -> f64 {
    // 53 random bits, shifted into (0, 1): never 0, so ln() is finite.
    ((bits >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal number for (seed, tick), by Box–Muller.
pub fn gaussian(seed: u64, tick: u64) -> f64 {
    let h = mix(seed ^ mix(tick));
    let u1 = unit_open(h);
    let u2 = unit_open(mix(h));
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// `out[i] = gaussian(seed, tick0 + i)`: a block of one generator's
/// numbers, the same values as drawn one by one. Each step of Box–Muller
/// runs over the whole block before the next (the hashes, the logarithms,
/// the cosines, then the square roots and products, which vectorise), so no
/// step waits on the one before. The logarithm and the cosine are the
/// platform's and cost most of it (docs/performance.md, "Monte Carlo,
/// batched").
pub fn gaussian_block(seed: u64, tick0: u64, out: &mut [f64]) {
    const CHUNK: usize = 64;
    let mut u1 = [0.0f64; CHUNK];
    let mut u2 = [0.0f64; CHUNK];
    for (c, block) in out.chunks_mut(CHUNK).enumerate() {
        let base = tick0.wrapping_add((CHUNK * c) as u64);
        let len = block.len();
        let (u1, u2) = (&mut u1[..len], &mut u2[..len]);
        for (i, (a, b)) in u1.iter_mut().zip(u2.iter_mut()).enumerate() {
            let h = mix(seed ^ mix(base.wrapping_add(i as u64)));
            *a = unit_open(h);
            *b = unit_open(mix(h));
        }
        for a in u1.iter_mut() {
            *a = a.ln();
        }
        for b in u2.iter_mut() {
            *b = (std::f64::consts::TAU * *b).cos();
        }
        for ((o, &l), &c) in block.iter_mut().zip(u1.iter()).zip(u2.iter()) {
            *o = (-2.0 * l).sqrt() * c;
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
