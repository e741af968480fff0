//! What `stats` and `sweep` share to run as shards: the `--shard K/N` and
//! `-o FILE` flags, the run's identity, and writing partial and result files.
//! The slicing, the file formats and the merge live in `anacomp-shard`.

use std::path::{Path, PathBuf};

use anacomp_shard::{Command, Identity, Partial, ResultFile, Shard};
use clap::Args;
use serde::Serialize;

use crate::common::{InputError, Loaded};

/// `--shard K/N` and `-o FILE`.
#[derive(Args, Clone, Debug)]
pub struct ShardArgs {
    /// Compute only shard K of N (K = 0 … N−1) and write its partial result
    /// to -o; `anacomp merge` combines the N partials into the result of the
    /// unsharded run, bit for bit.
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Write the result as JSON to FILE (with --shard: the partial result).
    #[arg(short = 'o', long = "output-file", alias = "out", value_name = "FILE")]
    pub out: Option<PathBuf>,
}

fn parse_shard(s: &str) -> Result<Shard, String> {
    s.parse::<Shard>().map_err(|e| {
        // clap prefixes "invalid value … for '--shard <K/N>'"; keep only the why.
        let m = e.to_string();
        m.split_once(": ").map_or(m.clone(), |(_, w)| w.to_string())
    })
}

/// The identity of a run of `command` on the loaded patch.
pub fn identity(
    command: Command,
    patch: &Path,
    loaded: &Loaded,
    variant: Option<String>,
    seed: u64,
    items: u64,
    request: &impl Serialize,
) -> Identity {
    Identity {
        command,
        anacomp: env!("CARGO_PKG_VERSION").to_string(),
        patch: patch.display().to_string(),
        patch_sha256: anacomp_shard::sha256_hex(loaded.file.text.as_bytes()),
        // The variant (or variants, for a sweep comparing them), so that runs
        // of different variants can never merge.
        variant,
        seed,
        items,
        request: serde_json::to_value(request).expect("a request serializes"),
    }
}

/// Refuses to write `out` over one of the command's inputs.
pub fn refuse_overwrite(out: &Path, inputs: &[&Path]) -> anyhow::Result<()> {
    // By device and inode: a hard link or another spelling is the same file.
    let Some(o) = anacomp_guard::FileId::of(out) else {
        return Ok(()); // not there yet: nothing to overwrite
    };
    for i in inputs {
        if anacomp_guard::FileId::of(i).is_some_and(|c| c == o) {
            return Err(InputError(format!(
                "error: {} is an input of this command; write the output elsewhere",
                out.display()
            ))
            .into());
        }
    }
    Ok(())
}

/// Writes shard `shard`'s partial result and says so on stdout.
pub fn write_partial<P: Serialize>(
    out: &Path,
    identity: Identity,
    shard: Shard,
    payload: P,
) -> anyhow::Result<()> {
    let p = Partial::new(
        identity,
        shard,
        std::env::args().collect::<Vec<_>>(),
        payload,
    );
    anacomp_recorder::write_atomic(out, p.to_json().as_bytes())?;
    println!(
        "shard {shard} of {}: {} {} of {} → {}",
        p.identity.command.name(),
        p.identity.command.items(),
        p.covers,
        p.identity.items,
        out.display()
    );
    Ok(())
}

/// Writes a result file (an unsharded run's, or a merge's: the same bytes).
pub fn write_result<R: Serialize>(out: &Path, identity: Identity, result: R) -> anyhow::Result<()> {
    let r = ResultFile::new(identity, result);
    anacomp_recorder::write_atomic(out, r.to_json().as_bytes())?;
    Ok(())
}

/// The error for flags that only the merge writes.
pub fn merge_only(flag: &str) -> anyhow::Error {
    InputError(format!(
        "error: {flag} cannot be used with --shard: a shard writes only its partial result (-o); `anacomp merge` writes {flag}"
    ))
    .into()
}
