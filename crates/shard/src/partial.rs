//! Partial-result files and their exact merge.
//!
//! A shard writes a [`Partial`]: the run's [`Identity`] (what was computed,
//! from which patch, with which seeds, cut into how many shards), which
//! shard it is, which items it covered, the command line that wrote it, and
//! a payload that [`Payload::combine`] adds up exactly. [`merge`] checks
//! that a set of partials is exactly the shards 0 … N−1 of one run (no mixed
//! identities, no duplicate, none missing) before combining them in shard
//! order, so that the merged payload is the payload of the unsharded run.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::slice::Shard;

/// The `format` of a partial-result file.
pub const PARTIAL_FORMAT: &str = "anacomp-partial/1";
/// The `format` of a result file (an unsharded run's or a merge's).
pub const RESULT_FORMAT: &str = "anacomp-result/1";
/// A partial-result file larger than this is refused before it is read.
pub const MAX_PARTIAL_BYTES: u64 = 256 << 20;

/// Which command a run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Command {
    /// `anacomp stats --method monte-carlo`: the items are Monte Carlo paths.
    Stats,
    /// `anacomp sweep`: the items are grid points.
    Sweep,
}

impl Command {
    pub fn name(self) -> &'static str {
        match self {
            Command::Stats => "stats",
            Command::Sweep => "sweep",
        }
    }

    /// What its numbered items are called.
    pub fn items(self) -> &'static str {
        match self {
            Command::Stats => "paths",
            Command::Sweep => "points",
        }
    }
}

/// What a run computes. Two partials merge only if their identities agree in
/// everything but `patch` (the file may sit at another path on another node;
/// its hash decides).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Identity {
    pub command: Command,
    /// The anacomp version that computed it.
    pub anacomp: String,
    /// The patch file as named on the command line.
    pub patch: String,
    /// SHA-256 of the patch file's bytes, lower-case hex.
    pub patch_sha256: String,
    /// The patch variant run, if any.
    pub variant: Option<String>,
    /// Monte Carlo base seed: path k has seed + k.
    pub seed: u64,
    /// How many items the whole run has: paths (stats) or grid points (sweep).
    pub items: u64,
    /// Everything else that decides the numbers, as the command resolved it.
    pub request: serde_json::Value,
}

/// One field in which two identities differ.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Difference {
    pub field: String,
    pub first: String,
    pub other: String,
}

impl Identity {
    /// The fields (request keys as `request.KEY`) in which `other` differs.
    pub fn differences(&self, other: &Identity) -> Vec<Difference> {
        let mut d = Vec::new();
        let mut cmp = |field: &str, a: String, b: String| {
            if a != b {
                d.push(Difference {
                    field: field.to_string(),
                    first: a,
                    other: b,
                });
            }
        };
        cmp(
            "command",
            self.command.name().into(),
            other.command.name().into(),
        );
        cmp("anacomp", self.anacomp.clone(), other.anacomp.clone());
        if self.patch_sha256 != other.patch_sha256 {
            cmp(
                "patch_sha256",
                format!("{} ({})", self.patch_sha256, self.patch),
                format!("{} ({})", other.patch_sha256, other.patch),
            );
        }
        let v = |x: &Option<String>| x.clone().unwrap_or_else(|| "(none)".into());
        cmp("variant", v(&self.variant), v(&other.variant));
        cmp("seed", self.seed.to_string(), other.seed.to_string());
        cmp(
            self.command.items(),
            self.items.to_string(),
            other.items.to_string(),
        );
        match (&self.request, &other.request) {
            (serde_json::Value::Object(a), serde_json::Value::Object(b)) => {
                let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
                for k in keys {
                    let show = |x: Option<&serde_json::Value>| {
                        x.map(|v| v.to_string())
                            .unwrap_or_else(|| "(absent)".into())
                    };
                    cmp(&format!("request.{k}"), show(a.get(k)), show(b.get(k)));
                }
            }
            (a, b) => cmp("request", a.to_string(), b.to_string()),
        }
        d
    }
}

/// The items a partial covers, `start..end`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Span {
    pub start: u64,
    pub end: u64,
}

/// One shard's file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Partial<P> {
    pub format: String,
    pub identity: Identity,
    pub shard: Shard,
    pub covers: Span,
    /// The command line that wrote this file (to rerun a missing shard).
    pub command_line: Vec<String>,
    pub payload: P,
}

impl<P> Partial<P> {
    /// Shard `shard` of the run `identity`, covering its slice of the items.
    pub fn new(identity: Identity, shard: Shard, command_line: Vec<String>, payload: P) -> Self {
        let r = shard.range(identity.items);
        Partial {
            format: PARTIAL_FORMAT.into(),
            identity,
            shard,
            covers: Span {
                start: r.start,
                end: r.end,
            },
            command_line,
            payload,
        }
    }
}

impl<P: Serialize> Partial<P> {
    /// The file's text (pretty JSON, ending in a newline).
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("a partial serializes");
        s.push('\n');
        s
    }
}

/// A result file: the run's identity and what it computed. An unsharded run
/// and a merge of its shards write the same bytes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResultFile<R> {
    pub format: String,
    pub identity: Identity,
    pub result: R,
}

impl<R: Serialize> ResultFile<R> {
    pub fn new(identity: Identity, result: R) -> Self {
        ResultFile {
            format: RESULT_FORMAT.into(),
            identity,
            result,
        }
    }

    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("a result serializes");
        s.push('\n');
        s
    }
}

/// A shard's payload: what it computed, in a form that adds up exactly.
pub trait Payload: Sized {
    /// How many items (paths, points) it holds; an error if its parts disagree.
    fn items(&self) -> Result<u64, String>;

    /// Combines the payloads of shards 0, 1, … N−1, given in that order, into
    /// the payload the unsharded run would have. Must be exact.
    fn combine(parts: Vec<Self>) -> Result<Self, String>;
}

/// Why a partial-result file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: larger than {} MiB; not a partial-result file", MAX_PARTIAL_BYTES >> 20)]
    TooLarge { path: PathBuf },
    #[error("{path}: not a partial-result file ({why})")]
    NotPartial { path: PathBuf, why: String },
    #[error("{path}: a {found} file, not a partial result of anacomp (expected format {PARTIAL_FORMAT})")]
    Format { path: PathBuf, found: String },
}

/// Reads a partial-result file, its payload left as JSON for
/// [`Partial::typed`] once the command is known.
pub fn read_partial(path: &Path) -> Result<Partial<serde_json::Value>, ReadError> {
    let io = |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    // Capped, and registered as an input: a merge's output can never be one of its partials.
    let bytes = anacomp_guard::read_capped(path, MAX_PARTIAL_BYTES, "partial-result file")
        .map_err(|e| match e {
            anacomp_guard::ReadError::TooLarge { .. } => ReadError::TooLarge {
                path: path.to_path_buf(),
            },
            anacomp_guard::ReadError::Io { source, .. } => io(source),
            other => io(std::io::Error::other(other.to_string())),
        })?;
    parse_partial(&bytes, path)
}

/// Parses the bytes of a partial-result file (`path` names it in errors).
pub fn parse_partial(bytes: &[u8], path: &Path) -> Result<Partial<serde_json::Value>, ReadError> {
    let not = |why: String| ReadError::NotPartial {
        path: path.to_path_buf(),
        why,
    };
    let v: serde_json::Value = serde_json::from_slice(bytes).map_err(|e| not(e.to_string()))?;
    match v.get("format").and_then(|f| f.as_str()) {
        Some(PARTIAL_FORMAT) => {}
        Some(other) => {
            return Err(ReadError::Format {
                path: path.to_path_buf(),
                found: other.to_string(),
            })
        }
        None => return Err(not("no `format` field".into())),
    }
    serde_json::from_value(v).map_err(|e| not(e.to_string()))
}

impl Partial<serde_json::Value> {
    /// The same partial with its payload read as `P`.
    pub fn typed<P: DeserializeOwned>(self, path: &Path) -> Result<Partial<P>, ReadError> {
        let payload = serde_json::from_value(self.payload).map_err(|e| ReadError::NotPartial {
            path: path.to_path_buf(),
            why: format!("payload: {e}"),
        })?;
        Ok(Partial {
            format: self.format,
            identity: self.identity,
            shard: self.shard,
            covers: self.covers,
            command_line: self.command_line,
            payload,
        })
    }
}

/// A shard that a merge did not get.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MissingShard {
    pub shard: Shard,
    pub covers: Span,
}

/// Why a set of partials does not merge.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    #[error("no partial-result files to merge")]
    Nothing,
    #[error("{other} is not from the same run as {first}: {}", show_differences(.differences))]
    Mixed {
        first: PathBuf,
        other: PathBuf,
        differences: Vec<Difference>,
    },
    #[error("{first} and {other} are both shard {shard}: each shard must be given once")]
    Duplicate {
        shard: Shard,
        first: PathBuf,
        other: PathBuf,
    },
    #[error("{path}: shard {shard} says it covers {items} {}..{} but that shard's slice is {}..{}; the file was edited or is corrupt",
        .covers.start, .covers.end, .expected.start, .expected.end)]
    Coverage {
        path: PathBuf,
        shard: Shard,
        items: &'static str,
        covers: Span,
        expected: Span,
    },
    #[error("{}", show_missing(.missing, .count, .items, .rerun))]
    Missing {
        count: u32,
        items: &'static str,
        missing: Vec<MissingShard>,
        /// The command line that reruns the first missing shard alone.
        rerun: Vec<String>,
    },
    #[error("the partials do not combine: {message}")]
    Payload { message: String },
}

fn show_differences(d: &[Difference]) -> String {
    d.iter()
        .map(|d| format!("{} is {} there but {} here", d.field, d.first, d.other))
        .collect::<Vec<_>>()
        .join("; ")
}

fn show_missing(missing: &[MissingShard], count: &u32, items: &str, rerun: &[String]) -> String {
    let list: Vec<String> = missing
        .iter()
        .take(8)
        .map(|m| {
            format!(
                "{} ({items} {}..{})",
                m.shard.index, m.covers.start, m.covers.end
            )
        })
        .collect();
    let more = if missing.len() > 8 {
        format!(" and {} more", missing.len() - 8)
    } else {
        String::new()
    };
    format!(
        "{} of {count} shards missing: {}{more}\n  missing shard indices: {}\n  rerun one alone with: {}",
        missing.len(),
        list.join(", "),
        compact_list(missing.iter().map(|m| m.shard.index)),
        shell_line(rerun),
    )
}

/// 0,2,3,4,7 → "0,2-4,7", the form `sbatch --array=` takes.
pub fn compact_list(ix: impl IntoIterator<Item = u32>) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut run: Option<(u32, u32)> = None;
    for i in ix {
        run = match run {
            Some((a, b)) if i == b + 1 => Some((a, i)),
            Some((a, b)) => {
                out.push(if a == b {
                    a.to_string()
                } else {
                    format!("{a}-{b}")
                });
                Some((i, i))
            }
            None => Some((i, i)),
        };
    }
    if let Some((a, b)) = run {
        out.push(if a == b {
            a.to_string()
        } else {
            format!("{a}-{b}")
        });
    }
    out.join(",")
}

/// The merged run: the identity and the combined payload.
#[derive(Debug, Clone)]
pub struct Merged<P> {
    pub identity: Identity,
    pub payload: P,
}

/// Checks that `parts` are the shards 0 … N−1 of one run, each once, without
/// looking at their payloads: the same identity and shard count, each
/// covering its own slice, no shard twice, none missing.
pub fn validate<P>(parts: &[(PathBuf, Partial<P>)]) -> Result<(), MergeError> {
    let Some((first_path, first)) = parts.first() else {
        return Err(MergeError::Nothing);
    };
    let (identity, count) = (&first.identity, first.shard.count);
    for (path, p) in parts {
        let mut differences = identity.differences(&p.identity);
        if p.shard.count != count {
            differences.push(Difference {
                field: "shard count".into(),
                first: count.to_string(),
                other: p.shard.count.to_string(),
            });
        }
        if !differences.is_empty() {
            return Err(MergeError::Mixed {
                first: first_path.clone(),
                other: path.clone(),
                differences,
            });
        }
        let r = p.shard.range(identity.items);
        let expected = Span {
            start: r.start,
            end: r.end,
        };
        if p.covers != expected {
            return Err(MergeError::Coverage {
                path: path.clone(),
                shard: p.shard,
                items: identity.command.items(),
                covers: p.covers,
                expected,
            });
        }
    }
    let mut order: Vec<&(PathBuf, Partial<P>)> = parts.iter().collect();
    order.sort_by_key(|(_, p)| p.shard.index);
    for w in order.windows(2) {
        if w[0].1.shard == w[1].1.shard {
            return Err(MergeError::Duplicate {
                shard: w[0].1.shard,
                first: w[0].0.clone(),
                other: w[1].0.clone(),
            });
        }
    }
    let have: std::collections::BTreeSet<u32> = parts.iter().map(|(_, p)| p.shard.index).collect();
    let missing: Vec<MissingShard> = (0..count)
        .filter(|k| !have.contains(k))
        .map(|k| {
            let shard = Shard { index: k, count };
            let r = shard.range(identity.items);
            MissingShard {
                shard,
                covers: Span {
                    start: r.start,
                    end: r.end,
                },
            }
        })
        .collect();
    if let Some(m) = missing.first() {
        let template = &order[0].1;
        return Err(MergeError::Missing {
            count,
            items: identity.command.items(),
            rerun: rerun_command(&template.command_line, template.shard, m.shard),
            missing,
        });
    }
    Ok(())
}

/// Merges the shards 0 … N−1 of one run, each given once, in any order
/// (checked by [`validate`]), each payload holding the items it covers,
/// combining the payloads in shard order.
pub fn merge<P: Payload>(parts: Vec<(PathBuf, Partial<P>)>) -> Result<Merged<P>, MergeError> {
    validate(&parts)?;
    for (path, p) in &parts {
        let want = p.covers.end - p.covers.start;
        match p.payload.items() {
            Ok(n) if n == want => {}
            Ok(n) => {
                return Err(MergeError::Payload {
                    message: format!(
                        "{} holds {n} {} but covers {want}; the file was edited or is corrupt",
                        path.display(),
                        p.identity.command.items()
                    ),
                })
            }
            Err(e) => {
                return Err(MergeError::Payload {
                    message: format!("{}: {e}", path.display()),
                })
            }
        }
    }
    let mut parts = parts;
    parts.sort_by_key(|(_, p)| p.shard.index);
    let identity = parts[0].1.identity.clone();
    let payload = P::combine(parts.into_iter().map(|(_, p)| p.payload).collect())
        .map_err(|message| MergeError::Payload { message })?;
    Ok(Merged { identity, payload })
}

/// `command_line` (which wrote shard `own`) with its `--shard` set to
/// `missing` and its `-o`/`--output-file` (or older `--out`) file renamed to match.
pub fn rerun_command(command_line: &[String], own: Shard, missing: Shard) -> Vec<String> {
    let mut out = Vec::with_capacity(command_line.len());
    let mut args = command_line.iter();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--shard" => {
                out.push(a.clone());
                args.next();
                out.push(missing.to_string());
            }
            "-o" | "--output-file" | "--out" => {
                out.push(a.clone());
                if let Some(p) = args.next() {
                    out.push(renamed(p, own.index, missing.index));
                }
            }
            _ if a.starts_with("--shard=") => out.push(format!("--shard={missing}")),
            _ if a.starts_with("--out=") => out.push(format!(
                "--out={}",
                renamed(&a[6..], own.index, missing.index)
            )),
            _ if a.starts_with("--output-file=") => out.push(format!(
                "--output-file={}",
                renamed(&a[14..], own.index, missing.index)
            )),
            _ => out.push(a.clone()),
        }
    }
    out
}

/// `part-2.json` for shard 2 → `part-3.json` for shard 3: the last number in
/// the file name equal to the old index is replaced; otherwise `-K` is added.
fn renamed(path: &str, old: u32, new: u32) -> String {
    let p = Path::new(path);
    let name = p.file_name().and_then(|n| n.to_str()).unwrap_or(path);
    let dir = &path[..path.len() - name.len()];
    let bytes = name.as_bytes();
    let mut i = bytes.len();
    while i > 0 {
        if bytes[i - 1].is_ascii_digit() {
            let end = i;
            while i > 0 && bytes[i - 1].is_ascii_digit() {
                i -= 1;
            }
            if name[i..end] == old.to_string() {
                return format!("{dir}{}{new}{}", &name[..i], &name[end..]);
            }
        } else {
            i -= 1;
        }
    }
    match name.rsplit_once('.') {
        Some((stem, ext)) => format!("{dir}{stem}-{new}.{ext}"),
        None => format!("{dir}{name}-{new}"),
    }
}

/// One argument as a POSIX shell word.
pub fn shell_word(s: &str) -> String {
    let safe = !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"-_./=:,+@%".contains(&b));
    if safe {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// A command line as one shell line.
pub fn shell_line(args: &[String]) -> String {
    args.iter()
        .map(|a| shell_word(a))
        .collect::<Vec<_>>()
        .join(" ")
}

/// SHA-256 of `bytes`, lower-case hex: the patch hash of an identity.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    let d = sha2::Sha256::digest(bytes);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

impl fmt::Display for Span {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}..{}", self.start, self.end)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A payload that is a list of item numbers: combining concatenates.
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    struct Items(Vec<u64>);

    impl Payload for Items {
        fn items(&self) -> Result<u64, String> {
            Ok(self.0.len() as u64)
        }

        fn combine(parts: Vec<Self>) -> Result<Self, String> {
            Ok(Items(parts.into_iter().flat_map(|p| p.0).collect()))
        }
    }

    fn identity() -> Identity {
        Identity {
            command: Command::Stats,
            anacomp: "0.1.0".into(),
            patch: "p.yaml".into(),
            patch_sha256: sha256_hex(b"patch"),
            variant: None,
            seed: 1,
            items: 10,
            request: serde_json::json!({"outputs": ["BM"], "runs": 10}),
        }
    }

    fn shard(k: u32, n: u32) -> (PathBuf, Partial<Items>) {
        let id = identity();
        let s = Shard::new(k, n).unwrap();
        let items = Items(s.range(id.items).collect());
        let line = [
            "anacomp",
            "stats",
            "p.yaml",
            "--shard",
            &s.to_string(),
            "-o",
            &format!("out/part-{k}.json"),
        ]
        .map(String::from)
        .to_vec();
        (
            PathBuf::from(format!("part-{k}.json")),
            Partial::new(id, s, line, items),
        )
    }

    #[test]
    fn merges_in_shard_order_whatever_the_order_given() {
        let m = merge(vec![shard(2, 3), shard(0, 3), shard(1, 3)]).unwrap();
        assert_eq!(m.payload, Items((0..10).collect()));
        let m = merge(vec![shard(0, 1)]).unwrap();
        assert_eq!(m.payload, Items((0..10).collect()));
    }

    #[test]
    fn refuses_missing_shards_and_names_them() {
        let e = merge(vec![shard(0, 4), shard(2, 4)]).unwrap_err();
        let s = e.to_string();
        assert!(
            s.starts_with("2 of 4 shards missing: 1 (paths 2..5), 3 (paths 7..10)"),
            "{s}"
        );
        assert!(s.contains("missing shard indices: 1,3"), "{s}");
        assert!(
            s.contains("rerun one alone with: anacomp stats p.yaml --shard 1/4 -o out/part-1.json"),
            "{s}"
        );
    }

    #[test]
    fn refuses_duplicates_and_mixed_runs() {
        let e = merge(vec![shard(0, 2), shard(1, 2), shard(1, 2)]).unwrap_err();
        assert!(matches!(e, MergeError::Duplicate { .. }), "{e}");
        assert!(e.to_string().contains("are both shard 1/2"), "{e}");
        let e = merge(vec![shard(0, 2), shard(1, 3)]).unwrap_err();
        assert!(
            e.to_string().contains("shard count is 2 there but 3 here"),
            "{e}"
        );
        let (p, mut other) = shard(1, 2);
        other.identity.seed = 7;
        other.identity.variant = Some("gusty".into());
        other.identity.request["outputs"] = serde_json::json!(["Yd"]);
        let e = merge(vec![shard(0, 2), (p, other)]).unwrap_err();
        let s = e.to_string();
        assert!(s.contains("variant is (none) there but gusty here"), "{s}");
        assert!(s.contains("seed is 1 there but 7 here"), "{s}");
        assert!(
            s.contains("request.outputs is [\"BM\"] there but [\"Yd\"] here"),
            "{s}"
        );
        // Another path to the same patch is the same run.
        let (p, mut moved) = shard(1, 2);
        moved.identity.patch = "/elsewhere/p.yaml".into();
        assert!(merge(vec![shard(0, 2), (p, moved)]).is_ok());
        let (p, mut edited) = shard(1, 2);
        edited.identity.patch_sha256 = sha256_hex(b"other patch");
        assert!(merge(vec![shard(0, 2), (p, edited)])
            .unwrap_err()
            .to_string()
            .contains("patch_sha256"));
        let (p, mut short) = shard(1, 2);
        short.payload.0.pop();
        let e = merge(vec![shard(0, 2), (p, short)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("holds 4 paths but covers 5"), "{e}");
        let (p, mut bad) = shard(1, 2);
        bad.covers.end += 1;
        assert!(matches!(
            merge(vec![shard(0, 2), (p, bad)]),
            Err(MergeError::Coverage { .. })
        ));
        assert!(matches!(merge::<Items>(vec![]), Err(MergeError::Nothing)));
    }

    #[test]
    fn file_round_trip_and_format_checks() {
        let dir = tempfile::tempdir().unwrap();
        let (_, p) = shard(1, 3);
        let path = dir.path().join("p.json");
        std::fs::write(&path, p.to_json()).unwrap();
        let back = read_partial(&path).unwrap().typed::<Items>(&path).unwrap();
        assert_eq!(back, p);
        let r = ResultFile::new(identity(), Items(vec![1]));
        std::fs::write(&path, r.to_json()).unwrap();
        let e = read_partial(&path).unwrap_err().to_string();
        assert!(
            e.contains("a anacomp-result/1 file, not a partial result"),
            "{e}"
        );
        std::fs::write(&path, "{\"format\": 3").unwrap();
        assert!(read_partial(&path)
            .unwrap_err()
            .to_string()
            .contains("not a partial-result file"));
        assert!(matches!(
            read_partial(&dir.path().join("none.json")),
            Err(ReadError::Io { .. })
        ));
    }

    #[test]
    fn rerun_lines() {
        let own = Shard::new(2, 8).unwrap();
        let miss = Shard::new(5, 8).unwrap();
        let l = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(
            rerun_command(
                &l(&[
                    "anacomp",
                    "sweep",
                    "a b.yaml",
                    "--shard=2/8",
                    "--out=r2/p-2.json"
                ]),
                own,
                miss
            ),
            l(&[
                "anacomp",
                "sweep",
                "a b.yaml",
                "--shard=5/8",
                "--out=r2/p-5.json"
            ])
        );
        assert_eq!(
            rerun_command(
                &l(&["anacomp", "stats", "--shard", "2/8", "-o", "mine.json"]),
                own,
                miss
            ),
            l(&["anacomp", "stats", "--shard", "5/8", "-o", "mine-5.json"])
        );
        assert_eq!(
            shell_line(&l(&["anacomp", "a b.yaml", "it's"])),
            "anacomp 'a b.yaml' 'it'\\''s'"
        );
        assert_eq!(compact_list([0, 2, 3, 4, 7]), "0,2-4,7");
        assert_eq!(compact_list([]), "");
    }

    #[test]
    fn sha256_of_a_known_string() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
