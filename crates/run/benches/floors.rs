//! The engine against its floor: each bench patch run by `anacomp_run::run`
//! (RK4 at 1 ms for 10 s, two signals sampled every 10 ms, the overload watch
//! on every amplifier) and by its hand-compiled floor (the same ODE as one
//! plain Rust function with the constants inlined, in a plain RK4 loop), side
//! by side in one criterion run. docs/performance.md quotes the ratios.
//!
//!     cargo bench -p anacomp-run --bench floors

#[path = "floor/mod.rs"]
mod floor;

use std::hint::black_box;

use anacomp_netlist::{validate, ValidateOptions};
use anacomp_program::Program;
use anacomp_run::{run, Record, RunOptions, Solver};
use criterion::{criterion_group, criterion_main, Criterion};

fn repo(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn engine(c: &mut Criterion) {
    let mut g = c.benchmark_group("rk4_1ms_10s");
    for (name, path, _) in floor::PATCHES {
        let patch = anacomp_patch::load_file(&repo(path)).unwrap();
        let (net, _) = validate(&patch, ValidateOptions::default()).unwrap();
        let prog = Program::compile(&net).unwrap();
        let slots: Vec<u32> = prog.state_slots().take(2).collect();
        let opts = RunOptions {
            solver: Some(Solver::rk4(1e-3).unwrap()),
            until: Some(10.0),
            sample: Some(0.01),
            record: Record::Slots(slots),
            ..RunOptions::default()
        };
        g.bench_function(format!("{name}/engine"), |b| {
            b.iter(|| run(&net, &prog, &opts).unwrap())
        });
        let mut trace = Vec::with_capacity(1001);
        match name {
            "fig16" => g.bench_function("fig16/floor", |b| {
                b.iter(|| {
                    floor::run_fig16(
                        black_box(&floor::fig16::Y0),
                        &[0.0],
                        1e-3,
                        10_000,
                        10,
                        &mut trace,
                    )
                })
            }),
            "van_der_pol" => g.bench_function("van_der_pol/floor", |b| {
                b.iter(|| {
                    floor::run_van_der_pol(
                        black_box(&floor::van_der_pol::Y0),
                        &[],
                        1e-3,
                        10_000,
                        10,
                        &mut trace,
                    )
                })
            }),
            "lorenz" => g.bench_function("lorenz/floor", |b| {
                b.iter(|| {
                    floor::run_lorenz(
                        black_box(&floor::lorenz::Y0),
                        &[],
                        1e-3,
                        10_000,
                        10,
                        &mut trace,
                    )
                })
            }),
            other => unreachable!("no floor for {other}"),
        };
    }
    g.finish();
}

criterion_group!(benches, engine);
criterion_main!(benches);
