//! Shared by tests/flight.rs and tests/nonlinear.rs: loading shipped patches
//! by their path in the repository, and Figure 16 as those two patches were
//! derived from it.
#![allow(dead_code)]

use std::path::PathBuf;

use anacomp_netlist::{validate, Netlist, ValidateOptions};

pub const FIG16: &str = "patchboards/er1193-fig16.yaml";

pub fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

pub fn load(rel: &str) -> Netlist {
    let patch =
        anacomp_patch::load_file(&repo(rel)).unwrap_or_else(|e| panic!("{rel} does not load: {e}"));
    validate(&patch, ValidateOptions::default())
        .unwrap_or_else(|e| panic!("{rel} does not validate:\n{e}"))
        .0
}

/// Figure 16 as the flight and cross-flow patches were derived from it: the
/// default reading, as written (docs/results.md, "On which reading"; the
/// derive scripts of patchboards/tools read the patch as written).
pub fn fig16_derived_from() -> Netlist {
    load(FIG16)
}
