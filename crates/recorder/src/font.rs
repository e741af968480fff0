//! The single embedded typeface used for every label the recorder draws.
//!
//! The recorder runs after a simulation and before the CLI; its PNGs must look
//! the same on every machine, so it ships DejaVu Sans (see
//! `fonts/LICENSE-DejaVu.txt`) instead of asking the system for fonts. That is
//! also why plotters' `ttf` feature (fontconfig/freetype) stays off.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// Family name every drawing function asks plotters for. It is plotters' own
/// default family, so defaults inside plotters (legend text, mesh labels)
/// resolve to the embedded font as well instead of failing at draw time.
pub(crate) const FAMILY: &str = "sans-serif";

static DEJAVU_SANS: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// How many times the font was handed to plotters; tests use it to prove the
/// registration really happens once even under concurrent renders.
static REGISTRATIONS: AtomicUsize = AtomicUsize::new(0);

/// Registers the embedded font with plotters exactly once per process.
///
/// plotters keeps fonts in a global map behind a lock; registering on every
/// render would race between threads and re-parse the font for nothing.
pub(crate) fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            REGISTRATIONS.fetch_add(1, Ordering::SeqCst);
            plotters::style::register_font(FAMILY, plotters::style::FontStyle::Normal, DEJAVU_SANS)
                .map_err(|_| "embedded DejaVu Sans font could not be parsed".to_string())
        })
        .clone()
}

#[cfg(test)]
pub(crate) fn registration_count() -> usize {
    REGISTRATIONS.load(Ordering::SeqCst)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{render_strip_chart_rgb, render_xy_plot_rgb, Channel, Curve, StripChart, XyPlot};

    #[test]
    fn font_registers_once_under_concurrent_renders() {
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
        let v: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        let pts: Vec<(f64, f64)> = t.iter().copied().zip(v.iter().copied()).collect();
        std::thread::scope(|s| {
            for k in 0..6 {
                let (t, v, pts) = (&t, &v, &pts);
                s.spawn(move || {
                    if k % 2 == 0 {
                        let chart = StripChart {
                            title: "threads",
                            subtitle: None,
                            time: t,
                            time_label: "time, s",
                            channels: vec![Channel {
                                label: "sin",
                                units: "V",
                                values: v,
                                full_scale: 1.0,
                                per_division: None,
                            }],
                        };
                        render_strip_chart_rgb(&chart, 900, 400).unwrap();
                    } else {
                        let plot = XyPlot {
                            title: "threads",
                            x_label: "t",
                            y_label: "sin",
                            curves: vec![Curve {
                                label: "sin",
                                points: pts,
                            }],
                        };
                        render_xy_plot_rgb(&plot, 600, 400).unwrap();
                    }
                });
            }
        });
        assert_eq!(registration_count(), 1);
        assert!(ensure_font().is_ok());
        assert_eq!(registration_count(), 1);
    }
}
