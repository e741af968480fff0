//! Reading a patch file: size limit, YAML parsing with bounded alias
//! expansion, and translation of parser errors into [`Diagnostic`]s with the
//! file, line and column.

use std::path::Path;

use crate::diagnostic::{Diagnostic, Loc, SourceFile};
use crate::model::PatchFile;
use crate::spelling::nearest;

/// The default cap on a patch file (`--max-patch-size`): anything past it is
/// refused before parsing, so a wrong file (a trace dump, a binary) cannot
/// eat memory. The patchboards of the report are a few kilobytes; a
/// generated patch of 100,000 elements is about 17 MB.
pub const MAX_PATCH_BYTES: u64 = anacomp_guard::Budget::DEFAULT.max_patch_bytes;

/// The cap in force: the process's budget (the command line's
/// `--max-patch-size`, else [`MAX_PATCH_BYTES`]).
pub fn max_patch_bytes() -> u64 {
    anacomp_guard::Budget::current().max_patch_bytes
}

/// The parser's budget for a text of at most `limit` bytes. Nodes and
/// events scale with the cap: written out, a node takes at least two bytes
/// of text (`a,`) and an event one, so for a file without aliases the byte
/// cap is the limit that binds. What aliases may expand (a small file into
/// millions of nodes) keeps the parser's fixed limits on aliases, anchors
/// and replayed events, which do not grow with the cap.
fn yaml_budget(limit: u64) -> serde_saphyr::Budget {
    let d = serde_saphyr::Budget::default();
    let limit = usize::try_from(limit).unwrap_or(usize::MAX);
    let mut b = d.clone();
    b.max_nodes = d.max_nodes.max(limit / 2);
    b.max_events = d.max_events.max(limit);
    b.max_total_scalar_bytes = d.max_total_scalar_bytes.max(limit);
    b
}

/// A parsed patch and the text it came from.
#[derive(Debug, Clone)]
pub struct Patch {
    pub source: SourceFile,
    pub file: PatchFile,
}

#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error("cannot read patch file {path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error(
        "{path}: {}, over the {limit}-byte limit for a patch file \
         (raise it with --max-patch-size {}; a patchboard is a few kilobytes: is this the right file?)",
        match size { Some(s) => format!("the file is {s} bytes"), None => "the file is longer than that".into() },
        suggest_size(*size, *limit)
    )]
    TooLarge {
        path: String,
        /// None for a device or a pipe, read only up to the limit.
        size: Option<u64>,
        limit: u64,
    },
    /// Boxed: a diagnostic with its source text is large, and `Result`s
    /// carrying it travel through every loader call.
    #[error(transparent)]
    Parse(Box<ParseError>),
}

/// A patch that could not be parsed: the file and what is wrong with it.
#[derive(Debug, thiserror::Error)]
#[error("{}", .file.render(.diagnostic))]
pub struct ParseError {
    pub file: SourceFile,
    pub diagnostic: Diagnostic,
}

impl LoadError {
    fn parse(file: SourceFile, diagnostic: Diagnostic) -> Self {
        LoadError::Parse(Box::new(ParseError { file, diagnostic }))
    }

    /// The diagnostic behind a parse error, for tests and JSON output.
    pub fn diagnostic(&self) -> Option<&Diagnostic> {
        match self {
            LoadError::Parse(p) => Some(&p.diagnostic),
            _ => None,
        }
    }
}

/// A round `--max-patch-size` that holds a file of `size` bytes (for a file
/// of unknown length, twice the limit).
fn suggest_size(size: Option<u64>, limit: u64) -> String {
    let need = size.unwrap_or(limit.saturating_mul(2));
    format!("{}M", need.div_ceil(1 << 20).max(1))
}

/// Reads and parses a patch file from disk: at most [`max_patch_bytes`]
/// (a device or a pipe is read up to the cap; a directory is refused), and
/// the file becomes an input of the process that no output may replace.
pub fn load_file(path: &Path) -> Result<Patch, LoadError> {
    let name = path.display().to_string();
    let bytes =
        anacomp_guard::read_capped(path, max_patch_bytes(), "patch file").map_err(|e| match e {
            anacomp_guard::ReadError::TooLarge { size, limit, .. } => LoadError::TooLarge {
                path: name.clone(),
                size,
                limit,
            },
            anacomp_guard::ReadError::Io { source, .. } => LoadError::Io {
                path: name.clone(),
                source,
            },
            other => LoadError::Io {
                path: name.clone(),
                source: std::io::Error::other(match other {
                    anacomp_guard::ReadError::Directory { .. } => {
                        "it is a directory, not a file".to_string()
                    }
                    o => o.to_string(),
                }),
            },
        })?;
    let text = match String::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => {
            let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
            let line = good.iter().filter(|&&b| b == b'\n').count() as u32 + 1;
            let col = good.iter().rev().take_while(|&&b| b != b'\n').count() as u32 + 1;
            let text = String::from_utf8_lossy(e.as_bytes()).into_owned();
            return Err(LoadError::parse(
                SourceFile::new(name, text),
                Diagnostic::error(
                    "not-utf8",
                    "the file is not UTF-8 text, so it is not a patch file",
                    Loc { line, col },
                )
                .hint("patch files are YAML text; see docs/patch-format.md"),
            ));
        }
    };
    load_str(&name, &text)
}

/// Parses patch text; `name` is used in diagnostics.
///
/// A patch in the plain style of the shipped boards is read by the fast
/// path ([`crate::stream`]); anything it does not read the same way as the
/// general loader, every file with an error included, goes to
/// [`load_str_general`], whose diagnostics are the ones the user sees.
pub fn load_str(name: &str, text: &str) -> Result<Patch, LoadError> {
    load_str_fast(name, text).map_or_else(|| load_str_general(name, text), Ok)
}

/// The fast path alone: the patch, or `None` where it leaves the text to
/// the general loader. Public for the test that holds the two loaders equal.
#[doc(hidden)]
pub fn load_str_fast(name: &str, text: &str) -> Option<Patch> {
    if text.len() as u64 > max_patch_bytes() {
        return None;
    }
    let file = crate::stream::from_str::<PatchFile>(text).ok()?;
    Some(Patch {
        source: SourceFile::new(name, text),
        file,
    })
}

/// Parses patch text with serde-saphyr alone: the loader behind every
/// diagnostic, and the reference the fast path is tested against.
pub fn load_str_general(name: &str, text: &str) -> Result<Patch, LoadError> {
    let file = SourceFile::new(name, text);
    let fail = |diagnostic: Diagnostic| LoadError::parse(file.clone(), diagnostic);
    let limit = max_patch_bytes();
    if text.len() as u64 > limit {
        return Err(LoadError::TooLarge {
            path: name.to_string(),
            size: Some(text.len() as u64),
            limit,
        });
    }
    let meaningful = text
        .lines()
        .map(str::trim)
        .any(|l| !l.is_empty() && !l.starts_with('#') && l != "---" && l != "...");
    if !meaningful {
        return Err(fail(
            Diagnostic::error("empty-file", "the patch file is empty", Loc { line: 1, col: 1 })
                .hint("a patch needs at least `title`, `machine` and `elements`; see docs/patch-format.md"),
        ));
    }
    let options = serde_saphyr::options! { with_snippet: false, budget: Some(yaml_budget(limit)) };
    match serde_saphyr::from_str_with_options::<PatchFile>(text, options) {
        Ok(patch) => Ok(Patch {
            source: file.clone(),
            file: patch,
        }),
        Err(e) => {
            let mut d = classify(&e);
            // A file with none of a patch's top-level keys is the wrong file,
            // whatever the parser tripped over first.
            let looks_like_patch = text.lines().any(|l| {
                l.starts_with("title:") || l.starts_with("machine:") || l.starts_with("elements:")
            });
            if !looks_like_patch && d.code != "yaml-budget" {
                d = Diagnostic::error("not-a-patch", format!("this is not an anacomp patch file ({})", d.message), d.loc)
                    .hint("a patch file is a YAML mapping with `title`, `machine` and `elements`; see docs/patch-format.md");
            }
            Err(fail(d))
        }
    }
}

/// Turns a serde-saphyr error into a diagnostic with a stable code and a hint.
fn classify(e: &serde_saphyr::Error) -> Diagnostic {
    let loc = e
        .location()
        .map(|l| Loc {
            line: l.line() as u32,
            col: l.column() as u32,
        })
        .unwrap_or(Loc { line: 1, col: 1 });
    let full = e.without_snippet().to_string();
    // The parser appends its own " at line L, column C"; we print the location ourselves.
    let msg = match full.find(" at line ").filter(|_| !full.contains("budget")) {
        Some(i) => full[..i].to_string(),
        None => full.clone(),
    };
    let top_level_fields = "expected one of `title`";
    if msg.contains("budget") || msg.contains("alias") && msg.contains("limit") {
        Diagnostic::error(
            "yaml-budget",
            format!("the YAML is too expensive to expand: {msg}"),
            loc,
        )
        .hint("patch files have no use for deep alias chains; write the elements out (the budget of a patch without aliases grows with --max-patch-size)")
    } else if msg.starts_with("duplicate mapping key") {
        let key = msg
            .trim_start_matches("duplicate mapping key:")
            .split(',')
            .next()
            .unwrap_or("")
            .trim();
        Diagnostic::error(
            "duplicate-key",
            format!("the key `{key}` appears twice in the same mapping"),
            loc,
        )
        .hint("remove one of them; YAML keeps only one value per key")
    } else if msg.contains(top_level_fields)
        || (loc == Loc { line: 1, col: 1 } && msg.contains("expected mapping"))
    {
        Diagnostic::error("not-a-patch", format!("this is not an anacomp patch file ({msg})"), loc)
            .hint("a patch file is a YAML mapping with `title`, `machine` and `elements`; see docs/patch-format.md")
    } else if msg.starts_with("unknown field") {
        let hint = match misspelt_field(&msg) {
            Some(near) => format!(
                "did you mean `{near}`? docs/patch-format.md lists the fields of each section"
            ),
            None => "check the spelling; docs/patch-format.md lists the fields of each section"
                .to_string(),
        };
        Diagnostic::error("unknown-field", msg, loc).hint(hint)
    } else if msg.starts_with("missing field") {
        Diagnostic::error("missing-field", msg, loc)
            .hint("add the field; docs/patch-format.md shows a complete example")
    } else if msg.starts_with("invalid type")
        || msg.starts_with("invalid value")
        || msg.starts_with("expected ")
        || msg.contains("invalid floating")
        || msg.contains("invalid integer")
    {
        Diagnostic::error("wrong-type", msg, loc)
            .hint("check the value's type: numbers, names and lists as in docs/patch-format.md")
    } else {
        Diagnostic::error("yaml-syntax", format!("YAML syntax error: {msg}"), loc)
            .hint("check indentation, brackets and quotes on this line or the one before")
    }
}

/// The expected field nearest to the unknown one, from serde's message
/// "unknown field `imput`, expected one of `id`, `kind`, …".
fn misspelt_field(msg: &str) -> Option<&str> {
    let field = msg.split('`').nth(1)?;
    let (_, expected) = msg.split_once("expected")?;
    nearest(field, expected.split('`').skip(1).step_by(2))
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = "title: t\nmachine: { preset: er1193 }\nelements:\n  - id: A1\n    kind: integrator\n    inputs: [{from: R, gain: 1}]\n  - { id: R, kind: reference, value: 1 }\n";

    #[test]
    fn parses_with_locations() {
        let p = load_str("p.yaml", OK).unwrap();
        let els = &p.file.elements.value;
        assert_eq!(els.len(), 2);
        assert_eq!(els[0].loc, Loc { line: 4, col: 5 });
        assert_eq!(els[0].value.id.value, "A1");
        let inp = &els[0].value.inputs.as_ref().unwrap().value[0];
        assert_eq!(inp.value.from.loc.line, 6);
    }

    fn code(text: &str) -> (&'static str, Loc) {
        let e = load_str("p.yaml", text).unwrap_err();
        let d = e.diagnostic().expect("a parse diagnostic");
        (d.code, d.loc)
    }

    #[test]
    fn classifies_errors() {
        assert_eq!(code("").0, "empty-file");
        assert_eq!(code("# only a comment\n\n").0, "empty-file");
        assert_eq!(code("just words").0, "not-a-patch");
        assert_eq!(code("foo: 1\nbar: 2\n").0, "not-a-patch");
        assert_eq!(
            code("title: t\nmachine: {}\nelements: [\n").0,
            "yaml-syntax"
        );
        let (c, l) =
            code("title: t\nmachine: {}\nelements:\n  - id: A\n    kind: summer\n    bogus: 1\n");
        assert_eq!((c, l), ("unknown-field", Loc { line: 6, col: 5 }));
        let (c, l) =
            code("title: t\nmachine: {}\nelements:\n  - id: A\n    id: B\n    kind: summer\n");
        assert_eq!(c, "duplicate-key");
        assert_eq!(l.line, 5);
        assert_eq!(
            code("title: t\nmachine: {}\nelements:\n  - id: A\n    kind: pot\n    setting: abc\n")
                .0,
            "wrong-type"
        );
    }

    #[test]
    fn alias_bomb_is_refused_quickly() {
        let mut s = String::from("a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n");
        for i in 1..12 {
            s.push_str(&format!(
                "a{i}: &a{i} [*a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}]\n",
                p = i - 1
            ));
        }
        s.push_str("title: t\nmachine: {}\nelements: *a11\n");
        let t0 = std::time::Instant::now();
        let e = load_str("bomb.yaml", &s).unwrap_err();
        assert!(
            t0.elapsed().as_secs() < 5,
            "alias expansion must be bounded"
        );
        assert!(e.diagnostic().is_some());
    }

    #[test]
    fn too_large_is_refused() {
        let big = "#".repeat(MAX_PATCH_BYTES as usize + 10);
        assert!(matches!(
            load_str("big.yaml", &big),
            Err(LoadError::TooLarge { .. })
        ));
    }
}

/// Writes a patch back as YAML (for passes that generate patches: time
/// scaling, settings, the adjoint). Locations are not written; reloading the
/// text gives the same patch with fresh locations.
pub fn to_yaml(file: &PatchFile) -> Result<String, String> {
    serde_saphyr::to_string(file).map_err(|e| e.to_string())
}

#[cfg(test)]
mod yaml_out_tests {
    use super::*;

    #[test]
    fn written_yaml_reloads_to_the_same_patch() {
        let text = "title: t\nsource: s\nmachine: { preset: er1193 }\nelements:\n  - { id: R, kind: reference, value: 1 }\n  - { id: P, kind: pot, number: 3, setting: 0.25, input: R, definition: \"a: b\" }\n  - { id: A, kind: integrator, ic: 0.5, inputs: [{ from: P, gain: 4 }] }\nrun: { dt: 0.01, modes: [{ mode: op, duration: 2 }] }\n";
        let p = load_str("t.yaml", text).unwrap();
        let out = to_yaml(&p.file).unwrap();
        let q = load_str("out.yaml", &out).unwrap_or_else(|e| panic!("{e}\n{out}"));
        assert_eq!(
            to_yaml(&q.file).unwrap(),
            out,
            "write → load → write is stable"
        );
        assert_eq!(
            q.file.elements.value[1].value.definition.as_deref(),
            Some("a: b")
        );
        assert_eq!(
            q.file.elements.value[2]
                .value
                .inputs
                .as_ref()
                .unwrap()
                .value[0]
                .value
                .gain
                .as_ref()
                .unwrap()
                .value,
            4.0
        );
    }
}
