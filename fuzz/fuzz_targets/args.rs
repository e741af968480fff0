//! Fuzz target: the command line's mini-languages. The first byte picks
//! one, the rest is its text: `--vary` (one axis, then a pair with the grid
//! built when the budget allows it), `--set`,
//! `--shard`, the budget's sizes and counts, and optimize's `--minimize`,
//! `--subject-to`, `--bounds` and `--start`. Each must give a value or
//! a message, never a panic, an unbounded allocation or a hang.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    match pick % 5 {
        0 => {
            let args: Vec<String> = text.splitn(2, '\n').map(str::to_string).collect();
            if let Ok(axes) = anacomp_stats::parse_axes(&args) {
                let n = anacomp_stats::grid_size(&axes);
                if anacomp_guard::Budget::DEFAULT.points(n, "the grid").is_ok() {
                    assert_eq!(anacomp_stats::grid(&axes).len() as f64, n);
                }
            }
        }
        1 => {
            if let Ok((_, v)) = anacomp_scaling::parse_assignment(text) {
                assert!(v.is_finite());
            }
        }
        2 => {
            if let Ok(s) = text.parse::<anacomp_shard::Shard>() {
                let r = s.range(1000);
                assert!(r.start <= r.end && r.end <= 1000);
            }
        }
        3 => {
            use anacomp_optimize::spec;
            let _ = spec::parse_quantity("--minimize", text, text, 0);
            let _ = spec::parse_constraint(text);
            if let Ok(b) = spec::parse_assignments("--bounds", text, true) {
                assert!(b.iter().all(|(_, v, _)| v.len() == 2));
            }
            let _ = spec::parse_assignments("--start", text, false);
        }
        _ => {
            let _ = anacomp_guard::parse_bytes(text);
            let _ = anacomp_guard::parse_count(text);
        }
    }
});
