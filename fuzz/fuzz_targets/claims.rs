//! Fuzz target: any bytes as a claims sheet (scaling/er1193-claims.yaml's
//! format) must parse and pass its checks or give an error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(sheet) = anacomp_claims::ClaimsFile::parse("fuzz.yaml", text) {
        for (name, _) in &sheet.modes {
            assert!(sheet.mode_index(name).is_some());
        }
    }
});
