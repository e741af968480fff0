//! Statistical linearization (Booton's method) of a patch's nonlinear
//! elements, the fourth estimator of the statistics stage beside the
//! adjoint, Lyapunov and Monte Carlo ones.
//!
//! The state is taken to be Gaussian, x ~ N(m, P). Each nonlinear *core*
//! (nonlinear elements wired to one another through no integrator) reads one
//! Gaussian signal r of the linear part; its outputs y(r) are replaced by
//! their equivalent gains, y ≈ E[y] + N (r − E[r]) with
//! N = E[(r − E r) y(r)]/σ_r² = E[y′(r)] (Booton; Stein's lemma), computed
//! from the current σ_r. The rest of the patch is then linear, and
//! dm/dt = A_eq m + f₀, dP/dt = A_eq P + P A_eqᵀ + q B Bᵀ are integrated with
//! the gains recomputed from (m, P) at every RK4 stage: the gains at each
//! instant are the fixed point that Booton's iteration reaches for that σ.
//!
//! What each element kind contributes is decided by one exhaustive match
//! ([`role`], [`kinks`]): its role (a coefficient of time, linear in the
//! state, or nonlinear) and where its output has kinks or jumps, which the
//! quadrature of E[·] splits at. docs/nonlinear.md lists the rules and the
//! method's limits.

use anacomp_netlist::{Element, ElementId, Input, Netlist, Part, Provenance};
use anacomp_program::{Program, StateKind, Workspace};
use nalgebra::{DMatrix, DVector};

use crate::linear::LinearModel;
use crate::StatsError;

/// How an element's output depends on the machine's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Role {
    /// A function of time only (time bases, references, coefficient networks).
    Clock,
    /// Affine in the integrators' outputs and the input noise.
    Linear,
    /// Anything else.
    Nonlinear,
}

/// The rule of each kind: its role from its inputs' roles, and whether the
/// element makes a nonlinearity itself (a *primary* nonlinear element) or
/// only carries one.
pub fn role(kind: &Part, of: impl Fn(ElementId) -> Role, is_input: bool) -> (Role, bool) {
    match kind {
        Part::Summer { inputs } => (
            inputs
                .iter()
                .map(|i| of(i.source))
                .max()
                .unwrap_or(Role::Clock),
            false,
        ),
        Part::Inverter { input } | Part::Pot { input, .. } => (of(*input), false),
        Part::Integrator { .. } => (Role::Linear, false),
        // A product with a coefficient of time is a time-varying gain (the
        // adjoint's rule 4); a product of two signals is nonlinear.
        Part::Multiplier { a, b } => match (of(*a), of(*b)) {
            (Role::Clock, r) | (r, Role::Clock) => (r, false),
            _ => (Role::Nonlinear, true),
        },
        Part::Function { input, .. } => match of(*input) {
            Role::Clock => (Role::Clock, false),
            _ => (Role::Nonlinear, true),
        },
        // A switching element of a signal is nonlinear ([`Part::characteristic`]
        // gives its levels and band for an equivalent gain).
        Part::Comparator { .. }
        | Part::Switch { .. }
        | Part::Limiter { .. }
        | Part::TrackHold { .. } => {
            match kind
                .sources()
                .into_iter()
                .map(of)
                .max()
                .unwrap_or(Role::Clock)
            {
                Role::Clock => (Role::Clock, false),
                _ => (Role::Nonlinear, true),
            }
        }
        // Only the noise under study is a signal; the others are held at zero.
        Part::Noise { .. } => (if is_input { Role::Linear } else { Role::Clock }, false),
        Part::Reference { .. } | Part::TimeBase { .. } => (Role::Clock, false),
    }
}

/// Where a primary nonlinear element's output is not smooth in its input
/// (machine units of the input): the quadrature splits there.
pub fn kinks(kind: &Part) -> Vec<f64> {
    match kind {
        Part::Function { table, .. } => table.iter().map(|p| p.0).collect(),
        Part::Multiplier { .. } => Vec::new(),
        // The jump of a comparator is at a zero of its input sum.
        Part::Comparator { .. } => vec![0.0],
        // A limiter's corners, for a single input of gain 1.
        Part::Limiter { lo, hi, .. } => vec![-hi, -lo],
        Part::Switch { .. } | Part::TrackHold { .. } => Vec::new(),
        Part::Summer { .. }
        | Part::Inverter { .. }
        | Part::Pot { .. }
        | Part::Integrator { .. }
        | Part::Noise { .. }
        | Part::Reference { .. }
        | Part::TimeBase { .. } => Vec::new(),
    }
}

/// Every element's role and whether it is primary, for a patch studied
/// from the noise generator `input` (None: no noise is a signal).
pub fn roles(net: &Netlist, input: Option<ElementId>) -> Vec<(Role, bool)> {
    let n = net.elements.len();
    let mut r = vec![(Role::Clock, false); n];
    // Roles only rise, so iterating to a fixed point ends (loops included).
    loop {
        let mut changed = false;
        for i in 0..n {
            let new = role(
                &net.elements[i].part,
                |s| r[s.index()].0,
                Some(ElementId(i as u32)) == input,
            );
            if new != r[i] {
                r[i] = new;
                changed = true;
            }
        }
        if !changed {
            return r;
        }
    }
}

/// The first primary nonlinear element upstream of `outputs`, with why it is
/// nonlinear: what a linear estimator must refuse.
pub fn first_nonlinear(
    net: &Netlist,
    input: ElementId,
    outputs: &[ElementId],
) -> Option<(String, &'static str)> {
    let mut keep = outputs.to_vec();
    keep.push(input);
    let cone = net.upstream_of(&keep);
    let input = cone.find(&net.element(input).name);
    let roles = roles(&cone, input);
    cone.elements
        .iter()
        .zip(&roles)
        .find_map(|(e, &(_, primary))| {
            primary.then(|| {
                let why = match e.part {
                    Part::Function { .. } => "a function generator of a signal",
                    _ => "a product of two signals",
                };
                (e.name.clone(), why)
            })
        })
}

// ------------------------------------------------------------- quadrature

/// 8-point Gauss–Legendre nodes and weights on [−1, 1].
fn gauss_legendre() -> &'static [(f64, f64)] {
    static GL: std::sync::OnceLock<Vec<(f64, f64)>> = std::sync::OnceLock::new();
    GL.get_or_init(|| {
        let n = 8;
        (1..=n)
            .map(|i| {
                // Newton on P_n from Chebyshev's guess.
                let mut x = (std::f64::consts::PI * (i as f64 - 0.25) / (n as f64 + 0.5)).cos();
                let mut dp = 0.0;
                for _ in 0..100 {
                    let (mut p0, mut p1) = (1.0, x);
                    for k in 2..=n {
                        let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                        p0 = p1;
                        p1 = p2;
                    }
                    dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                    let dx = p1 / dp;
                    x -= dx;
                    if dx.abs() < 1e-16 {
                        break;
                    }
                }
                (x, 2.0 / ((1.0 - x * x) * dp * dp))
            })
            .collect()
    })
}

/// E[y(r)] and the equivalent gain N = E[(r − μ) y(r)]/σ² (= E[y′(r)]) for
/// r ~ N(μ, σ²), splitting the integral at `kinks` (points of r where y is
/// not smooth), and each piece into panels of at most one σ, each by 8-point
/// Gauss–Legendre (a polynomial times the Gaussian there: about 1e-13
/// relative). With σ = 0 the gain is the slope at μ (the mean of the left and
/// right slopes at a kink).
pub fn gaussian_gain(
    mut y: impl FnMut(f64) -> f64,
    mu: f64,
    sigma: f64,
    kinks: &[f64],
) -> (f64, f64) {
    // A NaN σ falls here too: the slope at the mean.
    if sigma.is_nan() || sigma <= 1e-12 * (1.0 + mu.abs()) {
        let h = 1e-7 * (1.0 + mu.abs());
        return (y(mu), (y(mu + h) - y(mu - h)) / (2.0 * h));
    }
    let (lo, hi) = (mu - 9.0 * sigma, mu + 9.0 * sigma);
    let mut cuts: Vec<f64> = kinks
        .iter()
        .copied()
        .filter(|k| *k > lo && *k < hi)
        .collect();
    cuts.push(lo);
    cuts.push(hi);
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let norm = 1.0 / (sigma * (2.0 * std::f64::consts::PI).sqrt());
    let (mut m0, mut m1) = (0.0, 0.0);
    for w in cuts.windows(2) {
        let panels = ((w[1] - w[0]) / sigma).ceil().max(1.0) as usize;
        let width = (w[1] - w[0]) / panels as f64;
        for k in 0..panels {
            let a = w[0] + k as f64 * width;
            let (c, h) = (a + width / 2.0, width / 2.0);
            for &(x, wt) in gauss_legendre() {
                let r = c + h * x;
                let z = (r - mu) / sigma;
                let p = wt * h * norm * (-0.5 * z * z).exp();
                let v = y(r);
                m0 += p * v;
                m1 += p * v * (r - mu);
            }
        }
    }
    (m0, m1 / (sigma * sigma))
}

// ------------------------------------------------------------------ cores

/// A nonlinear core: primary nonlinear elements and what lies between them,
/// reading Gaussian signals of the linear part.
#[derive(Debug, Clone)]
struct Core {
    /// Elements whose outputs leave the core (replaced by their equivalents).
    exits: Vec<usize>,
    /// The linear signals the core reads (slots of the cone).
    reads: Vec<usize>,
    /// Kinks in machine units of each read signal: (read index, x).
    kinks: Vec<(usize, f64)>,
    /// Functions in the core whose input is inside the core (kinks unknown in r).
    inner_kinks: bool,
}

/// The equivalent model's overrides (carrier slot, value) and the gains as
/// reported, at one instant.
type GainsAt = (Vec<(usize, f64)>, Vec<EquivalentGain>);

/// The outputs' mean squares and the gains at one observation time.
type MomentsAt = (Vec<f64>, Vec<EquivalentGain>);

/// One nonlinear element's equivalent gain at an instant, as reported.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EquivalentGain {
    /// The element replaced (a core's exit).
    pub element: String,
    /// The Gaussian signal it reads.
    pub input: String,
    /// σ of that signal (machine units).
    pub input_sigma: f64,
    /// The equivalent gain N (machine units of output per machine unit of input).
    pub gain: f64,
    /// E[output] (machine units).
    pub mean: f64,
}

/// The statistical linearization of a patch for one input and its outputs.
pub struct StatLin {
    /// The cone of the outputs (the original elements).
    cone: Netlist,
    prog: Program,
    ws: Workspace,
    /// The equivalent linear model: the cone with each exit replaced by a
    /// summer of carriers, whose outputs are the requested outputs then the
    /// cores' read signals.
    model: LinearModel,
    n_out: usize,
    cores: Vec<Core>,
    /// Per core, per read: the carrier slot of −N (in the equivalent netlist).
    gain_carriers: Vec<Vec<Vec<usize>>>,
    /// Per core, per exit: the carrier slot of −bias.
    bias_carriers: Vec<Vec<usize>>,
    /// Model state k ↦ state index in `prog`.
    state_of: Vec<usize>,
    clocks: Vec<(usize, f64, f64)>,
    input_slot: usize,
    /// Output rows of the read signals in the model, per core.
    read_rows: Vec<Vec<usize>>,
}

impl StatLin {
    pub fn new(net: &Netlist, input: &str, outputs: &[String]) -> Result<StatLin, StatsError> {
        let input_id = net
            .find(input)
            .ok_or_else(|| StatsError::NotFound { name: input.into() })?;
        if !matches!(net.element(input_id).part, Part::Noise { .. }) {
            return Err(StatsError::InputNotNoise { name: input.into() });
        }
        let mut keep = vec![input_id];
        for o in outputs {
            keep.push(
                net.find(o)
                    .ok_or_else(|| StatsError::NotFound { name: o.clone() })?,
            );
        }
        let cone = net.upstream_of(&keep);
        let input_id = cone.find(input).expect("kept");
        let roles = roles(&cone, Some(input_id));
        let n = cone.elements.len();
        // Instantaneous readers of each element (states cut the graph).
        let mut readers: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (i, e) in cone.elements.iter().enumerate() {
            for s in e.part.sources() {
                readers[s.index()].push(i);
            }
        }
        let primary: Vec<bool> = roles.iter().map(|r| r.1).collect();
        let is_state = |i: usize| cone.elements[i].kind().is_state();
        // Elements reachable from a primary through no state, and those that reach one.
        let mut down = primary.clone();
        let mut stack: Vec<usize> = (0..n).filter(|&i| primary[i]).collect();
        while let Some(v) = stack.pop() {
            for &w in &readers[v] {
                if !is_state(w) && !down[w] {
                    down[w] = true;
                    stack.push(w);
                }
            }
        }
        let mut up = primary.clone();
        let mut stack: Vec<usize> = (0..n).filter(|&i| primary[i]).collect();
        while let Some(v) = stack.pop() {
            for s in cone.elements[v].part.sources() {
                let s = s.index();
                if !is_state(s) && !up[s] && roles[s].0 == Role::Nonlinear {
                    up[s] = true;
                    stack.push(s);
                }
            }
        }
        let in_core: Vec<bool> = (0..n).map(|i| primary[i] || (down[i] && up[i])).collect();
        // The white noise must not reach a nonlinear element through no integrator.
        for i in (0..n).filter(|&i| in_core[i]) {
            for s in cone.elements[i].part.sources() {
                if instant_path(&cone, s.index(), input_id.index()) {
                    return Err(StatsError::NoiseIntoNonlinear {
                        element: cone.elements[i].name.clone(),
                    });
                }
            }
        }
        // Connected components of the core elements.
        let mut comp = vec![usize::MAX; n];
        let mut cores = Vec::new();
        for start in (0..n).filter(|&i| in_core[i]) {
            if comp[start] != usize::MAX {
                continue;
            }
            let id = cores.len();
            let mut members = Vec::new();
            let mut stack = vec![start];
            comp[start] = id;
            while let Some(v) = stack.pop() {
                members.push(v);
                let nbrs: Vec<usize> = cone.elements[v]
                    .part
                    .sources()
                    .iter()
                    .map(|s| s.index())
                    .chain(readers[v].iter().copied())
                    .collect();
                for w in nbrs {
                    if in_core[w] && comp[w] == usize::MAX {
                        comp[w] = id;
                        stack.push(w);
                    }
                }
            }
            members.sort_unstable();
            let exits: Vec<usize> = members
                .iter()
                .copied()
                .filter(|&v| {
                    readers[v].iter().any(|&w| comp[w] != id)
                        || keep
                            .iter()
                            .any(|k| cone.find(&net.element(*k).name) == Some(ElementId(v as u32)))
                })
                .collect();
            let mut reads: Vec<usize> = Vec::new();
            let mut kink_list = Vec::new();
            let mut inner_kinks = false;
            for &v in &members {
                for s in cone.elements[v].part.sources() {
                    let s = s.index();
                    if comp[s] == id || roles[s].0 == Role::Clock {
                        continue;
                    }
                    if !reads.contains(&s) {
                        reads.push(s);
                    }
                }
                let k = kinks(&cone.elements[v].part);
                if !k.is_empty() {
                    let src = cone.elements[v].part.sources()[0].index();
                    match reads.iter().position(|&r| r == src) {
                        Some(j) if comp[src] != id => {
                            kink_list.extend(k.into_iter().map(|x| (j, x)));
                        }
                        _ => inner_kinks = true,
                    }
                }
            }
            cores.push(Core {
                exits,
                reads,
                kinks: kink_list,
                inner_kinks,
            });
        }
        // The equivalent netlist: each exit becomes Σ (carrier × read) + carrier.
        let mut eq = cone.clone();
        let mut gain_carriers = Vec::new();
        let mut bias_carriers = Vec::new();
        let carrier = |eq: &mut Netlist, name: String| -> usize {
            eq.elements.push(Element {
                name,
                scale: None,
                part: Part::Noise {
                    intensity: 0.0,
                    seed: 0,
                },
                provenance: Provenance::default(),
                loc: Default::default(),
                number: None,
            });
            eq.elements.len() - 1
        };
        for core in &cores {
            let mut gc = Vec::new();
            let mut bc = Vec::new();
            for &e in &core.exits {
                let name = cone.elements[e].name.clone();
                let mut inputs = Vec::new();
                let mut per_read = Vec::new();
                for &r in &core.reads {
                    let g = carrier(&mut eq, format!("{name}~N~{}", cone.elements[r].name));
                    eq.elements.push(Element {
                        name: format!("{name}~M~{}", cone.elements[r].name),
                        scale: None,
                        part: Part::Multiplier {
                            a: ElementId(g as u32),
                            b: ElementId(r as u32),
                        },
                        provenance: Provenance::default(),
                        loc: Default::default(),
                        number: None,
                    });
                    inputs.push(Input {
                        source: ElementId((eq.elements.len() - 1) as u32),
                        gain: 1.0,
                    });
                    per_read.push(g);
                }
                let b = carrier(&mut eq, format!("{name}~bias"));
                inputs.push(Input {
                    source: ElementId(b as u32),
                    gain: 1.0,
                });
                eq.elements[e].part = Part::Summer { inputs };
                gc.push(per_read);
                bc.push(b);
            }
            // gain_carriers is per core, per read, per exit: transpose.
            let reads = core.reads.len();
            let mut by_read = vec![Vec::new(); reads];
            for per_read in &gc {
                for (j, &g) in per_read.iter().enumerate() {
                    by_read[j].push(g);
                }
            }
            gain_carriers.push(by_read);
            bias_carriers.push(bc);
        }
        let mut model_outputs: Vec<String> = outputs.to_vec();
        let mut read_rows = Vec::new();
        for core in &cores {
            let mut rows = Vec::new();
            for &r in &core.reads {
                rows.push(model_outputs.len());
                model_outputs.push(cone.elements[r].name.clone());
            }
            read_rows.push(rows);
        }
        let model = LinearModel::new(&eq, input, &model_outputs)?;
        let prog = Program::compile(&cone).map_err(|e| StatsError::Generated(e.to_string()))?;
        // Program states are in element order with integrators and time bases;
        // the model's states index the equivalent netlist's program, which has
        // the same states in the same order (carriers and multipliers are not states).
        let state_of = model.states.clone();
        let mut clocks = Vec::new();
        for k in 0..prog.n_states() {
            if let StateKind::TimeBase { start, rate } = prog.state_kind(k) {
                clocks.push((k, start, rate));
            }
        }
        let ws = prog.new_workspace();
        Ok(StatLin {
            input_slot: input_id.index(),
            cone,
            prog,
            ws,
            model,
            n_out: outputs.len(),
            cores,
            gain_carriers,
            bias_carriers,
            state_of,
            clocks,
            read_rows,
        })
    }

    /// The number of states of the equivalent linear model.
    pub fn n(&self) -> usize {
        self.model.n()
    }

    /// The equivalent gains at machine time `t` for state mean `m` and
    /// covariance `p`, as carrier overrides of the equivalent model, and
    /// the gains as reported.
    fn gains(
        &mut self,
        t: f64,
        m: &DVector<f64>,
        p: &DMatrix<f64>,
        c: &DMatrix<f64>,
        y0: &DVector<f64>,
    ) -> Result<GainsAt, StatsError> {
        let mut over = Vec::new();
        let mut report = Vec::new();
        for ci in 0..self.cores.len() {
            let core = self.cores[ci].clone();
            let rows = self.read_rows[ci].clone();
            let g: Vec<DVector<f64>> = rows.iter().map(|&r| c.row(r).transpose()).collect();
            let mu: Vec<f64> = rows
                .iter()
                .zip(&g)
                .map(|(&r, gr)| gr.dot(m) + y0[r])
                .collect();
            // The first read is the root; every other read must be an affine
            // function of it (its gain row parallel), or the core is one
            // product of two Gaussian signals.
            let g0 = &g[0];
            let nn = g0.dot(g0);
            let parallel = g.iter().all(|gr| {
                let lam = if nn > 0.0 { gr.dot(g0) / nn } else { 0.0 };
                (gr - g0 * lam).norm() <= 1e-9 * gr.norm().max(1e-300)
            });
            let pg0 = p * g0;
            let s2 = g0.dot(&pg0);
            if parallel {
                let sigma = s2.max(0.0).sqrt();
                // Kinks of each read mapped to the root: read j = λ_j (r − μ₀) + μ_j.
                let lam: Vec<f64> = g
                    .iter()
                    .map(|gr| if nn > 0.0 { gr.dot(g0) / nn } else { 1.0 })
                    .collect();
                let kinks: Vec<f64> = core
                    .kinks
                    .iter()
                    .filter(|&&(j, _)| lam[j] != 0.0)
                    .map(|&(j, x)| mu[0] + (x - mu[j]) / lam[j])
                    .collect();
                if core.inner_kinks && sigma > 0.0 {
                    return Err(StatsError::UnsupportedNonlinearity {
                        element: self.cone.elements[core.exits[0]].name.clone(),
                        why: "a function generator reads the output of another nonlinear element, so its breakpoints in terms of the Gaussian input are unknown".into(),
                    });
                }
                for (k, &e) in core.exits.iter().enumerate() {
                    let (mean, gain) = {
                        let me = &mut *self;
                        let y = |rho: f64| -> f64 {
                            let dx = if s2 > 0.0 { (rho - mu[0]) / s2 } else { 0.0 };
                            let x = m + &pg0 * dx;
                            me.eval_original(t, &x, e)
                        };
                        gaussian_gain(y, mu[0], sigma, &kinks)
                    };
                    // exit ≈ mean + gain (r − μ₀), written on the root read only.
                    for (j, gslot) in self.gain_carriers[ci].iter().enumerate() {
                        let v = if j == 0 { -gain } else { 0.0 };
                        over.push((gslot[k], v));
                    }
                    over.push((self.bias_carriers[ci][k], -(mean - gain * mu[0])));
                    report.push(EquivalentGain {
                        element: self.cone.elements[e].name.clone(),
                        input: self.cone.elements[core.reads[0]].name.clone(),
                        input_sigma: sigma,
                        gain,
                        mean,
                    });
                }
            } else {
                // One multiplier of two Gaussian signals a, b: by Stein's lemma
                // E[ab] = μa μb + Cab and the gains are μb on a and μa on b.
                let single = core.exits.len() == 1
                    && core.reads.len() == 2
                    && matches!(
                        self.cone.elements[core.exits[0]].part,
                        Part::Multiplier { a, b }
                            if a.index() == core.reads[0] && b.index() == core.reads[1]
                                || a.index() == core.reads[1] && b.index() == core.reads[0]
                    );
                if !single {
                    return Err(StatsError::UnsupportedNonlinearity {
                        element: self.cone.elements[core.exits[0]].name.clone(),
                        why: format!(
                            "its nonlinear elements read independent signals ({}): statistical linearization here takes one Gaussian input per group of nonlinear elements, or one product of two",
                            core.reads
                                .iter()
                                .map(|&r| self.cone.elements[r].name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    });
                }
                let cab = g[0].dot(&(p * &g[1]));
                let mean = mu[0] * mu[1] + cab;
                let gains = [mu[1], mu[0]];
                for (j, gslot) in self.gain_carriers[ci].iter().enumerate() {
                    over.push((gslot[0], -gains[j]));
                }
                over.push((
                    self.bias_carriers[ci][0],
                    -(mean - gains[0] * mu[0] - gains[1] * mu[1]),
                ));
                for j in 0..2 {
                    report.push(EquivalentGain {
                        element: self.cone.elements[core.exits[0]].name.clone(),
                        input: self.cone.elements[core.reads[j]].name.clone(),
                        input_sigma: g[j].dot(&(p * &g[j])).max(0.0).sqrt(),
                        gain: gains[j],
                        mean,
                    });
                }
            }
        }
        Ok((over, report))
    }

    /// The value of element `slot` of the original cone at model state `x`.
    fn eval_original(&mut self, t: f64, x: &DVector<f64>, slot: usize) -> f64 {
        let mut y = vec![0.0; self.prog.n_states()];
        for (k, &s) in self.state_of.iter().enumerate() {
            y[s] = x[k];
        }
        for &(k, start, rate) in &self.clocks {
            y[k] = start + rate * t;
        }
        for (i, e) in self.cone.elements.iter().enumerate() {
            if matches!(e.part, Part::Noise { .. }) {
                self.ws.values[i] = 0.0;
            }
        }
        let _ = self.input_slot;
        match self.prog.eval(&mut self.ws, &y) {
            Ok(()) => self.ws.values[slot],
            Err(_) => f64::NAN,
        }
    }

    /// dm/dt, dP/dt of the equivalent system at (t, m, P).
    #[allow(clippy::type_complexity)]
    fn deriv(
        &mut self,
        t: f64,
        q: f64,
        m: &DVector<f64>,
        p: &DMatrix<f64>,
    ) -> Result<(DVector<f64>, DMatrix<f64>, Vec<EquivalentGain>), StatsError> {
        // The read signals' rows do not depend on the carriers (they are
        // upstream of the cores), so one evaluation gives them.
        let (_, _, c, _, _, y0) = self.model.at_affine(t, &[])?;
        let (over, report) = self.gains(t, m, p, &c, &y0)?;
        let (a, b, _, _, f0, _) = self.model.at_affine(t, &over)?;
        let ap = &a * p;
        Ok((
            &a * m + f0,
            &ap + ap.transpose() + (&b * b.transpose()) * q,
            report,
        ))
    }

    /// Integrates (m, P) from rest at 0 to each machine time of `times`
    /// (ascending) with RK4 steps of at most `dt`; at each time the outputs'
    /// mean squares E[y²] = (C m + y₀)² + C P Cᵀ (machine units²) and the
    /// equivalent gains there.
    pub fn along(&mut self, q: f64, times: &[f64], dt: f64) -> Result<Vec<MomentsAt>, StatsError> {
        let n = self.n();
        let mut m = DVector::<f64>::zeros(n);
        let mut p = DMatrix::<f64>::zeros(n, n);
        let mut t0 = 0.0;
        let mut rows = Vec::with_capacity(times.len());
        for &t1 in times {
            let span = (t1 - t0).max(0.0);
            let steps = (span / dt - 1e-9).ceil().max(1.0) as usize;
            let h = span / steps as f64;
            if span > 0.0 {
                for k in 0..steps {
                    let t = t0 + k as f64 * h;
                    let (dm1, dp1, _) = self.deriv(t, q, &m, &p)?;
                    let (dm2, dp2, _) = self.deriv(
                        t + h / 2.0,
                        q,
                        &(&m + &dm1 * (h / 2.0)),
                        &(&p + &dp1 * (h / 2.0)),
                    )?;
                    let (dm3, dp3, _) = self.deriv(
                        t + h / 2.0,
                        q,
                        &(&m + &dm2 * (h / 2.0)),
                        &(&p + &dp2 * (h / 2.0)),
                    )?;
                    let (dm4, dp4, _) = self.deriv(t + h, q, &(&m + &dm3 * h), &(&p + &dp3 * h))?;
                    m += (dm1 + dm2 * 2.0 + dm3 * 2.0 + dm4) * (h / 6.0);
                    p += (dp1 + dp2 * 2.0 + dp3 * 2.0 + dp4) * (h / 6.0);
                }
                t0 = t1;
            }
            let (_, _, c0, _, _, y00) = self.model.at_affine(t1, &[])?;
            let (over, report) = self.gains(t1, &m, &p, &c0, &y00)?;
            let (_, _, c, d, _, y0) = self.model.at_affine(t1, &over)?;
            for r in 0..self.n_out {
                if d[r].abs() > 1e-12 {
                    return Err(StatsError::DirectFeedthrough { output: r, d: d[r] });
                }
            }
            let ms = (0..self.n_out)
                .map(|r| {
                    let mean = (c.row(r) * &m)[(0, 0)] + y0[r];
                    mean * mean + (c.row(r) * &p * c.row(r).transpose())[(0, 0)]
                })
                .collect();
            rows.push((ms, report));
        }
        Ok(rows)
    }
}

/// True when `from`'s value depends on `to`'s through no state.
fn instant_path(net: &Netlist, from: usize, to: usize) -> bool {
    let mut seen = vec![false; net.elements.len()];
    let mut stack = vec![from];
    while let Some(v) = stack.pop() {
        if v == to {
            return true;
        }
        if std::mem::replace(&mut seen[v], true) || net.elements[v].kind().is_state() {
            continue;
        }
        stack.extend(net.elements[v].part.sources().iter().map(|s| s.index()));
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use anacomp_netlist::{validate, ValidateOptions};
    use std::f64::consts::PI;

    fn net(text: &str) -> Netlist {
        let p = anacomp_patch::load_str("t.yaml", text).unwrap();
        validate(&p, ValidateOptions::default()).unwrap().0
    }

    /// Φ, for the closed forms (Abramowitz–Stegun 7.1.26 is too coarse: erfc by its series).
    fn phi_cdf(z: f64) -> f64 {
        // ∫ by the rule itself would be circular; use the complementary error
        // function's continued fraction for |z| > 2 and the Taylor series inside.
        let x = z / 2f64.sqrt();
        let erf = if x.abs() < 2.5 {
            let mut sum = x;
            let mut term = x;
            for n in 1..200 {
                term *= -x * x / n as f64;
                sum += term / (2 * n + 1) as f64;
            }
            2.0 / PI.sqrt() * sum
        } else {
            let mut f = 0.0;
            for k in (1..200).rev() {
                f = k as f64 / 2.0 / (x.abs() + f);
            }
            let erfc = (-x * x).exp() / PI.sqrt() / (x.abs() + f);
            (1.0 - erfc) * x.signum()
        };
        0.5 * (1.0 + erf)
    }

    /// The rule for α|α| against its closed form: E[α·α|α|]/E[α²] =
    /// 2√(2/π) σ for zero-mean Gaussian α, and E[2|α|] about a mean μ.
    #[test]
    fn gain_of_alpha_abs_alpha_is_the_closed_form() {
        for sigma in [1e-3, 0.0139, 0.3, 2.0] {
            let (mean, gain) = gaussian_gain(|r| r * r.abs(), 0.0, sigma, &[0.0]);
            let want = 2.0 * (2.0 / PI).sqrt() * sigma;
            println!(
                "σ {sigma}: N = {gain:.15e}, 2√(2/π)σ = {want:.15e}, relative error {:.1e}",
                (gain - want).abs() / want
            );
            assert!(
                (gain - want).abs() < 1e-6 * want,
                "σ {sigma}: gain {gain} against {want} (tol 1e-6 relative)"
            );
            assert!(mean.abs() < 1e-12 * sigma * sigma, "σ {sigma}: mean {mean}");
        }
        for (mu, sigma) in [(0.5, 1.0), (-0.02, 0.01), (3.0, 0.5)] {
            let (_, gain) = gaussian_gain(|r| r * r.abs(), mu, sigma, &[0.0]);
            let z = mu / sigma;
            // E|r| = σ√(2/π) e^{−z²/2} + μ (1 − 2Φ(−z)).
            let e_abs =
                sigma * (2.0 / PI).sqrt() * (-0.5 * z * z).exp() + mu * (1.0 - 2.0 * phi_cdf(-z));
            assert!(
                (gain - 2.0 * e_abs).abs() < 1e-6 * 2.0 * e_abs,
                "μ {mu} σ {sigma}: {gain} against {}",
                2.0 * e_abs
            );
        }
        // A saturation (a limiter as a function table): N = P(|r| < 1).
        let sat = |r: f64| r.clamp(-1.0, 1.0);
        let (_, gain) = gaussian_gain(sat, 0.0, 0.7, &[-1.0, 1.0]);
        let want = 2.0 * phi_cdf(1.0 / 0.7) - 1.0;
        assert!(
            (gain - want).abs() < 1e-9,
            "saturation: {gain} against {want}"
        );
        // A relay (a jump): N = 2 φ(0)/σ = √(2/π)/σ, found through the jump by Stein's form.
        let (_, gain) = gaussian_gain(f64::signum, 0.0, 0.5, &[0.0]);
        let want = (2.0 / PI).sqrt() / 0.5;
        assert!((gain - want).abs() < 1e-9, "relay: {gain} against {want}");
        // σ = 0: the slope at the mean (0 for α|α| at rest).
        assert!(gaussian_gain(|r| r * r.abs(), 0.0, 0.0, &[0.0]).1.abs() < 1e-6);
    }

    /// dX/dt = −a X − k X|X| + U: |X| from a function generator, X|X| from a
    /// multiplier, as the cross-flow patch makes α|α|.
    const CUBIC: &str = "title: t\nmachine: { preset: er1193 }\nelements:\n  - {id: U, kind: noise, intensity: 0.04, seed: 1}\n  - {id: X, kind: integrator, inputs: [{from: PA}, {from: PK}, {from: PU}], max: 2, units: m}\n  - {id: PA, kind: pot, setting: 0.5, input: X}\n  - {id: ABS, kind: function, input: X, table: [[-5, 5], [0, 0], [5, 5]]}\n  - {id: M, kind: multiplier, inputs: [{from: X}, {from: ABS}]}\n  - {id: PK, kind: pot, setting: 0.8, input: M}\n  - {id: PU, kind: pot, setting: 1.0, input: U}\nrecorder:\n  channels: [{signal: X}]\n";

    /// The estimator reaches Booton's stationary fixed point, which plain
    /// iteration of σ ↦ gain ↦ Lyapunov ↦ σ also reaches; its reported gain is
    /// the closed form 2√(2/π) σ of the multiplier's input.
    #[test]
    fn reaches_bootons_fixed_point_and_reports_the_closed_form_gain() {
        let n = net(CUBIC);
        let mut sl = StatLin::new(&n, "U", &["X".into()]).unwrap();
        let rows = sl.along(0.04, &[2.0, 40.0], 0.005).unwrap();
        let (ms, gains) = &rows[1];
        assert_eq!(gains.len(), 1);
        let g = &gains[0];
        assert_eq!((g.element.as_str(), g.input.as_str()), ("M", "X"));
        let want = 2.0 * (2.0 / PI).sqrt() * g.input_sigma;
        println!(
            "patch: N = {:.15e}, 2√(2/π)σ = {want:.15e}, relative error {:.1e}",
            g.gain,
            (g.gain - want).abs() / want
        );
        assert!(
            (g.gain - want).abs() < 1e-6 * want,
            "gain {} against 2√(2/π)σ = {want}",
            g.gain
        );
        assert!((g.input_sigma * g.input_sigma - ms[0]).abs() < 1e-12);
        // Booton's iteration on the stationary scalar problem: σ² = q / (2 (a + k N(σ))).
        let (a, k, q) = (0.5, 0.8, 0.04);
        let mut s2: f64 = q / (2.0 * a);
        for _ in 0..200 {
            let nn = 2.0 * (2.0 / PI).sqrt() * s2.sqrt();
            s2 = 0.5 * s2 + 0.5 * q / (2.0 * (a + k * nn));
        }
        assert!(
            (ms[0] - s2).abs() < 1e-6 * s2,
            "stationary σ² {} against Booton's fixed point {s2}",
            ms[0]
        );
        // Below the linear answer q/2a, and the gain at 2 s (still growing σ) smaller.
        assert!(ms[0] < q / (2.0 * a));
        assert!(rows[0].1[0].gain < g.gain);
    }

    #[test]
    fn refuses_what_it_cannot_linearize() {
        // White noise straight into a nonlinear element.
        let text = CUBIC.replace(
            "{id: ABS, kind: function, input: X,",
            "{id: ABS, kind: function, input: PU,",
        );
        let e = StatLin::new(&net(&text), "U", &["X".into()])
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("ABS") && e.contains("through no integrator"),
            "{e}"
        );
        // A product of two independent signals is taken (Stein: mean = covariance, no gain) ...
        let two = "title: t\nmachine: { preset: er1193 }\nelements:\n  - {id: U, kind: noise, intensity: 0.04, seed: 1}\n  - {id: X, kind: integrator, inputs: [{from: PA}, {from: PU}]}\n  - {id: Y, kind: integrator, inputs: [{from: PB}, {from: X}]}\n  - {id: PA, kind: pot, setting: 0.5, input: X}\n  - {id: PB, kind: pot, setting: 0.3, input: Y}\n  - {id: PU, kind: pot, setting: 1.0, input: U}\n  - {id: M, kind: multiplier, inputs: [{from: X}, {from: Y}]}\n  - {id: Z, kind: integrator, inputs: [{from: M}, {from: PZ}]}\n  - {id: PZ, kind: pot, setting: 0.9, input: Z}\nrecorder:\n  channels: [{signal: Z}]\n";
        let mut sl = StatLin::new(&net(two), "U", &["Z".into()]).unwrap();
        let rows = sl.along(0.04, &[5.0], 0.01).unwrap();
        assert_eq!(rows[0].1.len(), 2);
        assert!(rows[0]
            .1
            .iter()
            .all(|g| g.gain.abs() < 1e-12 && g.mean != 0.0));
        // ... but a function of their product is two-dimensional: refused.
        let two_d = two.replace("  - {id: Z, kind: integrator, inputs: [{from: M}, {from: PZ}]}", "  - {id: F, kind: function, input: M, table: [[-1, -1], [0, 0], [1, 1]]}\n  - {id: Z, kind: integrator, inputs: [{from: F}, {from: PZ}]}");
        let mut sl = StatLin::new(&net(&two_d), "U", &["Z".into()]).unwrap();
        let e = sl.along(0.04, &[1.0], 0.01).err().unwrap().to_string();
        assert!(
            e.contains("independent signals") && e.contains('X') && e.contains('Y'),
            "{e}"
        );
        // A linear patch has no cores: the estimator is the Lyapunov equation.
        let lin = "title: t\nmachine: { preset: er1193 }\nelements:\n  - {id: U, kind: noise, intensity: 1, seed: 1}\n  - {id: X, kind: integrator, inputs: [{from: PA}, {from: PB}]}\n  - {id: PA, kind: pot, setting: 0.5, input: X}\n  - {id: PB, kind: pot, setting: 0.8, input: U}\nrecorder:\n  channels: [{signal: X}]\n";
        let mut sl = StatLin::new(&net(lin), "U", &["X".into()]).unwrap();
        let ms = sl.along(1.0, &[6.0], 0.001).unwrap()[0].0[0];
        let want = 0.64 * (1.0 - (-6.0f64).exp());
        assert!((ms - want).abs() < 1e-9, "{ms} against {want}");
    }
}
