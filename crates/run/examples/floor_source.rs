//! Writes the hand-compiled floor of a patch (its right-hand side as plain
//! Rust with the constants inlined) to stdout, for the engine benches:
//!
//!     cargo run --release -p anacomp-run --example floor_source -- \
//!         patchboards/er1193-fig16.yaml > crates/run/benches/floor/fig16.rs

use anacomp_netlist::{validate, ValidateOptions};
use anacomp_program::Program;

fn main() {
    let path = std::env::args().nth(1).expect("usage: floor_source PATCH");
    let patch = anacomp_patch::load_file(std::path::Path::new(&path)).expect("the patch loads");
    let (net, _) = validate(&patch, ValidateOptions::default()).expect("the patch validates");
    let prog = Program::compile(&net).expect("the patch compiles");
    let mut ws = prog.new_workspace();
    let mut y0 = vec![0.0; prog.n_states()];
    prog.initial_state(&mut ws, &mut y0)
        .expect("IC mode settles");
    let src = prog
        .hand_compiled_source(&path, &y0)
        .expect("the patch has a hand-compiled form");
    print!("{src}");
}
