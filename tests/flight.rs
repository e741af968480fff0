//! tests/flight.rs: Figure 16 flown through max q (patchboards/er1193-flight.yaml,
//! test target `flight` of anacomp-cli), written up in docs/flight.md.
//!
//! - the schedules in the patch are the declared trajectory (recomputed
//!   here from its definition: a gravity turn through max q at 80 s in the
//!   1976 standard atmosphere), and the trajectory has the properties
//!   docs/flight.md claims for it;
//! - at t = 80 s the flight patch is Figure 16: the same A, B, C;
//! - on the time-varying patch, the adjoint and Lyapunov methods agree and
//!   Monte Carlo brackets them.
//!
//! `make_flight_figures` (ignored) writes the figures and tables of
//! docs/flight.md: `cargo test --release -p anacomp-cli --test flight -- --ignored`.

use std::f64::consts::PI;

use anacomp_netlist::{Netlist, Part};
use anacomp_stats::{output_stats, output_stats_along, Estimator, LinearModel, StatsRequest};

mod er1193_support;
use er1193_support::*;
const FLIGHT: &str = "patchboards/er1193-flight.yaml";

/// Flight time of machine time 0, and problem seconds per MU of the time base.
const T_START: f64 = 60.0;
const T_SCALE: f64 = 50.0;
/// The noise scale of the flight patch: 1 MU of I is 100 V*.
const NOISE_MAX: f64 = 100.0;

// ------------------------------------------------------- the trajectory

const G0: f64 = 9.80665;
const R_AIR: f64 = 287.053;
const V80: f64 = 1.0 / 0.0019;
const AL80: f64 = 21.12;
const Q80: f64 = 33.8e3;
const ISP: f64 = 270.0;

/// Density and speed of sound, 1976 U.S. Standard Atmosphere, 0–32 km geopotential.
fn atmosphere(h: f64) -> (f64, f64) {
    let (t, p) = if h < 11000.0 {
        let t = 288.15 - 0.0065 * h;
        (t, 101325.0 * (t / 288.15).powf(G0 / (R_AIR * 0.0065)))
    } else if h < 20000.0 {
        let t = 216.65;
        (t, 22632.06 * (-G0 * (h - 11000.0) / (R_AIR * t)).exp())
    } else {
        let t = 216.65 + 0.001 * (h - 20000.0);
        (t, 5474.889 * (216.65 / t).powf(G0 / (R_AIR * 0.001)))
    };
    (p / (R_AIR * t), (1.4 * R_AIR * t).sqrt())
}

/// (V, γ, h, Q) at each whole second of flight 60..=100 s (index t − 60).
fn trajectory() -> Vec<(f64, f64, f64, f64)> {
    let scale_h = R_AIR * 216.65 / G0;
    let h80 = 11000.0 - scale_h * (2.0 * Q80 / (V80 * V80) / atmosphere(11000.0).0).ln();
    let s = 2.0 * AL80 * scale_h / (V80 * V80 + 2.0 * G0 * scale_h);
    let k = AL80 / (ISP * G0);
    let f = |t: f64, y: [f64; 3]| {
        let al = AL80 / (1.0 - k * (t - 80.0));
        [
            al - G0 * y[1].sin(),
            -G0 * y[1].cos() / y[0],
            y[0] * y[1].sin(),
        ]
    };
    let mut out = vec![[0.0; 3]; 41];
    for end in [60.0, 100.0] {
        let n = ((end - 80.0f64).abs() / 0.01).round() as usize;
        let h = (end - 80.0) / n as f64;
        let mut y = [V80, s.asin(), h80];
        out[20] = y;
        for i in 0..n {
            let t = 80.0 + i as f64 * h;
            let add = |y: [f64; 3], k: [f64; 3], c: f64| {
                [y[0] + c * k[0], y[1] + c * k[1], y[2] + c * k[2]]
            };
            let k1 = f(t, y);
            let k2 = f(t + h / 2.0, add(y, k1, h / 2.0));
            let k3 = f(t + h / 2.0, add(y, k2, h / 2.0));
            let k4 = f(t + h, add(y, k3, h));
            for j in 0..3 {
                y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            if (i + 1) % 100 == 0 {
                let tt = (80.0 + (i + 1) as f64 * h).round();
                out[(tt - T_START) as usize] = y;
            }
        }
    }
    out.iter()
        .map(|&[v, g, h]| (v, g, h, 0.5 * atmosphere(h).0 * v * v))
        .collect()
}

fn table(net: &Netlist, id: &str) -> Vec<(f64, f64)> {
    match &net
        .element(net.find(id).unwrap_or_else(|| panic!("no {id}")))
        .part
    {
        Part::Function { table, .. } => table.clone(),
        _ => panic!("{id} is not a function generator"),
    }
}

/// A schedule of (V/V80, Q/Q80).
type Schedule<'a> = &'a dyn Fn(f64, f64) -> f64;

#[test]
fn flight_schedules_are_the_declared_trajectory() {
    let net = load(FLIGHT);
    let traj = trajectory();
    let schedules: [(&str, f64, Schedule); 6] = [
        ("FQ", 1.0, &|_, q| q),
        ("FVinv", 2.0, &|r, _| 1.0 / r),
        ("FV", 2.0, &|r, _| r),
        ("FV2", 3.0, &|r, _| r * r),
        ("FV15", 2.5, &|r, _| r.powf(1.5)),
        ("FV05", 1.5, &|r, _| r.sqrt()),
    ];
    for (id, div, f) in schedules {
        let tab = table(&net, id);
        assert_eq!(tab.len(), 41, "{id}: one breakpoint a second over 60–100 s");
        for (k, &(x, y)) in tab.iter().enumerate() {
            let (v, _, _, q) = traj[k];
            assert!(
                (x - k as f64 / T_SCALE).abs() < 1e-12,
                "{id}: breakpoint {k} at {x}"
            );
            let want = f(v / V80, q / Q80) / div;
            assert!(
                (y - want).abs() < 1e-9,
                "{id} at {} s: {y} against {want}",
                60 + k
            );
            assert!(
                (0.05..=1.0).contains(&y),
                "{id} at {} s: {y} MU, outside the usable range",
                60 + k
            );
        }
    }
    // What docs/flight.md says of the trajectory.
    let q: Vec<f64> = traj.iter().map(|x| x.3).collect();
    let imax = (0..41).max_by(|&a, &b| q[a].total_cmp(&q[b])).unwrap();
    assert_eq!(imax, 20, "max q at 80 s");
    let mach1 = (0..41)
        .find(|&k| traj[k].0 >= atmosphere(traj[k].2).1)
        .unwrap();
    assert!(
        (2..=6).contains(&mach1),
        "Mach 1 at {} s (public flights: about 66 s)",
        60 + mach1
    );
    let (v80, g80, h80, _) = traj[20];
    assert!((v80 - V80).abs() < 1e-9 && (g80.to_degrees() - 41.86).abs() < 0.01);
    assert!(
        (13000.0..14000.0).contains(&h80),
        "max q at {h80} m (public: 13–14 km)"
    );
    assert!((traj[0].0 - 285.27).abs() < 0.01 && (traj[40].0 - 875.06).abs() < 0.01);
}

/// (A, B·√q, C) of a patch's model from I to BM and Ẏ at machine time t.
fn model(
    net: &Netlist,
    t: f64,
) -> (
    nalgebra::DMatrix<f64>,
    nalgebra::DVector<f64>,
    nalgebra::DMatrix<f64>,
) {
    let mut m = LinearModel::new(net, "I", &["BM".into(), "Yd".into()]).unwrap();
    let (a, b, c, d) = m.at(t).unwrap();
    assert!(d.iter().all(|v| *v == 0.0));
    (a, b, c)
}

#[test]
fn at_80_s_the_flight_is_figure_16() {
    let fig16 = fig16_derived_from();
    let flight = load(FLIGHT);
    let (a0, b0, c0) = model(&fig16, 0.0);
    let (a1, b1, c1) = model(&flight, 80.0 - T_START);
    assert_eq!(a0.shape(), a1.shape(), "the same integrators");
    let rel = |x: f64, y: f64, scale: f64| (x - y).abs() / scale;
    let amax = a0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (i, (x, y)) in a0.iter().zip(a1.iter()).enumerate() {
        assert!(
            rel(*x, *y, amax) < 1e-9,
            "A[{i}]: Figure 16 {x}, flight at 80 s {y}"
        );
    }
    // I is 100 × larger per MU in the flight patch, at 1/100² the intensity.
    let bmax = b0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (x, y) in b0.iter().zip(b1.iter()) {
        assert!(
            rel(*x, y / NOISE_MAX, bmax) < 1e-9,
            "B: {x} against {}",
            y / NOISE_MAX
        );
    }
    for (x, y) in c0.iter().zip(c1.iter()) {
        assert!((x - y).abs() < 1e-12, "C: {x} against {y}");
    }
    let q = match flight.element(flight.find("I").unwrap()).part {
        Part::Noise { intensity, .. } => intensity,
        _ => unreachable!(),
    };
    assert!(
        rel(q * NOISE_MAX * NOISE_MAX, PI, PI) < 1e-12,
        "q = π V*²·s"
    );
    // Away from 80 s the coefficients do move: 60 s and 100 s differ from 80 s.
    for t in [0.0, 40.0] {
        let (a, _, _) = model(&flight, t);
        let d = a
            .iter()
            .zip(a0.iter())
            .fold(0.0f64, |m, (x, y)| m.max(rel(*x, *y, amax)));
        assert!(
            d > 0.05,
            "at {} s the flight's A is within {d} of Figure 16's",
            T_START + t
        );
    }
}

fn req(method: Estimator, t2: f64, runs: usize, dt: Option<f64>) -> StatsRequest {
    StatsRequest {
        input: "I".into(),
        outputs: vec!["BM".into(), "Yd".into()],
        t2,
        intensity: None,
        estimator: method,
        runs,
        seed: 1,
        dt,
        linearize: false,
    }
}

/// The adjoint of the time-varying flight (rule 4: its time base run
/// backward from t2) agrees with the Lyapunov equation at three observation
/// times, and a small Monte Carlo brackets the Lyapunov answer.
#[test]
fn time_varying_flight_three_ways() {
    let net = load(FLIGHT);
    let times = [4.0, 20.0, 36.0];
    let lya = output_stats_along(&net, &req(Estimator::Lyapunov, 0.0, 0, None), &times).unwrap();
    for (k, &t2) in times.iter().enumerate() {
        let adj = output_stats(&net, &req(Estimator::Adjoint, t2, 0, None)).unwrap();
        for (a, l) in adj.iter().zip(&lya[k]) {
            let r = (a.mean_square - l.mean_square).abs() / l.mean_square;
            assert!(
                r < 1e-4,
                "{} at flight {} s: adjoint {} against Lyapunov {} (rel {r:e}, tol 1e-4)",
                a.output,
                T_START + t2,
                a.mean_square,
                l.mean_square
            );
        }
    }
    // Monte Carlo at 64 s: 240 paths at RK4 2 ms (the Lyapunov answer at
    // 1 ms); its 99 % interval is about ±25 % of the mean square.
    let mc = output_stats_along(
        &net,
        &req(Estimator::MonteCarlo, 0.0, 240, Some(0.002)),
        &[4.0],
    )
    .unwrap();
    for (m, l) in mc[0].iter().zip(&lya[0]) {
        let (lo, hi) = m.interval_99.unwrap();
        assert!(
            lo <= l.mean_square && l.mean_square <= hi,
            "{}: Lyapunov {} outside the Monte Carlo interval [{lo}, {hi}]",
            m.output,
            l.mean_square
        );
        assert!(
            hi - lo < 0.6 * l.mean_square,
            "{}: interval [{lo}, {hi}] too wide to test",
            m.output
        );
    }
}

// ------------------------------------------------------------------ figures

fn write_csv(path: &str, header: &str, rows: &[Vec<f64>]) {
    let mut s = String::from(header);
    s.push('\n');
    for r in rows {
        let line: Vec<String> = r.iter().map(|x| format!("{x:.6e}")).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    std::fs::write(repo(path), s).unwrap();
}

fn xy(path: &str, title: &str, xl: &str, yl: &str, curves: &[(String, Vec<(f64, f64)>)]) {
    let plot = anacomp_recorder::XyPlot {
        title,
        x_label: xl,
        y_label: yl,
        curves: curves
            .iter()
            .map(|(l, p)| anacomp_recorder::Curve {
                label: l,
                points: p,
            })
            .collect(),
    };
    anacomp_recorder::write_xy_plot(&repo(path), &plot).unwrap();
}

/// W(t2, t2 − t̄) against t̄ from one scaled adjoint run (physical units per V*·s).
fn weighting(net: &Netlist, output: &str, t2: f64) -> Vec<(f64, f64)> {
    let sa = anacomp_stats::scaled_adjoint(
        net,
        &anacomp_adjoint::Request {
            input: "I".into(),
            output: output.into(),
            t2,
            mean_square: false,
            step_response: false,
        },
        None,
    )
    .unwrap();
    let wf = anacomp_stats::weighting_function(&sa, None, Some(0.01)).unwrap();
    wf.tbar.iter().copied().zip(wf.w.iter().copied()).collect()
}

/// The flight patch with its clock stopped at flight time `t`: the
/// constant-coefficient vehicle of that instant.
fn frozen(net: &Netlist, t: f64) -> Netlist {
    let mut n = net.clone();
    let i = n.find("T").unwrap();
    match &mut n.elements[i.index()].part {
        Part::TimeBase { start, rate } => {
            *start = (t - T_START) / T_SCALE;
            *rate = 0.0;
        }
        _ => panic!("T is not a time base"),
    }
    n
}

#[test]
#[ignore]
fn make_flight_figures() {
    let flight = load(FLIGHT);
    let fig16 = fig16_derived_from();
    // Weighting functions at four observation times, each one adjoint run
    // (t̄ up to 10 s), with Figure 16's constant t = 80 s function beside them.
    for (output, units, png, csv) in [
        (
            "BM",
            "N·m per V*·s",
            "docs/figures/flight-bm-weighting.png",
            "docs/figures/flight-bm-weighting.csv",
        ),
        (
            "Yd",
            "m/s per V*·s",
            "docs/figures/flight-yd-weighting.png",
            "docs/figures/flight-yd-weighting.csv",
        ),
    ] {
        let mut curves = Vec::new();
        let mut cols = Vec::new();
        for t2 in [10.0, 20.0, 30.0, 40.0] {
            let w = weighting(&flight, output, t2);
            let w: Vec<(f64, f64)> = w.into_iter().filter(|p| p.0 <= 10.0 + 1e-9).collect();
            cols.push(w.clone());
            curves.push((format!("t2 = {} s (flight)", T_START + t2), w));
        }
        let c: Vec<(f64, f64)> = weighting(&fig16, output, 10.0);
        cols.push(c.clone());
        curves.push(("constant t = 80 s (Figure 16)".to_string(), c));
        let rows: Vec<Vec<f64>> = (0..cols[0].len())
            .map(|i| {
                let mut r = vec![cols[0][i].0];
                r.extend(cols.iter().map(|c| c.get(i).map_or(f64::NAN, |p| p.1)));
                r
            })
            .collect();
        write_csv(csv, "tbar,t2=70,t2=80,t2=90,t2=100,constant80", &rows);
        xy(
            png,
            &format!("Flight through max q: W {output}(t2, t2 - tbar), one adjoint run each"),
            "tbar = t2 - t1 (s): how long before t2 the impulse came",
            &format!("W {output} ({units})"),
            &curves,
        );
        for (k, c) in cols.iter().enumerate() {
            let (i, p) = c
                .iter()
                .enumerate()
                .max_by(|a, b| a.1 .1.abs().total_cmp(&b.1 .1.abs()))
                .unwrap();
            println!(
                "{output} column {k}: peak |W| {:.4e} at tbar {:.2} (index {i})",
                p.1, p.0
            );
        }
    }
    // 3σ along the flight: time-varying from rest at 60 s; Figure 16's
    // constant t = 80 s vehicle from rest at 60 s; the vehicle frozen at each
    // instant, stationary.
    let times: Vec<f64> = (0..=80).map(|k| k as f64 * 0.5).collect();
    let r = |m| req(m, 0.0, 0, None);
    let tv = output_stats_along(&flight, &r(Estimator::Lyapunov), &times).unwrap();
    let mut c16 = r(Estimator::Lyapunov);
    c16.intensity = Some(PI);
    let cst = output_stats_along(&fig16, &c16, &times).unwrap();
    let frozen_at: Vec<f64> = (0..=8).map(|k| 60.0 + 5.0 * k as f64).collect();
    let fz: Vec<_> = frozen_at
        .iter()
        .map(|&t| {
            let mut q = r(Estimator::Lyapunov);
            q.t2 = 60.0;
            q.dt = Some(0.002);
            output_stats(&frozen(&flight, t), &q).unwrap()
        })
        .collect();
    let mut rows = Vec::new();
    for (k, t) in times.iter().enumerate() {
        rows.push(vec![
            T_START + t,
            tv[k][0].three_sigma,
            cst[k][0].three_sigma,
            tv[k][1].three_sigma,
            cst[k][1].three_sigma,
        ]);
    }
    write_csv(
        "docs/figures/flight-3sigma.csv",
        "t,tv_3sigma_BM,const80_3sigma_BM,tv_3sigma_Yd,const80_3sigma_Yd",
        &rows,
    );
    let frows: Vec<Vec<f64>> = frozen_at
        .iter()
        .zip(&fz)
        .map(|(t, s)| vec![*t, s[0].three_sigma, s[1].three_sigma])
        .collect();
    write_csv(
        "docs/figures/flight-3sigma-frozen.csv",
        "t,frozen_stationary_3sigma_BM,frozen_stationary_3sigma_Yd",
        &frows,
    );
    for (i, (name, units, png)) in [
        ("BM", "N·m", "docs/figures/flight-3sigma-bm.png"),
        ("Yd", "m/s", "docs/figures/flight-3sigma-yd.png"),
    ]
    .iter()
    .enumerate()
    {
        let curves = vec![
            (
                "time-varying flight, from rest at 60 s".to_string(),
                times
                    .iter()
                    .zip(&tv)
                    .map(|(t, s)| (T_START + t, s[i].three_sigma))
                    .collect::<Vec<_>>(),
            ),
            (
                "constant t = 80 s (Figure 16), from rest at 60 s".to_string(),
                times
                    .iter()
                    .zip(&cst)
                    .map(|(t, s)| (T_START + t, s[i].three_sigma))
                    .collect(),
            ),
            (
                "frozen at each t, stationary".to_string(),
                frozen_at
                    .iter()
                    .zip(&fz)
                    .map(|(t, s)| (*t, s[i].three_sigma))
                    .collect(),
            ),
        ];
        xy(
            png,
            &format!("Flight through max q: 3 sigma {name} along the flight (Lyapunov)"),
            "flight time t (s)",
            &format!("3 sigma {name} ({units})"),
            &curves,
        );
    }
    for (k, t) in times.iter().enumerate() {
        if k % 10 == 0 {
            println!(
                "t {:5.1}: 3σ BM tv {:.4e} const {:.4e} | 3σ Yd tv {:.4} const {:.4}",
                T_START + t,
                tv[k][0].three_sigma,
                cst[k][0].three_sigma,
                tv[k][1].three_sigma,
                cst[k][1].three_sigma
            );
        }
    }
    for (t, s) in frozen_at.iter().zip(&fz) {
        println!(
            "frozen {t}: 3σ BM {:.4e} 3σ Yd {:.4}",
            s[0].three_sigma, s[1].three_sigma
        );
    }
}
