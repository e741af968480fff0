//! The patch loader's fast path against the general loader (serde-saphyr):
//! on every patch the repository ships or tests with, and on thousands of
//! one-line edits of the shipped boards, the fast path either gives up or
//! gives the same `Patch`, locations included; and what `load_str` returns
//! (a patch or a diagnostic) is what the general loader returns.

use std::path::{Path, PathBuf};

use anacomp_patch::{load_str, load_str_fast, load_str_general};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn yaml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            yaml_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "yaml" || x == "yml") {
            out.push(p);
        }
    }
}

/// Debug output of a load: the whole `PatchFile` with every location, or the
/// rendered diagnostic.
fn shown(r: &Result<anacomp_patch::Patch, anacomp_patch::LoadError>) -> String {
    match r {
        Ok(p) => format!("{:?}", p.file),
        Err(e) => format!("error: {e}"),
    }
}

/// The fast path gave up, or agrees with the general loader; and, if asked,
/// `load_str` agrees with the general loader either way.
fn agree(name: &str, text: &str, also_load_str: bool) -> bool {
    let general = load_str_general(name, text);
    let fast = load_str_fast(name, text);
    if let Some(f) = &fast {
        assert_eq!(
            format!("{:?}", f.file),
            shown(&general),
            "the fast path read {name} differently:\n{text}"
        );
    }
    if also_load_str {
        assert_eq!(shown(&load_str(name, text)), shown(&general), "{name}");
    }
    fast.is_some()
}

#[test]
fn every_shipped_and_test_patch_loads_the_same() {
    let root = root();
    let mut files = Vec::new();
    for dir in [
        "patchboards",
        "tests",
        "fuzz/corpus/load",
        "crates/run/benches",
        "docs",
    ] {
        yaml_files(&root.join(dir), &mut files);
    }
    files.sort();
    assert!(files.len() > 80, "found only {} patch files", files.len());
    let (mut fast, mut read) = (0, 0);
    for f in &files {
        let Ok(text) = std::fs::read_to_string(f) else {
            continue; // not UTF-8: refused before either loader runs
        };
        read += 1;
        let name = f.strip_prefix(&root).unwrap().display().to_string();
        let took = agree(&name, &text, true);
        fast += usize::from(took);
        if name.starts_with("patchboards/") {
            assert!(took, "the fast path gave up on the shipped board {name}");
        }
    }
    println!("{read} files, {fast} read by the fast path");
}

/// Values a hand edit may leave where a patch has a number, a name or a list.
const EDITS: &[&str] = &[
    "~",
    "null",
    "NULL",
    "",
    "\"\"",
    "''",
    "1_0",
    "0x1f",
    "0o7",
    ".inf",
    "-.inf",
    ".nan",
    "-.5",
    "+3",
    "01",
    "1e3",
    "1e",
    "\"1\"",
    "'2.5'",
    "true",
    "yes",
    "[1, 2]",
    "[]",
    "{a: 1}",
    "{}",
    "&a 1",
    "*a",
    "!!str 1",
    "!!float 1",
    "|\n      x",
    ">-\n      x y",
    "4294967296",
    "-1",
    "18446744073709551616",
    "x: y",
    "- 1",
    "\"a\\tb\"",
    "1 # c",
    "<<: {id: Q}",
    "-0",
    "010",
    "1e999",
    "-1e-400",
    "1.5e300",
    "12345678901234567891",
    "0.1e1",
    "'~'",
];

#[test]
fn edited_boards_load_the_same() {
    let mut files = Vec::new();
    yaml_files(&root().join("patchboards"), &mut files);
    files.sort();
    let (mut cases, mut fast) = (0, 0);
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            // Every third line gets one value edit, in turn through the
            // list, and every fifteenth is also deleted or doubled.
            if i % 3 != 0 {
                continue;
            }
            let mut variants = Vec::new();
            if let Some(colon) = line.find(": ") {
                let edit = EDITS[(i + cases) % EDITS.len()];
                variants.push(format!("{}: {edit}", &line[..colon]));
            } else if line.trim_start().starts_with("- ") {
                let indent = line.len() - line.trim_start().len();
                let edit = EDITS[(i + cases) % EDITS.len()];
                variants.push(format!("{}- {edit}", " ".repeat(indent)));
            }
            if i % 15 == 0 {
                variants.push(String::new());
                variants.push(format!("{line}\n{line}"));
            }
            for v in variants {
                let mut edited: Vec<&str> = lines.clone();
                edited[i] = &v;
                let edited = edited.join("\n") + "\n";
                cases += 1;
                fast += usize::from(agree(&format!("{}:{}", f.display(), i + 1), &edited, false));
            }
        }
    }
    assert!(cases > 1000, "only {cases} edits");
    println!("{cases} edits, {fast} read by the fast path");
}
