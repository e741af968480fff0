//! Engine benchmark: a linear patch the size of the report's Figure 16
//! (about 50 elements, 12 integrators), 10 s of problem time at a 1 ms RK4
//! step, and the same structure scaled up to show the cost per element.

use anacomp_netlist::{validate, ValidateOptions};
use anacomp_program::Program;
use anacomp_run::{run, Record, RunOptions, Solver};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

/// `blocks` damped oscillators (2 integrators, an inverter, 3 pots and a
/// coupling summer each: 8 elements), chained through their summers and
/// driven by a reference. 6 blocks = 49 elements, 12 integrators.
fn patch(blocks: usize) -> String {
    let mut s = String::from("title: bench\nmachine: { preset: er1193 }\nelements:\n  - {id: R, kind: reference, value: 1}\n");
    for b in 0..blocks {
        let prev = if b == 0 {
            "R".to_string()
        } else {
            format!("S{}", b - 1)
        };
        s.push_str(&format!(
            "  - {{id: V{b}, kind: integrator, inputs: [{{from: PD{b}}}, {{from: PK{b}, gain: 4}}, {{from: S{b}}}]}}\n\
             \x20 - {{id: X{b}, kind: integrator, ic: 0.1, inputs: [{{from: PX{b}, gain: 4}}]}}\n\
             \x20 - {{id: N{b}, kind: inverter, inputs: [{{from: V{b}}}]}}\n\
             \x20 - {{id: PD{b}, kind: pot, setting: 0.3, input: V{b}}}\n\
             \x20 - {{id: PK{b}, kind: pot, setting: 0.5, input: X{b}}}\n\
             \x20 - {{id: PX{b}, kind: pot, setting: 0.5, input: N{b}}}\n\
             \x20 - {{id: PC{b}, kind: pot, setting: 0.05, input: {prev}}}\n\
             \x20 - {{id: S{b}, kind: summer, inputs: [{{from: PC{b}}}, {{from: X{b}}}]}}\n"
        ));
    }
    s
}

fn compiled(blocks: usize) -> (anacomp_netlist::Netlist, Program) {
    let p = anacomp_patch::load_str("bench.yaml", &patch(blocks)).unwrap();
    let (n, _) = validate(&p, ValidateOptions::default()).unwrap();
    let prog = Program::compile(&n).unwrap();
    (n, prog)
}

fn opts() -> RunOptions {
    RunOptions {
        solver: Some(Solver::rk4(1e-3).unwrap()),
        until: Some(10.0),
        sample: Some(0.01),
        record: Record::Slots(vec![1, 2]),
        ..RunOptions::default()
    }
}

fn figure16_size(c: &mut Criterion) {
    let (net, prog) = compiled(6);
    assert_eq!(net.elements.len(), 49);
    assert_eq!(prog.n_states(), 12);
    let mut g = c.benchmark_group("run_10s_rk4_1ms");
    g.throughput(Throughput::Elements(10_000));
    g.bench_function("fig16_size_49_elements", |b| {
        b.iter(|| run(&net, &prog, &opts()).unwrap())
    });
    g.finish();
}

fn scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("run_1s_rk4_1ms_by_size");
    g.sample_size(10);
    for blocks in [6usize, 60, 625, 1250] {
        let (net, prog) = compiled(blocks);
        let n = net.elements.len();
        // Element evaluations: 4 stages × 1000 steps × computed elements.
        g.throughput(Throughput::Elements((4 * 1000 * n) as u64));
        let o = RunOptions {
            until: Some(1.0),
            ..opts()
        };
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| run(&net, &prog, &o).unwrap())
        });
    }
    g.finish();
}

fn tape(c: &mut Criterion) {
    let (_, prog) = compiled(6);
    let mut ws = prog.new_workspace();
    let y = vec![0.05; prog.n_states()];
    let mut dy = vec![0.0; prog.n_states()];
    c.bench_function("tape_eval_49_elements", |b| {
        b.iter(|| {
            prog.rhs(
                &mut ws,
                anacomp_netlist::Mode::Op,
                std::hint::black_box(&y),
                &mut dy,
            )
            .unwrap()
        })
    });
}

criterion_group!(benches, figure16_size, scaling, tape);
criterion_main!(benches);
