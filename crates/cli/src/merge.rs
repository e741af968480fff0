//! `anacomp merge`: the partial results of a sharded `stats` or `sweep`
//! combined into the result of the unsharded run — the same result file,
//! summary, table and plots, byte for byte. The checks and the exact
//! combination are `anacomp_shard::merge`; this file reads and writes.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anacomp_shard::{read_partial, Command, Merged, Partial, Payload};
use anacomp_stats::{MonteCarloSums, SweepPoints};
use clap::Args;
use serde::de::DeserializeOwned;

use crate::common::InputError;
use crate::shard::refuse_overwrite;
use crate::stats::StatsContext;
use crate::sweep::SweepContext;

/// Combine the partial results of `--shard K/N` runs into the whole run's result.
#[derive(Args)]
#[command(
    after_help = "Examples:\n  for k in 0 1 2 3; do anacomp stats patchboards/er1193-fig16.yaml --input I --observe BM --intensity 3.141592653589793 --method monte-carlo --runs 400 --shard $k/4 -o part-$k.json; done\n  anacomp merge part-0.json part-1.json part-2.json part-3.json -o result.json\n  for k in 0 1 2; do anacomp sweep patchboards/er1193-fig16.yaml --input I --intensity 3.141592653589793 --observe BM --vary g2=0.016:0.043:6 --vary a0=0.3,0.48,0.7 --shard $k/3 -o sweep-$k.json; done\n  anacomp merge sweep-*.json -o g2-a0.json --csv g2-a0.csv --png g2-a0.png\n\nThe partials may come in any order, but each of the N shards exactly once, all of one run\n(the same command, patch, variant, seed and options). A missing shard is named, with the\ncommand that reruns it alone. The result file, summary, table and plots are the bytes the\nunsharded run writes (docs/cluster.md)."
)]
pub struct MergeArgs {
    /// The partial-result files, one per shard.
    #[arg(required = true, value_name = "PARTIAL")]
    pub partials: Vec<PathBuf>,
    /// Write the merged result here (JSON, as the unsharded run's -o).
    #[arg(
        short = 'o',
        long = "output-file",
        alias = "out",
        value_name = "RESULT"
    )]
    pub out: PathBuf,
    /// Print the summary as JSON, as the command's --json does.
    #[arg(long)]
    pub json: bool,
    /// Sweeps: write the table here, as `sweep --csv`.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Sweeps: write the X-Y plot here, as `sweep --png`.
    #[arg(long)]
    pub png: Option<PathBuf>,
}

fn input(e: impl std::fmt::Display) -> anyhow::Error {
    InputError(format!("error: {e}")).into()
}

/// Reads, checks and combines the partials as payload `P`.
fn merged<P: Payload + DeserializeOwned>(
    raw: Vec<(PathBuf, Partial<serde_json::Value>)>,
) -> anyhow::Result<Merged<P>> {
    let typed = raw
        .into_iter()
        .map(|(path, p)| {
            let t = p.typed::<P>(&path).map_err(input)?;
            Ok((path, t))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    anacomp_shard::merge(typed).map_err(input)
}

fn context<C: DeserializeOwned>(m: &anacomp_shard::Identity, what: &str) -> anyhow::Result<C> {
    serde_json::from_value(m.request.clone())
        .map_err(|e| input(format!("the partials' {what} request does not read: {e}")))
}

pub fn main(a: MergeArgs) -> anyhow::Result<ExitCode> {
    let inputs: Vec<&Path> = a.partials.iter().map(|p| p.as_path()).collect();
    for out in [Some(&a.out), a.csv.as_ref(), a.png.as_ref()]
        .into_iter()
        .flatten()
    {
        refuse_overwrite(out, &inputs)?;
    }
    let raw = a
        .partials
        .iter()
        .map(|p| Ok((p.clone(), read_partial(p).map_err(input)?)))
        .collect::<anyhow::Result<Vec<_>>>()?;
    // Every check that needs no payload first, so that a stats partial among
    // sweep partials is named as another run, not as an unreadable payload.
    anacomp_shard::validate(&raw).map_err(input)?;
    match raw[0].1.identity.command {
        Command::Stats => {
            for (flag, given) in [("--csv", a.csv.is_some()), ("--png", a.png.is_some())] {
                if given {
                    return Err(input(format!(
                        "{flag} is for sweeps; these are partials of a Monte Carlo `stats`"
                    )));
                }
            }
            let m = merged::<MonteCarloSums>(raw)?;
            let ctx: StatsContext = context(&m.identity, "stats")?;
            let res = m.payload.finish().map_err(input)?;
            crate::stats::write_result(&a.out, m.identity.clone(), &ctx, &res)?;
            print!(
                "{}",
                crate::stats::summary(&ctx, &m.identity.patch, &res, a.json)
            );
        }
        Command::Sweep => {
            let m = merged::<SweepPoints>(raw)?;
            let ctx: SweepContext = context(&m.identity, "sweep")?;
            // A hand-edited file must not index past the grid.
            if !(1..=2).contains(&ctx.axes.len())
                || crate::sweep::grid(&ctx.axes).len() as u64 != m.identity.items
            {
                return Err(input(format!(
                    "the partials' grid ({} axes) does not have the {} points they say",
                    ctx.axes.len(),
                    m.identity.items
                )));
            }
            let rows = crate::sweep::rows_of(&ctx, &m.payload);
            crate::shard::write_result(&a.out, m.identity.clone(), &rows)?;
            crate::sweep::render(&ctx, &rows, a.csv.as_deref(), a.png.as_deref(), a.json)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
