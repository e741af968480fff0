//! Scaling passes on a patch: time scaling by β and writing a forward pass's
//! pot settings and gains into the patch's pots.
//!
//! Pipeline: a pass between the validated netlist and the compiled program.
//! It reads the netlist (to know who feeds whom) and writes a new
//! [`PatchFile`], so its result is an ordinary patch that every command loads.

use anacomp_netlist::{ElementKind, Netlist};
use anacomp_patch::{ElementSpec, InputSpec, PatchFile, Sp};

use crate::error::ScalingError;
use crate::forward::ForwardResult;
use crate::time_scale::TimeScale;

/// Why a pass could not rewrite a patch.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PassError {
    #[error(
        "integrator {integrator}: its input from {source_id} needs an effective gain of {needed} after time scaling, \
         more than the machine can give with parallel inputs of gain {max_gain} (limit 8 inputs)"
    )]
    GainTooLarge {
        integrator: String,
        source_id: String,
        needed: f64,
        max_gain: f64,
    },
    #[error("pot {number} of the sheet has no pot with that number in the patch")]
    NoSuchPot { number: u32 },
    #[error("pot {id} (number {number}) feeds no amplifier input, so its gain cannot be set")]
    PotFeedsNothing { id: String, number: u32 },
}

fn offered(gains: &[f64], g: f64) -> bool {
    gains.iter().any(|&o| (o - g).abs() <= 1e-12 * o.max(1.0))
}

/// The smallest offered gain that lets a pot give `coefficient` (setting ≤ 1),
/// which puts the setting as high on the dial as possible.
fn gain_for(gains: &[f64], coefficient: f64) -> Option<f64> {
    let mut sorted = gains.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted
        .into_iter()
        .find(|&g| coefficient <= g * (1.0 + 1e-12))
}

/// Rescales time by β (machine seconds per problem second): every integrator
/// input's effective gain is divided by β — through the input gain when the
/// machine offers the new one, else through the pot feeding that input (when
/// it feeds nothing else), else through a new pot inserted for the purpose —
/// and every time of the run is multiplied by β. Time bases run 1/β as fast
/// and noise intensities grow by β, so that integrated noise keeps its
/// variance in problem time. The result gives the same traces in problem time.
pub fn time_scale_patch(
    file: &PatchFile,
    net: &Netlist,
    ts: TimeScale,
) -> Result<PatchFile, ScalingError> {
    let beta = ts.beta();
    let gains = &net.machine.gains;
    let max_gain = gains.iter().copied().fold(0.0, f64::max);
    let mut out = file.clone();
    // How many amplifier inputs each element's output feeds.
    let mut uses = vec![0usize; net.elements.len()];
    for e in &net.elements {
        for s in e.kind.sources() {
            uses[s.index()] += 1;
        }
    }
    let mut new_pots: Vec<Sp<ElementSpec>> = Vec::new();
    let specs = &mut out.elements.value;
    let n_specs = specs.len();
    for i in 0..n_specs {
        if !matches!(net.elements[i].kind, ElementKind::Integrator { .. }) {
            if matches!(net.elements[i].kind, ElementKind::TimeBase { .. }) {
                let rate = net.elements[i].kind.clone();
                if let ElementKind::TimeBase { rate, .. } = rate {
                    specs[i].value.rate = Some(Sp::new(rate / beta));
                }
            }
            if let ElementKind::Noise { intensity, .. } = net.elements[i].kind {
                specs[i].value.intensity = Some(Sp::new(intensity * beta));
            }
            continue;
        }
        let owner = specs[i].value.id.value.clone();
        let Some(inputs) = specs[i].value.inputs.clone() else {
            continue;
        };
        let mut rewired: Vec<Sp<InputSpec>> = Vec::new();
        for (k, inp) in inputs.value.iter().enumerate() {
            let g = inp.value.gain.as_ref().map(|g| g.value).unwrap_or(1.0);
            let target = g / beta;
            let src_name = inp.value.from.value.clone();
            if offered(gains, target) {
                rewired.push(Sp::new(InputSpec::new(src_name, target)));
                continue;
            }
            let src = net.find(&src_name).expect("validated patch");
            let src_pot = match net.element(src).kind {
                ElementKind::Pot { setting, .. } if uses[src.index()] == 1 => Some(setting),
                _ => None,
            };
            let (from, coefficient, pot_setting_slot) = match src_pot {
                // Fold the factor into the pot that feeds only this input.
                Some(setting) => (src_name.clone(), setting * target, Some(src.index())),
                None => (src_name.clone(), target, None),
            };
            // Split into parallel inputs when one input cannot carry it.
            let n_parallel = (coefficient / max_gain).ceil().max(1.0) as usize;
            if n_parallel > 8 {
                return Err(PassError::GainTooLarge {
                    integrator: owner,
                    source_id: src_name,
                    needed: coefficient,
                    max_gain,
                }
                .into());
            }
            let per = coefficient / n_parallel as f64;
            let g2 = gain_for(gains, per).expect("per ≤ max gain");
            let setting = per / g2;
            let feed = match pot_setting_slot {
                Some(slot) => {
                    specs[slot].value.setting = Some(Sp::new(setting));
                    let note = format!(
                        "time scaling β = {beta}: setting {} → {setting}",
                        src_pot.unwrap_or_default()
                    );
                    specs[slot].value.note = Some(match &specs[slot].value.note {
                        Some(n) => format!("{n}; {note}"),
                        None => note,
                    });
                    from
                }
                None if (setting - 1.0).abs() <= 1e-12 => from,
                None => {
                    let id = format!("{owner}.ts{k}");
                    new_pots.push(Sp::new(ElementSpec {
                        id: Sp::new(id.clone()),
                        kind: Sp::new("pot".into()),
                        input: Some(Sp::new(from)),
                        setting: Some(Sp::new(setting)),
                        definition: Some(format!("1/β time-scale factor on input {k} of {owner}")),
                        note: Some(format!("inserted by time scaling β = {beta}")),
                        ..ElementSpec::default()
                    }));
                    id
                }
            };
            for _ in 0..n_parallel {
                rewired.push(Sp::new(InputSpec::new(feed.clone(), g2)));
            }
        }
        specs[i].value.inputs = Some(Sp::new(rewired));
    }
    specs.extend(new_pots);
    let run = out.run.get_or_insert_with(|| Sp::new(Default::default()));
    let r = &mut run.value;
    let cfg = &net.run;
    r.dt = Some(Sp::new(cfg.dt * beta));
    r.sample = Some(Sp::new(cfg.sample * beta));
    r.noise_clock = Some(Sp::new(cfg.noise_clock * beta));
    r.time_scale = Some(Sp::new(cfg.time_scale * beta));
    r.modes = Some(Sp::new(
        cfg.modes
            .iter()
            .map(|m| {
                Sp::new(anacomp_patch::ModeSpec {
                    mode: Sp::new(m.mode.name().to_lowercase()),
                    duration: Sp::new(m.duration * beta),
                })
            })
            .collect(),
    ));
    let what = format!("time-scaled by β = {beta} (machine seconds per problem second)");
    out.notes = Some(match &out.notes {
        Some(n) => format!("{n}\n{what}"),
        None => what,
    });
    Ok(out)
}

/// Writes settings from a forward pass into the patch's pots, matched by pot
/// number: the pot's setting, and the gain of every amplifier input it feeds.
/// The sign is the wiring's business and is left alone. Returns the new patch
/// and the numbers of the pots it changed.
pub fn apply_settings(
    file: &PatchFile,
    net: &Netlist,
    settings: &ForwardResult,
) -> Result<(PatchFile, Vec<u32>), ScalingError> {
    let mut out = file.clone();
    let mut changed = Vec::new();
    for s in &settings.settings {
        let Some(pot_idx) = net
            .elements
            .iter()
            .position(|e| matches!(e.kind, ElementKind::Pot { .. }) && e.number == Some(s.number))
        else {
            continue;
        };
        let pot_id = net.elements[pot_idx].name.clone();
        out.elements.value[pot_idx].value.setting = Some(Sp::new(s.setting));
        let mut fed = 0;
        for spec in out.elements.value.iter_mut() {
            if let Some(inputs) = spec.value.inputs.as_mut() {
                for inp in inputs.value.iter_mut() {
                    if inp.value.from.value == pot_id {
                        inp.value.gain = Some(Sp::new(s.gain));
                        fed += 1;
                    }
                }
            }
        }
        if fed == 0 && !offered(&net.machine.gains, s.gain) {
            return Err(PassError::PotFeedsNothing {
                id: pot_id,
                number: s.number,
            }
            .into());
        }
        changed.push(s.number);
    }
    Ok((out, changed))
}
