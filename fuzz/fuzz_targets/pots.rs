//! Fuzz target: any bytes as a pot sheet; a sheet that loads then goes
//! through the reverse pass (with the report's max values) and the forward
//! pass (with its coefficients), which must give a result or an error,
//! never a panic or a hang.
#![no_main]

use anacomp_scaling::PotSheet;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(pots) = PotSheet::from_yaml_str(text, "fuzz.yaml") else {
        return;
    };
    let s = anacomp_fuzz::shipped();
    anacomp_fuzz::both_passes(&pots, &s.max, &s.coefficients);
});
