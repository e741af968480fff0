//! Fuzz target: any bytes as a coefficient sheet; a sheet that loads then
//! drives both passes with the report's pot sheet and max values, which
//! must give a result or an error, never a panic.
#![no_main]

use anacomp_scaling::CoefficientSheet;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(sheet) = CoefficientSheet::from_yaml_str(text, "fuzz.yaml") else {
        return;
    };
    let s = anacomp_fuzz::shipped();
    anacomp_fuzz::both_passes(&s.pots, &s.max, &sheet.coefficients());
});
