//! The statistics of Figure 16 (3σ of Ẏ and BM at t₂ = 10 s, q = π) by each
//! estimator in one criterion run: the exact matrix exponential against the
//! integrating Lyapunov equation and the adjoint, and the exact one from the
//! extracted model alone (the work the peer times); and the 10 × 10 sweep's
//! 100 models, whose peer is benches/peers/sweep_vanloan.py. The numpy/scipy peer of the
//! exact one is benches/peers/vanloan.py. Results in docs/performance.md.

use anacomp_netlist::{validate, Netlist, ValidateOptions};
use anacomp_stats::{
    output_stats, output_stats_fine, Estimator, ExactModel, LinearModel, StatsRequest,
};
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

/// The 10 × 10 sweep's models (P23 × P14, the pots g₂ and a₀ move; the
/// grid of docs/performance.md's "Sweeps"), as the peer
/// benches/peers/sweep_vanloan.py gets them from `dump_sweep_models`.
fn sweep_nets(net: &Netlist) -> Vec<Netlist> {
    let (p23, p14) = (net.find("P23").unwrap(), net.find("P14").unwrap());
    let mut out = Vec::new();
    for i in 0..10 {
        for j in 0..10 {
            let mut n = net.clone();
            for (id, v) in [
                (p23, 0.2 + 0.4 * i as f64 / 9.0),
                (p14, 0.1 + 0.2 * j as f64 / 9.0),
            ] {
                if let anacomp_netlist::Part::Pot { setting, .. } = &mut n.elements[id.index()].part
                {
                    *setting = v;
                }
            }
            out.push(n);
        }
    }
    out
}

fn sweep(c: &mut Criterion) {
    let net = fig16();
    let nets = sweep_nets(&net);
    let outputs = vec!["BM".to_string(), "Yd".to_string()];
    let t2m = 10.0 * net.run.time_scale;
    let models: Vec<ExactModel> = nets
        .iter()
        .map(|n| {
            let mut l = LinearModel::new(n, "I", &outputs).unwrap();
            ExactModel::new(&mut l).unwrap().unwrap()
        })
        .collect();
    let mut g = c.benchmark_group("sweep_fig16_10x10");
    g.sample_size(10);
    // The peer's work: the 100 models' mean squares, the models made
    // before the clock starts; a sweep reports no error estimate, so
    // neither computes one.
    g.bench_function("exact_from_the_models", |b| {
        b.iter(|| {
            models
                .iter()
                .map(|m| m.mean_square_alone(std::f64::consts::PI, t2m)[0])
                .sum::<f64>()
        })
    });
    // And what `anacomp sweep` does at each point from its netlist:
    // compile, extract, the same numbers.
    g.bench_function("exact_from_the_netlists", |b| {
        b.iter(|| {
            nets.iter()
                .map(|n| output_stats_fine(n, &req(Estimator::Exact)).unwrap()[0].mean_square)
                .sum::<f64>()
        })
    });
    g.finish();
}

criterion_group!(benches, estimators, sweep);
criterion_main!(benches);
