//! Large patches (docs/performance.md, "Large patches"): what `anacomp check`
//! and `anacomp run` do before the first step, on the generated patch of
//! `examples/big_patch.rs` at 10k and 100k elements: parse the YAML, validate
//! it into a netlist, compile the program. The three stages are also timed
//! apart, so a regression shows where it is.

use anacomp_netlist::{validate, ValidateOptions};
use anacomp_program::Program;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

#[path = "../examples/big_patch.rs"]
mod big_patch;

fn large(c: &mut Criterion) {
    // The 100k-element text is about 24 MiB: over no limit of the default budget.
    let mut g = c.benchmark_group("large_patch");
    g.sample_size(10);
    for blocks in [1_000usize, 10_000] {
        let text = big_patch::big_patch(blocks);
        let n = 1 + 10 * blocks;
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(
            BenchmarkId::new("load_validate_compile", n),
            &text,
            |b, t| {
                b.iter(|| {
                    let p = anacomp_patch::load_str("big.yaml", t).unwrap();
                    let (net, _) = validate(&p, ValidateOptions::default()).unwrap();
                    Program::compile(&net).unwrap()
                })
            },
        );
        let p = anacomp_patch::load_str("big.yaml", &text).unwrap();
        let (net, _) = validate(&p, ValidateOptions::default()).unwrap();
        g.bench_with_input(BenchmarkId::new("load", n), &text, |b, t| {
            b.iter(|| anacomp_patch::load_str("big.yaml", t).unwrap())
        });
        g.bench_with_input(BenchmarkId::new("validate", n), &p, |b, p| {
            b.iter(|| validate(p, ValidateOptions::default()).unwrap())
        });
        g.bench_with_input(BenchmarkId::new("compile", n), &net, |b, net| {
            b.iter(|| Program::compile(net).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, large);
criterion_main!(benches);
