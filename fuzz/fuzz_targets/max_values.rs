//! Fuzz target: any bytes as a max-value sheet; a sheet that loads then
//! goes through the reverse and forward passes with the report's pot and
//! coefficient sheets, which must give a result or an error, never a panic.
#![no_main]

use anacomp_scaling::MaxValues;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(max) = MaxValues::from_yaml_str(text, "fuzz.yaml") else {
        return;
    };
    let s = anacomp_fuzz::shipped();
    anacomp_fuzz::both_passes(&s.pots, &max, &s.coefficients);
});
