//! `DIR/manifest.json`: what one command wrote into its results folder (`run
//! --out`, `spice --out`), with what produced it: the command line, the
//! patch's SHA-256, the variant, the seed and the anacomp version. The next
//! run into the same folder removes the files the old manifest listed that it
//! did not write again (a stale `xy-1.png` beside new charts), and touches
//! nothing else in the folder.

use std::path::{Component, Path, PathBuf};

use serde::{Deserialize, Serialize};

pub const NAME: &str = "manifest.json";

#[derive(Serialize, Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub anacomp: String,
    pub command_line: Vec<String>,
    pub patch: String,
    pub patch_sha256: String,
    pub variant: Option<String>,
    /// The noise seed the command was given (None: the patch's own seeds).
    pub seed: Option<u64>,
    /// The files written, relative to the folder, in the order written.
    pub files: Vec<String>,
}

/// What a results folder's files came from.
pub struct Origin<'a> {
    pub patch: &'a Path,
    pub patch_text: &'a str,
    pub variant: Option<&'a str>,
    pub seed: Option<u64>,
}

/// A name the manifest may list: relative, inside the folder, not the manifest.
fn listed_name(name: &str) -> bool {
    let p = Path::new(name);
    name != NAME && !name.is_empty() && p.components().all(|c| matches!(c, Component::Normal(_)))
}

/// Writes `dir/manifest.json` for `written` (paths inside `dir`) and removes
/// the files the previous manifest listed that were not written again.
/// Returns the manifest's path and the files removed.
pub fn write(
    dir: &Path,
    origin: &Origin,
    written: &[PathBuf],
) -> anyhow::Result<(PathBuf, Vec<PathBuf>)> {
    let path = dir.join(NAME);
    let files: Vec<String> = written
        .iter()
        .map(|p| {
            p.strip_prefix(dir)
                .unwrap_or(p)
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    let mut removed = Vec::new();
    if let Some(old) = previous(&path) {
        for name in old.files.iter().filter(|n| listed_name(n)) {
            if files.contains(name) {
                continue;
            }
            let stale = dir.join(name);
            // Never an input of this run, and only plain files (or links).
            if anacomp_guard::check_output(&stale).is_err() {
                continue;
            }
            let is_file = std::fs::symlink_metadata(&stale).is_ok_and(|m| !m.is_dir());
            if is_file && std::fs::remove_file(&stale).is_ok() {
                removed.push(stale);
            }
        }
    }
    let m = Manifest {
        anacomp: env!("CARGO_PKG_VERSION").to_string(),
        command_line: std::env::args().collect(),
        patch: origin.patch.display().to_string(),
        patch_sha256: anacomp_shard::sha256_hex(origin.patch_text.as_bytes()),
        variant: origin.variant.map(String::from),
        seed: origin.seed,
        files,
    };
    let mut text = serde_json::to_string_pretty(&m)?;
    text.push('\n');
    anacomp_recorder::write_atomic(&path, text.as_bytes())?;
    Ok((path, removed))
}

/// The folder's previous manifest, if it has a readable one (an unreadable
/// one is left alone, and so are the files it may name).
fn previous(path: &Path) -> Option<Manifest> {
    // Not through the guard's reader: that would make the manifest an input
    // of this run, which it then could not rewrite.
    if std::fs::metadata(path).ok()?.len() > 4 * 1024 * 1024 {
        eprintln!(
            "warning: {}: too large for a manifest; no stale files removed",
            path.display()
        );
        return None;
    }
    let bytes = std::fs::read(path).ok()?;
    match serde_json::from_slice(&bytes) {
        Ok(m) => Some(m),
        Err(e) => {
            eprintln!(
                "warning: {}: not a manifest anacomp can read ({e}); no stale files removed",
                path.display()
            );
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_plain_relative_names_are_removed() {
        assert!(listed_name("traces.png"));
        assert!(listed_name("sheets/xy-1.png"));
        assert!(!listed_name("../notes.txt"));
        assert!(!listed_name("/etc/passwd"));
        assert!(!listed_name("./a/../../b"));
        assert!(!listed_name(NAME));
        assert!(!listed_name(""));
    }
}
