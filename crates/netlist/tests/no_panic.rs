//! The loader's fuzz property on stable: mutated patches and random text go
//! through load → validate → compile with a result or a diagnostic, never a
//! panic (the same body as `fuzz/fuzz_targets/load.rs`).

use proptest::prelude::*;

const SEED: &str = include_str!("../../../patchboards/damped-oscillator.yaml");

fn pipeline(text: &str) {
    if let Ok(patch) = anacomp_patch::load_str("p.yaml", text) {
        if let Ok((net, _)) = anacomp_netlist::validate(&patch, Default::default()) {
            let _ = anacomp_program::Program::compile(&net);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn random_text_never_panics(s in "\\PC{0,200}") {
        pipeline(&s);
    }

    #[test]
    fn mutated_patches_never_panic(pos in 0usize..SEED.len(), len in 0usize..40, insert in "[-:{}\\[\\],. 0-9a-zA-Z#&*!|>\n]{0,12}") {
        let mut s: Vec<char> = SEED.chars().collect();
        let p = pos.min(s.len());
        let end = (p + len).min(s.len());
        s.splice(p..end, insert.chars());
        let text: String = s.into_iter().collect();
        pipeline(&text);
    }

    #[test]
    fn line_deletions_never_panic(line in 0usize..80) {
        let text: String = SEED.lines().enumerate().filter(|(i, _)| *i != line).map(|(_, l)| format!("{l}\n")).collect();
        pipeline(&text);
    }
}
