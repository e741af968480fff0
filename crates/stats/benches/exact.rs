//! The statistics of Figure 16 (3σ of Ẏ and BM at t₂ = 10 s, q = π) by each
//! estimator in one criterion run: the exact matrix exponential against the
//! integrating Lyapunov equation and the adjoint, and the exact one from the
//! extracted model alone (the work the peer times). The numpy/scipy peer of the
//! exact one is benches/peers/vanloan.py. Results in docs/performance.md.

use anacomp_netlist::{validate, Netlist, ValidateOptions};
use anacomp_stats::{output_stats, Estimator, ExactModel, LinearModel, StatsRequest};
use criterion::{criterion_group, criterion_main, Criterion};

fn fig16() -> Netlist {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../patchboards/er1193-fig16.yaml"
    );
    let p = anacomp_patch::load_file(std::path::Path::new(path)).unwrap();
    validate(&p, ValidateOptions::default()).unwrap().0
}

fn req(method: Estimator) -> StatsRequest {
    StatsRequest {
        input: "I".into(),
        outputs: vec!["Yd".into(), "BM".into()],
        t2: 10.0,
        intensity: Some(std::f64::consts::PI),
        estimator: method,
        runs: 0,
        seed: 1,
        dt: None,
        linearize: false,
    }
}

fn estimators(c: &mut Criterion) {
    let net = fig16();
    let mut g = c.benchmark_group("stats_fig16_yd_bm");
    g.sample_size(10);
    g.bench_function("exact", |b| {
        b.iter(|| output_stats(&net, &req(Estimator::Exact)).unwrap())
    });
    // The peer's work alone (benches/peers/vanloan.py times only this): the
    // mean squares from the extracted model, with anacomp's second,
    // finer computation for the error estimate included.
    let mut linear = LinearModel::new(&net, "I", &["Yd".into(), "BM".into()]).unwrap();
    let model = ExactModel::new(&mut linear).unwrap().unwrap();
    let t2m = 10.0 * net.run.time_scale;
    g.bench_function("exact_from_the_model", |b| {
        b.iter(|| model.mean_square(std::f64::consts::PI, t2m))
    });
    g.bench_function("lyapunov", |b| {
        b.iter(|| output_stats(&net, &req(Estimator::Lyapunov)).unwrap())
    });
    g.bench_function("adjoint", |b| {
        b.iter(|| output_stats(&net, &req(Estimator::Adjoint)).unwrap())
    });
    g.finish();
}

criterion_group!(benches, estimators);
criterion_main!(benches);
