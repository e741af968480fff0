//! The adjoint pass as a context struct whose phases are methods: find the
//! system between the input and the output, check it is linear, collect the
//! compound edges, emit their reversal (rules 2, 3, 6), the coefficient
//! networks run backward (rule 4), the impulse as initial conditions
//! (rule 5), and the patch around them.

use std::collections::{BTreeMap, BTreeSet};

use anacomp_netlist::{ElementId, ElementKind, Netlist, Part};
use anacomp_patch::{
    ChannelSpec, ElementSpec, InputSpec, MachineSpec, ModeSpec, PatchFile, RecorderSpec, RunSpec,
    Sp,
};

use crate::{Adjoint, AdjointError, Request};

/// A step of a compound edge between two amplifiers: a pot, or a multiplier
/// by a time-varying coefficient.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Pass {
    Pot { elem: usize, setting: f64 },
    Mul { elem: usize, coef: usize },
}

/// A compound edge: from amplifier (or the input) `from`, through `passes`,
/// into input `k` (gain `gain`) of amplifier `to`.
#[derive(Debug, Clone)]
struct Chain {
    from: usize,
    to: usize,
    gain: f64,
    passes: Vec<Pass>,
}

/// A reversed pass-through and where its weight comes from, for the impulse
/// propagation.
struct Emitted {
    id: String,
    input: String,
    weight: Weight,
}

enum Weight {
    Const(f64),
    Coef(usize),
}

/// An adjoint amplifier: its kind (which pruning may change) and its spec.
struct AdjAmp {
    kind: ElementKind,
    spec: ElementSpec,
}

fn adj_id(name: &str) -> String {
    format!("{name}*")
}

fn coef_id(name: &str) -> String {
    format!("{name}~")
}

fn nonlinear(element: &str, why: impl Into<String>) -> AdjointError {
    AdjointError::Nonlinear {
        element: element.to_string(),
        why: why.into(),
    }
}

/// Why a switching element on the signal path has no adjoint, naming its kind.
fn switching_refusal(kind: ElementKind) -> String {
    let how = match kind {
        ElementKind::Comparator => {
            "its output jumps between ±1 MU at events that depend on the signal"
        }
        ElementKind::Switch => {
            "its output changes over from one input to the other at its comparator's events"
        }
        ElementKind::Limiter => {
            "its output is clamped at its diode bounds, so its gain falls to zero on a large signal"
        }
        ElementKind::TrackHold => {
            "its output holds a sample of the signal from its comparator's last event"
        }
        ElementKind::Integrator
        | ElementKind::Summer
        | ElementKind::Inverter
        | ElementKind::Pot
        | ElementKind::Multiplier
        | ElementKind::Function
        | ElementKind::Noise
        | ElementKind::Reference
        | ElementKind::TimeBase => "its output is not linear in the signal",
    };
    format!(
        "it is a {} (`kind: {}`) on the signal path, and {how}: the system has no \
         impulse response and no weighting function. The adjoint method needs a linear path; \
         replace it by an equivalent gain (statistical linearization) or take it out of the \
         path from the input to the output",
        kind.noun(),
        kind.name()
    )
}

/// The adjoint being built: what is known of the original and what has been
/// emitted so far.
pub(crate) struct Builder<'a> {
    net: &'a Netlist,
    req: &'a Request,
    n: usize,
    /// The input point and the output of interest.
    s: usize,
    y: usize,
    /// Consumers of each element (signal inputs only: IC inputs play no part).
    consumers: Vec<Vec<usize>>,
    /// On some path from the input.
    fwd: Vec<bool>,
    /// On some path from the input to the output: the system R.
    in_r: Vec<bool>,
    /// The signals multipliers in R are driven by, and the networks behind them.
    coef_roots: Vec<usize>,
    in_coef: Vec<bool>,
    /// The amplifiers of R and the input point, and the edges out of them.
    amps: Vec<usize>,
    chains: Vec<Chain>,
    /// Emitted: the reversed passes, the adjoint amplifiers, the coefficient networks.
    passes: Vec<Sp<ElementSpec>>,
    emitted: Vec<Emitted>,
    amp_specs: Vec<AdjAmp>,
    coef_specs: Vec<Sp<ElementSpec>>,
    /// Inputs of each adjoint amplifier: (source id, gain), in chain order.
    adj_inputs: BTreeMap<usize, Vec<(String, f64)>>,
    origin: BTreeMap<String, Vec<String>>,
    used_ids: BTreeMap<String, usize>,
    w_id: String,
    y_star: String,
    t2_machine: f64,
    /// Rule 5's results: the integrators' ICs and the direct feedthrough.
    ics: Vec<(String, f64)>,
    direct: f64,
    impulse_scale: f64,
}

impl<'a> Builder<'a> {
    /// The input point and the output, checked.
    pub(crate) fn new(net: &'a Netlist, req: &'a Request) -> Result<Self, AdjointError> {
        if !(req.t2 > 0.0 && req.t2.is_finite()) {
            return Err(AdjointError::BadTime { t2: req.t2 });
        }
        let find = |role, name: &str| {
            net.find(name)
                .map(|i| i.index())
                .ok_or(AdjointError::NotFound {
                    role,
                    name: name.to_string(),
                })
        };
        let s = find("input", &req.input)?;
        let y = find("output", &req.output)?;
        if s == y {
            return Err(AdjointError::SameElement {
                name: req.input.clone(),
            });
        }
        // Any output can be the input point: the network that generates it (a
        // shaping filter, say) is cut off there, as in the report's Figure 2,
        // whose input is V_w itself. A pot is a gain, not a signal, so it cannot.
        let kind = |i: usize| net.elements[i].kind();
        if kind(s) == ElementKind::Pot {
            return Err(AdjointError::InputKind {
                name: req.input.clone(),
                kind: kind(s).name(),
            });
        }
        if !kind(y).is_summing() {
            return Err(AdjointError::OutputKind {
                name: req.output.clone(),
                kind: kind(y).name(),
            });
        }
        let n = net.elements.len();
        Ok(Builder {
            net,
            req,
            n,
            s,
            y,
            consumers: Vec::new(),
            fwd: Vec::new(),
            in_r: Vec::new(),
            coef_roots: Vec::new(),
            in_coef: Vec::new(),
            amps: Vec::new(),
            chains: Vec::new(),
            passes: Vec::new(),
            emitted: Vec::new(),
            amp_specs: Vec::new(),
            coef_specs: Vec::new(),
            adj_inputs: BTreeMap::new(),
            origin: BTreeMap::new(),
            used_ids: BTreeMap::new(),
            w_id: adj_id(&net.elements[s].name),
            y_star: adj_id(&net.elements[y].name),
            t2_machine: req.t2 * net.run.time_scale,
            ics: Vec::new(),
            direct: 0.0,
            impulse_scale: 1.0,
        })
    }

    fn part(&self, i: usize) -> &'a Part {
        &self.net.elements[i].part
    }

    fn name(&self, i: usize) -> &'a str {
        &self.net.elements[i].name
    }

    fn unreachable(&self) -> AdjointError {
        AdjointError::Unreachable {
            input: self.req.input.clone(),
            output: self.req.output.clone(),
        }
    }

    /// A new element id: `base`, or `base2`, `base3`… when taken.
    fn fresh(&mut self, base: String) -> String {
        let k = self.used_ids.entry(base.clone()).or_insert(0);
        *k += 1;
        if *k == 1 {
            base
        } else {
            format!("{base}{k}")
        }
    }

    /// The system R: every element on a path from the input to the output.
    pub(crate) fn reach(&mut self) -> Result<(), AdjointError> {
        let n = self.n;
        let mut consumers: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (i, e) in self.net.elements.iter().enumerate() {
            for src in e.part.sources() {
                if !consumers[src.index()].contains(&i) {
                    consumers[src.index()].push(i);
                }
            }
        }
        let mut fwd = vec![false; n];
        let mut stack = vec![self.s];
        while let Some(u) = stack.pop() {
            if std::mem::replace(&mut fwd[u], true) {
                continue;
            }
            stack.extend(consumers[u].iter().copied());
        }
        if !fwd[self.y] {
            return Err(self.unreachable());
        }
        // The input point's own inputs are cut: whatever generates it (a shaping
        // filter, its feedback) is not part of the system seen from the input.
        let mut bwd = vec![false; n];
        let mut stack = vec![self.y];
        while let Some(v) = stack.pop() {
            if std::mem::replace(&mut bwd[v], true) || v == self.s {
                continue;
            }
            stack.extend(self.part(v).sources().iter().map(|x| x.index()));
        }
        self.in_r = (0..n).map(|i| fwd[i] && bwd[i]).collect();
        self.fwd = fwd;
        self.consumers = consumers;
        Ok(())
    }

    /// Rule 4's precondition: everything in R is linear in the signal, and
    /// no second noise source feeds it.
    pub(crate) fn check_linear(&mut self) -> Result<(), AdjointError> {
        let (fwd, s) = (&self.fwd, self.s);
        for i in (0..self.n).filter(|&i| self.in_r[i]) {
            let e = &self.net.elements[i];
            match &e.part {
                Part::Function { .. } => {
                    return Err(nonlinear(
                        &e.name,
                        format!("a {} driven by the signal is nonlinear", e.kind().noun()),
                    ))
                }
                Part::Comparator { .. }
                | Part::Switch { .. }
                | Part::Limiter { .. }
                | Part::TrackHold { .. } => {
                    return Err(nonlinear(&e.name, switching_refusal(e.kind())));
                }
                Part::Multiplier { a, b } => {
                    let (fa, fb) = (fwd[a.index()], fwd[b.index()]);
                    if fa && fb {
                        return Err(nonlinear(
                            &e.name,
                            format!(
                                "a product of two signals ({} × {}) has no adjoint",
                                self.name(a.index()),
                                self.name(b.index())
                            ),
                        ));
                    }
                    self.coef_roots.push(if fa { b.index() } else { a.index() });
                }
                Part::Summer { .. }
                | Part::Inverter { .. }
                | Part::Integrator { .. }
                | Part::Pot { .. }
                | Part::Noise { .. }
                | Part::Reference { .. }
                | Part::TimeBase { .. } => {}
            }
            // Other inputs into the signal path (the input point's own are cut).
            // References and other constant inputs are biases: they do not enter W.
            // A second live noise source would be left out of the mean square;
            // one of intensity 0 is a zero signal, accepted as a bias is.
            for src in e.part.sources().into_iter().filter(|_| i != s) {
                let j = src.index();
                let live_noise = matches!(self.net.elements[j].part, Part::Noise { intensity, .. } if intensity != 0.0);
                if !fwd[j] && live_noise {
                    return Err(nonlinear(
                        self.name(j),
                        format!("a second noise source inside the system (it feeds {}); make it the --input, or remove it", e.name),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The coefficient networks behind the multipliers of R, which rule 4
    /// copies with time reversed: only time bases may hold state there.
    pub(crate) fn coefficient_networks(&mut self) -> Result<(), AdjointError> {
        let mut in_coef = vec![false; self.n];
        let mut stack = self.coef_roots.clone();
        while let Some(c) = stack.pop() {
            if std::mem::replace(&mut in_coef[c], true) {
                continue;
            }
            match self.part(c) {
                Part::Integrator { .. } => {
                    return Err(nonlinear(self.name(c), "a time-varying coefficient generated by an integrator cannot be run backward; drive it from a time base"))
                }
                Part::Noise { .. } => {
                    return Err(nonlinear(self.name(c), "a noise source drives a coefficient"))
                }
                Part::Comparator { .. }
                | Part::Switch { .. }
                | Part::Limiter { .. }
                | Part::TrackHold { .. } => {
                    return Err(nonlinear(
                        self.name(c),
                        format!(
                            "a {} in a coefficient network holds an output that depends on its history, which the backward run cannot reproduce",
                            self.part(c).kind().noun()
                        ),
                    ))
                }
                Part::Summer { .. }
                | Part::Inverter { .. }
                | Part::Pot { .. }
                | Part::Multiplier { .. }
                | Part::Function { .. }
                | Part::Reference { .. }
                | Part::TimeBase { .. } => {
                    stack.extend(self.part(c).sources().iter().map(|x| x.index()))
                }
            }
        }
        self.in_coef = in_coef;
        Ok(())
    }

    /// The compound edges out of every amplifier of R (and the input).
    pub(crate) fn compound_edges(&mut self) {
        let net = self.net;
        self.amps = (0..self.n)
            .filter(|&i| self.in_r[i] && (net.elements[i].kind().is_summing() || i == self.s))
            .collect();
        let mut chains = Vec::new();
        for &a in &self.amps {
            self.walk(a, a, &mut Vec::new(), &mut chains);
        }
        self.chains = chains;
    }

    /// The compound edges from `from` that continue at `at` through `passes`.
    fn walk(&self, from: usize, at: usize, passes: &mut Vec<Pass>, out: &mut Vec<Chain>) {
        for &c in &self.consumers[at] {
            // Nothing flows into the input point: its inputs are cut.
            if !self.in_r[c] || c == self.s {
                continue;
            }
            let chain = |gain: f64, passes: &Vec<Pass>| Chain {
                from,
                to: c,
                gain,
                passes: passes.clone(),
            };
            match self.part(c) {
                Part::Summer { inputs } | Part::Integrator { inputs, .. } => {
                    for inp in inputs.iter().filter(|i| i.source.index() == at) {
                        out.push(chain(inp.gain, passes));
                    }
                }
                Part::Inverter { .. } => out.push(chain(1.0, passes)),
                Part::Pot { setting, .. } => {
                    passes.push(Pass::Pot {
                        elem: c,
                        setting: *setting,
                    });
                    self.walk(from, c, passes, out);
                    passes.pop();
                }
                Part::Multiplier { a, b } => {
                    // Both factors may be this signal only if it were squared, refused above.
                    let coef = if a.index() == at {
                        b.index()
                    } else {
                        a.index()
                    };
                    passes.push(Pass::Mul { elem: c, coef });
                    self.walk(from, c, passes, out);
                    passes.pop();
                }
                // A function generator in R is refused by `check_linear`; sources
                // read nothing, so they are never consumers.
                Part::Function { .. }
                | Part::Comparator { .. }
                | Part::Switch { .. }
                | Part::Limiter { .. }
                | Part::TrackHold { .. }
                | Part::Noise { .. }
                | Part::Reference { .. }
                | Part::TimeBase { .. } => {}
            }
        }
    }

    /// Rule 3: every compound edge reversed, its pots and multipliers with
    /// input and output exchanged, into the adjoint of the amplifier it left.
    pub(crate) fn reverse_passes(&mut self) {
        for ch in std::mem::take(&mut self.chains) {
            // Reversed: to* → passes reversed → from*'s input with `gain`.
            let mut prev = adj_id(self.name(ch.to));
            for p in ch.passes.iter().rev() {
                let (elem, spec, weight) = self.reverse_pass(*p, &prev);
                let id = spec.id.value.clone();
                self.origin
                    .entry(self.name(elem).to_string())
                    .or_default()
                    .push(id.clone());
                self.emitted.push(Emitted {
                    id: id.clone(),
                    input: prev.clone(),
                    weight,
                });
                self.passes.push(Sp::new(spec));
                prev = id;
            }
            self.adj_inputs
                .entry(ch.from)
                .or_default()
                .push((prev, ch.gain));
        }
    }

    /// One pass of a chain, fed by `prev` in the adjoint.
    fn reverse_pass(&mut self, p: Pass, prev: &str) -> (usize, ElementSpec, Weight) {
        let net = self.net;
        match p {
            Pass::Pot { elem, setting } => {
                let o = &net.elements[elem];
                let id = self.fresh(adj_id(&o.name));
                let spec = ElementSpec {
                    id: Sp::new(id),
                    kind: Sp::new(ElementKind::Pot.name().into()),
                    number: o.number.map(Sp::new),
                    input: Some(Sp::new(prev.to_string())),
                    setting: Some(Sp::new(setting)),
                    definition: o.provenance.definition.clone(),
                    equation: o.provenance.equation.clone(),
                    note: Some(format!(
                        "rule 3: pot {} with input and output exchanged",
                        o.name
                    )),
                    ..ElementSpec::default()
                };
                (elem, spec, Weight::Const(setting))
            }
            Pass::Mul { elem, coef } => {
                let o = &net.elements[elem];
                let id = self.fresh(adj_id(&o.name));
                let input = |from: String| {
                    Sp::new(InputSpec {
                        from: Sp::new(from),
                        gain: None,
                    })
                };
                let spec = ElementSpec {
                    id: Sp::new(id),
                    kind: Sp::new(ElementKind::Multiplier.name().into()),
                    inputs: Some(Sp::new(vec![
                        input(coef_id(&net.elements[coef].name)),
                        input(prev.to_string()),
                    ])),
                    definition: o.provenance.definition.clone(),
                    equation: o.provenance.equation.clone(),
                    note: Some(format!("rules 3 and 4: multiplier {} reversed, its coefficient run backward from t2", o.name)),
                    ..ElementSpec::default()
                };
                (elem, spec, Weight::Coef(coef))
            }
        }
    }

    /// Rules 2 and 6: each amplifier of R becomes a summing point of the
    /// edges that left it; the input's adjoint carries W.
    pub(crate) fn adjoint_amplifiers(&mut self) -> Result<(), AdjointError> {
        for a in self.amps.clone() {
            let o = &self.net.elements[a];
            let ins = self.adj_inputs.remove(&a).unwrap_or_default();
            let is_integrator = o.kind() == ElementKind::Integrator;
            if ins.is_empty() && !(a == self.y && is_integrator) {
                // Only the output y can have no adjoint inputs (nothing in R reads it);
                // its adjoint carries just the impulse, which the ICs realise — but an
                // integrator output is itself the state that holds the impulse (rule 5).
                continue;
            }
            let id = adj_id(&o.name);
            // The input's adjoint carries W itself (rule 6): a summing point, even
            // when the input point is an integrator's output.
            let kind = if a != self.s && is_integrator {
                ElementKind::Integrator
            } else if ins.len() == 1 && ins[0].1 == 1.0 {
                ElementKind::Inverter
            } else {
                ElementKind::Summer
            };
            let rule = if a == self.s {
                format!(
                    "rule 6: the weighting function, measured where the input {} entered",
                    o.name
                )
            } else if a == self.y {
                format!(
                    "rules 2 and 5: adjoint of {} {}, the output of interest",
                    o.kind(),
                    o.name
                )
            } else {
                format!(
                    "rule 2: adjoint of {} {} (its outputs became its inputs)",
                    o.kind(),
                    o.name
                )
            };
            let unit_gain = kind == ElementKind::Inverter;
            let spec = ElementSpec {
                id: Sp::new(id.clone()),
                number: o.number.map(Sp::new),
                inputs: Some(Sp::new(
                    ins.iter()
                        .map(|(from, g)| {
                            Sp::new(InputSpec {
                                from: Sp::new(from.clone()),
                                gain: (!unit_gain).then(|| Sp::new(*g)),
                            })
                        })
                        .collect(),
                )),
                ic: (kind == ElementKind::Integrator).then(|| Sp::new(0.0)),
                definition: o
                    .provenance
                    .definition
                    .clone()
                    .map(|d| format!("adjoint of {d}")),
                equation: o.provenance.equation.clone(),
                note: Some(rule),
                ..ElementSpec::default()
            };
            self.origin.entry(o.name.clone()).or_default().push(id);
            self.amp_specs.push(AdjAmp { kind, spec });
        }
        if !self.has_amp(&self.w_id) {
            return Err(self.unreachable());
        }
        Ok(())
    }

    fn has_amp(&self, id: &str) -> bool {
        self.amp_specs.iter().any(|a| a.spec.id.value == id)
    }

    /// Rule 4: the coefficient networks, as functions of t̄ = t₂ − t, with
    /// their time bases started at their final values and run backward.
    pub(crate) fn reverse_coefficients(&mut self) -> Result<(), AdjointError> {
        let net = self.net;
        for c in (0..self.n).filter(|&c| self.in_coef[c]) {
            let o = &net.elements[c];
            let mut spec = ElementSpec {
                id: Sp::new(coef_id(&o.name)),
                kind: Sp::new(o.kind().name().into()),
                number: o.number.map(Sp::new),
                definition: o.provenance.definition.clone(),
                equation: o.provenance.equation.clone(),
                note: Some(format!(
                    "rule 4: coefficient network element {} as a function of t̄ = t2 − t",
                    o.name
                )),
                ..ElementSpec::default()
            };
            let src = |x: &ElementId| Sp::new(coef_id(&net.elements[x.index()].name));
            let plain = |x: &ElementId| {
                Sp::new(InputSpec {
                    from: src(x),
                    gain: None,
                })
            };
            match &o.part {
                Part::TimeBase { start, rate } => {
                    spec.start = Some(Sp::new(start + rate * self.t2_machine));
                    spec.rate = Some(Sp::new(-rate));
                    spec.note = Some(format!(
                        "rule 4: time base {} started at its final value (t = t2) and run backward",
                        o.name
                    ));
                }
                Part::Reference { value } => spec.value = Some(Sp::new(*value)),
                Part::Pot { setting, input, .. } => {
                    spec.setting = Some(Sp::new(*setting));
                    spec.input = Some(src(input));
                }
                Part::Function { input, table } => {
                    spec.input = Some(src(input));
                    spec.table = Some(Sp::new(table.iter().map(|&(a, b)| [a, b]).collect()));
                }
                Part::Summer { inputs } => {
                    spec.inputs = Some(Sp::new(
                        inputs
                            .iter()
                            .map(|i| {
                                Sp::new(InputSpec {
                                    from: src(&i.source),
                                    gain: Some(Sp::new(i.gain)),
                                })
                            })
                            .collect(),
                    ))
                }
                Part::Inverter { input } => spec.inputs = Some(Sp::new(vec![plain(input)])),
                Part::Multiplier { a, b } => spec.inputs = Some(Sp::new(vec![plain(a), plain(b)])),
                // `coefficient_networks` refuses them.
                Part::Integrator { .. }
                | Part::Noise { .. }
                | Part::Comparator { .. }
                | Part::Switch { .. }
                | Part::Limiter { .. }
                | Part::TrackHold { .. } => {
                    return Err(nonlinear(&o.name, "its state cannot be run backward"))
                }
            }
            self.origin
                .entry(o.name.clone())
                .or_default()
                .push(coef_id(&o.name));
            self.coef_specs.push(Sp::new(spec));
        }
        Ok(())
    }

    /// Rule 5: the unit impulse at y*, through the reversed algebraic
    /// paths, as the ICs of the adjoint integrators.
    pub(crate) fn impulse(&mut self) -> Result<(), AdjointError> {
        // Unknowns: the algebraic adjoint nodes (amplifiers that are not integrators, and pass-throughs).
        let mut alg: Vec<String> = Vec::new();
        let mut alg_inputs: Vec<Vec<(String, f64)>> = Vec::new();
        for a in &self.amp_specs {
            if a.kind == ElementKind::Integrator {
                continue;
            }
            alg.push(a.spec.id.value.clone());
            alg_inputs.push(signed_inputs(&a.spec));
        }
        for em in &self.emitted {
            alg.push(em.id.clone());
            let w = match em.weight {
                Weight::Const(k) => k,
                Weight::Coef(c) => coefficient_value(self.net, c, self.t2_machine),
            };
            alg_inputs.push(vec![(em.input.clone(), w)]);
        }
        let y_star = self.y_star.clone();
        let y_is_integrator = self.net.elements[self.y].kind() == ElementKind::Integrator;
        let pos = |id: &str| alg.iter().position(|a| a == id);
        let m = alg.len();
        let mut a_mat = nalgebra::DMatrix::<f64>::identity(m, m);
        let mut rhs = nalgebra::DVector::<f64>::zeros(m);
        for (r, ins) in alg_inputs.iter().enumerate() {
            for (from, w) in ins {
                if let Some(c) = pos(from) {
                    a_mat[(r, c)] -= w;
                } else if *from == y_star && !y_is_integrator {
                    // y* not emitted (or an algebraic y*): its value at t̄ = 0 is the unit impulse.
                    rhs[r] += w;
                }
            }
        }
        if !y_is_integrator {
            if let Some(r) = pos(&y_star) {
                rhs[r] += 1.0;
            }
        }
        let z = a_mat
            .lu()
            .solve(&rhs)
            .ok_or_else(|| AdjointError::SingularLoop {
                element: y_star.clone(),
            })?;
        let value_of = |id: &str| -> f64 {
            if let Some(i) = pos(id) {
                z[i]
            } else if id == y_star && !y_is_integrator {
                1.0
            } else {
                0.0
            }
        };
        let mut ics: Vec<(String, f64)> = Vec::new();
        for a in self
            .amp_specs
            .iter()
            .filter(|a| a.kind == ElementKind::Integrator)
        {
            let id = a.spec.id.value.clone();
            let mut ic: f64 = signed_inputs(&a.spec)
                .iter()
                .map(|(from, w)| w * value_of(from))
                .sum();
            if y_is_integrator && id == y_star {
                ic += 1.0;
            }
            ics.push((id, ic));
        }
        self.direct = value_of(&self.w_id);
        self.ics = ics;
        Ok(())
    }

    /// When nothing in R reads the output y, its adjoint y* carries only the
    /// impulse, which the ICs already realise: every path out of y* is zero
    /// for t̄ > 0 and is left off the patch.
    pub(crate) fn prune_dead_output(&mut self) -> Result<(), AdjointError> {
        if self.has_amp(&self.y_star) {
            return Ok(());
        }
        let mut dead: BTreeSet<String> = [self.y_star.clone()].into();
        loop {
            let before = dead.len();
            for em in &self.emitted {
                if dead.contains(&em.input) {
                    dead.insert(em.id.clone());
                }
            }
            for a in self.amp_specs.iter_mut() {
                if let Some(ins) = a.spec.inputs.as_mut() {
                    ins.value.retain(|i| !dead.contains(&i.value.from.value));
                    if ins.value.is_empty() && a.kind != ElementKind::Integrator {
                        dead.insert(a.spec.id.value.clone());
                    }
                }
            }
            if dead.len() == before {
                break;
            }
        }
        self.passes.retain(|e| !dead.contains(&e.value.id.value));
        self.amp_specs.retain(|a| !dead.contains(&a.spec.id.value));
        for a in self.amp_specs.iter_mut() {
            simplify(a);
        }
        for o in self.origin.values_mut() {
            o.retain(|id| !dead.contains(id));
        }
        if !self.has_amp(&self.w_id) {
            return Err(self.unreachable());
        }
        Ok(())
    }

    /// The ICs scaled so every one is within ±0.5 machine units.
    pub(crate) fn scale_impulse(&mut self) {
        let max_ic = self.ics.iter().map(|x| x.1.abs()).fold(0.0, f64::max);
        self.impulse_scale = if max_ic > 0.5 {
            1.0 / anacomp_scaling::round_up_nice(2.0 * max_ic)
        } else {
            1.0
        };
        for a in self.amp_specs.iter_mut() {
            if let Some((_, ic)) = self.ics.iter().find(|(id, _)| *id == a.spec.id.value) {
                let v = ic * self.impulse_scale;
                a.spec.ic = Some(Sp::new(if v.abs() < 1e-15 { 0.0 } else { v }));
            }
        }
        for ic in self.ics.iter_mut() {
            ic.1 *= self.impulse_scale;
        }
    }

    /// The patch: W's scale and units, the recorder, the mean-square chain,
    /// the machine and the run from 0 to t₂.
    pub(crate) fn finish(mut self) -> Adjoint {
        let net = self.net;
        let (s, y) = (&net.elements[self.s], &net.elements[self.y]);
        // Physical meaning of W: y_max / u_max per machine unit, divided by the impulse scale.
        let max = |e: &anacomp_netlist::Element| e.scale.as_ref().map(|s| s.max).unwrap_or(1.0);
        let units = |e: &anacomp_netlist::Element| {
            e.scale
                .as_ref()
                .map(|s| s.units.clone())
                .unwrap_or_default()
        };
        let w_per_mu = max(y) / (max(s) * self.impulse_scale);
        let (y_units, u_units) = (units(y), units(s));
        // An output with a max but no units is physical in undeclared units:
        // W is then too, and says so ("units not declared"), not "MU".
        let y_physical = y.scale.is_some();
        let w_units = match (y_units.is_empty(), u_units.is_empty()) {
            (false, false) => Some(format!("{y_units} per {u_units}·s")),
            (false, true) => Some(format!("{y_units} per unit impulse")),
            (true, _) if y_physical => None,
            (true, _) => Some("MU".to_string()),
        };
        let w_id = self.w_id.clone();
        for a in self.amp_specs.iter_mut() {
            if a.spec.id.value == w_id {
                a.spec.variable = Some(format!("W_{}", y.name));
                a.spec.max = Some(Sp::new(w_per_mu));
                a.spec.units = w_units.clone();
            }
        }
        let mut channels = vec![Sp::new(ChannelSpec {
            signal: Sp::new(w_id.clone()),
            label: Some(format!("W {}", y.name)),
            units: w_units,
            max: Some(Sp::new(w_per_mu)),
            per_division: None,
        })];
        let (mut ms_id, mut ms_per_mu, mut extra) = (None, 0.0, Vec::new());
        if self.req.mean_square {
            ms_per_mu = w_per_mu * w_per_mu;
            let (ms, specs, channel) = self.mean_square(&y.name, &y_units, y_physical, ms_per_mu);
            extra = specs;
            channels.push(channel);
            ms_id = Some(ms);
        }
        let mut step_id = None;
        if self.req.step_response {
            let (step, specs, channel) = self.step_response(&y.name, &y_units, w_per_mu);
            extra.extend(specs);
            channels.push(channel);
            step_id = Some(step);
        }
        let mut elements = std::mem::take(&mut self.coef_specs);
        elements.extend(self.amp_specs.into_iter().map(|a| {
            let mut spec = a.spec;
            spec.kind = Sp::new(a.kind.name().into());
            Sp::new(spec)
        }));
        elements.extend(std::mem::take(&mut self.passes));
        elements.extend(extra);
        let file = PatchFile {
            title: Sp::new(format!(
                "Adjoint of {}: W({}) for input {}",
                net.title, self.req.output, self.req.input
            )),
            source: Some(format!("anacomp adjoint of {}", net.file.name)),
            notes: Some(notes(net, self.req, &w_id, self.impulse_scale, self.direct)),
            machine: Sp::new(MachineSpec {
                preset: None,
                reference_volts: Some(Sp::new(net.machine.reference_volts)),
                gains: Some(Sp::new(net.machine.gains.clone())),
                overload: Some(Sp::new(net.machine.overload)),
            }),
            elements: Sp::new(elements),
            recorder: Some(RecorderSpec {
                channels,
                plotters: Vec::new(),
            }),
            run: Some(Sp::new(run_spec(net, self.t2_machine))),
            variants: Vec::new(),
            sheets: None,
        };
        Adjoint {
            file,
            w_id,
            ms_id,
            step_id,
            w_per_mu,
            ms_per_mu,
            impulse_scale: self.impulse_scale,
            direct: self.direct * self.impulse_scale,
            ics: self.ics,
            origin: self.origin.into_iter().collect(),
        }
    }

    /// ⟨Y²(t2)⟩ = ∫₀^t2 W*²(t2, τ) dτ = ∫₀^t2 w(t̄)² dt̄ (eq. 12): a squarer,
    /// an inverter and an integrator after W, and a channel for it.
    fn mean_square(
        &mut self,
        y_name: &str,
        y_units: &str,
        y_physical: bool,
        ms_per_mu: f64,
    ) -> (String, Vec<Sp<ElementSpec>>, Sp<ChannelSpec>) {
        let ms_units = match (y_units.is_empty(), y_physical) {
            (false, _) => Some(format!("({y_units})² per unit intensity")),
            (true, true) => None,
            (true, false) => Some("MU²·s".to_string()),
        };
        let w_id = self.w_id.clone();
        let sq = self.fresh(format!("{w_id}sq"));
        let neg = self.fresh(format!("{w_id}nsq"));
        let ms = self.fresh("MS*".to_string());
        let unit = |from: &str| {
            Sp::new(InputSpec {
                from: Sp::new(from.to_string()),
                gain: None,
            })
        };
        let specs = vec![
            Sp::new(ElementSpec {
                id: Sp::new(sq.clone()),
                kind: Sp::new(ElementKind::Multiplier.name().into()),
                inputs: Some(Sp::new(vec![unit(&w_id), unit(&w_id)])),
                note: Some("mean square: W² (eq. 12)".into()),
                ..ElementSpec::default()
            }),
            Sp::new(ElementSpec {
                id: Sp::new(neg.clone()),
                kind: Sp::new(ElementKind::Inverter.name().into()),
                inputs: Some(Sp::new(vec![unit(&sq)])),
                note: Some("mean square: −W², so the integrator's inversion gives +∫W²".into()),
                ..ElementSpec::default()
            }),
            Sp::new(ElementSpec {
                id: Sp::new(ms.clone()),
                kind: Sp::new(ElementKind::Integrator.name().into()),
                inputs: Some(Sp::new(vec![Sp::new(InputSpec::new(neg, 1.0))])),
                ic: Some(Sp::new(0.0)),
                variable: Some(format!("ms_{y_name}")),
                max: Some(Sp::new(ms_per_mu)),
                units: ms_units.clone(),
                definition: Some(format!("⟨{y_name}²(t2)⟩ = ∫ W² dt̄")),
                equation: Some("eq. (12)".into()),
                note: Some(
                    "mean square in one run: the integral of the squared weighting function".into(),
                ),
                ..ElementSpec::default()
            }),
        ];
        let channel = Sp::new(ChannelSpec {
            signal: Sp::new(ms.clone()),
            label: Some(format!("<{y_name}²>")),
            units: ms_units,
            max: Some(Sp::new(ms_per_mu)),
            per_division: None,
        });
        (ms, specs, channel)
    }
}

impl Builder<'_> {
    /// The step response ∫₀^t̄ W dt̄: Y(t₂) for a unit step at the input from
    /// t₂ − t̄ on (for a time-invariant patch, the step response at time t̄;
    /// for a homing loop run in time-to-go, the miss against flight time).
    /// An inverter and an integrator after W, and a channel for it.
    fn step_response(
        &mut self,
        y_name: &str,
        y_units: &str,
        w_per_mu: f64,
    ) -> (String, Vec<Sp<ElementSpec>>, Sp<ChannelSpec>) {
        let w_id = self.w_id.clone();
        let neg = self.fresh(format!("{w_id}n"));
        let step = self.fresh("STEP*".to_string());
        let specs = vec![
            Sp::new(ElementSpec {
                id: Sp::new(neg.clone()),
                kind: Sp::new(ElementKind::Inverter.name().into()),
                inputs: Some(Sp::new(vec![Sp::new(InputSpec::new(w_id, 1.0))])),
                note: Some("step response: −W, so the integrator's inversion gives +∫W".into()),
                ..ElementSpec::default()
            }),
            Sp::new(ElementSpec {
                id: Sp::new(step.clone()),
                kind: Sp::new(ElementKind::Integrator.name().into()),
                inputs: Some(Sp::new(vec![Sp::new(InputSpec::new(neg, 1.0))])),
                ic: Some(Sp::new(0.0)),
                variable: Some(format!("step_{y_name}")),
                max: Some(Sp::new(w_per_mu)),
                units: Some(if y_units.is_empty() {
                    "MU per unit step".into()
                } else {
                    format!("{y_units} per unit step")
                }),
                definition: Some(format!("{y_name}(t2) for a unit step from t2 − t̄: ∫ W dt̄")),
                note: Some(
                    "step response in one run: the integral of the weighting function".into(),
                ),
                ..ElementSpec::default()
            }),
        ];
        let channel = Sp::new(ChannelSpec {
            signal: Sp::new(step.clone()),
            label: Some(format!("step {y_name}")),
            units: None,
            max: Some(Sp::new(w_per_mu)),
            per_division: None,
        });
        (step, specs, channel)
    }
}

/// An amplifier's inputs as (source, −gain): its output is Σ of them.
fn signed_inputs(spec: &ElementSpec) -> Vec<(String, f64)> {
    spec.inputs
        .as_ref()
        .map(|l| {
            l.value
                .iter()
                .map(|i| {
                    (
                        i.value.from.value.clone(),
                        -i.value.gain.as_ref().map(|g| g.value).unwrap_or(1.0),
                    )
                })
                .collect()
        })
        .unwrap_or_default()
}

/// After pruning: a summer left with one unit input is an inverter, and an
/// integrator left with none has no `inputs:`.
fn simplify(a: &mut AdjAmp) {
    let v = &mut a.spec;
    if a.kind == ElementKind::Summer {
        if let Some(ins) = v.inputs.as_mut() {
            if ins.value.len() == 1
                && ins.value[0]
                    .value
                    .gain
                    .as_ref()
                    .is_none_or(|g| g.value == 1.0)
            {
                a.kind = ElementKind::Inverter;
                ins.value[0].value.gain = None;
            }
        }
    }
    if a.kind == ElementKind::Integrator && v.inputs.as_ref().is_some_and(|i| i.value.is_empty()) {
        v.inputs = None;
    }
}

/// What an adjoint run's time is: the strip chart's time axis says so.
pub const TIME_AXIS: &str = "t̄ = t₂ − t₁ (s)";

/// The adjoint runs on the original's solver settings, IC then OP for t₂.
fn run_spec(net: &Netlist, t2_machine: f64) -> RunSpec {
    let args = &net.run.solver_args;
    let some = |x: Option<f64>| x.map(Sp::new);
    let mode = |mode: &str, duration: f64| {
        Sp::new(ModeSpec {
            mode: Sp::new(mode.into()),
            duration: Sp::new(duration),
        })
    };
    RunSpec {
        method: Some(Sp::new(net.run.solver.kind().name().into())),
        dt: some(args.dt),
        rtol: some(args.rtol),
        atol: some(args.atol),
        max_step: some(args.max_step),
        sample: Some(Sp::new(net.run.sample)),
        time_scale: Some(Sp::new(net.run.time_scale)),
        noise_clock: None,
        modes: Some(Sp::new(vec![mode("ic", 0.0), mode("op", t2_machine)])),
        time_axis: Some(TIME_AXIS.into()),
    }
}

fn notes(net: &Netlist, req: &Request, w_id: &str, impulse_scale: f64, direct: f64) -> String {
    let mut notes = format!(
        "Modified adjoint of \"{}\" for the output {} and the input {}, t2 = {} s, generated by the six reversal rules.\n\
         Run time is t̄ = t2 − t1: the trace of {w_id} at t̄ is W({}; t2, t1 = t2 − t̄).\n\
         The unit impulse of rule 5 is scaled by {impulse_scale} to fit the machine; {w_id}'s max value undoes it.",
        net.title, req.output, req.input, req.t2, req.output
    );
    if direct.abs() > 1e-12 {
        notes.push_str(&format!(
            "\nW also contains a direct impulse {direct:.6e}·δ(t2 − t1) (machine units) from the input to the output, which no run can record."
        ));
    }
    notes
}

/// The value of a coefficient-network element at machine time `t`, with its
/// time bases at start + rate·t.
fn coefficient_value(net: &Netlist, c: usize, t: f64) -> f64 {
    let v = |x: &ElementId| coefficient_value(net, x.index(), t);
    match &net.elements[c].part {
        Part::TimeBase { start, rate } => start + rate * t,
        Part::Reference { value } => *value,
        Part::Pot { setting, input, .. } => setting * v(input),
        Part::Function { input, table } => anacomp_netlist::interpolate(table, v(input)),
        Part::Summer { inputs } => -inputs.iter().map(|i| i.gain * v(&i.source)).sum::<f64>(),
        Part::Inverter { input } => -v(input),
        Part::Multiplier { a, b } => v(a) * v(b),
        // Refused in coefficient networks.
        Part::Integrator { .. }
        | Part::Noise { .. }
        | Part::Comparator { .. }
        | Part::Switch { .. }
        | Part::Limiter { .. }
        | Part::TrackHold { .. } => 0.0,
    }
}
