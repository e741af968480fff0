//! tests/nonlinear.rs: Figure 16 with the cross-flow normal force
//! (patchboards/er1193-fig16-crossflow.yaml, test target `nonlinear` of
//! anacomp-cli), written up in docs/nonlinear.md.
//!
//! - the linear estimators refuse the nonlinear patch, naming the element,
//!   and with --linearize give Figure 16's answer (the cross-flow term's
//!   slope at rest is zero);
//! - statistical linearization reports the closed-form gain 2√(2/π)σ_α for
//!   the α|α| multiplier, and lies inside the Monte Carlo 99 % interval at
//!   the nominal turbulence;
//! - the patch is Figure 16 with the cross-flow term: with k = 0 it is
//!   Figure 16's model exactly.
//!
//! `make_nonlinear_figure` (ignored, about fifteen minutes) writes the three
//! curves of docs/nonlinear.md and the departure at the cross-flow element: `cargo test --release -p anacomp-cli --test
//! nonlinear -- --ignored --nocapture`.

use std::f64::consts::PI;

use anacomp_netlist::Part;
use anacomp_stats::{
    output_stats, statistical_linearization, Estimator, OutputStats, StatsRequest,
};

mod er1193_support;
use er1193_support::*;
const CROSSFLOW: &str = "patchboards/er1193-fig16-crossflow.yaml";
/// The nominal turbulence of Figure 16: L = 304 m, σ = 1.414 m/s.
const SIGMA_NOMINAL: f64 = 1.414;

/// The request at turbulence intensity `sigma` (m/s): q = π (σ/σ₀)², as the
/// Press filter's K is proportional to σ.
fn req(method: Estimator, sigma: f64, t2: f64, runs: usize, outputs: &[&str]) -> StatsRequest {
    StatsRequest {
        input: "I".into(),
        outputs: outputs.iter().map(|s| s.to_string()).collect(),
        t2,
        intensity: Some(PI * (sigma / SIGMA_NOMINAL).powi(2)),
        estimator: method,
        runs,
        seed: 1,
        dt: if method == Estimator::MonteCarlo {
            Some(0.002)
        } else {
            None
        },
        linearize: false,
    }
}

#[test]
fn linear_estimators_refuse_it_and_linearize_only_when_asked() {
    let net = load(CROSSFLOW);
    let r = req(Estimator::Lyapunov, SIGMA_NOMINAL, 10.0, 0, &["BM"]);
    let e = output_stats(&net, &r).unwrap_err().to_string();
    assert!(
        e.contains("nonlinear")
            && (e.contains("absA") || e.contains("Mcf"))
            && e.contains("--linearize"),
        "{e}"
    );
    let e = output_stats(
        &net,
        &StatsRequest {
            estimator: Estimator::Adjoint,
            ..r.clone()
        },
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("Mcf") || e.to_string().contains("absA"),
        "{e}"
    );
    let lin = output_stats(
        &net,
        &StatsRequest {
            linearize: true,
            ..r.clone()
        },
    )
    .unwrap();
    let fig16 = output_stats(&fig16_derived_from(), &r).unwrap();
    let rel = (lin[0].mean_square - fig16[0].mean_square).abs() / fig16[0].mean_square;
    assert!(
        rel < 1e-6,
        "tangent linearization {} against Figure 16 {} (rel {rel:e})",
        lin[0].mean_square,
        fig16[0].mean_square
    );
    // With k = 0 (pot 60 at 0) the statistically linearized patch is Figure 16.
    let mut k0 = net.clone();
    let i = k0.find("Pcf").unwrap();
    if let Part::Pot { setting, .. } = &mut k0.elements[i.index()].part {
        *setting = 0.0;
    }
    let sl = output_stats(
        &k0,
        &StatsRequest {
            estimator: Estimator::StatisticalLinearization,
            ..r
        },
    )
    .unwrap();
    let rel = (sl[0].mean_square - fig16[0].mean_square).abs() / fig16[0].mean_square;
    assert!(
        rel < 1e-9,
        "k = 0: {} against {} (rel {rel:e})",
        sl[0].mean_square,
        fig16[0].mean_square
    );
}

#[test]
fn statistical_linearization_is_inside_monte_carlo_at_the_nominal_sigma() {
    let net = load(CROSSFLOW);
    let t2 = 4.0;
    let outs = ["BM", "alphaN"];
    let sl = statistical_linearization(
        &net,
        &req(
            Estimator::StatisticalLinearization,
            SIGMA_NOMINAL,
            t2,
            0,
            &outs,
        ),
        &[t2],
    )
    .unwrap();
    let (stats, gains) = &sl[0];
    // Booton's gain of the α|α| multiplier is the closed form for its input's σ.
    let g = gains.iter().find(|g| g.element == "Mcf").unwrap();
    assert_eq!(g.input, "alpha");
    let want = 2.0 * (2.0 / PI).sqrt() * g.input_sigma;
    assert!(
        (g.gain - want).abs() < 1e-9 * want,
        "gain {} against 2√(2/π)σ = {want}",
        g.gain
    );
    // 600 paths at RK4 2 ms: a ±15 % interval on the mean square, in seconds.
    let mc = output_stats(
        &net,
        &req(Estimator::MonteCarlo, SIGMA_NOMINAL, t2, 600, &outs),
    )
    .unwrap();
    for (s, m) in stats.iter().zip(&mc) {
        let (lo, hi) = m.interval_99.unwrap();
        assert!(
            lo <= s.mean_square && s.mean_square <= hi,
            "{}: statistical linearization {:e} outside the Monte Carlo interval [{lo:e}, {hi:e}]",
            s.output,
            s.mean_square
        );
    }
}

fn three(o: &[OutputStats]) -> f64 {
    o[0].three_sigma
}

#[test]
#[ignore]
fn make_nonlinear_figure() {
    let net = load(CROSSFLOW);
    let t2 = 10.0;
    // (σ multiple of the nominal, Monte Carlo paths): more paths where the
    // methods part, so the interval can tell them apart.
    // (σ multiple of the nominal, Monte Carlo paths).
    let points = [
        (1.0, 2000),
        (4.0, 1000),
        (8.0, 1000),
        (16.0, 1000),
        (32.0, 2000),
    ];
    let mut rows = Vec::new();
    let mut curves: Vec<(String, Vec<(f64, f64)>)> = vec![
        ("Monte Carlo (the nonlinear patch)".into(), vec![]),
        ("Monte Carlo 99 % interval, low".into(), vec![]),
        ("Monte Carlo 99 % interval, high".into(), vec![]),
        ("statistical linearization (Booton)".into(), vec![]),
        ("linear (tangent at rest, --linearize)".into(), vec![]),
    ];
    for (f, runs) in points {
        let sigma = SIGMA_NOMINAL * f;
        let outs = ["BM", "alphaN", "Mcf"];
        let sl = statistical_linearization(
            &net,
            &req(Estimator::StatisticalLinearization, sigma, t2, 0, &outs),
            &[t2],
        )
        .unwrap();
        let lin = output_stats(
            &net,
            &StatsRequest {
                linearize: true,
                ..req(Estimator::Lyapunov, sigma, t2, 0, &outs)
            },
        )
        .unwrap();
        let mc = output_stats(&net, &req(Estimator::MonteCarlo, sigma, t2, runs, &outs)).unwrap();
        let (lo, hi) = mc[0].interval_99.unwrap();
        let k3 = |v: f64| 3.0 * v.max(0.0).sqrt();
        // What docs/nonlinear.md §5 says: statistical linearization inside the
        // interval at every σ; the linear answer outside it from 8× up.
        assert!(
            lo <= sl[0].0[0].mean_square && sl[0].0[0].mean_square <= hi,
            "σ {sigma}: statistical linearization outside [{lo:e}, {hi:e}]"
        );
        if f >= 8.0 {
            assert!(
                lin[0].mean_square < lo,
                "σ {sigma}: linear inside the interval"
            );
        }
        let g = &sl[0].1[0];
        println!(
            "σ = {sigma:.3} m/s: 3σ BM MC {:.5e} [{:.5e}, {:.5e}] (N {runs}), SL {:.5e}, linear {:.5e}; σ_α {:.4e} rad, N {:.4e}; ms Mcf MC {:.5e} [{:.5e}, {:.5e}], SL {:.5e} (SL/MC {:.4})",
            three(&mc),
            k3(lo),
            k3(hi),
            three(&sl[0].0),
            three(&lin),
            g.input_sigma * 0.2,
            g.gain,
            mc[2].mean_square,
            mc[2].interval_99.unwrap().0,
            mc[2].interval_99.unwrap().1,
            sl[0].0[2].mean_square,
            sl[0].0[2].mean_square / mc[2].mean_square
        );
        rows.push(vec![
            sigma,
            three(&mc),
            k3(lo),
            k3(hi),
            three(&sl[0].0),
            three(&lin),
            mc[1].three_sigma,
            sl[0].0[1].three_sigma,
            lin[1].three_sigma,
            g.input_sigma * 0.2,
            g.gain,
            mc[2].mean_square,
            mc[2].interval_99.unwrap().0,
            mc[2].interval_99.unwrap().1,
            sl[0].0[2].mean_square,
            runs as f64,
        ]);
        // Per unit of turbulence intensity: the linear answer is a flat line.
        for (c, v) in
            curves
                .iter_mut()
                .zip([three(&mc), k3(lo), k3(hi), three(&sl[0].0), three(&lin)])
        {
            c.1.push((sigma, v / sigma));
        }
    }
    let mut s = String::from("sigma_w,mc_3sigma_BM,mc_99_low,mc_99_high,sl_3sigma_BM,linear_3sigma_BM,mc_3sigma_alphaN,sl_3sigma_alphaN,linear_3sigma_alphaN,sl_sigma_alpha_rad,sl_gain_Mcf,mc_ms_Mcf,mc_ms_Mcf_99_low,mc_ms_Mcf_99_high,sl_ms_Mcf,mc_runs\n");
    for r in &rows {
        let line: Vec<String> = r.iter().map(|x| format!("{x:.6e}")).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    std::fs::write(repo("docs/figures/nonlinear-3sigma-bm.csv"), s).unwrap();
    let plot = anacomp_recorder::XyPlot {
        title: "Cross-flow normal force: 3 sigma BM per unit turbulence sigma, t2 = 10 s",
        x_label: "turbulence intensity sigma_w (m/s), L = 304 m",
        y_label: "3 sigma BM / sigma_w (N·m per m/s)",
        curves: curves
            .iter()
            .map(|(l, p)| anacomp_recorder::Curve {
                label: l,
                points: p,
            })
            .collect(),
    };
    anacomp_recorder::write_xy_plot(&repo("docs/figures/nonlinear-3sigma-bm.png"), &plot).unwrap();

    // Where Booton's gain must fall short: the cross-flow element's own
    // output. For Gaussian α, E[(α|α|)²] = 3σ⁴ while the equivalent gain
    // carries (N σ)² = (8/π) σ⁴: statistical linearization is low by
    // 1 − 8/(3π) = 15.1 % in the mean square, at any σ. Many paths (t2 = 4 s
    // to afford them) so the interval can show it.
    let t2 = 4.0;
    let outs = ["Mcf", "alpha"];
    let runs = 12000;
    let sl = statistical_linearization(
        &net,
        &req(
            Estimator::StatisticalLinearization,
            SIGMA_NOMINAL,
            t2,
            0,
            &outs,
        ),
        &[t2],
    )
    .unwrap();
    let mc = output_stats(
        &net,
        &req(Estimator::MonteCarlo, SIGMA_NOMINAL, t2, runs, &outs),
    )
    .unwrap();
    let (lo, hi) = mc[0].interval_99.unwrap();
    let ratio = sl[0].0[0].mean_square / mc[0].mean_square;
    // §6: below the interval, near the Gaussian ratio.
    assert!(sl[0].0[0].mean_square < lo, "Mcf: no visible departure");
    assert!(
        (ratio - 8.0 / (3.0 * PI)).abs() < 0.05,
        "Mcf: SL/MC {ratio}"
    );
    println!(
        "Mcf at σ nominal, t2 {t2} s: ms MC {:.5e} [{lo:.5e}, {hi:.5e}] (N {runs}), SL {:.5e}; SL/MC {ratio:.4} (Gaussian α: 8/(3π) = {:.4}); ms alpha MC {:.5e} SL {:.5e}",
        mc[0].mean_square,
        sl[0].0[0].mean_square,
        8.0 / (3.0 * PI),
        mc[1].mean_square,
        sl[0].0[1].mean_square
    );
    std::fs::write(
        repo("docs/figures/nonlinear-mcf-departure.csv"),
        format!(
            "sigma_w,t2,mc_runs,mc_ms_Mcf,mc_ms_Mcf_99_low,mc_ms_Mcf_99_high,sl_ms_Mcf,sl_over_mc,gaussian_8_over_3pi,mc_ms_alpha,sl_ms_alpha\n{SIGMA_NOMINAL},{t2},{runs},{:e},{lo:e},{hi:e},{:e},{ratio:.6},{:.6},{:e},{:e}\n",
            mc[0].mean_square,
            sl[0].0[0].mean_square,
            8.0 / (3.0 * PI),
            mc[1].mean_square,
            sl[0].0[1].mean_square
        ),
    )
    .unwrap();
}

/// The request for the small loops of tests/nonlinear/: input U, output X,
/// t₂ = 8 s (eight time constants), the patch's own intensity.
fn loop_req(method: Estimator, runs: usize) -> StatsRequest {
    StatsRequest {
        input: "U".into(),
        outputs: vec!["X".into()],
        t2: 8.0,
        intensity: None,
        estimator: method,
        runs,
        seed: 1,
        dt: Some(0.01),
        linearize: false,
    }
}

/// E[x²] of the stationary density ∝ exp(−2V(x)/q) of dx = −V′(x) dt + dW
/// (Fokker–Planck), by the trapezoid rule on [−3, 3] (the density is below
/// 1e-30 beyond): the exact answer for a first-order loop.
fn fokker_planck_ms(v: impl Fn(f64) -> f64, q: f64) -> f64 {
    // ±8: the relay's density e^{−4|x|} leaves 1e-12 of its second moment
    // beyond (±3 left 2e-4, more than the 1e-6 asked of it).
    let n = 160_000;
    let h = 16.0 / n as f64;
    let (mut s0, mut s2) = (0.0, 0.0);
    for i in 0..=n {
        let x = -8.0 + i as f64 * h;
        let w = (-2.0 * v(x) / q).exp() * if i == 0 || i == n { 0.5 } else { 1.0 };
        s0 += w;
        s2 += w * x * x;
    }
    s2 / s0
}

/// The comparator/limiter family's rules on small noise-driven loops,
/// against Monte Carlo of the real switching runs (2000 paths, RK4 10 ms):
/// statistical linearization inside the 99 % interval; for the limiter the
/// exact Fokker–Planck answer inside it too, and the tangent linearization
/// at rest outside it.
#[test]
fn relay_and_limiter_loops_against_monte_carlo() {
    // x' = −0.5x − sat(x) + u, sat to ±0.2, q = 0.2.
    let net = load("tests/nonlinear/limiter-leak-noise.yaml");
    let sl = output_stats(&net, &loop_req(Estimator::StatisticalLinearization, 0)).unwrap();
    let mc = output_stats(&net, &loop_req(Estimator::MonteCarlo, 2000)).unwrap();
    let lin = output_stats(
        &net,
        &StatsRequest {
            linearize: true,
            ..loop_req(Estimator::Lyapunov, 0)
        },
    )
    .unwrap();
    let sat_integral = |x: f64| {
        if x.abs() < 0.2 {
            x * x / 2.0
        } else {
            0.2 * x.abs() - 0.02
        }
    };
    let exact = fokker_planck_ms(|x| 0.25 * x * x + sat_integral(x), 0.2);
    let (lo, hi) = mc[0].interval_99.unwrap();
    println!(
        "limiter loop: E[x²] MC {:.5e} [{lo:.5e}, {hi:.5e}], statistical linearization {:.5e}, Fokker–Planck {exact:.5e}, tangent at rest {:.5e}",
        mc[0].mean_square, sl[0].mean_square, lin[0].mean_square
    );
    assert!(lo <= sl[0].mean_square && sl[0].mean_square <= hi);
    assert!(lo <= exact && exact <= hi, "Fokker–Planck {exact} outside");
    assert!(lin[0].mean_square < lo, "the tangent at rest should be low");
    // x' = −x − 0.2 sgn z + u, z' = x − z.
    let net = load("tests/nonlinear/relay-lag-noise.yaml");
    let sl = output_stats(&net, &loop_req(Estimator::StatisticalLinearization, 0)).unwrap();
    let mc = output_stats(&net, &loop_req(Estimator::MonteCarlo, 2000)).unwrap();
    let (lo, hi) = mc[0].interval_99.unwrap();
    println!(
        "relay on a lag: E[x²] MC {:.5e} [{lo:.5e}, {hi:.5e}], statistical linearization {:.5e}, without the relay {:.5e}",
        mc[0].mean_square, sl[0].mean_square, 0.1
    );
    assert!(lo <= sl[0].mean_square && sl[0].mean_square <= hi);
    assert!(hi < 0.1, "the relay should visibly damp the loop");
}

/// The relay alone in a first-order loop: statistical linearization's
/// answer is the closed form π q²/(8k²), π/4 of the exact q²/(2k²); the
/// machine's own run of it is a sliding mode at every zero that its held
/// noise cannot carry through, which Monte Carlo reports by name.
#[test]
fn the_relay_alone_departs_by_pi_over_4_and_its_run_slides() {
    let net = load("tests/nonlinear/relay-noise.yaml");
    let sl = output_stats(&net, &loop_req(Estimator::StatisticalLinearization, 0)).unwrap();
    let (q, k) = (0.2, 0.4);
    let booton = PI * q * q / (8.0 * k * k);
    let exact = fokker_planck_ms(|x| k * x.abs(), q);
    assert!((exact - q * q / (2.0 * k * k)).abs() < 1e-6 * exact);
    println!(
        "relay alone: statistical linearization {:.6e}, π q²/8k² {booton:.6e}, exact {exact:.6e}",
        sl[0].mean_square
    );
    // Eight time constants from rest: within 1e-3 of the stationary value.
    assert!((sl[0].mean_square - booton).abs() < 1e-3 * booton);
    let e = output_stats(&net, &loop_req(Estimator::MonteCarlo, 20))
        .unwrap_err()
        .to_string();
    assert!(e.contains("`C`") && e.contains("sliding mode"), "{e}");
}
