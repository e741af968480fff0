//! The benches' hand-compiled floors are the patches they stand for: each
//! committed file is what `Program::hand_compiled_source` generates from its
//! patch today, and its RK4 run ends where the engine's RK4 run ends.

#[path = "../benches/floor/mod.rs"]
mod floor;

use anacomp_netlist::{validate, ValidateOptions};
use anacomp_program::Program;
use anacomp_run::{run, Record, RunOptions, Solver};

fn repo(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn compiled(path: &str) -> (anacomp_netlist::Netlist, Program) {
    let patch = anacomp_patch::load_file(&repo(path)).unwrap();
    let (net, _) = validate(&patch, ValidateOptions::default()).unwrap();
    let prog = Program::compile(&net).unwrap();
    (net, prog)
}

#[test]
fn each_floor_file_is_what_its_patch_generates() {
    for (name, path, file) in floor::PATCHES {
        let (_, prog) = compiled(path);
        let mut ws = prog.new_workspace();
        let mut y0 = vec![0.0; prog.n_states()];
        prog.initial_state(&mut ws, &mut y0).unwrap();
        let want = prog.hand_compiled_source(path, &y0).unwrap();
        let have = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("benches/floor")
                .join(file),
        )
        .unwrap();
        assert!(
            have == want,
            "benches/floor/{file} ({name}) is stale: regenerate it with\n  \
             cargo run --release -p anacomp-run --example floor_source -- {path} > crates/run/benches/floor/{file}"
        );
    }
}

/// The floor and the engine integrate the same ODE: every state after 10 s
/// of RK4 at 1 ms agrees to 1e-10 of the largest state (the two sum the
/// stages in different orders, so they differ by rounding).
#[test]
fn each_floor_ends_where_the_engine_ends() {
    for (name, path, _) in floor::PATCHES {
        let (net, prog) = compiled(path);
        let slots: Vec<u32> = prog.state_slots().collect();
        let opts = RunOptions {
            solver: Some(Solver::rk4(1e-3).unwrap()),
            until: Some(10.0),
            sample: Some(0.01),
            record: Record::Slots(slots),
            ..RunOptions::default()
        };
        let r = run(&net, &prog, &opts).unwrap();
        let engine: Vec<f64> = r.traces.iter().map(|t| *t.last().unwrap()).collect();
        let mut trace = Vec::new();
        let floor: Vec<f64> = match name {
            "fig16" => {
                floor::run_fig16(&floor::fig16::Y0, &[0.0], 1e-3, 10_000, 10, &mut trace).to_vec()
            }
            "van_der_pol" => {
                floor::run_van_der_pol(&floor::van_der_pol::Y0, &[], 1e-3, 10_000, 10, &mut trace)
                    .to_vec()
            }
            "lorenz" => {
                floor::run_lorenz(&floor::lorenz::Y0, &[], 1e-3, 10_000, 10, &mut trace).to_vec()
            }
            other => panic!("no floor for {other}"),
        };
        assert_eq!(trace.len(), 1001, "{name}: the floor keeps 1001 samples");
        let scale = engine.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(scale > 1e-3, "{name}: the run went somewhere ({scale})");
        for (k, (e, f)) in engine.iter().zip(&floor).enumerate() {
            assert!(
                (e - f).abs() <= 1e-10 * scale,
                "{name}: state {k} engine {e} floor {f} (scale {scale})"
            );
        }
    }
}
