//! Scaling passes on a patch: time scaling by β and writing a forward pass's
//! pot settings and gains into the patch's pots.
//!
//! Pipeline: a pass between the validated netlist and the compiled program.
//! It reads the netlist (to know who feeds whom) and writes a new
//! [`PatchFile`], so its result is an ordinary patch that every command loads.

use anacomp_netlist::{ElementKind, Netlist, Part};
use anacomp_patch::{ElementSpec, InputSpec, PatchFile, Sp};

use crate::error::{PassError, ScalingError};
use crate::forward::ForwardResult;
use crate::time_scale::TimeScale;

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

/// Multiplies the effective gain of every amplifier input by `factor(v, k)`
/// (v the consuming amplifier's element index, k the input's index): through
/// the input gain when the machine offers the new one, else through the pot
/// feeding that input (when it feeds nothing else), else through a new pot
/// inserted for the purpose, with parallel inputs when one input cannot carry
/// it. `why` goes into the notes of the pots it touches.
fn rewire_inputs(
    out: &mut PatchFile,
    net: &Netlist,
    factor: &dyn Fn(usize, usize) -> f64,
    why: &str,
) -> Result<(), ScalingError> {
    let gains = &net.machine.gains;
    let max_gain = gains.iter().copied().fold(0.0, f64::max);
    // How many inputs each element's output feeds.
    let mut uses = vec![0usize; net.elements.len()];
    for e in &net.elements {
        for s in e.part.sources() {
            uses[s.index()] += 1;
        }
    }
    let mut new_pots: Vec<Sp<ElementSpec>> = Vec::new();
    let specs = &mut out.elements.value;
    for i in 0..net.elements.len() {
        if !net.elements[i].kind().is_summing() {
            continue;
        }
        let owner = specs[i].value.id.value.clone();
        let Some(inputs) = specs[i].value.inputs.clone() else {
            continue;
        };
        let factors: Vec<f64> = (0..inputs.value.len()).map(|k| factor(i, k)).collect();
        if factors.iter().all(|&f| f == 1.0) {
            continue;
        }
        let mut rewired: Vec<Sp<InputSpec>> = Vec::new();
        for (k, inp) in inputs.value.iter().enumerate() {
            let g = inp.value.gain.as_ref().map(|g| g.value).unwrap_or(1.0);
            let target = g * factors[k];
            let src_name = inp.value.from.value.clone();
            if offered(gains, target) {
                rewired.push(Sp::new(InputSpec::new(src_name, target)));
                continue;
            }
            let src = net.find(&src_name).expect("validated patch");
            // A pot that feeds only this input can take the factor itself.
            let src_pot = match net.element(src).part {
                Part::Pot { setting, .. } => (uses[src.index()] == 1).then_some(setting),
                Part::Summer { .. }
                | Part::Inverter { .. }
                | Part::Integrator { .. }
                | Part::Multiplier { .. }
                | Part::Function { .. }
                | Part::Noise { .. }
                | Part::Reference { .. }
                | Part::TimeBase { .. }
                | Part::Comparator { .. }
                | Part::Switch { .. }
                | Part::Limiter { .. }
                | Part::TrackHold { .. } => None,
            };
            let coefficient = src_pot.map(|s| s * target).unwrap_or(target);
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
            let feed = match src_pot {
                Some(old) => {
                    let slot = src.index();
                    specs[slot].value.setting = Some(Sp::new(setting));
                    let note = format!("{why}: setting {old} → {setting}");
                    specs[slot].value.note = Some(match &specs[slot].value.note {
                        Some(n) => format!("{n}; {note}"),
                        None => note,
                    });
                    src_name
                }
                None if (setting - 1.0).abs() <= 1e-12 => src_name,
                None => {
                    let id = format!("{owner}.k{k}");
                    new_pots.push(Sp::new(ElementSpec {
                        id: Sp::new(id.clone()),
                        kind: Sp::new("pot".into()),
                        input: Some(Sp::new(src_name)),
                        setting: Some(Sp::new(setting)),
                        definition: Some(format!("scale factor on input {k} of {owner}")),
                        note: Some(format!("inserted by {why}")),
                        ..ElementSpec::default()
                    }));
                    id
                }
            };
            for _ in 0..n_parallel {
                rewired.push(Sp::new(InputSpec::new(feed.clone(), g2)));
            }
        }
        // An inverter is a unit-gain summer: with another gain or more inputs it becomes one.
        if specs[i].value.kind.value == "inverter"
            && (rewired.len() != 1
                || rewired
                    .iter()
                    .any(|r| r.value.gain.as_ref().is_some_and(|g| g.value != 1.0)))
        {
            specs[i].value.kind = Sp::new("summer".into());
        }
        specs[i].value.inputs = Some(Sp::new(rewired));
    }
    specs.extend(new_pots);
    Ok(())
}

/// Rescales time by β (machine seconds per problem second): every integrator
/// input's effective gain is divided by β and every time of the run is
/// multiplied by β. Time bases run 1/β as fast and noise intensities grow by
/// β, so that integrated noise keeps its variance in problem time. The result
/// gives the same traces in problem time.
pub fn time_scale_patch(
    file: &PatchFile,
    net: &Netlist,
    ts: TimeScale,
) -> Result<PatchFile, ScalingError> {
    let beta = ts.beta();
    let mut out = file.clone();
    for (i, e) in net.elements.iter().enumerate() {
        // What time scaling does to each kind's own settings (amplifier
        // inputs are rewired below).
        match e.part {
            Part::TimeBase { rate, .. } => {
                out.elements.value[i].value.rate = Some(Sp::new(rate / beta))
            }
            Part::Noise { intensity, .. } => {
                out.elements.value[i].value.intensity = Some(Sp::new(intensity * beta))
            }
            Part::Summer { .. }
            | Part::Inverter { .. }
            | Part::Integrator { .. }
            | Part::Pot { .. }
            | Part::Multiplier { .. }
            | Part::Function { .. }
            | Part::Reference { .. }
            | Part::Comparator { .. }
            | Part::Switch { .. }
            | Part::Limiter { .. }
            | Part::TrackHold { .. } => {}
        }
    }
    let is_integrator = |i: usize| net.elements[i].kind() == ElementKind::Integrator;
    rewire_inputs(
        &mut out,
        net,
        &|i, _| if is_integrator(i) { 1.0 / beta } else { 1.0 },
        &format!("time scaling β = {beta}"),
    )?;
    let run = out.run.get_or_insert_with(|| Sp::new(Default::default()));
    let r = &mut run.value;
    let cfg = &net.run;
    r.dt = Some(Sp::new(cfg.dt() * beta));
    if let Some(h) = cfg.solver_args.max_step {
        r.max_step = Some(Sp::new(h * beta));
    }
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

/// Amplitude rescaling: multiplies the output of each listed amplifier by
/// its factor s (its new machine value is s × the old, so its max value is
/// divided by s). Every input of an amplifier v from a signal u is scaled by
/// s_v / s_u, where a pot or multiplier carries the scale of what feeds it
/// (a multiplier the product of both), and sources (references, noise, time
/// bases) have scale 1. ICs and `max:` follow. The machine computes the same
/// problem, with each amplifier nearer its best range.
pub fn rescale_amplitudes(
    file: &PatchFile,
    net: &Netlist,
    factors: &[(String, f64)],
) -> Result<PatchFile, ScalingError> {
    let n = net.elements.len();
    let mut s_amp = vec![1.0f64; n];
    for (name, f) in factors {
        let id = net
            .find(name)
            .ok_or_else(|| PassError::NoSuchElement { id: name.clone() })?;
        if !(f.is_finite() && *f > 0.0) {
            return Err(PassError::BadFactor {
                id: name.clone(),
                factor: *f,
            }
            .into());
        }
        s_amp[id.index()] = *f;
    }
    // Effective scale of every signal, following pots and multipliers.
    fn eff(
        net: &Netlist,
        s_amp: &[f64],
        i: usize,
        memo: &mut Vec<Option<f64>>,
        depth: usize,
    ) -> Result<f64, PassError> {
        if let Some(v) = memo[i] {
            return Ok(v);
        }
        let e = &net.elements[i];
        let v = match &e.part {
            Part::Summer { .. } | Part::Inverter { .. } | Part::Integrator { .. } => s_amp[i],
            Part::Pot { .. } | Part::Multiplier { .. } if depth >= 10_000 => 1.0,
            Part::Pot { input, .. } => eff(net, s_amp, input.index(), memo, depth + 1)?,
            Part::Multiplier { a, b } => {
                eff(net, s_amp, a.index(), memo, depth + 1)?
                    * eff(net, s_amp, b.index(), memo, depth + 1)?
            }
            // Bounds, contacts and a held value are in machine units of the
            // signals as patched: they pass no rescaled signal.
            Part::Limiter { .. } | Part::Switch { .. } | Part::TrackHold { .. } => {
                for s in e.part.sources() {
                    if eff(net, s_amp, s.index(), memo, depth + 1)? != 1.0 {
                        return Err(PassError::ThroughFunction { id: e.name.clone() });
                    }
                }
                1.0
            }
            Part::Function { input, .. } => {
                if eff(net, s_amp, input.index(), memo, depth + 1)? != 1.0 {
                    return Err(PassError::ThroughFunction { id: e.name.clone() });
                }
                1.0
            }
            // A comparator's output is a ±1 MU level whatever its inputs' scales.
            Part::Noise { .. }
            | Part::Reference { .. }
            | Part::TimeBase { .. }
            | Part::Comparator { .. } => 1.0,
        };
        memo[i] = Some(v);
        Ok(v)
    }
    let mut memo = vec![None; n];
    let mut s_eff = vec![1.0; n];
    for (i, s) in s_eff.iter_mut().enumerate() {
        *s = eff(net, &s_amp, i, &mut memo, 0)?;
    }
    let mut out = file.clone();
    let sources: Vec<Vec<usize>> = net
        .elements
        .iter()
        .map(|e| e.part.sources().iter().map(|s| s.index()).collect())
        .collect();
    rewire_inputs(
        &mut out,
        net,
        &|v, k| s_amp[v] / s_eff[sources[v][k]],
        "amplitude rescaling",
    )?;
    for (i, e) in net.elements.iter().enumerate() {
        if s_amp[i] == 1.0 {
            continue;
        }
        let spec = &mut out.elements.value[i].value;
        if let Part::Integrator {
            ic: anacomp_netlist::Ic::Value(v),
            ..
        } = e.part
        {
            spec.ic = Some(Sp::new(v * s_amp[i]));
        }
        if let Some(m) = &e.scale {
            spec.max = Some(Sp::new(m.max / s_amp[i]));
        }
    }
    // Recorder channels keep their physical meaning.
    if let Some(rec) = out.recorder.as_mut() {
        for ch in rec.channels.iter_mut() {
            if let Some(id) = net.find(&ch.value.signal.value) {
                let f = s_eff[id.index()];
                if f != 1.0 {
                    let old = ch
                        .value
                        .max
                        .as_ref()
                        .map(|m| m.value)
                        .or(net.element(id).scale.as_ref().map(|s| s.max))
                        .unwrap_or(1.0);
                    ch.value.max = Some(Sp::new(old / f));
                }
            }
        }
    }
    Ok(out)
}

/// The element index of the pot numbered `number`, if the patch has one.
fn pot_index(net: &Netlist, number: u32) -> Option<usize> {
    net.elements
        .iter()
        .position(|e| e.kind() == ElementKind::Pot && e.number == Some(number))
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
        let Some(pot_idx) = pot_index(net, s.number) else {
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

/// The forward settings written into a netlist directly, where that gives
/// what [`apply_settings`] and a new validation would: each pot's setting,
/// and the gain of every input it feeds. None, with `net` left part-way,
/// when the patch file's validation must judge (a setting outside [0, 1], a
/// gain on an input without a resistor or not offered by the machine, a pot
/// that feeds nothing); the caller then takes [`apply_settings`].
pub fn apply_settings_to_netlist(net: &mut Netlist, settings: &ForwardResult) -> Option<()> {
    for s in &settings.settings {
        let Some(pot_idx) = pot_index(net, s.number) else {
            continue;
        };
        if !(0.0..=1.0).contains(&s.setting) || !offered(&net.machine.gains, s.gain) {
            return None;
        }
        match &mut net.elements[pot_idx].part {
            Part::Pot { setting, .. } => *setting = s.setting,
            _ => return None,
        }
        let pot = anacomp_netlist::ElementId(pot_idx as u32);
        let mut fed = 0;
        for e in net.elements.iter_mut() {
            match &mut e.part {
                Part::Summer { inputs }
                | Part::Integrator { inputs, .. }
                | Part::Comparator { inputs, .. }
                | Part::Limiter { inputs, .. } => {
                    for i in inputs.iter_mut().filter(|i| i.source == pot) {
                        i.gain = s.gain;
                        fed += 1;
                    }
                }
                // No input resistor: only a gain of 1 is the patch as written.
                part @ (Part::Inverter { .. }
                | Part::Pot { .. }
                | Part::Function { .. }
                | Part::Multiplier { .. }
                | Part::Switch { .. }
                | Part::TrackHold { .. }
                | Part::Noise { .. }
                | Part::Reference { .. }
                | Part::TimeBase { .. }) => {
                    if s.gain != 1.0 && part.inputs().iter().any(|i| i.source == pot) {
                        return None;
                    }
                }
            }
        }
        if fed == 0 {
            return None;
        }
    }
    Some(())
}
