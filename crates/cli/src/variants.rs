//! `anacomp variants`: the named overlays of a patch, with what each changes.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use serde::Serialize;

use crate::common;

/// List the named variants of a patch.
#[derive(Args)]
#[command(
    after_help = "Examples:\n  anacomp variants patchboards/er1193-fig16.yaml\n  anacomp variants patchboards/er1193-fig1.yaml\n\nEvery command that takes a patch takes --variant NAME; `anacomp check` checks them all."
)]
pub struct VariantsArgs {
    /// The patch file (YAML).
    pub patch: PathBuf,
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Row {
    name: String,
    description: String,
    changed: Vec<String>,
    added: Vec<String>,
    removed: Vec<String>,
    sections: Vec<&'static str>,
}

pub fn main(a: VariantsArgs) -> anyhow::Result<ExitCode> {
    let p = common::load_patch(&a.patch, None)?;
    let rows: Vec<Row> = p
        .variant_summaries()
        .into_iter()
        .map(|s| Row {
            name: s.name,
            description: s.description,
            changed: s.changed,
            added: s.added,
            removed: s.removed,
            sections: s.sections,
        })
        .collect();
    if a.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(ExitCode::SUCCESS);
    }
    if rows.is_empty() {
        println!("{}: no variants", a.patch.display());
        return Ok(ExitCode::SUCCESS);
    }
    println!("{}: {} variant(s)", a.patch.display(), rows.len());
    for r in &rows {
        let mut what = Vec::new();
        if !r.changed.is_empty() {
            what.push(format!("changes {}", r.changed.join(", ")));
        }
        if !r.added.is_empty() {
            what.push(format!("adds {}", r.added.join(", ")));
        }
        if !r.removed.is_empty() {
            what.push(format!("removes {}", r.removed.join(", ")));
        }
        if !r.sections.is_empty() {
            what.push(format!("replaces {}", r.sections.join(", ")));
        }
        println!();
        println!("  {}", r.name);
        for line in wrap(&r.description, 74) {
            println!("      {line}");
        }
        println!("      [{}]", what.join("; "));
    }
    Ok(ExitCode::SUCCESS)
}

/// Greedy word wrap for descriptions written as one YAML paragraph.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut cur = String::new();
    for w in text.split_whitespace() {
        if !cur.is_empty() && cur.chars().count() + 1 + w.chars().count() > width {
            lines.push(std::mem::take(&mut cur));
        }
        if !cur.is_empty() {
            cur.push(' ');
        }
        cur.push_str(w);
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
}
