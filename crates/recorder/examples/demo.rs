//! Demo of the recorder stage (after a run, before the CLI): writes a
//! six-channel strip chart, an X-Y plot and a CSV of synthetic traces to
//! /tmp/recorder-demo/ (or the directory given as the first argument), so a
//! person can look at what the recorder draws.
//!
//! Run with `cargo run -p anacomp-recorder --example demo`.

use std::path::PathBuf;

use anacomp_recorder::{
    write_csv, write_strip_chart, write_xy_plot, Channel, Curve, StripChart, XyPlot,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/tmp/recorder-demo"));
    std::fs::create_dir_all(&dir)?;

    let dt = 0.01;
    let time: Vec<f64> = (0..=8000).map(|i| i as f64 * dt).collect();
    let damped: Vec<f64> = time
        .iter()
        .map(|t| 2.0 * (-0.05 * t).exp() * (1.3 * t).sin())
        .collect();
    let expo: Vec<f64> = time
        .iter()
        .map(|t| 40.0 * (1.0 - (-t / 15.0).exp()))
        .collect();
    // Deliberately over-ranges: shows the pen stop and the OVER marks.
    let over: Vec<f64> = time
        .iter()
        .map(|t| 1.6e6 * (0.35 * t).sin() + 4e5 * (2.1 * t).sin())
        .collect();
    // NaN gap mid-run: the pen must lift, not draw a line across the gap.
    let gappy: Vec<f64> = time
        .iter()
        .map(|&t| {
            if (30.0..34.0).contains(&t) {
                f64::NAN
            } else {
                0.3 * (0.8 * t).cos() + 0.05 * (7.0 * t).sin()
            }
        })
        .collect();
    let ramp_neg: Vec<f64> = time.iter().map(|t| -t * 12.0).collect();
    let noise: Vec<f64> = time
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let h =
                ((i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as f64 / (1u64 << 24) as f64;
            0.02 * (h - 0.5) + 0.05 * (0.2 * t).sin()
        })
        .collect();

    let chart = StripChart {
        title: "Saturn V first-stage flight, wind-shear case A",
        subtitle: Some("demo traces — synthetic signals, not simulation output"),
        time: &time,
        time_label: "time, s",
        channels: vec![
            Channel {
                label: "pitch attitude θ",
                units: "deg",
                values: &damped,
                full_scale: 2.5,
                per_division: Some(0.5),
            },
            Channel {
                label: "lateral drift",
                units: "ft",
                values: &expo,
                full_scale: 50.0,
                per_division: None,
            },
            Channel {
                label: "bending moment at station 1541",
                units: "lbf·in",
                values: &over,
                full_scale: 1.5e6,
                per_division: Some(5e5),
            },
            Channel {
                label: "angle of attack α",
                units: "deg",
                values: &gappy,
                full_scale: 0.5,
                per_division: Some(0.1),
            },
            Channel {
                label: "engine gimbal β",
                units: "deg",
                values: &ramp_neg,
                full_scale: 1000.0,
                per_division: None,
            },
            Channel {
                label: "rate gyro",
                units: "deg/s",
                values: &noise,
                full_scale: 0.1,
                per_division: Some(0.02),
            },
        ],
    };
    write_strip_chart(&dir.join("strip.png"), &chart)?;

    let curves: Vec<Vec<(f64, f64)>> = (0..3)
        .map(|k| {
            let gain = 0.6 + 0.4 * k as f64;
            time.iter()
                .step_by(10)
                .map(|&t| {
                    let m = gain * (-0.04 * t).exp() * (0.9 * t).sin() * 1e6;
                    let d = gain * 20.0 * (1.0 - (-t / 20.0).exp()) + 3.0 * (0.9 * t).cos();
                    (d, m)
                })
                .collect()
        })
        .collect();
    let labels = ["gain 0.6", "gain 1.0", "gain 1.4"];
    let plot = XyPlot {
        title: "Bending moment against drift",
        x_label: "lateral drift, ft",
        y_label: "bending moment, lbf·in",
        curves: curves
            .iter()
            .zip(labels)
            .map(|(p, label)| Curve { label, points: p })
            .collect(),
    };
    write_xy_plot(&dir.join("xy.png"), &plot)?;

    write_csv(
        &dir.join("traces.csv"),
        "t",
        &time,
        &[("theta", &damped), ("drift", &expo), ("moment", &over)],
    )?;
    println!("wrote {}", dir.display());
    Ok(())
}
