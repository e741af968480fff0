//! Validation: from the unchecked patch to the netlist, collecting every
//! problem (not only the first) as a located diagnostic with a hint.
//!
//! The pass is a [`Validator`] whose phases are methods, run in order by
//! [`Validator::run`]: the machine, the element ids, each element by its
//! kind, the recorder, the run settings (`settings.rs`), the algebraic loops
//! and the unused outputs.

use std::collections::HashMap;

use anacomp_patch::{
    Diagnostic, ElementSpec, Loc, MachineProfile, Patch, Severity, SourceFile, Sp,
};

use anacomp_patch::spelling::nearest;

use crate::kind::{ElementKind, Field};
use crate::loops::find_loops;
use crate::model::*;

#[derive(Debug, Clone, Copy, Default)]
pub struct ValidateOptions {
    /// Algebraic loops are errors instead of warnings.
    pub strict: bool,
}

/// The patch did not validate. Holds every diagnostic (warnings included)
/// and the file, so it renders with source lines.
#[derive(Debug, thiserror::Error)]
#[error("{}", .file.render_all(.diagnostics))]
pub struct ValidationError {
    pub file: SourceFile,
    pub diagnostics: Vec<Diagnostic>,
}

impl ValidationError {
    pub fn errors(&self) -> impl Iterator<Item = &Diagnostic> {
        self.diagnostics.iter().filter(|d| d.is_error())
    }
}

/// Validates a parsed patch. On success returns the netlist and the
/// warnings; on failure every diagnostic found.
/// Text from the patch as it is printed and drawn: control and
/// bidirectional characters escaped, so a shared patch cannot drive the
/// terminal of whoever runs it.
fn clean(s: &str) -> String {
    anacomp_guard::sanitize(s).into_owned()
}

fn clean_opt(s: &Option<String>) -> Option<String> {
    s.as_deref().map(clean)
}

pub fn validate(
    patch: &Patch,
    opts: ValidateOptions,
) -> Result<(Netlist, Vec<Diagnostic>), ValidationError> {
    Validator::new(patch, opts).run()
}

/// The validation pass: what has been checked so far and every diagnostic.
pub(crate) struct Validator<'p> {
    patch: &'p Patch,
    opts: ValidateOptions,
    pub(crate) diags: Vec<Diagnostic>,
    machine: Option<MachineProfile>,
    by_name: HashMap<&'p str, (ElementId, Loc)>,
    elements: Vec<Element>,
    channels: Vec<Channel>,
    plotters: Vec<Plotter>,
}

/// The element being checked: its spec, id and kind, for messages.
struct Spec<'p> {
    e: &'p ElementSpec,
    owner: &'p str,
    kind: ElementKind,
}

impl Spec<'_> {
    fn n_inputs(&self) -> usize {
        self.e.inputs.as_ref().map(|i| i.value.len()).unwrap_or(0)
    }
}

/// Which input gains an element's inputs may have.
#[derive(Clone, Copy)]
enum GainRule {
    /// The gains the machine offers (an amplifier's input resistors).
    Machine,
    /// Only 1: the element has no input resistors.
    UnitOnly,
}

impl<'p> Validator<'p> {
    fn new(patch: &'p Patch, opts: ValidateOptions) -> Self {
        Validator {
            patch,
            opts,
            diags: Vec::new(),
            machine: None,
            by_name: HashMap::new(),
            elements: Vec::new(),
            channels: Vec::new(),
            plotters: Vec::new(),
        }
    }

    pub(crate) fn err(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn has_errors(&self) -> bool {
        self.diags.iter().any(|d| d.is_error())
    }

    /// The phases in order.
    fn run(mut self) -> Result<(Netlist, Vec<Diagnostic>), ValidationError> {
        let pf = &self.patch.file;
        self.machine = self.resolve_machine(&pf.machine);
        self.register_ids();
        self.check_elements();
        self.check_channels();
        self.check_plotters();
        let run = self.resolve_run(pf.run.as_ref());
        let loops = if self.has_errors() {
            Vec::new()
        } else {
            find_loops(&self.elements)
        };
        self.report_loops(&loops);
        if !self.has_errors() {
            self.warn_unused_outputs();
            self.lint(&run);
        }
        self.finish(run, loops)
    }

    /// Names first, so inputs can refer to elements written later in the file.
    fn register_ids(&mut self) {
        let pf = &self.patch.file;
        let specs = &pf.elements.value;
        self.by_name.reserve(specs.len());
        for (i, sp) in specs.iter().enumerate() {
            let id = &sp.value.id;
            if id.value.trim().is_empty()
                || id.value.chars().any(|c| c.is_whitespace() || c == ',')
                || anacomp_guard::has_control(&id.value)
            {
                self.err(
                    Diagnostic::error(
                        "bad-id",
                        format!("`{}` is not a usable element id", clean(&id.value)),
                        id.loc,
                    )
                    .hint("ids are single words such as A12 or P31 (letters, digits, _ - . ')"),
                );
            }
            if let Some((_, first)) = self.by_name.get(id.value.as_str()) {
                let line = first.line;
                self.err(
                    Diagnostic::error(
                        "duplicate-id",
                        format!(
                            "element id `{}` is used twice (first at line {line})",
                            id.value
                        ),
                        id.loc,
                    )
                    .element(&id.value)
                    .hint("every element needs its own id; renumber one of them"),
                );
            } else {
                self.by_name
                    .insert(&id.value, (ElementId(i as u32), id.loc));
            }
        }
        if specs.is_empty() {
            self.err(
                Diagnostic::error("no-elements", "the patch has no elements", pf.elements.loc)
                    .hint(
                        "add the amplifiers, pots and sources of the patchboard under `elements:`",
                    ),
            );
        }
    }

    /// The element a wire names, or a `missing-element` error with the
    /// nearest id as a hint.
    fn resolve(&mut self, name: &Sp<String>, owner: &str, what: &str) -> Option<ElementId> {
        if let Some((id, _)) = self.by_name.get(name.value.as_str()) {
            return Some(*id);
        }
        let hint = match nearest(&name.value, self.by_name.keys().copied()) {
            Some(n) => format!("no element has this id; did you mean `{n}`?"),
            None => "no element has this id; add it or correct the name".to_string(),
        };
        self.err(
            Diagnostic::error(
                "missing-element",
                format!(
                    "{what} `{}` of `{owner}` refers to a missing element",
                    name.value
                ),
                name.loc,
            )
            .element(owner)
            .hint(hint),
        );
        None
    }

    fn check_elements(&mut self) {
        let specs = &self.patch.file.elements.value;
        self.elements.reserve(specs.len());
        for sp in specs {
            let element = self.element(&sp.value, sp.loc);
            self.elements.push(element);
        }
    }

    /// One element: its kind, its fields, then the checks of that kind.
    fn element(&mut self, e: &'p ElementSpec, loc: Loc) -> Element {
        let owner = e.id.value.as_str();
        let kind = match e.kind.value.parse::<ElementKind>() {
            Ok(k) => k,
            Err(_) => {
                self.unknown_kind(e);
                return placeholder(e, loc);
            }
        };
        let s = Spec { e, owner, kind };
        self.check_fields(&s);
        let part = match kind {
            ElementKind::Summer => self.summer(&s),
            ElementKind::Inverter => self.inverter(&s),
            ElementKind::Integrator => Some(self.integrator(&s)),
            ElementKind::Pot => self.pot(&s),
            ElementKind::Multiplier => self.multiplier(&s),
            ElementKind::Function => self.function(&s),
            ElementKind::Noise => Some(self.noise(&s)),
            ElementKind::Reference => Some(self.reference(&s)),
            ElementKind::TimeBase => Some(self.time_base(&s)),
            ElementKind::Comparator => Some(self.comparator(&s)),
            ElementKind::Switch => self.switch(&s),
            ElementKind::Limiter => Some(self.limiter(&s)),
            ElementKind::TrackHold => self.track_hold(&s),
        };
        let Some(part) = part else {
            return placeholder(e, loc);
        };
        Element {
            scale: self.output_scale(&s),
            name: e.id.value.clone(),
            part,
            provenance: Provenance {
                definition: clean_opt(&e.definition),
                equation: clean_opt(&e.equation),
                note: clean_opt(&e.note),
            },
            loc,
            number: e.number.as_ref().map(|n| n.value),
        }
    }

    fn unknown_kind(&mut self, e: &ElementSpec) {
        let kind = e.kind.value.as_str();
        let names: Vec<&str> = ElementKind::ALL.iter().map(|k| k.name()).collect();
        let near = nearest(kind, names.iter().copied());
        self.err(
            Diagnostic::error(
                "unknown-kind",
                format!("unknown element kind `{kind}`"),
                e.kind.loc,
            )
            .element(&e.id.value)
            .hint(match near {
                Some(n) => format!("did you mean `{n}`? kinds: {}", names.join(", ")),
                None => format!("kinds: {}", names.join(", ")),
            }),
        );
    }

    /// A field of another kind is an error at its own line.
    fn check_fields(&mut self, s: &Spec) {
        let allowed = s.kind.fields();
        for field in Field::ALL {
            let Some(loc) = field.loc_in(s.e) else {
                continue;
            };
            if !allowed.contains(&field) {
                let names: Vec<&str> = allowed.iter().map(|f| f.name()).collect();
                self.err(
                    Diagnostic::error(
                        "field-not-for-kind",
                        format!("`{}` is not a field of a {}", field.name(), s.kind),
                        loc,
                    )
                    .element(s.owner)
                    .hint(format!("a {} takes: {}", s.kind, names.join(", "))),
                );
            }
        }
    }

    /// The `inputs:` list, each wire resolved and its gain checked.
    fn inputs_of(&mut self, s: &Spec<'p>, rule: GainRule) -> Vec<Input> {
        let Some(list) = &s.e.inputs else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for inp in &list.value {
            let src = self.resolve(&inp.value.from, s.owner, "input");
            let gain = inp.value.gain.as_ref().map(|g| g.value).unwrap_or(1.0);
            let gloc = inp.value.gain.as_ref().map(|g| g.loc).unwrap_or(inp.loc);
            self.check_gain(s, rule, gain, gloc);
            if let Some(source) = src {
                out.push(Input { source, gain });
            }
        }
        out
    }

    fn check_gain(&mut self, s: &Spec, rule: GainRule, gain: f64, loc: Loc) {
        match rule {
            GainRule::Machine => {
                let Some(m) = &self.machine else {
                    return;
                };
                if m.offers_gain(gain) {
                    return;
                }
                let d = Diagnostic::error(
                    "gain-not-offered",
                    format!("input gain {gain} is not offered by the machine ({})", m.name),
                    loc,
                )
                .element(s.owner)
                .hint(format!(
                    "the machine's input gains are {}; put a pot before the input for a smaller factor",
                    fmt_list(&m.gains)
                ));
                self.err(d);
            }
            GainRule::UnitOnly => {
                if gain != 1.0 {
                    self.err(
                        Diagnostic::error(
                            "gain-not-offered",
                            format!("{} inputs have no gain resistor (got gain {gain})", s.kind),
                            loc,
                        )
                        .element(s.owner)
                        .hint("remove `gain`, or use a summer or a pot for the factor"),
                    );
                }
            }
        }
    }

    fn wrong_count(&mut self, s: &Spec, want: &str) {
        let loc = s.e.inputs.as_ref().map(|i| i.loc).unwrap_or(s.e.kind.loc);
        self.err(
            Diagnostic::error(
                "wrong-input-count",
                format!(
                    "a {} takes {want}, but `{}` has {}",
                    s.kind,
                    s.owner,
                    s.n_inputs()
                ),
                loc,
            )
            .element(s.owner)
            .hint(format!("give `inputs:` {want}")),
        );
    }

    /// The single `input:` of a pot or function generator.
    fn single_input(&mut self, s: &Spec<'p>) -> Option<ElementId> {
        match &s.e.input {
            Some(name) => self.resolve(name, s.owner, "input"),
            None => {
                self.err(
                    Diagnostic::error(
                        "wrong-input-count",
                        format!("the {} `{}` has no `input`", s.kind, s.owner),
                        s.e.kind.loc,
                    )
                    .element(s.owner)
                    .hint("add `input: <id>` naming the signal it reads"),
                );
                None
            }
        }
    }

    fn missing_field(&mut self, s: &Spec, message: String, hint: &str) {
        self.err(
            Diagnostic::error("missing-field", message, s.e.kind.loc)
                .element(s.owner)
                .hint(hint),
        );
    }

    fn summer(&mut self, s: &Spec<'p>) -> Option<Part> {
        if s.n_inputs() == 0 {
            self.wrong_count(s, "at least one input");
        }
        Some(Part::Summer {
            inputs: self.inputs_of(s, GainRule::Machine),
        })
    }

    fn inverter(&mut self, s: &Spec<'p>) -> Option<Part> {
        if s.n_inputs() != 1 {
            self.wrong_count(s, "exactly one input");
        }
        let ins = self.inputs_of(s, GainRule::UnitOnly);
        ins.first().map(|i| Part::Inverter { input: i.source })
    }

    fn integrator(&mut self, s: &Spec<'p>) -> Part {
        let inputs = self.inputs_of(s, GainRule::Machine);
        let (e, owner) = (s.e, s.owner);
        if s.n_inputs() == 0 {
            self.err(
                Diagnostic::warning(
                    "integrator-no-input",
                    format!("integrator `{owner}` has no input; its output stays at its IC"),
                    e.kind.loc,
                )
                .element(owner)
                .hint("patch an input to it, or use a reference and a pot for a constant"),
            );
        }
        let ic = match (&e.ic, &e.ic_from) {
            (Some(_), Some(f)) => {
                self.err(
                    Diagnostic::error(
                        "ic-twice",
                        "an integrator takes `ic` or `ic_from`, not both",
                        f.loc,
                    )
                    .element(owner)
                    .hint("keep one of them"),
                );
                Ic::Value(0.0)
            }
            (Some(v), None) => {
                self.check_ic(owner, v);
                Ic::Value(v.value)
            }
            (None, Some(f)) => self
                .resolve(f, owner, "IC input")
                .map(Ic::From)
                .unwrap_or(Ic::Value(0.0)),
            (None, None) => Ic::Value(0.0),
        };
        Part::Integrator { inputs, ic }
    }

    fn check_ic(&mut self, owner: &str, v: &Sp<f64>) {
        let Some(m) = &self.machine else {
            return;
        };
        if v.value.is_finite() && v.value.abs() <= m.overload {
            return;
        }
        let message = format!(
            "IC {} is beyond the machine's ±{} machine units",
            v.value, m.overload
        );
        self.err(
            Diagnostic::error("ic-out-of-range", message, v.loc)
                .element(owner)
                .hint("rescale the variable so its IC is within reference"),
        );
    }

    fn pot(&mut self, s: &Spec<'p>) -> Option<Part> {
        let input = self.single_input(s);
        let setting = match &s.e.setting {
            Some(x) if (0.0..=1.0).contains(&x.value) => x.value,
            Some(x) => {
                self.err(
                    Diagnostic::error(
                        "pot-setting",
                        format!("pot setting {} is outside [0, 1]", x.value),
                        x.loc,
                    )
                    .element(s.owner)
                    .hint(if x.value > 1.0 {
                        "a coefficient pot can only attenuate: use a larger input gain on the amplifier it feeds and divide the setting by it"
                    } else {
                        "pot settings are magnitudes: take the sign with an inverter (or a summer) and set the magnitude"
                    }),
                );
                0.0
            }
            None => {
                let message = format!("pot `{}` has no `setting`", s.owner);
                self.missing_field(s, message, "add `setting:` between 0 and 1");
                0.0
            }
        };
        input.map(|input| Part::Pot {
            number: s.e.number.as_ref().map(|n| n.value),
            setting,
            input,
        })
    }

    fn multiplier(&mut self, s: &Spec<'p>) -> Option<Part> {
        if s.n_inputs() != 2 {
            self.wrong_count(s, "exactly two inputs");
        }
        match self.inputs_of(s, GainRule::UnitOnly)[..] {
            [a, b] => Some(Part::Multiplier {
                a: a.source,
                b: b.source,
            }),
            _ => None,
        }
    }

    fn function(&mut self, s: &Spec<'p>) -> Option<Part> {
        let input = self.single_input(s);
        let table = match &s.e.table {
            None => {
                let message = format!("function generator `{}` has no `table`", s.owner);
                self.missing_field(
                    s,
                    message,
                    "add `table: [[x0, y0], [x1, y1], ...]` with x increasing",
                );
                Vec::new()
            }
            Some(t) => {
                let pts: Vec<(f64, f64)> = t.value.iter().map(|p| (p[0], p[1])).collect();
                self.check_table(s, &pts, t.loc);
                pts
            }
        };
        input.map(|input| Part::Function { input, table })
    }

    fn check_table(&mut self, s: &Spec, pts: &[(f64, f64)], loc: Loc) {
        let bad = |message: &str| Diagnostic::error("bad-table", message.to_string(), loc);
        let d = if pts.len() < 2 {
            bad("a function table needs at least two breakpoints")
                .hint("give [x, y] pairs with x increasing")
        } else if pts
            .windows(2)
            .any(|w| w[1].0.partial_cmp(&w[0].0) != Some(std::cmp::Ordering::Greater))
        {
            bad("function table x values must increase strictly")
                .hint("sort the breakpoints by x and remove repeated x values")
        } else if pts.iter().any(|p| !p.0.is_finite() || !p.1.is_finite()) {
            bad("function table values must be finite")
        } else {
            return;
        };
        self.err(d.element(s.owner));
    }

    fn noise(&mut self, s: &Spec) -> Part {
        let intensity = match &s.e.intensity {
            Some(q) if q.value >= 0.0 && q.value.is_finite() => q.value,
            Some(q) => {
                self.err(
                    Diagnostic::error(
                        "bad-value",
                        format!("noise intensity {} must be ≥ 0", q.value),
                        q.loc,
                    )
                    .element(s.owner)
                    .hint("intensity is the two-sided spectral density q in MU²·s"),
                );
                0.0
            }
            None => {
                let message = format!("noise generator `{}` has no `intensity`", s.owner);
                self.missing_field(s, message, "add `intensity:` (MU²·s) and `seed:`");
                0.0
            }
        };
        Part::Noise {
            intensity,
            seed: s.e.seed.as_ref().map(|x| x.value).unwrap_or(1),
        }
    }

    fn reference(&mut self, s: &Spec) -> Part {
        let value = match &s.e.value {
            Some(v) if v.value == 1.0 || v.value == -1.0 => v.value,
            Some(v) => {
                self.err(
                    Diagnostic::error(
                        "bad-value",
                        format!("a reference is +1 or −1 machine unit, not {}", v.value),
                        v.loc,
                    )
                    .element(s.owner)
                    .hint("use a pot after the reference for other constants"),
                );
                1.0
            }
            None => 1.0,
        };
        Part::Reference { value }
    }

    fn time_base(&mut self, s: &Spec) -> Part {
        for x in [&s.e.start, &s.e.rate].into_iter().flatten() {
            if !x.value.is_finite() {
                self.err(
                    Diagnostic::error(
                        "bad-value",
                        format!("time base value {} must be finite", x.value),
                        x.loc,
                    )
                    .element(s.owner)
                    .hint("start is in machine units, rate in machine units per machine second"),
                );
            }
        }
        Part::TimeBase {
            start: s.e.start.as_ref().map(|x| x.value).unwrap_or(0.0),
            rate: s.e.rate.as_ref().map(|x| x.value).unwrap_or(1.0),
        }
    }

    /// A comparator: a sum of inputs through the machine's gains, and a
    /// hysteresis band inside the machine's range.
    fn comparator(&mut self, s: &Spec<'p>) -> Part {
        if s.n_inputs() == 0 {
            self.wrong_count(s, "at least one input");
        }
        let inputs = self.inputs_of(s, GainRule::Machine);
        let overload = self.machine.as_ref().map(|m| m.overload).unwrap_or(1.0);
        let hysteresis = match &s.e.hysteresis {
            None => 0.0,
            Some(h) if h.value >= 0.0 && h.value < overload => h.value,
            Some(h) => {
                self.err(
                    Diagnostic::error(
                        "bad-value",
                        format!(
                            "comparator hysteresis {} is outside [0, {overload}) machine units",
                            h.value
                        ),
                        h.loc,
                    )
                    .element(s.owner)
                    .hint("hysteresis is the half-width h of the band: the output rises at +h and falls at −h; 0 for none"),
                );
                0.0
            }
        };
        Part::Comparator { inputs, hysteresis }
    }

    /// The `control:` of a switch or track-and-hold: a comparator, whose
    /// relay drives it.
    fn control(&mut self, s: &Spec<'p>) -> Option<ElementId> {
        let Some(name) = &s.e.control else {
            let message = format!("the {} `{}` has no `control`", s.kind.noun(), s.owner);
            self.missing_field(
                s,
                message,
                "add `control: <id>` naming the comparator that drives it",
            );
            return None;
        };
        let id = self.resolve(name, s.owner, "control")?;
        let kind = &self.patch.file.elements.value[id.index()].value.kind.value;
        if kind.parse::<ElementKind>() == Ok(ElementKind::Comparator) {
            return Some(id);
        }
        self.err(
            Diagnostic::error(
                "control-not-comparator",
                format!(
                    "the control `{}` of `{}` is not a comparator (its kind is `{kind}`)",
                    name.value, s.owner
                ),
                name.loc,
            )
            .element(s.owner)
            .hint(format!(
                "a {} is driven by a comparator's relay: add a comparator with `inputs: [{{ from: {} }}]` and name it here",
                s.kind,
                name.value
            )),
        );
        None
    }

    fn switch(&mut self, s: &Spec<'p>) -> Option<Part> {
        if s.n_inputs() != 2 {
            self.wrong_count(
                s,
                "exactly two inputs (the first passed at +1, the second at −1)",
            );
        }
        let ins = self.inputs_of(s, GainRule::UnitOnly);
        let control = self.control(s);
        match (&ins[..], control) {
            ([a, b], Some(control)) => Some(Part::Switch {
                control,
                a: a.source,
                b: b.source,
            }),
            _ => None,
        }
    }

    fn limiter(&mut self, s: &Spec<'p>) -> Part {
        if s.n_inputs() == 0 {
            self.wrong_count(s, "at least one input");
        }
        let inputs = self.inputs_of(s, GainRule::Machine);
        let overload = self.machine.as_ref().map(|m| m.overload).unwrap_or(1.0);
        let (lo, hi) = match &s.e.bounds {
            None => {
                let message = format!("limiter `{}` has no `bounds`", s.owner);
                self.missing_field(
                    s,
                    message,
                    "add `bounds: [lo, hi]` in machine units, lo < hi",
                );
                (-overload, overload)
            }
            Some(b) => {
                let [lo, hi] = b.value;
                let ok = lo.is_finite() && hi.is_finite() && lo < hi;
                if !ok || lo < -overload || hi > overload {
                    self.err(
                        Diagnostic::error(
                            "bad-bounds",
                            format!(
                                "limiter bounds [{lo}, {hi}] are not an interval inside ±{overload} machine units"
                            ),
                            b.loc,
                        )
                        .element(s.owner)
                        .hint(if ok {
                            "diode bounds clamp below the overload level: bring them within ±1 reference"
                        } else {
                            "give `bounds: [lo, hi]` with lo < hi, e.g. [-0.5, 0.5]"
                        }),
                    );
                }
                (lo, hi)
            }
        };
        Part::Limiter { inputs, lo, hi }
    }

    fn track_hold(&mut self, s: &Spec<'p>) -> Option<Part> {
        let input = self.single_input(s);
        let control = self.control(s);
        Some(Part::TrackHold {
            input: input?,
            control: control?,
        })
    }

    /// The output's amplitude scaling (`max:`, `variable:`, `units:`).
    fn output_scale(&mut self, s: &Spec) -> Option<Scale> {
        let m = s.e.max.as_ref()?;
        if !(m.value > 0.0 && m.value.is_finite()) {
            self.err(
                Diagnostic::error(
                    "bad-value",
                    format!("max {} must be positive", m.value),
                    m.loc,
                )
                .element(s.owner)
                .hint("max is the physical value of one machine unit of this output"),
            );
        }
        Some(Scale {
            variable: s.e.variable.clone(),
            max: m.value,
            units: clean_opt(&s.e.units).unwrap_or_default(),
        })
    }

    /// The recorder's pens.
    fn check_channels(&mut self) {
        let Some(rec) = &self.patch.file.recorder else {
            return;
        };
        for ch in &rec.channels {
            let c = &ch.value;
            let Some(id) = self.resolve(&c.signal, "recorder", "channel signal") else {
                continue;
            };
            // A channel without its own scale takes the scale of the output it records.
            let el_scale = self
                .elements
                .get(id.index())
                .and_then(|e: &Element| e.scale.clone());
            let max = c
                .max
                .as_ref()
                .map(|m| m.value)
                .or(el_scale.as_ref().map(|s| s.max))
                .unwrap_or(1.0);
            if let Some(m) = &c.max {
                if !(m.value > 0.0 && m.value.is_finite()) {
                    self.err(
                        Diagnostic::error(
                            "bad-value",
                            format!("channel max {} must be positive", m.value),
                            m.loc,
                        )
                        .element(&c.signal.value)
                        .hint("max is the physical value of one machine unit"),
                    );
                }
            }
            if let Some(p) = &c.per_division {
                if !(p.value > 0.0 && p.value.is_finite()) {
                    self.err(
                        Diagnostic::error(
                            "bad-value",
                            format!("per_division {} must be positive", p.value),
                            p.loc,
                        )
                        .element(&c.signal.value),
                    );
                }
            }
            let units = clean_opt(&c.units)
                .or(el_scale
                    .as_ref()
                    .filter(|s| c.max.is_none() && !s.units.is_empty())
                    .map(|s| s.units.clone()))
                .unwrap_or_else(|| "MU".to_string());
            self.channels.push(Channel {
                signal: id,
                label: clean_opt(&c.label).unwrap_or_else(|| c.signal.value.clone()),
                units,
                max,
                per_division: c.per_division.as_ref().map(|p| p.value),
            });
        }
    }

    /// X-Y plotters. An axis is labelled and scaled like a channel of the
    /// same signal, else by the output's own scale, else in machine units.
    fn check_plotters(&mut self) {
        let pf = &self.patch.file;
        let Some(rec) = &pf.recorder else {
            return;
        };
        let mut names: Vec<String> = Vec::new();
        for (k, pl) in rec.plotters.iter().enumerate() {
            let p = &pl.value;
            let owner = format!("plotter {}", k + 1);
            let x = self.resolve(&p.x, &owner, "X signal");
            let y = self.resolve(&p.y, &owner, "Y signal");
            let name = match &p.name {
                Some(n) => {
                    self.check_plotter_name(n, &owner, &names);
                    n.value.clone()
                }
                None => format!("xy-{}", k + 1),
            };
            names.push(name.clone());
            let (Some(x), Some(y)) = (x, y) else {
                continue;
            };
            let axis = |id: ElementId| axis_of(&self.elements, &self.channels, id);
            let plotter = Plotter {
                x: axis(x),
                y: axis(y),
                title: clean_opt(&p.title).unwrap_or_else(|| clean(&pf.title.value)),
                name,
            };
            self.plotters.push(plotter);
        }
    }

    fn check_plotter_name(&mut self, n: &Sp<String>, owner: &str, taken: &[String]) {
        let plain = !n.value.is_empty()
            && n.value
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
        if !plain {
            self.err(
                Diagnostic::error(
                    "bad-value",
                    format!("plotter name `{}` is not a plain file name", n.value),
                    n.loc,
                )
                .element(owner)
                .hint("use letters, digits, `-` and `_`: it names the PNG file"),
            );
        } else if taken.contains(&n.value) {
            self.err(
                Diagnostic::error(
                    "duplicate-id",
                    format!("two plotters are named `{}`", n.value),
                    n.loc,
                )
                .element(owner)
                .hint("each plotter writes its own PNG: give them different names"),
            );
        }
    }

    /// Each algebraic loop: a warning, or an error with `strict`.
    fn report_loops(&mut self, loops: &[AlgebraicLoop]) {
        let strict = self.opts.strict;
        for l in loops {
            let first = &self.elements[l.cycle[0].index()];
            let what = if l.linear { "linear" } else { "nonlinear" };
            let how = if l.linear {
                "it will be solved exactly at every evaluation"
            } else {
                "it will be solved by Newton iteration at every evaluation"
            };
            let d = Diagnostic {
                severity: if strict {
                    Severity::Error
                } else {
                    Severity::Warning
                },
                code: "algebraic-loop",
                message: format!(
                    "{what} algebraic loop {} (no integrator in the loop)",
                    l.describe(&self.elements)
                ),
                loc: first.loc,
                element: Some(first.name.clone()),
                hint: Some(if strict {
                    "break the loop with an integrator, or run without --strict to have it solved"
                        .to_string()
                } else {
                    format!("{how}; --strict makes this an error")
                }),
            };
            self.diags.push(d);
        }
    }

    /// The silent mistakes of a patch that validates (crate::lint).
    fn lint(&mut self, run: &RunConfig) {
        let machine = self
            .machine
            .as_ref()
            .expect("no errors means the machine resolved");
        let found = crate::lint::warnings(self.patch, &self.elements, run, machine);
        self.diags.extend(found);
    }

    /// Unused outputs: a warning, as a forgotten wire is the commonest
    /// patching slip.
    fn warn_unused_outputs(&mut self) {
        let mut used = vec![false; self.elements.len()];
        for e in &self.elements {
            for s in e.part.sources().into_iter().chain(e.part.ic_source()) {
                used[s.index()] = true;
            }
        }
        for c in &self.channels {
            used[c.signal.index()] = true;
        }
        for p in &self.plotters {
            used[p.x.signal.index()] = true;
            used[p.y.signal.index()] = true;
        }
        for (i, e) in self.elements.iter().enumerate() {
            if !used[i] {
                self.diags.push(
                    Diagnostic::warning(
                        "unused-output",
                        format!("the output of {} `{}` is used by nothing", e.kind(), e.name),
                        e.loc,
                    )
                    .element(&e.name)
                    .hint("wire it to an input or a recorder channel, or remove it"),
                );
            }
        }
    }

    fn finish(
        self,
        run: RunConfig,
        loops: Vec<AlgebraicLoop>,
    ) -> Result<(Netlist, Vec<Diagnostic>), ValidationError> {
        let patch = self.patch;
        if self.has_errors() {
            return Err(ValidationError {
                file: patch.source.clone(),
                diagnostics: self.diags,
            });
        }
        let pf = &patch.file;
        let machine = self.machine.expect("no errors means the machine resolved");
        let graph = build_graph(&self.elements);
        Ok((
            Netlist {
                title: clean(&pf.title.value),
                source: clean_opt(&pf.source),
                notes: pf.notes.clone(),
                machine,
                elements: self.elements,
                channels: self.channels,
                plotters: self.plotters,
                run,
                loops,
                graph,
                file: patch.source.clone(),
            },
            self.diags,
        ))
    }
}

/// The element an unusable spec stands for, so later phases keep their ids.
fn placeholder(e: &ElementSpec, loc: Loc) -> Element {
    Element {
        scale: None,
        name: e.id.value.clone(),
        part: Part::Reference { value: 0.0 },
        provenance: Provenance::default(),
        loc,
        number: None,
    }
}

pub(crate) fn fmt_list(xs: &[f64]) -> String {
    xs.iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl Netlist {
    /// The element id closest to a mistyped `name`, for "did you mean" hints.
    pub fn nearest_name(&self, name: &str) -> Option<&str> {
        nearest(name, self.elements.iter().map(|e| e.name.as_str()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_prefers_transpositions() {
        let kinds = || ElementKind::ALL.iter().map(|k| k.name());
        assert_eq!(nearest("P21", ["A1", "P12", "R"].into_iter()), Some("P12"));
        assert_eq!(nearest("integrater", kinds()), Some("integrator"));
        assert_eq!(nearest("zzzzzz", kinds()), None);
    }

    #[test]
    fn plotter_axes_take_the_channel_then_the_output_scale_then_machine_units() {
        let text = "title: t\nmachine: { preset: er1193 }\nelements:\n  - { id: R, kind: reference, value: -1 }\n  - { id: X, kind: integrator, inputs: [{ from: R }], variable: x, max: 2, units: m }\n  - { id: N, kind: inverter, inputs: [{ from: X }] }\n  - { id: M, kind: inverter, inputs: [{ from: N }] }\nrecorder:\n  channels: [{ signal: N, label: minus x, units: ft, max: 6.5 }]\n  plotters:\n    - { x: X, y: N }\n    - { x: M, y: X, name: second, title: Second }\n";
        let p = anacomp_patch::load_str("t.yaml", text).unwrap();
        let (net, warnings) = validate(&p, ValidateOptions::default()).unwrap();
        // The plotters use M: it is not reported as unused.
        assert!(
            warnings.iter().all(|w| w.code != "unused-output"),
            "{warnings:?}"
        );
        let [a, b] = &net.plotters[..] else {
            panic!("two plotters")
        };
        assert_eq!((a.name.as_str(), a.title.as_str()), ("xy-1", "t"));
        assert_eq!((a.x.label.as_str(), a.x.max), ("x (m)", 2.0));
        assert_eq!(
            (a.y.label.as_str(), a.y.name.as_str(), a.y.max),
            ("minus x (ft)", "minus x", 6.5)
        );
        assert_eq!((b.name.as_str(), b.title.as_str()), ("second", "Second"));
        assert_eq!((b.x.label.as_str(), b.x.max), ("M (MU)", 1.0));
    }
}
