//! `anacomp scale`: amplitude and time scaling from max-value tables and pot
//! sheets, both ways, and the operator's rescaling after a run.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anacomp_recorder::{eng, Align, Table};
use anacomp_run::{Record, RunOptions};
use anacomp_scaling::{
    apply_settings, forward, reverse, round_up_nice, time_scale_patch, GainRule, MaxValues,
    PotSheet, TimeScale,
};
use anyhow::Context;
use clap::{Args, Subcommand};
use serde::Serialize;

use crate::common::{self, InputError};
use crate::sheets::{self, PatchSheets, Sheets};

/// Scale a problem onto the machine, or read a machine setup back.
#[derive(Args)]
#[command(
    after_help = "Examples:\n  anacomp scale forward                       # the report's sheets → pot settings and gains\n  anacomp scale forward --set g2=0.023 --patch patchboards/er1193-fig16.yaml -o fig16-g2.yaml\n  anacomp scale reverse                       # pot sheet + max values → physical coefficients\n  anacomp scale time patchboards/damped-oscillator.yaml --factor 10 -o slow.yaml\n  anacomp scale suggest patchboards/er1193-fig16.yaml   # new max values from a run's peaks"
)]
pub struct ScaleArgs {
    #[command(subcommand)]
    pub command: ScaleCommand,
}

#[derive(Subcommand)]
pub enum ScaleCommand {
    /// Physical coefficients + max values → pot settings and input gains.
    Forward {
        #[command(flatten)]
        sheets: Sheets,
        /// The physical coefficients (default: the patch's `sheets: coefficients:`,
        /// else the built-in ER-1193 sheet).
        #[arg(long, value_name = "FILE")]
        coefficients: Option<PathBuf>,
        /// Override a coefficient, e.g. g2=0.023 (repeatable).
        #[arg(long = "set", value_name = "SYMBOL=VALUE")]
        set: Vec<String>,
        /// Write the settings into this patch's pots (matched by number)...
        #[arg(long, requires = "output")]
        patch: Option<PathBuf>,
        #[command(flatten)]
        variant: common::VariantArg,
        /// ...and save the result here.
        #[arg(
            short = 'o',
            long = "output-file",
            alias = "output",
            value_name = "FILE"
        )]
        output: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
    /// Pot sheet + max values → physical coefficients.
    Reverse {
        #[command(flatten)]
        sheets: Sheets,
        #[arg(long)]
        json: bool,
    },
    /// Rescale time by a factor (machine seconds per problem second).
    Time {
        /// The patch file.
        patch: PathBuf,
        #[command(flatten)]
        variant: common::VariantArg,
        /// β: machine seconds per problem second (10 runs ten times slower).
        #[arg(long)]
        factor: f64,
        #[arg(
            short = 'o',
            long = "output-file",
            alias = "output",
            value_name = "FILE"
        )]
        output: PathBuf,
    },
    /// Run a patch and propose max values so every amplifier peaks near 80 % of reference.
    Suggest {
        /// The patch file (amplifiers need `max:` to be rescaled).
        patch: PathBuf,
        #[command(flatten)]
        variant: common::VariantArg,
        /// Problem time to run.
        #[arg(long)]
        until: Option<f64>,
        /// Target peak as a fraction of reference.
        #[arg(long, default_value_t = 0.8)]
        target: f64,
        /// Rescale the amplifiers that overload or stay below 20 % of reference to
        /// their suggested max values, and write the patch to --output.
        #[arg(long, requires = "output")]
        apply: bool,
        /// With --apply, rescale only the amplifiers that overload.
        #[arg(long, requires = "apply")]
        only_overloads: bool,
        #[arg(
            short = 'o',
            long = "output-file",
            alias = "output",
            value_name = "FILE"
        )]
        output: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
}

fn input<E: std::fmt::Display>(e: E) -> anyhow::Error {
    InputError(format!("error: {e}")).into()
}

fn load_sheets(f: &sheets::Forward) -> anyhow::Result<(PotSheet, MaxValues)> {
    f.announce();
    Ok((f.pots.pots()?, f.max.max_values()?))
}

/// True for `-o -`: the one file goes to stdout (and what would be printed, to stderr).
pub fn is_stdout(output: &Path) -> bool {
    output.as_os_str() == "-"
}

/// Where a command's report goes: stdout, or stderr when stdout carries the file.
pub fn report_stream(output: &Path) -> Box<dyn std::io::Write> {
    if is_stdout(output) {
        Box::new(std::io::stderr())
    } else {
        Box::new(std::io::stdout())
    }
}

/// Writes a generated patch after checking that it loads and validates
/// (`-` writes it to stdout).
pub fn write_patch(file: &anacomp_patch::PatchFile, output: &Path) -> anyhow::Result<()> {
    let text =
        anacomp_patch::to_yaml(file).map_err(|e| anyhow::anyhow!("cannot write YAML: {e}"))?;
    let name = output.display().to_string();
    let reloaded = anacomp_patch::load_str(&name, &text)
        .map_err(|e| anyhow::anyhow!("generated patch does not reload (a bug): {e}"))?;
    anacomp_netlist::validate(&reloaded, Default::default())
        .map_err(|e| anyhow::anyhow!("generated patch does not validate (a bug): {e}"))?;
    if is_stdout(output) {
        use std::io::Write;
        std::io::stdout().write_all(text.as_bytes())?;
        return Ok(());
    }
    anacomp_recorder::write_atomic(output, text.as_bytes())?;
    Ok(())
}

#[derive(Serialize)]
struct SuggestRow {
    element: String,
    variable: Option<String>,
    units: String,
    max: Option<f64>,
    peak: f64,
    suggested_max: Option<f64>,
}

pub fn main(a: ScaleArgs) -> anyhow::Result<ExitCode> {
    match a.command {
        ScaleCommand::Forward {
            sheets,
            coefficients,
            set,
            patch,
            variant,
            output,
            json,
        } => {
            // With a patch, the sheets it names are the defaults.
            let patched = match &patch {
                Some(p) => Some(common::load_variant(p, variant.name(), false)?),
                None => None,
            };
            let spec = patched.as_ref().and_then(|l| sheets::of_patch(&l.file));
            let at = patched.as_ref().map(|l| PatchSheets {
                file: &l.file.name,
                sheets: spec.as_ref(),
            });
            let f = sheets::Forward::resolve(&sheets, Some(coefficients.as_deref()), at)?;
            let coef_sheet = f.coefficients.as_ref().expect("asked for");
            let (sheet, max) = load_sheets(&f)?;
            let mut coeffs = coef_sheet.coefficients()?.coefficients();
            for s in &set {
                let (k, v) = s
                    .split_once('=')
                    .ok_or_else(|| input(format!("--set {s}: expected SYMBOL=VALUE")))?;
                let v: f64 = v
                    .trim()
                    .parse()
                    .map_err(|_| input(format!("--set {s}: {v} is not a number")))?;
                if coeffs.get(k.trim()).is_none() {
                    return Err(input(format!(
                        "--set {s}: no coefficient `{k}` in {}; known: {}",
                        coef_sheet.name,
                        coeffs.iter().map(|(k, _)| k).collect::<Vec<_>>().join(", ")
                    )));
                }
                coeffs.insert(k.trim(), v);
            }
            // With a patch, the patch's own max values (its operator's rescaling) count.
            let max = match &patched {
                Some(l) => common::max_values_of_patch(&l.net, &max),
                None => max,
            };
            let res = forward(&sheet, &coeffs, &max, &GainRule::er1193()).map_err(input)?;
            if json {
                #[derive(Serialize)]
                struct Row {
                    number: u32,
                    setting: f64,
                    gain: f64,
                    value: f64,
                    low: bool,
                    /// The sheet's setting and gain, parsed; `null` when blank.
                    printed_setting: Option<f64>,
                    printed_gain: Option<f64>,
                    /// Exactly as the sheet (the report's OCR) has them.
                    setting_printed: Option<String>,
                    gain_printed: Option<String>,
                }
                let rows: Vec<Row> = res
                    .settings
                    .iter()
                    .map(|s| {
                        let pot = sheet.pot(s.number);
                        Row {
                            number: s.number,
                            setting: s.setting,
                            gain: s.gain,
                            value: s.value,
                            low: s.low,
                            printed_setting: pot.and_then(|p| p.setting).map(|n| n.value),
                            printed_gain: pot.and_then(|p| p.printed_gain()),
                            setting_printed: pot.map(|p| p.setting_printed.clone()),
                            gain_printed: pot.map(|p| p.gain_printed.clone()),
                        }
                    })
                    .collect();
                println!(
                    "{}",
                    serde_json::to_string_pretty(&serde_json::json!({
                        "settings": rows,
                        "unsettable": res.unsettable.iter().map(|u| serde_json::json!({"number": u.number, "value": u.value, "needed_gain": u.needed_gain})).collect::<Vec<_>>(),
                    }))?
                );
            } else {
                let mut t = Table::new(&[
                    ("POT", Align::Left),
                    ("SETTING", Align::Right),
                    ("GAIN", Align::Right),
                    ("COEF×RATIO", Align::Right),
                    ("PRINTED SETTING", Align::Right),
                    ("PRINTED GAIN", Align::Right),
                    ("", Align::Left),
                ]);
                for s in &res.settings {
                    let pot = sheet.pot(s.number);
                    // The sheet's numbers, parsed (its raw OCR text is in --json);
                    // a setting keeps the printed decimals, which are its precision.
                    let printed = pot
                        .and_then(|p| p.setting)
                        .map(|n| format!("{:.*}", n.decimals as usize, n.value))
                        .unwrap_or_else(|| "—".into());
                    let gain = pot
                        .and_then(|p| p.printed_gain())
                        .map(eng)
                        .unwrap_or_else(|| "—".into());
                    t.row([
                        format!("({})", s.number),
                        format!("{:.4}", s.setting),
                        eng(s.gain),
                        eng(s.value),
                        printed,
                        gain,
                        if s.low { "(low setting)" } else { "" }.to_string(),
                    ]);
                }
                print!("{t}");
                for u in &res.unsettable {
                    println!(
                        "{:<6} CANNOT BE SET: needs gain {:.2} > {} offered",
                        format!("({})", u.number),
                        u.needed_gain,
                        u.max_gain
                    );
                }
            }
            if let (Some(p), Some(o), Some(l)) = (patch, output, patched) {
                let loaded = common::load_patch(&p, variant.name())?;
                let (file, changed) = apply_settings(&loaded.file, &l.net, &res).map_err(input)?;
                write_patch(&file, &o)?;
                eprintln!(
                    "wrote {} ({} pots set from the forward pass)",
                    o.display(),
                    changed.len()
                );
            }
        }
        ScaleCommand::Reverse { sheets, json } => {
            let f = sheets::Forward::resolve(&sheets, None, None)?;
            let (sheet, max) = load_sheets(&f)?;
            let rev = reverse(&sheet, &max).map_err(input)?;
            if json {
                let map: serde_json::Map<String, serde_json::Value> = rev
                    .coefficients
                    .iter()
                    .map(|(k, v)| (k.to_string(), serde_json::json!(v)))
                    .collect();
                println!("{}", serde_json::to_string_pretty(&map)?);
            } else {
                let mut t = Table::new(&[("COEFFICIENT", Align::Left), ("VALUE", Align::Right)]);
                for (k, v) in rev.coefficients.iter() {
                    t.row([k.to_string(), eng(v)]);
                }
                print!("{t}");
                let bad: Vec<_> = rev
                    .fits
                    .iter()
                    .filter(|f| f.used && f.normalized_residual > 1.0)
                    .collect();
                println!();
                if bad.is_empty() {
                    println!("every used pot is reproduced within its printed precision");
                } else {
                    for f in bad {
                        println!(
                            "pot {}: fitted {:?} vs printed, {:.2} half-digits off",
                            f.number, f.fitted_setting, f.normalized_residual
                        );
                    }
                }
            }
        }
        ScaleCommand::Time {
            patch,
            variant,
            factor,
            output,
        } => {
            let ts = TimeScale::new(factor).map_err(input)?;
            let loaded = common::load_patch(&patch, variant.name())?;
            let l = common::validated(&loaded, false)?;
            anacomp_guard::check_output(&output).map_err(|e| InputError(format!("error: {e}")))?;
            let file = time_scale_patch(&loaded.file, &l.net, ts).map_err(input)?;
            // A factor so large (or small) that the run times or gains leave
            // the numbers is the command line's fault, not a bug.
            let text = anacomp_patch::to_yaml(&file)
                .map_err(|e| anyhow::anyhow!("cannot write YAML: {e}"))?;
            let fits = anacomp_patch::load_str(&output.display().to_string(), &text)
                .map_err(|e| e.to_string())
                .and_then(|p| {
                    anacomp_netlist::validate(&p, Default::default())
                        .map(|_| ())
                        .map_err(|e| e.to_string())
                });
            if let Err(e) = fits {
                return Err(InputError(format!(
                    "error: --factor {factor:e}: the time-scaled patch would not be valid ({}); use a factor that keeps the run times and gains finite",
                    e.lines().find(|l| !l.trim().is_empty()).unwrap_or("").trim()
                ))
                .into());
            }
            write_patch(&file, &output)?;
            writeln!(
                report_stream(&output),
                "wrote {} (time scale ×{factor}: integrator gains ÷{factor}, run times ×{factor})",
                output.display()
            )?;
        }
        ScaleCommand::Suggest {
            patch,
            variant,
            until,
            target,
            apply,
            only_overloads,
            output,
            json,
        } => {
            if !(target > 0.0 && target <= 1.0) {
                return Err(input("--target must be in (0, 1]"));
            }
            let loaded = common::load_patch(&patch, variant.name())?;
            let l = common::validated(&loaded, false)?;
            if let Some(o) = &output {
                anacomp_guard::check_output(o).map_err(|e| InputError(format!("error: {e}")))?;
            }
            let prog = common::compile(&l)?;
            let run = anacomp_run::run(
                &l.net,
                &prog,
                &RunOptions {
                    until,
                    record: Record::Slots(vec![]),
                    ..RunOptions::default()
                },
            )
            .with_context(|| format!("running {}", patch.display()))?;
            let rows: Vec<SuggestRow> = run
                .peaks
                .iter()
                .map(|p| {
                    let e = l
                        .net
                        .element(l.net.find(&p.element).expect("peak of an element"));
                    let s = e.scale.as_ref();
                    SuggestRow {
                        element: p.element.clone(),
                        variable: s.and_then(|s| s.variable.clone()),
                        units: s.map(|s| s.units.clone()).unwrap_or_default(),
                        max: s.map(|s| s.max),
                        peak: p.peak,
                        suggested_max: s
                            .filter(|_| p.peak > 0.0)
                            .map(|s| round_up_nice(s.max * p.peak / target)),
                    }
                })
                .collect();
            if json {
                println!("{}", serde_json::to_string_pretty(&rows)?);
            } else {
                let mut t = Table::new(&[
                    ("element", Align::Left),
                    ("variable", Align::Left),
                    ("max now", Align::Right),
                    ("peak (%)", Align::Right),
                    ("suggested max", Align::Right),
                    ("units", Align::Left),
                ]);
                for r in &rows {
                    t.row([
                        r.element.to_string(),
                        r.variable.as_deref().unwrap_or("—").to_string(),
                        r.max.map(eng).unwrap_or_else(|| "—".into()),
                        eng(100.0 * r.peak),
                        r.suggested_max.map(eng).unwrap_or_else(|| "—".into()),
                        r.units.to_string(),
                    ]);
                }
                print!("{t}");
                println!();
                println!("Suggested max values put each amplifier's peak between {:.0} % and {:.0} % of reference.", 50.0 * target, 100.0 * target);
                if !apply {
                    println!("--apply -o NEW.yaml rescales the amplifiers out of range (pots and gains re-set).");
                }
            }
            if apply {
                // As an operator would after a first run: only the amplifiers out of
                // their useful range are rescaled; the rest keep their max values.
                let factors: Vec<(String, f64)> = rows
                    .iter()
                    .filter(|r| r.peak > 1.0 || (!only_overloads && r.peak > 0.0 && r.peak < 0.2))
                    .filter_map(|r| Some((r.element.clone(), r.max? / r.suggested_max?)))
                    .collect();
                let file = anacomp_scaling::rescale_amplitudes(&loaded.file, &l.net, &factors)
                    .map_err(input)?;
                let out = output.expect("clap requires --output with --apply");
                write_patch(&file, &out)?;
                eprintln!(
                    "wrote {} ({} amplifiers rescaled: {}; their pots and gains re-set)",
                    out.display(),
                    factors.len(),
                    factors
                        .iter()
                        .map(|f| f.0.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
