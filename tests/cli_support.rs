//! Shared by the CLI tests: where the repository is, running the `anacomp`
//! binary from it, and an output's text for assertion messages. A test
//! file takes it with `mod cli_support;`.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root, where the shipped patches and sheets are.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `anacomp ARGS` run from the repository root.
pub fn anacomp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_anacomp"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run anacomp")
}

/// Standard output, then standard error, as text.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}
