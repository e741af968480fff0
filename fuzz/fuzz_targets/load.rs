//! Fuzz target: any bytes through load → validate → compile must give a
//! result or a diagnostic, never a panic or a hang.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(patch) = anacomp_patch::load_str("fuzz.yaml", text) {
        if let Ok((net, _)) = anacomp_netlist::validate(&patch, Default::default()) {
            let _ = anacomp_program::Program::compile(&net);
        }
    }
});
