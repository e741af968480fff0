//! The patch file model: the first stage of anacomp's pipeline.
//!
//! A [`Patch`] is what the YAML file says, with the line and column of every
//! value and no meaning attached yet (the `LowArgs` of the pipeline). The
//! validated graph is built from it by `anacomp-netlist`. Keeping the YAML crate
//! behind this crate means the rest of the engine never sees `serde_saphyr`.

mod diagnostic;
mod load;
mod machine;
mod model;
pub mod spelling;
mod stream;
mod variant;
mod yaml;

pub use diagnostic::{Diagnostic, Loc, Severity, SourceFile};
pub use load::{
    load_file, load_str, load_str_fast, load_str_general, max_patch_bytes, to_yaml, LoadError,
    ParseError, Patch, MAX_PATCH_BYTES,
};
pub use machine::{MachineProfile, PRESETS};
pub use model::*;
pub use variant::{VariantError, VariantSummary};
pub use yaml::{from_yaml_str, YamlError};
