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

#[cfg(test)]
mod tests {
    use super::*;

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
