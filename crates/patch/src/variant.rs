//! Named variants: overlays that turn a patch into a related board (a sign
//! read the other way, the accelerometer moved, the other turbulence filter)
//! without a second file whose comments drift away from the first.
//!
//! An overlay is applied to the parsed [`Patch`] before validation, so the
//! result is an ordinary patch and every later stage treats it as one. The
//! overlay's values are moved in with their own spans: a bad setting in a
//! variant is reported at its line and column in the `variants:` section,
//! not at the element it replaces.

use std::fmt::Write as _;

use crate::diagnostic::{Diagnostic, Loc, SourceFile};
use crate::load::Patch;
use crate::model::{
    ElementChange, ElementSpec, MachineSpec, RecorderChange, RecorderSpec, RunSpec, Sp, VariantSpec,
};

/// A variant that cannot be applied: every problem found in its overlay.
#[derive(Debug, thiserror::Error)]
#[error("{}", .file.render_all(.diagnostics))]
pub struct VariantError {
    pub file: SourceFile,
    pub diagnostics: Vec<Diagnostic>,
}

/// One line of `anacomp variants`: what a variant does, counted.
#[derive(Debug, Clone, PartialEq)]
pub struct VariantSummary {
    pub name: String,
    pub description: String,
    pub changed: Vec<String>,
    pub added: Vec<String>,
    pub removed: Vec<String>,
    /// Sections replaced besides elements: `title`, `machine`, `run`, `recorder`.
    pub sections: Vec<&'static str>,
}

impl Patch {
    /// The names of the patch's variants, in file order.
    pub fn variant_names(&self) -> Vec<&str> {
        self.file
            .variants
            .iter()
            .map(|v| v.value.name.value.as_str())
            .collect()
    }

    /// What each variant changes, in file order.
    pub fn variant_summaries(&self) -> Vec<VariantSummary> {
        self.file
            .variants
            .iter()
            .map(|v| {
                let v = &v.value;
                let mut sections = Vec::new();
                if v.title.is_some() {
                    sections.push("title");
                }
                if v.machine.is_some() {
                    sections.push("machine");
                }
                if v.run.is_some() {
                    sections.push("run");
                }
                if v.recorder.is_some() {
                    sections.push("recorder");
                }
                VariantSummary {
                    name: v.name.value.clone(),
                    description: v.description.value.trim().to_string(),
                    changed: v.change.iter().map(|c| c.value.id.value.clone()).collect(),
                    added: v.add.iter().map(|a| a.value.id.value.clone()).collect(),
                    removed: v.remove.iter().map(|r| r.value.clone()).collect(),
                    sections,
                }
            })
            .collect()
    }

    /// Problems of the `variants:` section as a whole: names that are not
    /// one word, names given twice, empty descriptions. Each variant's own
    /// overlay is checked when it is applied.
    pub fn variant_section_problems(&self) -> Vec<Diagnostic> {
        let mut out = Vec::new();
        let mut seen: Vec<(&str, Loc)> = Vec::new();
        for v in &self.file.variants {
            let name = &v.value.name;
            if !is_word(&name.value) {
                out.push(
                    Diagnostic::error(
                        "bad-variant-name",
                        format!("`{}` is not a usable variant name", name.value),
                        name.loc,
                    )
                    .hint("a variant name is one word: letters, digits, `-`, `_` or `.`, as given to --variant"),
                );
            }
            if let Some((_, first)) = seen.iter().find(|(n, _)| *n == name.value) {
                out.push(
                    Diagnostic::error(
                        "duplicate-variant",
                        format!(
                            "variant `{}` is defined twice (first at line {})",
                            name.value, first.line
                        ),
                        name.loc,
                    )
                    .hint("rename one of them; --variant picks a variant by name"),
                );
            } else {
                seen.push((name.value.as_str(), name.loc));
            }
            if v.value.description.value.trim().is_empty() {
                out.push(
                    Diagnostic::error(
                        "empty-description",
                        format!("variant `{}` has an empty description", name.value),
                        v.value.description.loc,
                    )
                    .hint("say what the variant is and why it exists; `anacomp variants` shows it"),
                );
            }
        }
        out
    }

    /// The patch with the named variant applied: a patch without variants
    /// of its own, whose title names the variant and whose notes end with
    /// its description.
    pub fn variant(&self, name: &str) -> Result<Patch, VariantError> {
        self.variants(&[name])
    }

    /// The patch with several variants applied in turn (for instance a
    /// reading and, on top of it, the accelerometer moved).
    pub fn variants<S: AsRef<str>>(&self, names: &[S]) -> Result<Patch, VariantError> {
        let mut file = self.file.clone();
        file.variants.clear();
        let mut diagnostics = Vec::new();
        for name in names {
            let name = name.as_ref();
            let Some(v) = self
                .file
                .variants
                .iter()
                .find(|v| v.value.name.value == name)
            else {
                let known = self.variant_names();
                let hint = if known.is_empty() {
                    "this patch has no `variants:` section".to_string()
                } else {
                    let mut h = format!("the variants of this patch: {}", known.join(", "));
                    if let Some(n) = nearest(name, known.iter().copied()) {
                        let _ = write!(h, " (did you mean `{n}`?)");
                    }
                    h
                };
                // Point at the first variant (where the list is), or the top.
                let loc = self
                    .file
                    .variants
                    .first()
                    .map_or(Loc { line: 1, col: 1 }, |v| v.value.name.loc);
                diagnostics.push(
                    Diagnostic::error(
                        "unknown-variant",
                        format!("the patch has no variant `{name}`"),
                        loc,
                    )
                    .hint(hint),
                );
                continue;
            };
            apply(&mut file, &v.value, &mut diagnostics);
        }
        if diagnostics.iter().any(Diagnostic::is_error) {
            return Err(VariantError {
                file: self.source.clone(),
                diagnostics,
            });
        }
        Ok(Patch {
            source: self.source.clone(),
            file,
        })
    }
}

/// Applies one overlay to `file` in place, collecting problems.
fn apply(file: &mut crate::model::PatchFile, v: &VariantSpec, diags: &mut Vec<Diagnostic>) {
    let name = &v.name.value;
    let in_variant = |d: Diagnostic| d.element(format!("variant {name}"));
    // Ids before any removal, for "did you mean".
    let ids: Vec<String> = file
        .elements
        .value
        .iter()
        .map(|e| e.value.id.value.clone())
        .collect();
    let missing = |id: &Sp<String>, what: &str| {
        let mut d = Diagnostic::error(
            "unknown-element",
            format!(
                "variant `{name}` {what} `{}`, which the patch does not have",
                id.value
            ),
            id.loc,
        );
        let hint = match nearest(&id.value, ids.iter().map(String::as_str)) {
            Some(n) => format!("did you mean `{n}`? (ids are matched exactly)"),
            None => "the id must be one of the patch's elements, as written in `elements:`".into(),
        };
        d = d.hint(hint);
        in_variant(d)
    };

    for id in &v.remove {
        match file
            .elements
            .value
            .iter()
            .position(|e| e.value.id.value == id.value)
        {
            Some(i) => {
                file.elements.value.remove(i);
            }
            None => diags.push(missing(id, "removes")),
        }
    }
    for c in &v.change {
        let c = &c.value;
        if v.remove.iter().any(|r| r.value == c.id.value) {
            diags.push(in_variant(
                Diagnostic::error(
                    "change-of-removed",
                    format!(
                        "variant `{name}` removes `{}` and also changes it",
                        c.id.value
                    ),
                    c.id.loc,
                )
                .hint("to replace an element, remove it and give the new one under `add:`"),
            ));
            continue;
        }
        let Some(el) = file
            .elements
            .value
            .iter_mut()
            .find(|e| e.value.id.value == c.id.value)
        else {
            let mut d = missing(&c.id, "changes");
            if v.add.iter().any(|a| a.value.id.value == c.id.value) {
                d = d.hint(
                    "the element is added by this variant: write the field in its `add:` entry",
                );
            }
            diags.push(d);
            continue;
        };
        if !change_fields(&mut el.value, c) {
            diags.push(in_variant(
                Diagnostic::error(
                    "empty-change",
                    format!(
                        "variant `{name}` changes `{}` but gives no field",
                        c.id.value
                    ),
                    c.id.loc,
                )
                .hint("give the fields to replace, e.g. `{ id: P23, setting: 0.4 }`"),
            ));
        }
    }
    for a in &v.add {
        file.elements.value.push(a.clone());
    }
    if let Some(m) = &v.machine {
        merge_machine(&mut file.machine.value, &m.value);
    }
    if let Some(r) = &v.run {
        match &mut file.run {
            Some(run) => merge_run(&mut run.value, &r.value),
            None => file.run = Some(r.clone()),
        }
    }
    if let Some(r) = &v.recorder {
        merge_recorder(
            file.recorder.get_or_insert_with(RecorderSpec::default),
            &r.value,
        );
    }
    match &v.title {
        Some(t) => file.title = t.clone(),
        None => file.title.value = format!("{} [variant {name}]", file.title.value),
    }
    let line = format!("Variant {name}: {}", v.description.value.trim());
    file.notes = Some(match file.notes.take() {
        Some(n) if !n.trim().is_empty() => format!("{}\n{line}", n.trim_end()),
        _ => line,
    });
}

/// Moves every field the change gives into the element; false if it gives none.
fn change_fields(el: &mut ElementSpec, c: &ElementChange) -> bool {
    let mut any = false;
    macro_rules! take {
        ($($f:ident),*) => {$(
            if let Some(x) = &c.$f {
                el.$f = Some(x.clone());
                any = true;
            }
        )*};
    }
    take!(
        number, inputs, input, setting, ic, ic_from, table, intensity, seed, value, start, rate,
        hysteresis, control, bounds, variable, max, units, definition, equation, note
    );
    if let Some(k) = &c.kind {
        el.kind = k.clone();
        any = true;
    }
    any
}

fn merge_machine(m: &mut MachineSpec, o: &MachineSpec) {
    // Named field by field, so a new field of the machine must be listed
    // here (or the build fails) rather than be dropped by a variant.
    let MachineSpec {
        preset,
        reference_volts,
        gains,
        overload,
    } = o;
    take(&mut m.preset, preset);
    take(&mut m.reference_volts, reference_volts);
    take(&mut m.gains, gains);
    take(&mut m.overload, overload);
}

/// The variant's value where it gives one.
fn take<T: Clone>(into: &mut Option<T>, from: &Option<T>) {
    if from.is_some() {
        into.clone_from(from);
    }
}

fn merge_run(r: &mut RunSpec, o: &RunSpec) {
    // Every field by name, as in `merge_machine`: `max_step` was once left
    // out of a list and a variant's largest step silently did nothing.
    let RunSpec {
        method,
        dt,
        rtol,
        atol,
        max_step,
        sample,
        time_scale,
        noise_clock,
        modes,
        time_axis,
    } = o;
    take(&mut r.method, method);
    take(&mut r.dt, dt);
    take(&mut r.rtol, rtol);
    take(&mut r.atol, atol);
    take(&mut r.max_step, max_step);
    take(&mut r.sample, sample);
    take(&mut r.time_scale, time_scale);
    take(&mut r.noise_clock, noise_clock);
    take(&mut r.modes, modes);
    take(&mut r.time_axis, time_axis);
}

fn merge_recorder(r: &mut RecorderSpec, o: &RecorderChange) {
    if let Some(c) = &o.channels {
        r.channels = c.clone();
    }
    if let Some(p) = &o.plotters {
        r.plotters = p.clone();
    }
}

fn is_word(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

/// The closest candidate within a few edits, for "did you mean".
fn nearest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let lower = name.to_lowercase();
    candidates
        .map(|c| (levenshtein(&lower, &c.to_lowercase()), c))
        .filter(|(d, c)| *d <= 2.max(c.len() / 3))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use crate::load::load_str;
    use crate::Loc;

    const BASE: &str = "\
title: t
machine: { preset: er1193 }
elements:
  - { id: R, kind: reference, value: 1 }
  - { id: P1, kind: pot, setting: 0.5, input: R }
  - { id: A, kind: integrator, inputs: [{ from: P1, gain: 1 }] }
run: { dt: 0.01, modes: [{ mode: op, duration: 2 }] }
variants:
  - name: half
    description: pot 1 at a quarter, fed from the inverted reference
    change:
      - { id: P1, setting: 0.25, input: Rn }
    add:
      - { id: Rn, kind: inverter, inputs: [{ from: R }] }
    run: { modes: [{ mode: op, duration: 4 }] }
  - name: bad
    description: refers to elements that do not exist
    remove: [Q7]
    change:
      - { id: P2, setting: 2 }
";

    #[test]
    fn applies_fields_with_the_overlays_spans() {
        let p = load_str("p.yaml", BASE).unwrap();
        assert_eq!(p.variant_names(), ["half", "bad"]);
        let v = p.variant("half").unwrap();
        assert!(v.file.variants.is_empty());
        assert_eq!(v.file.title.value, "t [variant half]");
        let p1 = &v.file.elements.value[1].value;
        let s = p1.setting.as_ref().unwrap();
        assert_eq!(s.value, 0.25);
        assert_eq!(s.loc.line, 12, "the setting keeps the overlay's line");
        assert_eq!(p1.input.as_ref().unwrap().value, "Rn");
        assert_eq!(v.file.elements.value.len(), 4);
        let run = v.file.run.as_ref().unwrap();
        assert_eq!(
            run.value.dt.as_ref().unwrap().value,
            0.01,
            "run fields merge"
        );
        assert_eq!(
            run.value.modes.as_ref().unwrap().value[0]
                .value
                .duration
                .value,
            4.0
        );
        assert!(v
            .file
            .notes
            .unwrap()
            .contains("Variant half: pot 1 at a quarter"));
    }

    #[test]
    fn a_variant_sets_every_run_field_it_gives_max_step_included() {
        let text = BASE.replace(
            "    run: { modes: [{ mode: op, duration: 4 }] }",
            "    run: { method: dopri5, rtol: 1e-9, atol: 1e-12, max_step: 0.002, sample: 0.05, \
             time_scale: 2, noise_clock: 0.004, time_axis: 'tbar, s', \
             modes: [{ mode: op, duration: 4 }] }",
        );
        let p = load_str("p.yaml", &text).unwrap();
        let run = p.variant("half").unwrap().file.run.unwrap().value;
        assert_eq!(run.method.unwrap().value, "dopri5");
        assert_eq!(run.dt.unwrap().value, 0.01, "kept from the base");
        assert_eq!(run.rtol.unwrap().value, 1e-9);
        assert_eq!(run.atol.unwrap().value, 1e-12);
        assert_eq!(run.max_step.unwrap().value, 0.002);
        assert_eq!(run.sample.unwrap().value, 0.05);
        assert_eq!(run.time_scale.unwrap().value, 2.0);
        assert_eq!(run.noise_clock.unwrap().value, 0.004);
        assert_eq!(run.time_axis.unwrap(), "tbar, s");
        assert_eq!(run.modes.unwrap().value[0].value.duration.value, 4.0);
    }

    #[test]
    fn every_problem_of_an_overlay_is_located_in_it() {
        let p = load_str("p.yaml", BASE).unwrap();
        let e = p.variant("bad").unwrap_err();
        let codes: Vec<(&str, Loc)> = e.diagnostics.iter().map(|d| (d.code, d.loc)).collect();
        assert_eq!(
            codes,
            [
                ("unknown-element", Loc { line: 18, col: 14 }),
                ("unknown-element", Loc { line: 20, col: 15 }),
            ]
        );
        let text = e.to_string();
        assert!(text.contains("did you mean `P1`"), "{text}");
        assert!(text.contains("= element: variant bad"), "{text}");
        let u = p.variant("halve").unwrap_err().to_string();
        assert!(
            u.contains("no variant `halve`") && u.contains("did you mean `half`"),
            "{u}"
        );
    }

    #[test]
    fn variants_compose_in_order_and_names_are_checked() {
        let text = BASE.replace("name: bad", "name: half").replace("Q7", "Rn");
        let p = load_str("p.yaml", &text).unwrap();
        let probs = p.variant_section_problems();
        assert_eq!(probs.len(), 1);
        assert_eq!(probs[0].code, "duplicate-variant");
        assert_eq!(probs[0].loc.line, 16);
        let two = load_str("p.yaml", BASE)
            .unwrap()
            .variants(&["half", "half"])
            .map(|v| v.file.title.value);
        assert_eq!(two.unwrap(), "t [variant half] [variant half]");
    }

    #[test]
    fn an_unknown_overlay_field_is_a_parse_error_at_its_line() {
        let text = BASE.replace("setting: 0.25", "setings: 0.25");
        let e = load_str("p.yaml", &text).unwrap_err();
        let d = e.diagnostic().unwrap();
        assert_eq!((d.code, d.loc.line), ("unknown-field", 12));
    }
}
