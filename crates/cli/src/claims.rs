//! `anacomp claims`: a report's statements about its results, decided on a
//! patch (or one of its variants); with --search, every combination of the
//! patch's open signs scored against them all.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anacomp_claims::{
    search, ClaimsFile, Combination, Context, PatchReading, SearchOptions, SignReading,
};
use anacomp_scaling::MaxValues;
use clap::Args;
use serde::Serialize;

use crate::common::{self, InputError};
use crate::sheets::{self, Kind, PatchSheets, Sheet};

/// Decide the claims of a claims sheet on a patch, or search the open signs.
#[derive(Args)]
#[command(
    after_help = "Examples:\n  anacomp claims patchboards/er1193-fig16.yaml\n  anacomp claims patchboards/er1193-fig16.yaml --variant appendix-signs\n  anacomp claims patchboards/er1193-fig16.yaml --search --hold \"1+ 14+\" --top 10\n\nThe claims are decided on the linear form of the patch (its free response to the\n10 × impulse, the covariance of its noise response and its closed-loop modes); the\nsheet says what each claim measures and why its threshold is what it is."
)]
pub struct ClaimsArgs {
    /// The patch file (YAML).
    pub patch: PathBuf,
    #[command(flatten)]
    pub variant: common::VariantArg,
    /// The claims sheet (default: the patch's `sheets: claims:`, else the
    /// built-in ER-1193 sheet).
    #[arg(long, value_name = "FILE")]
    pub claims: Option<PathBuf>,
    /// Score every combination of the signs of the sheet's open pots.
    #[arg(long)]
    pub search: bool,
    /// Decide the claims for these signs of the open pots instead of the
    /// patch's, e.g. "23+ 27-" (pots not named keep the patch's sign).
    #[arg(long, value_name = "SIGNS", conflicts_with = "search")]
    pub signs: Option<String>,
    /// With --search: hold these pots at these signs instead of searching
    /// them, e.g. "1+ 14+".
    #[arg(long, value_name = "SIGNS", requires = "search")]
    pub hold: Option<String>,
    /// With --search: how many of the best combinations to list.
    #[arg(long, default_value_t = 10)]
    pub top: usize,
    #[arg(long)]
    pub json: bool,
}

fn input<E: std::fmt::Display>(e: E) -> anyhow::Error {
    InputError(format!("error: {e}")).into()
}

/// The claims sheet and the max-value sheet it names (relative to it; the
/// built-in claims sheet names the built-in max values).
pub fn load_sheets(sheet: &Sheet) -> anyhow::Result<(ClaimsFile, MaxValues)> {
    let spec = ClaimsFile::parse(&sheet.name, &sheet.text).map_err(input)?;
    let max = match &sheet.path {
        Some(path) => {
            let dir = path.parent().unwrap_or(Path::new("."));
            Sheet::resolve(Kind::MaxValues, Some(&dir.join(&spec.max_values)), None)?
        }
        None => {
            let (builtin, _) = Kind::MaxValues.builtin();
            if Path::new(builtin).file_name() != Path::new(&spec.max_values).file_name() {
                return Err(input(format!(
                    "{}: names max values `{}`, which is not built in",
                    sheet.name, spec.max_values
                )));
            }
            Sheet::resolve(Kind::MaxValues, None, None)?
        }
    };
    Ok((spec, max.max_values()?))
}

#[derive(Serialize)]
struct VerdictRow<'a> {
    id: &'a str,
    figure: &'a str,
    holds: bool,
    measured: &'a str,
}

#[derive(Serialize)]
struct RankRow {
    rank: usize,
    signs: String,
    satisfied: usize,
    contradicted: usize,
    failed: Vec<String>,
    roots: Vec<String>,
    readings: Vec<String>,
}

/// "23+ 27-" → [(23, +1), (27, −1)].
fn parse_signs(flag: &str, text: &str) -> anyhow::Result<Vec<(u32, f64)>> {
    text.split([' ', ','])
        .filter(|t| !t.is_empty())
        .map(|t| {
            let last = t.chars().last().map_or(0, char::len_utf8);
            let (num, sign) = t.split_at(t.len() - last);
            let s = match sign {
                "+" => 1.0,
                "-" | "−" => -1.0,
                _ => {
                    return Err(input(format!(
                        "{flag}: `{t}` is not a pot number and a sign, as in 23+"
                    )))
                }
            };
            let n: u32 = num.parse().map_err(|_| {
                input(format!(
                    "{flag}: `{t}` is not a pot number and a sign, as in 23+"
                ))
            })?;
            Ok((n, s))
        })
        .collect()
}

/// The sheet's open pots, as ids.
fn open_pots(spec: &ClaimsFile) -> Vec<String> {
    let mut v: Vec<u32> = spec.sign_statements.iter().map(|s| s.pot).collect();
    v.sort_unstable();
    v.dedup();
    v.iter().map(|p| format!("P{p}")).collect()
}

fn label(pots: &[u32], signs: &[f64]) -> String {
    pots.iter()
        .zip(signs)
        .map(|(p, s)| format!("{p}{}", if *s > 0.0 { '+' } else { '−' }))
        .collect::<Vec<_>>()
        .join(" ")
}

fn root(r: &anacomp_claims::C64) -> String {
    if r.im.abs() < 1e-9 {
        format!("{:.3}", r.re)
    } else {
        format!("{:.3}±{:.3}j", r.re, r.im)
    }
}

pub fn main(a: ClaimsArgs) -> anyhow::Result<ExitCode> {
    let patch = common::load_patch(&a.patch, None)?;
    let sheet = Sheet::resolve(
        Kind::Claims,
        a.claims.as_deref(),
        Some(PatchSheets {
            file: &patch.source.name,
            sheets: patch.file.sheets.as_ref(),
        }),
    )?;
    sheets::announce(&[&sheet]);
    let (spec, max) = load_sheets(&sheet)?;
    let reading = PatchReading::new(&patch, a.variant.name(), &spec).map_err(input)?;
    if !a.search {
        let ids = open_pots(&spec);
        let proto = SignReading::new(&reading, &ids, &vec![1.0; ids.len()]).map_err(input)?;
        let signed = match &a.signs {
            Some(text) => {
                let mut signs = proto.patch_signs().to_vec();
                for (num, s) in parse_signs("--signs", text)? {
                    let k = ids
                        .iter()
                        .position(|p| p[1..] == num.to_string())
                        .ok_or_else(|| {
                            input(format!(
                                "--signs: pot {num} is not one of the open pots ({})",
                                ids.join(", ")
                            ))
                        })?;
                    signs[k] = s;
                }
                Some(proto.with_signs(&signs))
            }
            None => None,
        };
        let r: &dyn anacomp_claims::Reading = match &signed {
            Some(s) => s,
            None => &reading,
        };
        let mut ctx = Context::new(&spec, r, &max);
        let verdicts = ctx.evaluate_all().map_err(input)?;
        if a.json {
            let rows: Vec<VerdictRow> = spec
                .claims
                .iter()
                .zip(&verdicts)
                .map(|(c, v)| VerdictRow {
                    id: &c.id,
                    figure: &c.figure,
                    holds: v.holds,
                    measured: &v.measured,
                })
                .collect();
            println!("{}", serde_json::to_string_pretty(&rows)?);
            return Ok(ExitCode::SUCCESS);
        }
        let n = verdicts.iter().filter(|v| v.holds).count();
        println!(
            "{}{}{}: {n} of {} claims hold",
            a.patch.display(),
            a.variant
                .name()
                .map(|v| format!(" --variant {v}"))
                .unwrap_or_default(),
            signed
                .as_ref()
                .map(|s| {
                    let pots: Vec<u32> = ids.iter().map(|p| p[1..].parse().unwrap_or(0)).collect();
                    format!(" with signs {}", label(&pots, &s.signs))
                })
                .unwrap_or_default(),
            verdicts.len()
        );
        let w = spec.claims.iter().map(|c| c.id.len()).max().unwrap_or(10);
        for v in &verdicts {
            println!(
                "  {:<w$}  {:<6}  {}",
                v.id,
                if v.holds { "holds" } else { "FAILS" },
                v.measured
            );
        }
        return Ok(ExitCode::SUCCESS);
    }
    let t0 = std::time::Instant::now();
    let hold = match &a.hold {
        Some(h) => parse_signs("--hold", h)?,
        None => Vec::new(),
    };
    let res = search(
        &spec,
        &reading,
        &max,
        &SearchOptions {
            pots: Vec::new(),
            hold: hold.clone(),
        },
    )
    .map_err(input)?;
    // Where the patch's own reading and each of its variants stand.
    let ids: Vec<String> = res.pots.iter().map(|p| format!("P{p}")).collect();
    let mut readings: Vec<(String, Vec<f64>)> = Vec::new();
    // The variants that are readings (not the claims' own boards X_A = −5, L = 1000).
    let mut names: Vec<Option<&str>> = vec![None];
    names.extend(
        patch
            .variant_names()
            .into_iter()
            .filter(|v| *v != spec.operating_points.xa_minus_5 && *v != spec.operating_points.l1000)
            .map(Some),
    );
    for v in names {
        let Ok(r) = PatchReading::new(&patch, v, &spec) else {
            continue;
        };
        let s = SignReading::new(&r, &ids, &vec![1.0; ids.len()]).map_err(input)?;
        readings.push((v.unwrap_or("default").to_string(), s.patch_signs().to_vec()));
    }
    let tag = |c: &Combination| -> Vec<String> {
        readings
            .iter()
            .filter(|(_, s)| *s == c.signs)
            .map(|(n, _)| n.clone())
            .collect()
    };
    let row = |rank: usize, c: &Combination| RankRow {
        rank: rank + 1,
        signs: c.label(&res.pots),
        satisfied: c.satisfied,
        contradicted: c.contradicted,
        failed: res
            .claims
            .iter()
            .zip(&c.holds)
            .filter(|(_, h)| !**h)
            .map(|(id, _)| id.clone())
            .collect(),
        roots: c.roots.iter().map(root).collect(),
        readings: tag(c),
    };
    let mut rows: Vec<RankRow> = res
        .ranked
        .iter()
        .take(a.top)
        .enumerate()
        .map(|(k, c)| row(k, c))
        .collect();
    for (_, s) in &readings {
        if let Some(k) = res.rank_of(s) {
            if k >= a.top && !rows.iter().any(|r| r.rank == k + 1) {
                rows.push(row(k, &res.ranked[k]));
            }
        }
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "{} combinations of the signs of pots {} scored against {} claims ({:.1} s){}",
        res.ranked.len(),
        res.pots
            .iter()
            .map(|p| p.to_string())
            .collect::<Vec<_>>()
            .join(", "),
        res.claims.len(),
        t0.elapsed().as_secs_f64(),
        if hold.is_empty() {
            String::new()
        } else {
            format!(
                "; held: {}",
                hold.iter()
                    .map(|(p, s)| format!("{p}{}", if *s > 0.0 { '+' } else { '−' }))
                    .collect::<Vec<_>>()
                    .join(" ")
            )
        }
    );
    for g in &res.gauges {
        println!(
            "sign convention: flipping pots {} together changes no claim (one sign of the group is searched as +, its partner listed)",
            g.iter().map(|p| p.to_string()).collect::<Vec<_>>().join(", ")
        );
    }
    println!("rank  claims  against print  signs");
    for r in &rows {
        println!(
            "{:>4}  {:>2}/{:<2}   {:>3}           {}{}",
            r.rank,
            r.satisfied,
            res.claims.len(),
            r.contradicted,
            r.signs,
            if r.readings.is_empty() {
                String::new()
            } else {
                format!("   [{}]", r.readings.join(", "))
            }
        );
        println!(
            "        fails: {}",
            if r.failed.is_empty() {
                "none".into()
            } else {
                r.failed.join(", ")
            }
        );
        println!("        roots: {}", r.roots.join(", "));
    }
    Ok(ExitCode::SUCCESS)
}
