//! Number helpers shared by the strip chart and the X-Y plot: choosing
//! "nice" grid steps (1, 2, 5 × 10^k, as on printed chart paper) and writing
//! short, human-readable labels. Pure functions, no drawing.

/// The smallest 1/2/5 × 10^k step that is at least `raw`.
pub(crate) fn nice_step(raw: f64) -> f64 {
    if !raw.is_finite() || raw <= 0.0 {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    let m = raw / mag;
    let nice = if m <= 1.0 + 1e-9 {
        1.0
    } else if m <= 2.0 + 1e-9 {
        2.0
    } else if m <= 5.0 + 1e-9 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

/// How many minor subdivisions a major step of mantissa 1, 2 or 5 gets, so
/// minor lines also land on round values.
pub(crate) fn minor_count(step: f64) -> usize {
    let mag = 10f64.powf(step.log10().floor());
    let m = (step / mag).round() as i64;
    if m == 2 {
        4
    } else {
        5
    }
}

/// Multiples of `step` inside `[lo, hi]`, computed from integer indices so
/// repeated addition cannot drift labels to 0.30000000000000004.
pub(crate) fn ticks(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    if step.is_nan() || step <= 0.0 || !lo.is_finite() || !hi.is_finite() || hi < lo {
        return Vec::new();
    }
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    if last - first > 10_000 {
        return Vec::new();
    }
    (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            if v.abs() < step * 1e-9 {
                0.0
            } else {
                v
            }
        })
        .collect()
}

/// A label for a value with no grid step to follow: the tables' one
/// format, [`crate::eng`] ("0.5", "12.5", "2.5e6", "-300e-6").
pub(crate) fn fmt_num(v: f64) -> String {
    crate::eng(v)
}

/// Tick label for a value on an axis whose step is `step`: enough decimals to
/// tell neighbouring ticks apart, and no more.
pub(crate) fn fmt_tick(v: f64, step: f64) -> String {
    let a = step.abs();
    if v == 0.0 {
        return "0".into();
    }
    if !(1e-4..1e6).contains(&a) || v.abs() >= 1e7 {
        return fmt_num(v);
    }
    // Fewest decimals that represent the step itself (0.5 → 1, 0.25 → 2).
    let decimals = (0..10)
        .find(|&d| {
            let scaled = a * 10f64.powi(d);
            (scaled - scaled.round()).abs() < 1e-6 * scaled.max(1.0)
        })
        .unwrap_or(10) as usize;
    format!("{v:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps() {
        assert_eq!(nice_step(0.7), 1.0);
        assert_eq!(nice_step(1.0), 1.0);
        assert_eq!(nice_step(1.3), 2.0);
        assert_eq!(nice_step(3.0), 5.0);
        assert_eq!(nice_step(7.0), 10.0);
        assert!((nice_step(0.013) - 0.02).abs() < 1e-15);
    }

    #[test]
    fn tick_values_are_clean() {
        let t = ticks(0.0, 1.0, 0.1);
        assert_eq!(t.len(), 11);
        assert_eq!(fmt_tick(t[3], 0.1), "0.3");
        assert_eq!(ticks(-1.0, 1.0, 0.5), [-1.0, -0.5, 0.0, 0.5, 1.0]);
    }

    #[test]
    fn number_labels() {
        assert_eq!(fmt_num(0.5), "0.5");
        assert_eq!(fmt_num(12.5), "12.5");
        assert_eq!(fmt_num(2.5e6), "2.5e6");
        assert_eq!(fmt_num(-3e-4), "-300e-6");
        assert_eq!(fmt_num(100.0), "100");
        assert_eq!(fmt_tick(20.0, 5.0), "20");
        assert_eq!(fmt_tick(1.25, 0.25), "1.25");
    }
}
