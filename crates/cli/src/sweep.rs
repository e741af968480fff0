//! `anacomp sweep`: trade studies — `stats` re-run over pot settings or
//! physical coefficients, the pots rescaled through the scaling sheet, with a
//! table and an X-Y plotter sheet of 3σ against the varied parameter. The
//! grid points are numbered in grid order; `--shard K/N` runs one slice of
//! them and `anacomp merge` puts the slices back together.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anacomp_netlist::{validate, ElementKind, Netlist, ValidateOptions};
use anacomp_patch::PatchFile;
use anacomp_recorder::{eng, Align, Table};
use anacomp_run::{Curve, Sheet};
use anacomp_shard::Command;
use anacomp_stats::{output_stats_fine, PointResult, PointRow, StatsRequest, SweepPoints};
use clap::Args;
use serde::{Deserialize, Serialize};

use crate::common::{self, InputError};
use crate::knobs::{write_settings, Forward, Knob};
use crate::shard::{self as sharding, ShardArgs};
use crate::sheets::{self, PatchSheets, Sheets};
use crate::stats::NoiseQuery;

/// Re-run `stats` over a grid of parameters.
#[derive(Args)]
#[command(
    after_help = "Examples:\n  anacomp sweep patchboards/er1193-fig16.yaml --input I --intensity 3.141592653589793 --observe BM --observe Yd --vary g2=0.016:0.043:6 --png g2.png --csv g2.csv\n  anacomp sweep patchboards/er1193-fig16.yaml --input I --intensity 3.141592653589793 --observe BM --vary g2=0.016,0.023,0.031,0.039,0.043 --vary a0=0.3,0.48,0.7 --png g2-a0.png\n  anacomp sweep patchboards/er1193-fig16.yaml --input I --intensity 3.141592653589793 --observe BM --vary P23=0.2:0.8:7 --csv p23.csv\n\nA NAME that is a coefficient of the coefficient sheet (g2, a0, a1, …) is set through the\nforward scaling pass, which resets every pot that uses it (matched by pot number) and\nleaves the patch's other pots as they are. A NAME\nthat is a pot id (e.g. P23) sets that pot's dial directly. The first --vary is the X axis;\na second one gives one curve per value (one sheet per output).\n\nThe grid points are numbered in grid order (the first --vary fastest). With --shard K/N only\nshard K's slice of them is run and its partial result written to -o; `anacomp merge` puts\nthe N partials together and writes the table, plot and result (docs/cluster.md)."
)]
pub struct SweepArgs {
    /// The patch file (YAML).
    pub patch: PathBuf,
    /// A named variant of the patch (`anacomp variants PATCH`); repeat it to
    /// compare variants in one table (the base board is `--variant base`).
    #[arg(long = "variant", value_name = "NAME")]
    pub variants: Vec<String>,
    #[command(flatten)]
    pub query: NoiseQuery,
    /// NAME=FROM:TO:STEPS or NAME=V1,V2,… (repeatable; at most two).
    #[arg(long = "vary", required = true)]
    pub vary: Vec<String>,
    #[command(flatten)]
    pub sheets: Sheets,
    /// The physical coefficients (default: the patch's `sheets: coefficients:`,
    /// else the built-in ER-1193 sheet).
    #[arg(long, value_name = "FILE")]
    pub coefficients: Option<PathBuf>,
    /// Write the X-Y plot here (with two --vary, one file per output: NAME-OUTPUT.png).
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Write the table here; each point's rows are added as the point finishes
    /// (in grid order), so an interrupted sweep keeps them.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Continue an interrupted sweep from its CSV: the points already in it
    /// are kept, the rest computed and added (the result is the same file an
    /// uninterrupted run writes).
    #[arg(long, value_name = "CSV", conflicts_with = "csv")]
    pub resume: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub shard: ShardArgs,
}

pub use anacomp_stats::{grid, Axis};

/// A sheet file a sweep read, by its hash.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SheetHash {
    pub path: String,
    pub sha256: String,
}

/// What the result of `sweep` depends on beyond the patch: the `request` of
/// its identity, and what its table and plots are drawn from.
#[derive(Serialize, Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields)]
pub struct SweepContext {
    pub title: String,
    pub axes: Vec<Axis>,
    /// The query made at every point (its t2 is the base patch's).
    pub query: StatsRequest,
    /// The pot sheet, max values and coefficient sheet, when a coefficient is varied.
    pub sheets: Vec<SheetHash>,
    /// The variants compared, in order (`base`: the board without one);
    /// empty when the sweep is of one board. The grid runs once per variant.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variants: Vec<String>,
}

#[derive(Serialize)]
pub struct Row {
    #[serde(skip_serializing_if = "Option::is_none")]
    variant: Option<String>,
    params: Vec<(String, f64)>,
    output: String,
    units: String,
    mean_square: f64,
    three_sigma: f64,
}

/// One board of the sweep (the patch or one of its variants): what each
/// grid point starts from.
struct Board {
    net: Netlist,
    /// The patch as loaded: each point edits a copy of its file, keeping
    /// its source for the locations of any diagnostic.
    patch: anacomp_patch::Patch,
    knobs: Vec<Knob>,
    sheets: Option<Forward>,
}

pub fn main(a: SweepArgs) -> anyhow::Result<ExitCode> {
    let bad = |m: String| anyhow::Error::from(InputError(format!("error: {m}")));
    let axes: Vec<Axis> = anacomp_stats::parse_axes(&a.vary).map_err(bad)?;
    let budget = anacomp_guard::Budget::current();
    let n_boards = a.variants.len().max(1);
    budget
        .points(
            anacomp_stats::grid_size(&axes) * n_boards as f64,
            "the sweep's grid",
        )
        .map_err(|e| bad(e.hint("use fewer values per --vary").to_string()))?;
    let csv_out = a.resume.clone().or_else(|| a.csv.clone());
    if let Some(r) = &a.resume {
        if a.shard.shard.is_some() {
            return Err(bad(
                "--resume continues a whole sweep's CSV; a shard is re-run by itself".into(),
            ));
        }
        if !r.is_file() {
            return Err(bad(format!(
                "--resume {}: no such file (the CSV of the interrupted sweep)",
                r.display()
            )));
        }
    }
    // `base` names the board without overlays, so it can be compared with its variants.
    let variants: Vec<Option<&str>> = if a.variants.is_empty() {
        vec![None]
    } else {
        a.variants
            .iter()
            .map(|v| (v != "base").then_some(v.as_str()))
            .collect()
    };
    let l = common::load(&a.patch, false)?;
    // The text already loaded (and hashed into the identity), not a second read.
    let text =
        anacomp_patch::load_str(&l.file.name, &l.file.text).map_err(|e| bad(e.to_string()))?;
    let mut boards = Vec::with_capacity(variants.len());
    // The sheets, resolved (and announced) once, when a board needs them.
    let mut fwd: Option<sheets::Forward> = None;
    for v in &variants {
        let patch = match v {
            Some(v) => text
                .variant(v)
                .map_err(|e| anyhow::Error::from(InputError(e.to_string())))?,
            None => text.clone(),
        };
        let net = common::validated(&patch, false)?.net;
        let at = PatchSheets {
            file: &l.file.name,
            sheets: text.file.sheets.as_ref(),
        };
        boards.push(board(&a, &axes, net, patch, &mut fwd, at)?);
    }
    let needs_sheets = boards[0].sheets.is_some();
    // The observation time of the first board, for every board.
    let base_req = a.query.request(&boards[0].net);
    let t2 = base_req.t2;
    let mut sheet_hashes = Vec::new();
    if let (true, Some(f)) = (needs_sheets, &fwd) {
        for s in f.all() {
            sheet_hashes.push(SheetHash {
                path: s.name.clone(),
                sha256: anacomp_shard::sha256_hex(s.text.as_bytes()),
            });
        }
    }
    // The same query at every point: t2 as the base patch's.
    let req = StatsRequest {
        t2,
        ..base_req.clone()
    };
    let ctx = SweepContext {
        title: boards[0].net.title.clone(),
        axes,
        query: req.clone(),
        sheets: sheet_hashes,
        variants: a.variants.clone(),
    };
    let axes = &ctx.axes;
    let grid = grid(axes);
    // Every board runs the whole grid: point i is board i / grid, point i % grid.
    let total = (grid.len() * boards.len()) as u64;
    let per_point = {
        let net = &boards[0].net;
        let q = &ctx.query;
        q.t2 * net.run.time_scale / q.dt.unwrap_or(net.run.dt())
            * match q.estimator {
                anacomp_stats::Estimator::MonteCarlo => q.runs as f64,
                anacomp_stats::Estimator::Adjoint => 3.0 * q.outputs.len() as f64,
                anacomp_stats::Estimator::Lyapunov
                | anacomp_stats::Estimator::StatisticalLinearization => 1.5,
                anacomp_stats::Estimator::Exact => 0.0,
            }
    };
    budget
        .steps(
            per_point * total as f64,
            format!("a sweep of {total} points"),
        )
        .map_err(|e| {
            bad(e
                .hint("use fewer points, a larger --dt or a shorter --t2")
                .to_string())
        })?;
    let identity = sharding::identity(
        Command::Sweep,
        &a.patch,
        &l,
        (!a.variants.is_empty()).then(|| a.variants.join(",")),
        req.seed,
        total,
        &ctx,
    );
    let sheet_files = fwd.as_ref().map(|f| f.files()).unwrap_or_default();
    let mut inputs = vec![a.patch.as_path()];
    inputs.extend(sheet_files.iter().map(|p| p.as_path()));
    for out in [&a.shard.out, &a.csv, &a.png].into_iter().flatten() {
        anacomp_guard::check_output(out).map_err(|e| bad(e.to_string()))?;
        sharding::refuse_overwrite(out, &inputs)?;
    }
    if a.shard.shard.is_some() {
        if a.shard.out.is_none() {
            return Err(bad(
                "--shard needs -o FILE: the file the shard writes its partial result to".into(),
            ));
        }
        for (flag, given) in [
            ("--csv", a.csv.is_some()),
            ("--png", a.png.is_some()),
            ("--json", a.json),
        ] {
            if given {
                return Err(sharding::merge_only(flag));
            }
        }
    }
    // `scratch` is a worker's copy of a board's netlist, kept from point to
    // point: every point writes the same pots (the varied ones and those the
    // forward pass sets, the same set at every point), so what an earlier
    // point wrote is overwritten, not inherited.
    let point =
        |index: u64, scratch: &mut Option<(usize, Netlist)>| -> anyhow::Result<Vec<PointRow>> {
            let board_index = index as usize / grid.len();
            let b = &boards[board_index];
            let vals = &grid[index as usize % grid.len()];
            let (net, knobs) = (&b.net, &b.knobs);
            // The point's netlist: the board's with the point's settings written
            // in, or, where the patch file's validation must judge a setting,
            // the board's file edited and validated again.
            if scratch.as_ref().is_none_or(|(k, _)| *k != board_index) {
                *scratch = Some((board_index, net.clone()));
            }
            let point_net = &mut scratch.as_mut().expect("set just above").1;
            let params = axes
                .iter()
                .map(|ax| ax.name.as_str())
                .zip(knobs.iter().copied())
                .zip(vals.iter().copied());
            let file = write_settings(point_net, net, &b.patch.file, b.sheets.as_ref(), params)?;
            // The table reports no error estimate, so none is computed.
            let res = match file {
                Some(f) => output_stats_fine(&reload(&b.patch, f)?, &req)?,
                None => output_stats_fine(point_net, &req)?,
            };
            Ok(res.into_iter().map(PointRow::from).collect())
        };
    let range = match a.shard.shard {
        Some(s) => s.range(total),
        None => 0..total,
    };
    // The rows already in the CSV of an interrupted sweep, and where to go on.
    let mut journal = None;
    let mut done: Vec<PointResult> = Vec::new();
    if a.shard.shard.is_none() {
        if let Some(path) = &csv_out {
            let (j, kept) = Journal::open(path, &ctx, total, a.resume.is_some())?;
            journal = Some(j);
            done = kept;
        }
    }
    let start = range.start + done.len() as u64;
    let _coop = anacomp_guard::cancel::cooperate();
    let progress = anacomp_guard::Progress::watched();
    progress.add(done.len() as u64);
    let bar = common::progress_bar(a.json, range.end - range.start, "points", &progress);
    // Points are taken in grid order and written in grid order as the
    // prefix before them completes: an interrupt stops taking new ones, lets
    // those in hand finish, and leaves a CSV of whole points, every one
    // finished before the interrupt. Each point is independent and seeded by
    // itself, so the table does not depend on how the workers share the
    // grid, nor on how the shards do.
    let next = std::sync::atomic::AtomicU64::new(start);
    let out = std::sync::Mutex::new((
        journal,
        std::collections::BTreeMap::<u64, Vec<PointRow>>::new(),
        start,
        Vec::<PointResult>::new(),
    ));
    let first_error = std::sync::Mutex::new(None::<(u64, anyhow::Error)>);
    let workers = rayon::current_num_threads().max(1);
    rayon::scope(|sc| {
        for _ in 0..workers {
            sc.spawn(|_| {
                let mut scratch = None;
                loop {
                    if anacomp_guard::cancel::interrupted() || first_error.lock().unwrap().is_some()
                    {
                        return;
                    }
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    if i >= range.end {
                        return;
                    }
                    match point(i, &mut scratch) {
                        Ok(rows) => {
                            let mut g = out.lock().unwrap();
                            let (j, pending, written, results) = &mut *g;
                            pending.insert(i, rows);
                            while let Some(rows) = pending.remove(written) {
                                if let Some(j) = j.as_mut() {
                                    if let Err(e) = j.append(&ctx, *written, &rows) {
                                        first_error.lock().unwrap().get_or_insert((*written, e));
                                    }
                                }
                                results.push(PointResult {
                                    index: *written,
                                    rows,
                                });
                                *written += 1;
                            }
                            progress.add(1);
                        }
                        // A point cut short by the interrupt is not an error: it is not done.
                        Err(_) if anacomp_guard::cancel::interrupted() => return,
                        Err(e) => {
                            let mut f = first_error.lock().unwrap();
                            if f.as_ref().is_none_or(|(k, _)| i < *k) {
                                *f = Some((i, e));
                            }
                            return;
                        }
                    }
                }
            });
        }
    });
    drop(bar);
    if let Some((_, e)) = first_error.into_inner().unwrap() {
        return Err(e);
    }
    let (_, _, written, results) = out.into_inner().unwrap();
    done.extend(results);
    let points = done;
    if written < range.end {
        eprintln!(
            "interrupted: {} of {} points finished{}",
            written - range.start,
            range.end - range.start,
            match &csv_out {
                Some(c) if a.shard.shard.is_none() => format!(
                    " and kept in {}; continue with --resume {}",
                    c.display(),
                    c.display()
                ),
                _ => " (give --csv to keep finished points)".into(),
            }
        );
        return Ok(ExitCode::from(anacomp_guard::cancel::exit_status()));
    }
    let points = SweepPoints { points };
    if let (Some(shard), Some(out)) = (a.shard.shard, &a.shard.out) {
        sharding::write_partial(out, identity, shard, points)?;
        return Ok(ExitCode::SUCCESS);
    }
    let rows = rows_of(&ctx, &points);
    if let Some(out) = &a.shard.out {
        sharding::write_result(out, identity, &rows)?;
    }
    // The CSV is already written, point by point.
    render(&ctx, &rows, None, a.png.as_deref(), a.json)?;
    Ok(ExitCode::SUCCESS)
}

/// Resolves how each varied name reaches one board, and loads the sheets
/// (with the board's own max values) when a coefficient is varied.
fn board(
    a: &SweepArgs,
    axes: &[Axis],
    net: Netlist,
    patch: anacomp_patch::Patch,
    fwd: &mut Option<sheets::Forward>,
    at: PatchSheets,
) -> anyhow::Result<Board> {
    let bad = |m: String| anyhow::Error::from(InputError(format!("error: {m}")));
    let mut needs_sheets = false;
    let knobs: Vec<Knob> = axes
        .iter()
        .map(|ax| match net.find(&ax.name) {
            Some(id) if net.element(id).kind() == ElementKind::Pot => Ok(Knob::Pot(id.index())),
            Some(_) => Err(bad(format!(
                "--vary {}: `{}` is not a pot; vary a pot id or a coefficient of the sheet",
                anacomp_guard::sanitize(&ax.name),
                anacomp_guard::sanitize(&ax.name)
            ))),
            None => {
                needs_sheets = true;
                Ok(Knob::Coefficient)
            }
        })
        .collect::<Result<_, _>>()?;
    let sheets = if needs_sheets {
        if fwd.is_none() {
            let f = sheets::Forward::resolve(&a.sheets, Some(a.coefficients.as_deref()), Some(at))?;
            f.announce();
            *fwd = Some(f);
        }
        let f = fwd.as_ref().expect("resolved above");
        let coef_sheet = f.coefficients.as_ref().expect("asked for");
        let sheet = f.pots.pots()?;
        let max = common::max_values_of_patch(&net, &f.max.max_values()?);
        let coeffs = coef_sheet.coefficients()?.coefficients();
        for (ax, k) in axes.iter().zip(&knobs) {
            if matches!(k, Knob::Coefficient) && coeffs.get(&ax.name).is_none() {
                return Err(bad(format!(
                    "--vary {}: neither a pot of the patch nor a coefficient of {}; coefficients: {}",
                    ax.name,
                    coef_sheet.name,
                    coeffs.iter().map(|(k, _)| k).collect::<Vec<_>>().join(", ")
                )));
            }
        }
        // Only the pots whose coefficient uses a varied name are re-set; the
        // rest keep the patch's dials (an operator's corrections, a rewired
        // pot such as X_A < 0) rather than the sheet's.
        let varied: Vec<&str> = axes
            .iter()
            .zip(&knobs)
            .filter(|(_, k)| matches!(k, Knob::Coefficient))
            .map(|(ax, _)| ax.name.as_str())
            .collect();
        let uses: std::collections::BTreeSet<u32> = sheet
            .defined()
            .filter(|(_, e)| e.coefficient.symbols().any(|s| varied.contains(&s)))
            .map(|(p, _)| p.number)
            .collect();
        Some(Forward {
            sheet,
            max,
            coeffs,
            uses,
        })
    } else {
        None
    };
    Ok(Board {
        net,
        patch,
        knobs,
        sheets,
    })
}

/// The column names of a sweep's CSV.
fn csv_columns(ctx: &SweepContext) -> Vec<&str> {
    let mut header: Vec<&str> = Vec::new();
    if !ctx.variants.is_empty() {
        header.push("variant");
    }
    header.extend(ctx.axes.iter().map(|x| x.name.as_str()));
    header.extend(["output", "units", "mean_square", "three_sigma"]);
    header
}

/// The header line of a sweep's CSV.
fn csv_header(ctx: &SweepContext) -> String {
    anacomp_recorder::table_string(&csv_columns(ctx), &[])
}

/// One row's line of a sweep's CSV, as the recorder writes a table.
fn csv_line(
    variant: Option<&str>,
    vals: &[f64],
    output: &str,
    units: &str,
    mean_square: f64,
    three_sigma: f64,
) -> String {
    use anacomp_recorder::Cell;
    let mut row: Vec<Cell> = Vec::new();
    if let Some(v) = variant {
        row.push(Cell::Text(v.to_string()));
    }
    row.extend(vals.iter().map(|v| Cell::Number(*v)));
    row.extend([
        Cell::Text(output.to_string()),
        Cell::Text(units.to_string()),
        Cell::Number(mean_square),
        Cell::Number(three_sigma),
    ]);
    // The header of a table with no columns is one newline.
    let s = anacomp_recorder::table_string(&[], &[row]);
    s[1..].to_string()
}

/// Point `index`'s variant (when variants are compared) and parameter values.
fn point_of(ctx: &SweepContext, grid: &[Vec<f64>], index: u64) -> (Option<String>, Vec<f64>) {
    let n = grid.len();
    (
        ctx.variants.get(index as usize / n).cloned(),
        grid[index as usize % n].clone(),
    )
}

/// One point's lines of a sweep's CSV.
fn csv_lines(ctx: &SweepContext, grid: &[Vec<f64>], index: u64, rows: &[PointRow]) -> String {
    let (variant, vals) = point_of(ctx, grid, index);
    rows.iter()
        .map(|r| {
            csv_line(
                variant.as_deref(),
                &vals,
                &r.output,
                &r.units,
                r.mean_square,
                r.three_sigma,
            )
        })
        .collect()
}

/// A sweep's CSV written as its points finish.
struct Journal {
    file: std::fs::File,
    grid: Vec<Vec<f64>>,
}

impl Journal {
    /// Opens the CSV: a new one (header only), or with `resume` the CSV of an
    /// interrupted sweep, whose whole points are returned after checking that
    /// they are this sweep's (header, variant, parameter values, outputs).
    fn open(
        path: &Path,
        ctx: &SweepContext,
        total: u64,
        resume: bool,
    ) -> anyhow::Result<(Journal, Vec<PointResult>)> {
        use std::io::Write;
        let bad = |m: String| anyhow::Error::from(InputError(format!("error: {m}")));
        let grid = grid(&ctx.axes);
        let header = csv_header(ctx);
        let mut kept = Vec::new();
        if !resume {
            anacomp_guard::check_output(path).map_err(|e| bad(e.to_string()))?;
            let mut file = std::fs::File::create(path)
                .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
            file.write_all(header.as_bytes())?;
            return Ok((Journal { file, grid }, kept));
        }
        let text = anacomp_guard::read_capped_text(path, 1 << 30, "sweep CSV")
            .map_err(|e| bad(e.to_string()))?;
        // The file is an output being continued, not an input to protect.
        anacomp_guard::forget_input(path);
        if !text.starts_with(&header) {
            return Err(bad(format!(
                "--resume {}: its header is not this sweep's ({}): was it made with other --vary or --variant?",
                path.display(),
                header.trim_end()
            )));
        }
        let mut keep_bytes = header.len();
        let n_out = ctx.query.outputs.len();
        let body = &text[header.len()..];
        let lines: Vec<&str> = body
            .split_inclusive('\n')
            .filter(|l| l.ends_with('\n'))
            .collect();
        for (k, chunk) in lines.chunks(n_out).enumerate() {
            if chunk.len() < n_out || k as u64 >= total {
                break;
            }
            let (variant, vals) = point_of(ctx, &grid, k as u64);
            let mut rows = Vec::new();
            for (o, line) in ctx.query.outputs.iter().zip(chunk) {
                let refuse = || {
                    bad(format!(
                        "--resume {}: point {} is not this sweep's ({}): was it made with other options?",
                        path.display(),
                        k + 1,
                        anacomp_guard::sanitize(line.trim_end())
                    ))
                };
                // The last two fields are numbers; the line must then be
                // exactly the one this point writes.
                let mut f = line.trim_end_matches('\n').rsplitn(3, ',');
                let (ts, ms, head) = (f.next(), f.next(), f.next());
                let (Some(ts), Some(ms), Some(head)) = (ts, ms, head) else {
                    return Err(refuse());
                };
                let (Ok(ms), Ok(ts)) = (ms.parse::<f64>(), ts.parse::<f64>()) else {
                    return Err(refuse());
                };
                let lead = csv_line(variant.as_deref(), &vals, o, "", 0.0, 0.0);
                let lead = lead.strip_suffix(",0,0\n").unwrap_or(&lead);
                let Some(units) = head.strip_prefix(lead) else {
                    return Err(refuse());
                };
                let units = match units.strip_prefix('"').and_then(|u| u.strip_suffix('"')) {
                    Some(q) => q.replace("\"\"", "\""),
                    None => units.to_string(),
                };
                if csv_line(variant.as_deref(), &vals, o, &units, ms, ts) != *line {
                    return Err(refuse());
                }
                rows.push(PointRow {
                    output: o.clone(),
                    units,
                    mean_square: ms,
                    three_sigma: ts,
                });
            }
            keep_bytes += csv_lines(ctx, &grid, k as u64, &rows).len();
            kept.push(PointResult {
                index: k as u64,
                rows,
            });
        }
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| anyhow::anyhow!("cannot continue {}: {e}", path.display()))?;
        // A line cut short by the interrupt is dropped.
        file.set_len(keep_bytes as u64)?;
        let mut j = Journal { file, grid };
        use std::io::Seek;
        j.file.seek(std::io::SeekFrom::End(0))?;
        Ok((j, kept))
    }

    fn append(&mut self, ctx: &SweepContext, index: u64, rows: &[PointRow]) -> anyhow::Result<()> {
        use std::io::Write;
        self.file
            .write_all(csv_lines(ctx, &self.grid, index, rows).as_bytes())?;
        self.file.flush()?;
        Ok(())
    }
}

/// The table's rows: each point's parameters with each output's result.
pub fn rows_of(ctx: &SweepContext, points: &SweepPoints) -> Vec<Row> {
    let grid = grid(&ctx.axes);
    points
        .points
        .iter()
        .flat_map(|p| {
            let vals = &grid[p.index as usize % grid.len()];
            let variant = ctx.variants.get(p.index as usize / grid.len()).cloned();
            p.rows.iter().map(move |r| Row {
                variant: variant.clone(),
                params: ctx
                    .axes
                    .iter()
                    .map(|x| x.name.clone())
                    .zip(vals.iter().copied())
                    .collect(),
                output: r.output.clone(),
                units: r.units.clone(),
                mean_square: r.mean_square,
                three_sigma: r.three_sigma,
            })
        })
        .collect()
}

/// Writes the table (`csv`) and plots (`png`) and prints the table, or
/// with `json` the rows as JSON: what `sweep` and a merge of its shards show.
pub fn render(
    ctx: &SweepContext,
    rows: &[Row],
    csv: Option<&Path>,
    png: Option<&Path>,
    json: bool,
) -> anyhow::Result<()> {
    let axes = &ctx.axes;
    let with_variant = !ctx.variants.is_empty();
    if let Some(csv) = csv {
        let mut text = csv_header(ctx);
        for r in rows {
            let vals: Vec<f64> = r.params.iter().map(|p| p.1).collect();
            text.push_str(&csv_line(
                r.variant.as_deref(),
                &vals,
                &r.output,
                &r.units,
                r.mean_square,
                r.three_sigma,
            ));
        }
        anacomp_recorder::write_atomic(csv, text.as_bytes())?;
    }
    if let Some(png) = png {
        write_plots(png, &ctx.title, axes, &ctx.query.outputs, rows)?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        let mut head: Vec<(String, Align)> = Vec::new();
        if with_variant {
            head.push(("variant".into(), Align::Left));
        }
        for x in axes {
            head.push((x.name.clone(), Align::Right));
        }
        for h in ["output", "mean square", "3σ", "units"] {
            let a = if h == "output" || h == "units" {
                Align::Left
            } else {
                Align::Right
            };
            head.push((h.into(), a));
        }
        let cols: Vec<(&str, Align)> = head.iter().map(|(h, a)| (h.as_str(), *a)).collect();
        let mut t = Table::new(&cols);
        for r in rows {
            let mut cells: Vec<String> = r.variant.iter().cloned().collect();
            if with_variant && r.variant.is_none() {
                cells.push(String::new());
            }
            cells.extend(r.params.iter().map(|(_, v)| eng(*v)));
            cells.push(r.output.clone());
            cells.push(eng(r.mean_square));
            cells.push(eng(r.three_sigma));
            cells.push(r.units.clone());
            t.row(cells);
        }
        print!("{t}");
    }
    Ok(())
}

/// A point's netlist: the board's patch with the point's file, validated
/// as it is (no YAML written and parsed again per point).
fn reload(board: &anacomp_patch::Patch, file: PatchFile) -> anyhow::Result<Netlist> {
    let p = anacomp_patch::Patch {
        source: board.source.clone(),
        file,
    };
    Ok(validate(&p, ValidateOptions::default())
        .map_err(|e| anyhow::anyhow!("{e}"))?
        .0)
}

/// The trade study's sheets: 3σ against the first parameter, one panel per
/// output, each in its own units (one curve per compared variant), or
/// with a second parameter one sheet per output (`NAME-OUTPUT.png`) and one
/// curve per value of it.
fn write_plots(
    png: &Path,
    title: &str,
    axes: &[Axis],
    outputs: &[String],
    rows: &[Row],
) -> anyhow::Result<()> {
    let x_label = axes[0].name.clone();
    // Compared variants give one curve each, named by the variant.
    let mut names: Vec<Option<String>> = Vec::new();
    for r in rows {
        if !names.contains(&r.variant) {
            names.push(r.variant.clone());
        }
    }
    let tag = |v: &Option<String>, l: String| match v {
        Some(v) => format!("{v}: {l}"),
        None => l,
    };
    let units_of = |o: &str| {
        rows.iter()
            .find(|r| r.output == o)
            .map(|r| r.units.clone())
            .unwrap_or_default()
    };
    let sheet = |title: String, y_label: String, curves: Vec<Curve>| Sheet {
        name: String::new(),
        title,
        x_label: x_label.clone(),
        y_label,
        curves,
    };
    if axes.len() == 1 {
        // Output-major: each output's curves (one per variant) together.
        let curves: Vec<Curve> = outputs
            .iter()
            .flat_map(|o| {
                names.iter().map(move |v| Curve {
                    label: tag(v, format!("3σ {o} ({})", units_of(o))),
                    points: rows
                        .iter()
                        .filter(|r| &r.output == o && &r.variant == v)
                        .map(|r| (r.params[0].1, r.three_sigma))
                        .collect(),
                })
            })
            .collect();
        if outputs.len() == 1 {
            let label = if curves.len() == 1 {
                curves[0].label.clone()
            } else {
                format!("3σ {} ({})", outputs[0], units_of(&outputs[0]))
            };
            let t = format!("{label} against {x_label} — {}", short(title));
            anacomp_recorder::write_sheet(&sheet(t, label, curves), png)?;
            return Ok(());
        }
        // Several outputs: one panel each, stacked over the common x axis,
        // each in its own physical units (docs/cli.md, "Charts").
        let y_labels: Vec<String> = outputs
            .iter()
            .map(|o| format!("3σ {o} ({})", units_of(o)))
            .collect();
        let per = names.len();
        let panels: Vec<anacomp_recorder::Panel> = y_labels
            .iter()
            .enumerate()
            .map(|(k, y)| anacomp_recorder::Panel {
                y_label: y,
                curves: curves[k * per..(k + 1) * per]
                    .iter()
                    .map(|c| anacomp_recorder::Curve {
                        label: &c.label,
                        points: &c.points,
                    })
                    .collect(),
            })
            .collect();
        let t = format!("3σ against {x_label} — {}", short(title));
        anacomp_recorder::write_xy_panels(
            png,
            &anacomp_recorder::XyPanels {
                title: &t,
                x_label: &x_label,
                panels,
            },
        )?;
        return Ok(());
    }
    for o in outputs {
        let curves: Vec<Curve> = names
            .iter()
            .flat_map(|v| {
                axes[1].values.iter().map(move |&z| Curve {
                    label: tag(v, format!("{} = {z}", axes[1].name)),
                    points: rows
                        .iter()
                        .filter(|r| &r.output == o && r.params[1].1 == z && &r.variant == v)
                        .map(|r| (r.params[0].1, r.three_sigma))
                        .collect(),
                })
            })
            .collect();
        let stem = png.file_stem().and_then(|s| s.to_str()).unwrap_or("sweep");
        let path = png.with_file_name(format!("{stem}-{o}.png"));
        let t = format!("3σ {o} against {x_label} — {}", short(title));
        let s = sheet(t, format!("3σ {o} ({})", units_of(o)), curves);
        anacomp_recorder::write_sheet(&s, &path)?;
    }
    Ok(())
}

/// The head of a patch title (up to its first colon), which fits a chart.
fn short(title: &str) -> &str {
    title.split(':').next().unwrap_or(title).trim()
}
