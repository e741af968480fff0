//! Criterion benches for `anacomp-ode`, the numerical integrator under the engine's run loop
//! (below `anacomp-run`). The 12-state linear system stands in for a mid-sized patch: six
//! damped oscillators, each a pair of integrators closed through a summer.

use anacomp_ode::{Dopri5, FnSystem, Rk4, Tolerances};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

const N: usize = 12;

fn linear_system() -> FnSystem<impl FnMut(f64, &[f64], &mut [f64])> {
    FnSystem::new(N, |_t, y: &[f64], dy: &mut [f64]| {
        for j in 0..N / 2 {
            let w = 1.0 + j as f64;
            let (x, v) = (y[2 * j], y[2 * j + 1]);
            dy[2 * j] = v;
            // Weak coupling to the neighbour keeps the compiler from splitting the blocks.
            let next = y[(2 * j + 2) % N];
            dy[2 * j + 1] = -w * w * x - 0.1 * v + 0.01 * next;
        }
    })
}

fn initial() -> [f64; N] {
    let mut y = [0.0; N];
    for (i, yi) in y.iter_mut().enumerate() {
        *yi = if i % 2 == 0 { 1.0 } else { 0.0 };
    }
    y
}

fn bench_rk4(c: &mut Criterion) {
    c.bench_function("rk4_linear12_10000_steps", |b| {
        let mut sys = linear_system();
        let mut rk = Rk4::new(N);
        b.iter(|| {
            let mut y = initial();
            let dt = 1e-3;
            for i in 0..10_000 {
                rk.step(&mut sys, i as f64 * dt, &mut y, dt).unwrap();
            }
            black_box(y)
        })
    });
}

fn bench_dopri5(c: &mut Criterion) {
    c.bench_function("dopri5_linear12_t10", |b| {
        let mut sys = linear_system();
        let mut dp = Dopri5::new(N, Tolerances::default());
        b.iter(|| {
            dp.reset();
            let (mut t, mut y) = (0.0, initial());
            while t < 10.0 {
                dp.step(&mut sys, &mut t, &mut y, 10.0).unwrap();
            }
            black_box(y)
        })
    });
}

criterion_group!(benches, bench_rk4, bench_dopri5);
criterion_main!(benches);
