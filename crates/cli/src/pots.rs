//! `anacomp pots`: the pot sheet of a patch, in the layout of the report's
//! "ANALOG DIAGRAM COMPONENT DEFINITIONS" (number, setting, definition, gain).

use std::path::PathBuf;
use std::process::ExitCode;

use anacomp_netlist::{Netlist, Part};
use anacomp_recorder::{eng, Align, Table};
use clap::Args;
use serde::Serialize;

use crate::common;

/// Print the pot sheet of a patch.
#[derive(Args)]
#[command(
    after_help = "Examples:\n  anacomp pots patchboards/er1193-fig16.yaml\n  anacomp pots patchboards/er1193-fig16.yaml --variant appendix-signs --json\n\nGAIN is the input gain of the amplifier input each pot feeds (several when it feeds several)."
)]
pub struct PotsArgs {
    /// The patch file (YAML).
    pub patch: PathBuf,
    #[command(flatten)]
    pub variant: common::VariantArg,
    /// Print the sheet as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
pub struct PotRow {
    pub number: Option<u32>,
    pub id: String,
    pub setting: f64,
    pub gains: Vec<f64>,
    pub input: String,
    pub feeds: Vec<String>,
    pub definition: Option<String>,
    pub equation: Option<String>,
    pub note: Option<String>,
}

pub fn pot_rows(net: &Netlist) -> Vec<PotRow> {
    let mut rows: Vec<PotRow> = net
        .ids()
        .filter_map(|id| {
            let e = net.element(id);
            let Part::Pot {
                setting,
                input,
                number,
            } = &e.part
            else {
                return None;
            };
            let mut gains = Vec::new();
            let mut feeds = Vec::new();
            for c in &net.elements {
                for i in c.part.inputs().iter().filter(|i| i.source == id) {
                    gains.push(i.gain);
                    feeds.push(c.name.clone());
                }
            }
            Some(PotRow {
                number: *number,
                id: e.name.clone(),
                setting: *setting,
                gains,
                input: net.name(*input).to_string(),
                feeds,
                definition: e.provenance.definition.clone(),
                equation: e.provenance.equation.clone(),
                note: e.provenance.note.clone(),
            })
        })
        .collect();
    rows.sort_by_key(|r| (r.number.is_none(), r.number, r.id.clone()));
    rows
}

pub fn main(a: PotsArgs) -> anyhow::Result<ExitCode> {
    let l = common::load_variant(&a.patch, a.variant.name(), false)?;
    let rows = pot_rows(&l.net);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!("ANALOG DIAGRAM COMPONENT DEFINITIONS — {}", l.net.title);
    println!();
    let mut t = Table::new(&[
        ("POT", Align::Left),
        ("SETTING", Align::Right),
        ("GAIN", Align::Right),
        ("POT DEFINITION", Align::Left),
        ("INPUT → FEEDS", Align::Left),
        ("EQUATION", Align::Left),
    ]);
    for r in &rows {
        let number = r
            .number
            .map(|n| format!("({n})"))
            .unwrap_or_else(|| r.id.clone());
        let gains = if r.gains.is_empty() {
            "—".to_string()
        } else {
            r.gains
                .iter()
                .map(|g| eng(*g))
                .collect::<Vec<_>>()
                .join(",")
        };
        let def = r.definition.as_deref().unwrap_or("");
        let wiring = format!(
            "{} → {}",
            r.input,
            if r.feeds.is_empty() {
                "—".to_string()
            } else {
                r.feeds.join(",")
            }
        );
        // A setting is read off a ten-turn dial: four decimals.
        t.row([
            number,
            format!("{:.4}", r.setting),
            gains,
            truncate(def, 44),
            wiring,
            r.equation.clone().unwrap_or_default(),
        ]);
    }
    print!("{t}");
    println!();
    println!("{} pots", rows.len());
    Ok(ExitCode::SUCCESS)
}

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(n - 1).collect();
        t.push('…');
        t
    }
}
