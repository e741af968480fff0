//! `anacomp spice`: a patch as the machine's circuit for ngspice, and, when
//! ngspice is installed, the circuit simulated and its traces compared with
//! anacomp's own run — an independent check at the level of resistors,
//! capacitors and amplifiers.

use std::path::PathBuf;
use std::process::{Command, ExitCode};

use anacomp_netlist::{ElementId, ElementKind};
use anacomp_recorder::{eng, Align, Table};
use anacomp_run::{Record, Recording, RunOptions, Solver};
use anacomp_spice::{deck, read_data, DeckOptions};
use anyhow::Context;
use clap::Args;
use serde::Serialize;

use crate::common::{self, InputError};

/// Write a patch as a SPICE circuit; with --run, simulate it in ngspice and compare.
#[derive(Args)]
#[command(
    after_help = "Examples:\n  anacomp spice patchboards/er1193-fig1.yaml --out out\n  anacomp spice patchboards/er1193-fig1.yaml --out out --run\n\nWrites DIR/<patch>.cir: every amplifier an inverting op-amp with input resistors\nR0/gain and a feedback resistor R0 or capacitor 1 s/R0, pots as ideal dividers.\nThe deck runs the patch's modes from its ICs (IC/OP/HOLD relays when needed). With --run and\nngspice on the PATH it runs `ngspice -b`, writes DIR/spice-traces.csv and prints how\nfar the circuit's traces are from anacomp's (dopri5, rtol 1e-10); without ngspice\nit says so and leaves the deck."
)]
pub struct SpiceArgs {
    /// The patch file (YAML).
    pub patch: PathBuf,
    #[command(flatten)]
    pub variant: common::VariantArg,
    /// Output directory.
    #[arg(long, short_alias = 'o', value_name = "DIR", default_value = "out")]
    pub out: PathBuf,
    /// Stop at this problem time, cutting or extending the modes as `anacomp run --until` does.
    #[arg(long)]
    pub until: Option<f64>,
    /// Run the deck in ngspice and compare with anacomp.
    #[arg(long)]
    pub run: bool,
    /// Feedback resistor R0, ohms (inputs are R0/gain; C0 = 1 s/R0).
    #[arg(long, default_value_t = 1e6)]
    pub r0: f64,
    /// Open-loop gain of the operational amplifiers.
    #[arg(long, default_value_t = 1e8)]
    pub open_loop_gain: f64,
    /// The simulator's largest step, machine seconds (default: a twentieth of the sampling interval).
    #[arg(long)]
    pub max_step: Option<f64>,
    /// The IC network's resistors, ohms: in IC mode an integrator settles with time constant R·C0.
    #[arg(long, default_value_t = 10.0)]
    pub ic_resistor: f64,
    /// Print what was written and the comparison as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn main(a: SpiceArgs) -> anyhow::Result<ExitCode> {
    let l = common::load_variant(&a.patch, a.variant.name(), false)?;
    common::print_warnings(&l);
    let prog = common::compile(&l)?;
    let net = &l.net;
    let cfg = &net.run;
    // The patch's mode sequence, cut or extended by --until as `anacomp run` does.
    let modes = match a.until {
        Some(u) => {
            let u = anacomp_run::positive("until", u)
                .map_err(|e| InputError(format!("error: {}", common::solver_error(&e))))?;
            anacomp_run::modes_until(&cfg.modes, u * cfg.time_scale)
        }
        None => cfg.modes.clone(),
    };
    let t_stop: f64 = modes.iter().map(|m| m.duration).sum();
    if t_stop <= 0.0 || t_stop.is_nan() {
        return Err(InputError(format!(
            "error: the modes of {} take no time; give --until",
            a.patch.display()
        ))
        .into());
    }
    let step = cfg.sample;
    let max_step = a.max_step.unwrap_or(step / 20.0);

    // The ICs as IC mode leaves them, and each noise generator's held values.
    let mut ws = prog.new_workspace();
    prog.set_noise(&mut ws, 0, cfg.noise_clock);
    let mut y = vec![0.0; prog.n_states()];
    prog.initial_state(&mut ws, &mut y)
        .with_context(|| format!("setting the ICs of {}", a.patch.display()))?;
    let mut initial = vec![0.0; net.elements.len()];
    for (k, s) in prog.state_slots().enumerate() {
        initial[s as usize] = y[k];
    }
    // A comparator starts where IC mode leaves its relay.
    for id in net.ids() {
        if net.element(id).kind() == ElementKind::Comparator {
            initial[id.index()] = ws.values[id.index()];
        }
    }
    let noise_ids: Vec<ElementId> = net
        .ids()
        .filter(|&id| net.element(id).kind() == ElementKind::Noise)
        .collect();
    let ticks_f = (t_stop / cfg.noise_clock).ceil() + 1.0;
    if !noise_ids.is_empty() {
        // Each held value is stored, then written as two breakpoints of a
        // PWL source (about 80 bytes of deck).
        anacomp_guard::Budget::current()
            .memory(
                ticks_f * noise_ids.len() as f64 * 88.0,
                format!(
                    "the deck's {} held noise values per generator ({} s at noise_clock {} s)",
                    anacomp_guard::show_count(ticks_f),
                    anacomp_guard::show_count(t_stop / cfg.time_scale),
                    cfg.noise_clock / cfg.time_scale
                ),
            )
            .map_err(|e| {
                InputError(format!(
                    "error: {}: {}",
                    anacomp_guard::sanitize(&a.patch.display().to_string()),
                    e.hint("use a shorter --until or a longer noise_clock")
                ))
            })?;
    }
    let ticks = ticks_f as u64;
    if a.run && !noise_ids.is_empty() && ticks > 20_000 && !a.json {
        // Each held value is two breakpoints for the simulator: 10,000 took
        // ngspice about 25 s here.
        eprintln!(
            "note: {} held noise values per generator; ngspice may take minutes \
             (a longer noise_clock or a shorter --until is quicker)",
            ticks
        );
    }
    let mut noise: Vec<(ElementId, Vec<f64>)> = noise_ids
        .iter()
        .map(|&id| (id, Vec::with_capacity(ticks as usize)))
        .collect();
    for tick in 0..ticks {
        prog.set_noise(&mut ws, tick, cfg.noise_clock);
        for (id, v) in noise.iter_mut() {
            v.push(ws.values[id.index()]);
        }
    }
    let save: Vec<ElementId> = anacomp_run::chart_slots(net)
        .into_iter()
        .map(ElementId)
        .collect();
    // The deck names its data file in a `wrdata` line: no spaces or quotes.
    let stem: String = a
        .patch
        .file_stem()
        .and_then(|s| s.to_str())
        .map(|s| match a.variant.name() {
            Some(v) => format!("{s}-{v}"),
            None => s.to_string(),
        })
        .unwrap_or_else(|| "patch".into())
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let data_file = format!("{stem}.data");
    let d = deck(
        net,
        &DeckOptions {
            r0: a.r0,
            open_loop_gain: a.open_loop_gain,
            modes: modes.clone(),
            ic_resistor: a.ic_resistor,
            step,
            max_step,
            initial,
            noise,
            noise_clock: cfg.noise_clock,
            save: save.clone(),
            data_file: data_file.clone(),
        },
    )
    .map_err(|e| InputError(format!("error: {e}")))?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create output directory {}", a.out.display()))?;
    let cir = a.out.join(format!("{stem}.cir"));
    anacomp_recorder::write_atomic(&cir, d.text.as_bytes())?;
    let mut summary = Summary {
        deck: cir.display().to_string(),
        simulated: false,
        data: None,
        traces: None,
        chart: None,
        manifest: String::new(),
        samples: 0,
        signals: Vec::new(),
    };
    let done = |s: &mut Summary, written: &[std::path::PathBuf]| -> anyhow::Result<ExitCode> {
        let (m, removed) = crate::manifest::write(
            &a.out,
            &crate::manifest::Origin {
                patch: &a.patch,
                patch_text: &l.file.text,
                variant: a.variant.name(),
                seed: None,
            },
            written,
        )?;
        for r in &removed {
            eprintln!(
                "removed {} (the previous run's, listed in its manifest)",
                r.display()
            );
        }
        s.manifest = m.display().to_string();
        if a.json {
            println!("{}", serde_json::to_string_pretty(s)?);
        }
        Ok(ExitCode::SUCCESS)
    };
    if !a.json {
        println!("wrote {}", cir.display());
    }
    if !a.run {
        return done(&mut summary, std::slice::from_ref(&cir));
    }

    let data_path = a.out.join(&data_file);
    let _ = std::fs::remove_file(&data_path);
    let spin = crate::common::spinner(a.json, "ngspice");
    let output = Command::new("ngspice")
        .arg("-b")
        .arg(format!("{stem}.cir"))
        .current_dir(&a.out)
        .output();
    drop(spin);
    let output = match output {
        Ok(o) => o,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            eprintln!(
                "ngspice is not installed, so the circuit was not simulated; the deck is {} \
                 (install ngspice, e.g. `apt install ngspice`, and run `anacomp spice … --run` again, \
                 or `ngspice -b {stem}.cir` in {})",
                cir.display(),
                a.out.display()
            );
            return done(&mut summary, std::slice::from_ref(&cir));
        }
        Err(e) => return Err(e).context("starting ngspice"),
    };
    let data = std::fs::read_to_string(&data_path).map_err(|_| {
        anyhow::anyhow!(
            "ngspice wrote no data ({}); its output:\n{}{}",
            data_path.display(),
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr)
        )
    })?;
    let (t_sp, rows) = read_data(&data, save.len())
        .map_err(|e| anyhow::anyhow!("{}: {e}", data_path.display()))?;
    let vref = net.machine.reference_volts;

    // anacomp's own run of the same modes, accurate enough that the
    // difference is the circuit's.
    let mut same = net.clone();
    same.run.modes = modes;
    let run = anacomp_run::run(
        &same,
        &prog,
        &RunOptions {
            solver: Some(Solver::dopri5(1e-10, 1e-12)?),
            until: None,
            sample: None,
            record: Record::Slots(save.iter().map(|s| s.0).collect()),
            ..RunOptions::default()
        },
    )
    .with_context(|| format!("running {}", a.patch.display()))?;
    let n = run.time.len().min(t_sp.len());
    for (i, (&ta, &ts)) in run.time.iter().zip(&t_sp).enumerate() {
        let tm = ta * cfg.time_scale;
        if (tm - ts).abs() > 1e-6 * step {
            anyhow::bail!(
                "ngspice's sample {i} is at {ts} s, anacomp's at {tm} s: the two grids differ"
            );
        }
    }

    // The circuit's traces as anacomp's recorder writes traces.csv and
    // traces.png (`save` is the chart's signals: the channels', or the amplifiers).
    let mu: Vec<Vec<f64>> = (0..save.len())
        .map(|j| rows.iter().map(|r| r[j] / vref).collect())
        .collect();
    let recorded: Vec<(u32, &[f64])> = save
        .iter()
        .map(|s| s.0)
        .zip(mu.iter().map(|t| t.as_slice()))
        .collect();
    let t_problem: Vec<f64> = t_sp.iter().map(|t| t / cfg.time_scale).collect();
    let csv = a.out.join("spice-traces.csv");
    let png = a.out.join("spice-traces.png");
    let subtitle = format!(
        "the circuit in ngspice: R0 {} ohm, op-amp gain {:e}",
        a.r0, a.open_loop_gain
    );
    let rec = Recording::new(net, &t_problem, &recorded, subtitle);
    anacomp_recorder::write_recording(
        &rec,
        &anacomp_recorder::Outputs {
            csv: Some(&csv),
            chart: Some(&png),
            ..Default::default()
        },
    )?;
    summary.simulated = true;
    summary.data = Some(data_path.display().to_string());
    summary.traces = Some(csv.display().to_string());
    summary.chart = Some(png.display().to_string());
    summary.samples = n;
    for (j, &id) in save.iter().enumerate() {
        let ours = run.trace(net.name(id)).expect("recorded");
        let (mut peak, mut dev) = (0.0f64, 0.0f64);
        for (row, &x) in rows.iter().zip(ours).take(n) {
            peak = peak.max(x.abs());
            dev = dev.max((row[j] / vref - x).abs());
        }
        summary.signals.push(SignalRow {
            signal: net.name(id).to_string(),
            peak,
            max_abs_difference: dev,
            relative: if peak > 0.0 { dev / peak } else { dev },
        });
    }
    let written = [cir.clone(), data_path.clone(), csv.clone(), png.clone()];
    if a.json {
        return done(&mut summary, &written);
    }
    done(&mut summary, &written)?;
    println!(
        "wrote {} (ngspice's raw output), {}, {}, {}",
        data_path.display(),
        csv.display(),
        png.display(),
        summary.manifest
    );
    println!();
    println!(
        "circuit (ngspice, R0 {} ohm, op-amp gain {:e}) against anacomp (dopri5, rtol 1e-10), {} samples over {} s:",
        a.r0,
        a.open_loop_gain,
        n,
        t_stop / cfg.time_scale
    );
    let mut t = Table::new(&[
        ("signal", Align::Left),
        ("peak MU", Align::Right),
        ("max |Δ| MU", Align::Right),
        ("Δ / peak", Align::Right),
    ])
    .indent(2);
    for r in &summary.signals {
        t.row([
            r.signal.to_string(),
            eng(r.peak),
            eng(r.max_abs_difference),
            eng(r.relative),
        ]);
    }
    print!("{t}");
    Ok(ExitCode::SUCCESS)
}

/// What `--json` prints.
#[derive(Serialize)]
struct Summary {
    deck: String,
    /// False when the deck was only written (no --run, or no ngspice).
    simulated: bool,
    /// ngspice's own output (`wrdata`), read back for the traces.
    data: Option<String>,
    traces: Option<String>,
    chart: Option<String>,
    /// The folder's manifest (docs/cli.md#results-folders).
    manifest: String,
    samples: usize,
    signals: Vec<SignalRow>,
}

/// One signal of the comparison, in machine units.
#[derive(Serialize)]
struct SignalRow {
    signal: String,
    peak: f64,
    max_abs_difference: f64,
    relative: f64,
}
