//! `output_stats_fine` (what a sweep calls: no error estimate) gives the
//! mean squares, σ and 3σ of `output_stats` bit for bit, for each estimator
//! that skips work for it, on Figure 16.

use anacomp_netlist::{validate, ValidateOptions};
use anacomp_stats::{output_stats, output_stats_fine, Estimator, StatsRequest};

#[test]
fn the_fine_statistics_are_the_full_ones_without_the_estimate() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../patchboards/er1193-fig16.yaml"
    );
    let patch = anacomp_patch::load_file(std::path::Path::new(path)).unwrap();
    let net = validate(&patch, ValidateOptions::default()).unwrap().0;
    for (estimator, t2, dt) in [
        (Estimator::Exact, 10.0, None),
        // Short records keep the integrating estimators cheap.
        (Estimator::Lyapunov, 2.0, Some(2e-3)),
        (Estimator::Adjoint, 2.0, Some(2e-3)),
    ] {
        let req = StatsRequest {
            input: "I".into(),
            outputs: vec!["Yd".into(), "BM".into()],
            t2,
            intensity: Some(std::f64::consts::PI),
            estimator,
            runs: 0,
            seed: 1,
            dt,
            linearize: false,
        };
        let full = output_stats(&net, &req).unwrap();
        let fine = output_stats_fine(&net, &req).unwrap();
        for (f, g) in full.iter().zip(&fine) {
            assert_eq!(f.output, g.output);
            assert_eq!(
                f.mean_square.to_bits(),
                g.mean_square.to_bits(),
                "{estimator:?} {}",
                f.output
            );
            assert_eq!(f.three_sigma.to_bits(), g.three_sigma.to_bits());
            assert!(f.error_estimate.is_finite() && g.error_estimate.is_nan());
        }
    }
}
