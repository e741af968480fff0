//! Warnings for a patch that validates but would compute something other
//! than its author meant: the last phase of validation, run on the checked
//! elements and run settings, before any run.
//!
//! Three silent mistakes are caught here, each a warning (the run still
//! goes ahead, as the operator may mean it):
//!
//! - `time-scale-mismatch`: `run.time_scale` says β machine seconds per
//!   problem second, but the gains of the integrators that state their
//!   intent imply another β. An integrator states it when its output and an
//!   input both carry a scaled variable, the input named as the output's
//!   derivative (`Y` ← `Yd`, `Yd` ← `Ydd`, or `_dot`/`dot`), both with a
//!   `max`: then its total gain on that input must be Ẋ_m / (X_m · β).
//! - `table-beyond-range`: a function generator whose table, over the
//!   inputs it can be given (±overload), reaches beyond ±overload. Its output is not an amplifier's, so the
//!   overload latch never sees it; whatever it feeds does.
//! - `raw-noise-overload`: an amplifier that takes a noise generator's raw
//!   white noise (through pots only) whose expected peak over the run,
//!   σ·√(2 ln N) with σ = gain·√(q/Δt) per held value and N held values,
//!   exceeds the overload limit.

use anacomp_patch::{Diagnostic, MachineProfile, Patch};

use crate::{Element, ElementId, Mode, Part, RunConfig};

/// How far apart the declared and the implied time scale may be before it
/// is a mistake rather than a rounded pot setting.
const TIME_SCALE_TOLERANCE: f64 = 0.02;

pub(crate) fn warnings(
    patch: &Patch,
    elements: &[Element],
    run: &RunConfig,
    machine: &MachineProfile,
) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    time_scale(patch, elements, run, &mut out);
    tables(patch, elements, machine, &mut out);
    raw_noise(elements, run, machine, &mut out);
    out
}

/// The element a signal comes from through a chain of pots, and the product
/// of their settings (a pot is the only element between an amplifier's
/// output and another's input that leaves the signal's shape alone).
fn through_pots(elements: &[Element], mut id: ElementId) -> (ElementId, f64) {
    let mut k = 1.0;
    // A chain longer than the patch is a loop of pots: stop anywhere on it.
    for _ in 0..elements.len() {
        match elements[id.index()].part {
            Part::Pot { setting, input, .. } => {
                k *= setting;
                id = input;
            }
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
            | Part::TrackHold { .. } => break,
        }
    }
    (id, k)
}

/// `d` names the time derivative of `v` by the usual suffixes, either of
/// them perhaps carried with a minus sign (`-xd`, an inverter's output).
fn is_derivative(d: &str, v: &str) -> bool {
    unsigned(d)
        .strip_prefix(unsigned(v))
        .is_some_and(|rest| matches!(rest, "d" | "dot" | "_dot"))
}

/// A variable's name without the minus sign an inverted signal carries.
fn unsigned(s: &str) -> &str {
    s.trim_start_matches(['-', '−'])
}

/// One integrator's stated intent: the β its gains imply.
struct Implied {
    name: String,
    derivative: String,
    variable: String,
    gain: f64,
    beta: f64,
}

fn implied_time_scale(elements: &[Element], e: &Element) -> Option<Implied> {
    let Part::Integrator { inputs, .. } = &e.part else {
        return None;
    };
    let out = e.scale.as_ref()?;
    let v = out.variable.as_deref()?;
    let mut gain = 0.0;
    let mut derivative = None;
    for i in inputs {
        let (src, k) = through_pots(elements, i.source);
        let Some(s) = elements[src.index()].scale.as_ref() else {
            continue;
        };
        if let Some(d) = s.variable.as_deref().filter(|d| is_derivative(d, v)) {
            gain += (i.gain * k).abs();
            derivative = Some((d.to_string(), s.max));
        }
    }
    let (d, d_max) = derivative?;
    (gain > 0.0).then(|| Implied {
        name: e.name.clone(),
        variable: v.to_string(),
        beta: d_max / (out.max * gain),
        derivative: d,
        gain,
    })
}

fn time_scale(patch: &Patch, elements: &[Element], run: &RunConfig, out: &mut Vec<Diagnostic>) {
    let beta = run.time_scale;
    let off: Vec<Implied> = elements
        .iter()
        .filter_map(|e| implied_time_scale(elements, e))
        .filter(|i| (i.beta / beta - 1.0).abs() > TIME_SCALE_TOLERANCE)
        .collect();
    let Some(first) = off.first() else { return };
    let loc = patch
        .file
        .run
        .as_ref()
        .and_then(|r| r.value.time_scale.as_ref().map(|t| t.loc))
        .unwrap_or(elements[0].loc);
    let others = match off.len() {
        1 => String::new(),
        n => format!(" (and {} more integrator(s))", n - 1),
    };
    out.push(
        Diagnostic::warning(
            "time-scale-mismatch",
            format!(
                "time_scale is {beta} machine s per problem s, but integrator `{}`{others} is \
                 patched for time scale {}: its gain {} on `{}` equals {}_m / ({}_m · β) only \
                 with β = {}",
                first.name,
                show(first.beta),
                show(first.gain),
                first.derivative,
                unsigned(&first.derivative),
                unsigned(&first.variable),
                show(first.beta),
            ),
            loc,
        )
        .element(&first.name)
        .hint(format!(
            "time_scale only relabels the time axis; rescale the gains with `anacomp scale time \
             PATCH --factor {}` from the patch as written for β = {}, or set time_scale: {}",
            show(beta / first.beta),
            show(first.beta),
            show(first.beta),
        )),
    );
}

fn tables(
    patch: &Patch,
    elements: &[Element],
    machine: &MachineProfile,
    out: &mut Vec<Diagnostic>,
) {
    let limit = machine.overload;
    for (i, e) in elements.iter().enumerate() {
        let Part::Function { table, .. } = &e.part else {
            continue;
        };
        // Its input is an amplifier's output, within ±overload or latched:
        // only that part of the table can be reached.
        let peak = table
            .iter()
            .filter(|&&(x, _)| x.abs() <= limit)
            .map(|&(_, y)| y)
            .chain([
                crate::interpolate(table, -limit),
                crate::interpolate(table, limit),
            ])
            .map(f64::abs)
            .fold(0.0, f64::max);
        if peak <= limit * (1.0 + 1e-12) {
            continue;
        }
        let loc = patch.file.elements.value[i]
            .value
            .table
            .as_ref()
            .map_or(e.loc, |t| t.loc);
        out.push(
            Diagnostic::warning(
                "table-beyond-range",
                format!(
                    "function generator `{}` has table values up to {} MU, beyond the machine's \
                     ±{} MU; no overload is latched on it, but whatever it feeds will overload",
                    e.name,
                    show(peak),
                    show(limit),
                ),
                loc,
            )
            .element(&e.name)
            .hint(format!(
                "scale the table down: divide its values by {} or more and raise the gain or \
                 pot that follows by the same factor (docs/scaling.md)",
                show((peak / limit).ceil()),
            )),
        );
    }
}

fn raw_noise(
    elements: &[Element],
    run: &RunConfig,
    machine: &MachineProfile,
    out: &mut Vec<Diagnostic>,
) {
    let op: f64 = run
        .modes
        .iter()
        .filter(|m| m.mode == Mode::Op)
        .map(|m| m.duration)
        .sum();
    let held = (op / run.noise_clock).max(2.0);
    let peak_factor = (2.0 * held.ln()).sqrt();
    for e in elements {
        // The gains from each source into this amplifier, when it follows
        // its inputs at once (an integrator smooths the noise; a limiter
        // clamps it by design).
        let taken: Vec<(ElementId, f64)> = match &e.part {
            Part::Summer { inputs } => inputs
                .iter()
                .map(|i| {
                    let (s, k) = through_pots(elements, i.source);
                    (s, (i.gain * k).abs())
                })
                .collect(),
            Part::Inverter { input } | Part::TrackHold { input, .. } => {
                let (s, k) = through_pots(elements, *input);
                vec![(s, k.abs())]
            }
            Part::Integrator { .. }
            | Part::Limiter { .. }
            | Part::Pot { .. }
            | Part::Multiplier { .. }
            | Part::Function { .. }
            | Part::Noise { .. }
            | Part::Reference { .. }
            | Part::TimeBase { .. }
            | Part::Comparator { .. }
            | Part::Switch { .. } => continue,
        };
        let mut seen: Vec<ElementId> = Vec::new();
        for (src, _) in &taken {
            if seen.contains(src) {
                continue;
            }
            seen.push(*src);
            let Part::Noise { intensity, .. } = elements[src.index()].part else {
                continue;
            };
            if intensity <= 0.0 {
                continue;
            }
            let gain: f64 = taken.iter().filter(|(s, _)| s == src).map(|(_, g)| g).sum();
            let sigma = gain * (intensity / run.noise_clock).sqrt();
            let peak = sigma * peak_factor;
            if peak <= machine.overload {
                continue;
            }
            let noise = &elements[src.index()].name;
            out.push(
                Diagnostic::warning(
                    "raw-noise-overload",
                    format!(
                        "{} `{}` takes the raw white noise of `{noise}` (q = {} MU²·s held {} s: \
                         σ = {} MU at its input); over the run's {} held values its expected peak \
                         is about {} MU, beyond the ±{} MU overload",
                        e.kind(),
                        e.name,
                        show(intensity),
                        show(run.noise_clock),
                        show(sigma),
                        show(held.round()),
                        show(peak),
                        show(machine.overload),
                    ),
                    e.loc,
                )
                .element(&e.name)
                .hint(
                    "white noise held for Δt has σ = √(q/Δt): shape it first (an integrator or a \
                     first-order filter), lower its pot, or lengthen run.noise_clock (docs/spectra.md)",
                ),
            );
        }
    }
}

/// A number for a message: four significant digits, no exponent for
/// everyday sizes.
fn show(x: f64) -> String {
    if x != 0.0 && (x.abs() >= 1e6 || x.abs() < 1e-3) {
        format!("{x:.3e}")
    } else {
        let s = format!(
            "{:.*}",
            (3 - x.abs().log10().floor() as i32).clamp(0, 6) as usize,
            x
        );
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_are_named_by_suffix() {
        assert!(is_derivative("Yd", "Y"));
        assert!(is_derivative("Ydd", "Yd"));
        assert!(is_derivative("x_dot", "x"));
        assert!(is_derivative("-xd", "x"));
        assert!(is_derivative("−Ydd", "-Yd"));
        assert!(!is_derivative("Ydd", "Y"));
        assert!(!is_derivative("Y", "Y"));
    }

    #[test]
    fn numbers_read_as_printed() {
        assert_eq!(show(10.0), "10");
        assert_eq!(show(0.6), "0.6");
        assert_eq!(show(4166.7), "4167");
        assert_eq!(show(56.04991), "56.05");
        assert_eq!(show(1e-4), "1.000e-4");
    }
}
