//! Monte Carlo of Figure 16 (BM and Ẏ at t₂ = 10 s, q = π, RK4 at 1 ms, a
//! new noise value every step, N = 2000): the batched study on one thread
//! and on two, the Gaussians it draws alone, its matrix steps alone, and
//! the per-path runs it
//! replaced (200 paths: a path costs the same whichever path it is). The
//! numpy peer is benches/peers/montecarlo.py. Results in docs/performance.md.

use anacomp_netlist::{validate, Netlist, ValidateOptions};
use anacomp_stats::{monte_carlo_sums_by, Estimator, PathRun, StatsRequest};
use criterion::{criterion_group, criterion_main, Criterion};

fn fig16() -> Netlist {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../patchboards/er1193-fig16.yaml"
    );
    let p = anacomp_patch::load_file(std::path::Path::new(path)).unwrap();
    validate(&p, ValidateOptions::default()).unwrap().0
}

fn req(runs: usize) -> StatsRequest {
    StatsRequest {
        input: "I".into(),
        outputs: vec!["Yd".into(), "BM".into()],
        t2: 10.0,
        intensity: Some(std::f64::consts::PI),
        estimator: Estimator::MonteCarlo,
        runs,
        seed: 1,
        dt: Some(1e-3),
        linearize: false,
    }
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

fn study(c: &mut Criterion) {
    let net = fig16();
    let (one, two) = (pool(1), pool(2));
    let mut g = c.benchmark_group("montecarlo_fig16");
    g.sample_size(10);
    let n2000 = req(2000);
    let batched = PathRun::default();
    g.bench_function("n2000/batched/1-thread", |b| {
        b.iter(|| one.install(|| monte_carlo_sums_by(&net, &n2000, 0..2000, &[10.0], batched)))
    });
    g.bench_function("n2000/batched/2-threads", |b| {
        b.iter(|| two.install(|| monte_carlo_sums_by(&net, &n2000, 0..2000, &[10.0], batched)))
    });
    // What the batched study spends on its noise: 2000 paths × 10,000 ticks,
    // as the study draws them: batches of DEFAULT_LANES paths, eight ticks
    // of the whole batch at a time (`gaussian_grid`), a Box–Muller pair
    // for each two ticks, each pair's half of the hash shared by the batch's
    // paths.
    g.bench_function("n2000/gaussians-only/1-thread", |b| {
        let lanes = anacomp_stats::DEFAULT_LANES;
        let mut grid = vec![0.0; 8 * lanes];
        let mut ph = [0u64; 4];
        b.iter(|| {
            let mut s = 0.0;
            for k0 in (0..2000u64).step_by(lanes) {
                let seeds: Vec<u64> = (k0..(k0 + lanes as u64).min(2000)).map(|k| 1 + k).collect();
                let cells = &mut grid[..8 * seeds.len()];
                for t0 in (0..10_000u64).step_by(8) {
                    anacomp_program::pair_hashes(t0, &mut ph);
                    anacomp_program::gaussian_grid(&seeds, &ph, 1.0, cells);
                    s += cells[0];
                }
            }
            s
        })
    });
    // The same one path at a time from the tick (`gaussian_block`), as
    // before the shared hashes and the grids.
    g.bench_function("n2000/gaussians-only-unshared/1-thread", |b| {
        let mut block = vec![0.0; 128];
        b.iter(|| {
            let mut s = 0.0;
            for k in 0..2000u64 {
                for t0 in (0..10_000u64).step_by(128) {
                    let len = (10_000 - t0).min(128) as usize;
                    anacomp_program::gaussian_block(1 + k, t0, &mut block[..len]);
                    s += block[0];
                }
            }
            s
        })
    });
    // And on its matrix steps: the batch kernel alone, 2000 paths × 10,000
    // steps in batches of DEFAULT_LANES, a constant input.
    let keep: Vec<_> = ["I", "Yd", "BM"]
        .iter()
        .map(|s| net.find(s).unwrap())
        .collect();
    let prog = anacomp_program::Program::compile(&net.upstream_of(&keep)).unwrap();
    let l = prog.lti_rk4(1e-3).unwrap();
    g.bench_function("n2000/matrix-steps-only/1-thread", |b| {
        let lanes = anacomp_stats::DEFAULT_LANES;
        let mut bufs = l.batch_states(lanes);
        for r in l.n..l.n + l.wu {
            bufs.fill_row(r, 1e-3);
        }
        b.iter(|| {
            for _ in 0..2000 / lanes + 1 {
                for _ in 0..10_000 {
                    l.step_batch(&mut bufs);
                }
            }
            bufs.current()[0]
        })
    });
    let n200 = req(200);
    for (name, how) in [
        ("n200/old-recompiled/1-thread", PathRun::Recompiled),
        ("n200/per-path-one-compile/1-thread", PathRun::PerPath),
        ("n200/batched/1-thread", batched),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| one.install(|| monte_carlo_sums_by(&net, &n200, 0..200, &[10.0], how)))
        });
    }
    g.finish();
}

criterion_group!(benches, study);
criterion_main!(benches);
