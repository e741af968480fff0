//! Fuzz target: any bytes through load → validate → compile must give a
//! result or a diagnostic, never a panic or a hang. Every variant the patch
//! declares goes the same way, since `--variant` applies an overlay the
//! fuzzer wrote.
#![no_main]

use anacomp_patch::Patch;
use libfuzzer_sys::fuzz_target;

fn lower(patch: &Patch) {
    if let Ok((net, _)) = anacomp_netlist::validate(patch, Default::default()) {
        let _ = anacomp_program::Program::compile(&net);
    }
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(patch) = anacomp_patch::load_str("fuzz.yaml", text) else {
        return;
    };
    lower(&patch);
    let _ = patch.variant_section_problems();
    // A patch may declare many variants; a handful covers the overlay code.
    for name in patch.variant_names().into_iter().take(4) {
        if let Ok(v) = patch.variant(name) {
            lower(&v);
        }
    }
});
