//! The exact estimator against an independent integration: the Lyapunov
//! differential equation Ṗ = AP + PAᵀ + q BBᵀ, P(0) = 0, written out here on
//! the model anacomp extracts and integrated by Dormand–Prince at rtol 1e-12
//! (none of `ExactModel`'s series, doublings or balancing). Issue 12 asks the
//! exact path to agree with dopri5 at rtol 1e-12 to ≤ 1e-10 (relative).

use anacomp_netlist::{validate, ValidateOptions};
use anacomp_ode::{Dopri5, FnSystem, Tolerances};
use anacomp_stats::{ExactModel, LinearModel};

/// c P(t2) cᵀ for each row of `c`, by dopri5 on the n² entries of P.
fn lyapunov_dopri5(a: &[f64], b: &[f64], c: &[Vec<f64>], q: f64, t2: f64) -> Vec<f64> {
    let n = b.len();
    let mut sys = FnSystem::new(n * n, |_t, p: &[f64], dp: &mut [f64]| {
        for i in 0..n {
            for j in 0..n {
                let mut s = q * b[i] * b[j];
                for k in 0..n {
                    s += a[i * n + k] * p[k * n + j] + p[i * n + k] * a[j * n + k];
                }
                dp[i * n + j] = s;
            }
        }
    });
    let tol = Tolerances {
        rtol: 1e-12,
        // The entries of P start at 0: an absolute floor far below the
        // mean squares compared (1e-4 and more, machine units²).
        atol: 1e-18,
        h_min: 0.0,
        max_steps: 10_000_000,
        ..Tolerances::default()
    };
    let mut solver = Dopri5::new(n * n, tol);
    let (mut t, mut p) = (0.0, vec![0.0; n * n]);
    while t < t2 {
        solver.step(&mut sys, &mut t, &mut p, t2).unwrap();
    }
    c.iter()
        .map(|row| {
            (0..n)
                .map(|i| row[i] * (0..n).map(|j| p[i * n + j] * row[j]).sum::<f64>())
                .sum()
        })
        .collect()
}

#[test]
fn exact_agrees_with_dopri5_at_rtol_1e_12_on_figure_16() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../patchboards/er1193-fig16.yaml"
    );
    let patch = anacomp_patch::load_file(std::path::Path::new(path)).unwrap();
    let net = validate(&patch, ValidateOptions::default()).unwrap().0;
    let outputs = vec!["Yd".to_string(), "BM".to_string()];
    let mut linear = LinearModel::new(&net, "I", &outputs).unwrap();
    let (a, b, c, _) = linear.at(0.0).unwrap();
    let n = a.nrows();
    let a_rows: Vec<f64> = (0..n * n).map(|k| a[(k / n, k % n)]).collect();
    let b: Vec<f64> = b.iter().copied().collect();
    let c_rows: Vec<Vec<f64>> = (0..c.nrows())
        .map(|r| c.row(r).iter().copied().collect())
        .collect();
    let q = std::f64::consts::PI;
    let t2 = 10.0 * net.run.time_scale;
    let reference = lyapunov_dopri5(&a_rows, &b, &c_rows, q, t2);
    let exact = ExactModel::new(&mut linear).unwrap().unwrap();
    let (ms, err) = exact.mean_square(q, t2);
    for (k, name) in outputs.iter().enumerate() {
        let rel = (ms[k] - reference[k]).abs() / reference[k];
        assert!(
            rel <= 1e-10,
            "{name}: exact {} vs dopri5 rtol 1e-12 {} (rel {rel:e}, tol 1e-10)",
            ms[k],
            reference[k]
        );
        // The rounding estimate is far inside that.
        assert!(err[k] <= 1e-11 * ms[k], "{name}: estimate {}", err[k]);
        eprintln!(
            "{name}: exact {} dopri5 {} rel {rel:e}",
            ms[k], reference[k]
        );
    }
}
