//! Fuzz target: any bytes read as a partial-result file, then merged alone
//! and finished, must give a result or an error, never a panic.
#![no_main]

use std::path::PathBuf;

use anacomp_shard::{merge, parse_partial};
use anacomp_stats::{MonteCarloSums, SweepPoints};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = PathBuf::from("fuzz.json");
    let Ok(raw) = parse_partial(data, &path) else {
        return;
    };
    if let Ok(p) = raw.clone().typed::<MonteCarloSums>(&path) {
        if let Ok(m) = merge(vec![(path.clone(), p)]) {
            let _ = m.payload.finish();
        }
    }
    if let Ok(p) = raw.typed::<SweepPoints>(&path) {
        let _ = merge(vec![(path, p)]);
    }
});
