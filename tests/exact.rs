//! tests/exact.rs: the exact estimator (`anacomp stats --method exact`, Van
//! Loan's matrix exponential) against the integrating estimators on Figure
//! 16, and its refusal of a time-varying patch. Written up in
//! docs/performance.md (exact statistics) and docs/spectra.md.

mod cli_support;
use cli_support::*;

use anacomp_netlist::{validate, Netlist, ValidateOptions};
use anacomp_stats::{output_stats, Estimator, OutputStats, StatsRequest};

fn fig16() -> Netlist {
    let p = anacomp_patch::load_file(&root().join("patchboards/er1193-fig16.yaml")).unwrap();
    validate(&p, ValidateOptions::default()).unwrap().0
}

fn req(method: Estimator, dt: Option<f64>) -> StatsRequest {
    StatsRequest {
        input: "I".into(),
        outputs: vec!["Yd".into(), "BM".into()],
        t2: 10.0,
        intensity: Some(std::f64::consts::PI),
        estimator: method,
        runs: 0,
        seed: 1,
        dt,
        linearize: false,
    }
}

fn rel(a: &OutputStats, b: &OutputStats) -> f64 {
    (a.mean_square - b.mean_square).abs() / b.mean_square.abs()
}

#[test]
fn exact_agrees_with_the_lyapunov_equation_and_the_adjoint_on_figure_16() {
    let net = fig16();
    let exact = output_stats(&net, &req(Estimator::Exact, None)).unwrap();
    // RK4 at 1 ms of machine time: its step error is far below 1e-8.
    let lya = output_stats(&net, &req(Estimator::Lyapunov, Some(1e-3))).unwrap();
    let adj = output_stats(&net, &req(Estimator::Adjoint, Some(1e-3))).unwrap();
    for i in 0..2 {
        let (e, l, a) = (&exact[i], &lya[i], &adj[i]);
        assert!(e.mean_square > 0.0);
        assert!(
            rel(e, l) <= 1e-8,
            "{}: exact {} vs Lyapunov RK4 1 ms {} (rel {:e}, tol 1e-8)",
            e.output,
            e.mean_square,
            l.mean_square,
            rel(e, l)
        );
        assert!(
            rel(e, a) <= 1e-8,
            "{}: exact {} vs adjoint RK4 1 ms {} (rel {:e}, tol 1e-8)",
            e.output,
            e.mean_square,
            a.mean_square,
            rel(e, a)
        );
        // Its own rounding estimate is tiny, and the step-doubling one of the
        // integrating estimators covers the difference.
        assert!(e.error_estimate <= 1e-11 * e.mean_square, "{e:?}");
    }
}

#[test]
fn the_cli_prints_the_exact_estimate_and_refuses_a_time_varying_patch() {
    let o = anacomp(&[
        "stats",
        "patchboards/er1193-fig16.yaml",
        "--input",
        "I",
        "--output",
        "BM",
        "--output",
        "Yd",
        "--intensity",
        "3.141592653589793",
        "--method",
        "exact",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let net = fig16();
    let lib = output_stats(
        &net,
        &StatsRequest {
            outputs: vec!["BM".into(), "Yd".into()],
            ..req(Estimator::Exact, None)
        },
    )
    .unwrap();
    for (r, l) in v["results"].as_array().unwrap().iter().zip(&lib) {
        assert_eq!(r["method"], "exact");
        assert_eq!(r["three_sigma"].as_f64().unwrap(), l.three_sigma);
    }
    // The table names the method as `--method` takes it.
    let o = anacomp(&[
        "stats",
        "patchboards/er1193-fig16.yaml",
        "--input",
        "I",
        "--output",
        "BM",
        "--intensity",
        "3.141592653589793",
        "--method",
        "exact",
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains(" exact (±"), "{text}");

    let dir = tempfile::tempdir().unwrap();
    let tv = dir.path().join("tv.yaml");
    std::fs::write(
        &tv,
        "title: time-varying\nmachine: { preset: er1193 }\nelements:\n\
  - {id: U, kind: noise, intensity: 1, seed: 1}\n\
  - {id: T, kind: timebase, rate: 0.1}\n\
  - {id: M, kind: multiplier, inputs: [{from: T}, {from: U}]}\n\
  - {id: X, kind: integrator, inputs: [{from: M}, {from: P}]}\n\
  - {id: P, kind: pot, setting: 0.5, input: X}\n\
recorder:\n  channels: [{signal: X}]\n",
    )
    .unwrap();
    let o = anacomp(&[
        "stats",
        tv.to_str().unwrap(),
        "--input",
        "U",
        "--output",
        "X",
        "--t2",
        "5",
        "--method",
        "exact",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("time-invariant") && err.contains("--method lyapunov"),
        "{err}"
    );
}
