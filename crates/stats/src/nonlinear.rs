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
            (Role::Linear | Role::Nonlinear, Role::Linear | Role::Nonlinear) => {
                (Role::Nonlinear, true)
            }
        },
        Part::Function { input, .. } => match of(*input) {
            Role::Clock => (Role::Clock, false),
            Role::Linear | Role::Nonlinear => (Role::Nonlinear, true),
        },
        // A comparator or limiter of a signal is nonlinear
        // ([`Part::characteristic`] gives its levels, band and clamp).
        Part::Comparator { inputs, .. } | Part::Limiter { inputs, .. } => {
            match inputs.iter().map(|i| of(i.source)).max() {
                None | Some(Role::Clock) => (Role::Clock, false),
                Some(_) => (Role::Nonlinear, true),
            }
        }
        // Relay contacts moved by time alone select one signal or the other
        // at known instants: a time-varying linear element. Moved by a
        // signal, they are nonlinear.
        Part::Switch { control, a, b } => match of(*control) {
            Role::Clock => (of(*a).max(of(*b)), false),
            Role::Linear | Role::Nonlinear => (Role::Nonlinear, true),
        },
        // A held value is a past value of its input: even under a clock it
        // is no function of the present state (the estimator refuses it).
        Part::TrackHold { input, control } => match of(*input).max(of(*control)) {
            Role::Clock => (Role::Clock, false),
            Role::Linear | Role::Nonlinear => (Role::Nonlinear, true),
        },
        // Only the noise under study is a signal; the others are held at zero.
        Part::Noise { .. } => (if is_input { Role::Linear } else { Role::Clock }, false),
        Part::Reference { .. } | Part::TimeBase { .. } => (Role::Clock, false),
    }
}

/// Where a primary nonlinear element's output is not smooth, as values of
/// its [`argument`]: the quadrature splits there.
pub fn kinks(kind: &Part) -> Vec<f64> {
    match kind {
        Part::Function { table, .. } => table.iter().map(|p| p.0).collect(),
        Part::Multiplier { .. } => Vec::new(),
        // The jump of a comparator is at a zero of its input sum (a band is
        // refused before any gain is taken: it has memory).
        Part::Comparator { .. } => vec![0.0],
        // A limiter's corners, on its unclamped output.
        Part::Limiter { lo, hi, .. } => vec![*lo, *hi],
        // Their jumps are their comparator's, which is in the same core.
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

/// The combination Σ cᵢ·xᵢ of its inputs that an element with [`kinks`]
/// is a function of: a function generator's input, a comparator's input
/// sum, a limiter's unclamped (inverted) output. None for the others.
pub fn argument(kind: &Part) -> Option<Vec<(ElementId, f64)>> {
    match kind {
        Part::Function { input, .. } => Some(vec![(*input, 1.0)]),
        Part::Comparator { inputs, .. } => {
            Some(inputs.iter().map(|i| (i.source, i.gain)).collect())
        }
        Part::Limiter { inputs, .. } => Some(inputs.iter().map(|i| (i.source, -i.gain)).collect()),
        Part::Multiplier { .. }
        | Part::Switch { .. }
        | Part::TrackHold { .. }
        | Part::Summer { .. }
        | Part::Inverter { .. }
        | Part::Pot { .. }
        | Part::Integrator { .. }
        | Part::Noise { .. }
        | Part::Reference { .. }
        | Part::TimeBase { .. } => None,
    }
}

/// Why a primary nonlinear element is nonlinear, for a linear estimator's refusal.
fn why_nonlinear(kind: &Part) -> &'static str {
    match kind {
        Part::Function { .. } => "a function generator of a signal",
        Part::Multiplier { .. } => "a product of two signals",
        Part::Comparator { .. } => "a comparator of a signal (a relay)",
        Part::Limiter { .. } => "a limiter of a signal (a saturation)",
        Part::Switch { .. } => "a switch moved by a comparator of a signal",
        Part::TrackHold { .. } => "a track-and-hold of a signal (it has memory)",
        Part::Summer { .. }
        | Part::Inverter { .. }
        | Part::Pot { .. }
        | Part::Integrator { .. }
        | Part::Noise { .. }
        | Part::Reference { .. }
        | Part::TimeBase { .. } => "a linear element (never primary)",
    }
}

/// Why a primary nonlinear element has no equivalent gain of the present
/// Gaussian state (None: it has one).
fn why_no_gain(kind: &Part) -> Option<&'static str> {
    match kind {
        Part::Comparator { hysteresis, .. } if *hysteresis > 0.0 => Some(
            "a comparator with a hysteresis band has memory: inside the band its output is the level it last had, which depends on the path of its input and not on its present value, so there is no equivalent gain of the present Gaussian value (the random-input describing function of a hysteretic relay needs the joint law of the input and its rate); set `hysteresis: 0` to linearize the ideal relay, or use --method monte-carlo",
        ),
        Part::TrackHold { .. } => Some(
            "a track-and-hold has memory: while holding, its output is its input at the instant its comparator last fell, a random past value and no function of the present Gaussian state; use --method monte-carlo",
        ),
        Part::Comparator { .. }
        | Part::Function { .. }
        | Part::Multiplier { .. }
        | Part::Limiter { .. }
        | Part::Switch { .. }
        | Part::Summer { .. }
        | Part::Inverter { .. }
        | Part::Pot { .. }
        | Part::Integrator { .. }
        | Part::Noise { .. }
        | Part::Reference { .. }
        | Part::TimeBase { .. } => None,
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
    // The elements upstream of the outputs and the input (what
    // `Netlist::upstream_of` keeps, in the same order), without building
    // that netlist: an element's role depends only on its sources', and the
    // upstream set holds every source of its members, so the roles over the
    // whole board are the cone's own on it.
    let mut needed = vec![false; net.elements.len()];
    let mut stack: Vec<ElementId> = outputs.to_vec();
    stack.push(input);
    while let Some(id) = stack.pop() {
        if std::mem::replace(&mut needed[id.index()], true) {
            continue;
        }
        let part = &net.elements[id.index()].part;
        stack.extend(part.sources());
        stack.extend(part.ic_source());
    }
    let roles = roles(net, Some(input));
    net.elements
        .iter()
        .zip(&roles)
        .zip(&needed)
        .find_map(|((e, &(_, primary)), &kept)| {
            (kept && primary).then(|| (e.name.clone(), why_nonlinear(&e.part)))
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
/// right slopes at a kink) and the mean the mean of the two sides.
pub fn gaussian_gain(
    mut y: impl FnMut(f64) -> f64,
    mu: f64,
    sigma: f64,
    kinks: &[f64],
) -> (f64, f64) {
    // A NaN σ falls here too: the slope at the mean.
    // The mean is taken symmetrically too: at a jump (a relay at rest) it
    // is the limit of E[y] as σ → 0, not the level the jump's point has.
    if sigma.is_nan() || sigma <= 1e-12 * (1.0 + mu.abs()) {
        let h = 1e-7 * (1.0 + mu.abs());
        let (up, down) = (y(mu + h), y(mu - h));
        return ((up + down) / 2.0, (up - down) / (2.0 * h));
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

/// The standard normal distribution function Φ(z): erf by its Taylor
/// series inside |z| < 2.5√2, erfc by its continued fraction outside
/// (about 1e-14 absolute).
pub fn normal_cdf(z: f64) -> f64 {
    use std::f64::consts::PI;
    let x = z / 2f64.sqrt();
    if x.abs() < 2.5 {
        let mut sum = x;
        let mut term = x;
        for n in 1..200 {
            term *= -x * x / n as f64;
            sum += term / (2 * n + 1) as f64;
        }
        0.5 * (1.0 + 2.0 / PI.sqrt() * sum)
    } else {
        let mut f = 0.0;
        for k in (1..200).rev() {
            f = k as f64 / 2.0 / (x.abs() + f);
        }
        let erfc = (-x * x).exp() / PI.sqrt() / (x.abs() + f);
        if x > 0.0 {
            1.0 - erfc / 2.0
        } else {
            erfc / 2.0
        }
    }
}

/// The equivalent of a switch y = a while σ_c ≥ 0, b while σ_c < 0, moved
/// by a comparator of σ_c, with (a, b, σ_c) jointly Gaussian, and of that
/// comparator's relay output 2H(σ_c) − 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchGain {
    /// E[y].
    pub mean: f64,
    /// The gains E[∂y/∂a] = Φ(z), E[∂y/∂b] = 1 − Φ(z) and
    /// E[∂y/∂σ_c] = φ(z)/σ_c · E[a − b | σ_c = 0], z = μ_c/σ_c.
    pub on_a: f64,
    pub on_b: f64,
    pub on_c: f64,
    /// The comparator's E[out] = 2Φ(z) − 1 and gain 2φ(z)/σ_c.
    pub relay_mean: f64,
    pub relay_gain: f64,
}

/// [`SwitchGain`] from the means, σ_c and the covariances C(a, σ_c),
/// C(b, σ_c). By Stein's lemma for a Gaussian vector the gains are the
/// mean gradient; with d = a − b regressed on σ_c,
/// E[y] = μ_b + μ_d Φ(z) + C(d, σ_c) φ(z)/σ_c. With σ_c = 0 the switch is
/// where the mean puts it (half-way at a mean of zero) and has no gain on σ_c.
pub fn switch_gain(mu_a: f64, mu_b: f64, mu_c: f64, s_c: f64, c_ac: f64, c_bc: f64) -> SwitchGain {
    let (mu_d, c_dc) = (mu_a - mu_b, c_ac - c_bc);
    if s_c.is_nan() || s_c <= 1e-12 * (1.0 + mu_c.abs()) {
        let h = if mu_c > 0.0 {
            1.0
        } else if mu_c < 0.0 {
            0.0
        } else {
            0.5
        };
        return SwitchGain {
            mean: mu_b + mu_d * h,
            on_a: h,
            on_b: 1.0 - h,
            on_c: 0.0,
            relay_mean: 2.0 * h - 1.0,
            relay_gain: 0.0,
        };
    }
    let z = mu_c / s_c;
    let cdf = normal_cdf(z);
    let pdf = (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
    SwitchGain {
        mean: mu_b + mu_d * cdf + c_dc / s_c * pdf,
        on_a: cdf,
        on_b: 1.0 - cdf,
        on_c: pdf / s_c * (mu_d - c_dc * mu_c / (s_c * s_c)),
        relay_mean: 2.0 * cdf - 1.0,
        relay_gain: 2.0 * pdf / s_c,
    }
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
    /// Every element of the core.
    members: Vec<usize>,
    /// Elements with [`kinks`] whose [`argument`] reads only signals outside
    /// the core (so it is affine in them).
    kinked: Vec<usize>,
    /// An element with kinks reads one inside the core (kinks unknown in r).
    inner_kinks: bool,
}

/// The equivalent model's overrides (carrier slot, value) and the gains as
/// reported, at one instant.
type GainsAt = (Vec<(usize, f64)>, Vec<EquivalentGain>);

/// The outputs' mean squares and the gains at one observation time.
type MomentsAt = (Vec<f64>, Vec<EquivalentGain>);

/// A core's equivalent at an instant: per exit, the gain on each read and
/// E[exit]; and per exit what is reported, (input, its σ, gain) rows.
struct CoreLinear {
    exits: Vec<(Vec<f64>, f64)>,
    reported: Vec<Vec<(String, f64, f64)>>,
}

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
            let mut kinked = Vec::new();
            let mut inner_kinks = false;
            for &v in &members {
                if let Some(why) = why_no_gain(&cone.elements[v].part) {
                    return Err(StatsError::UnsupportedNonlinearity {
                        element: cone.elements[v].name.clone(),
                        why: why.into(),
                    });
                }
                for s in cone.elements[v].part.sources() {
                    let s = s.index();
                    if comp[s] == id || roles[s].0 == Role::Clock {
                        continue;
                    }
                    if !reads.contains(&s) {
                        reads.push(s);
                    }
                }
                let part = &cone.elements[v].part;
                if !kinks(part).is_empty() {
                    let args = argument(part).unwrap_or_default();
                    if args.iter().any(|(s, _)| comp[s.index()] == id) {
                        inner_kinks = true;
                    } else {
                        kinked.push(v);
                    }
                }
            }
            cores.push(Core {
                exits,
                reads,
                members,
                kinked,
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
            let g: Vec<DVector<f64>> = self.read_rows[ci]
                .iter()
                .map(|&r| c.row(r).transpose())
                .collect();
            let mu: Vec<f64> = self.read_rows[ci]
                .iter()
                .zip(&g)
                .map(|(&r, gr)| gr.dot(m) + y0[r])
                .collect();
            let lin = self.linearize_core(t, m, p, &core, &g, &mu)?;
            for (k, &e) in core.exits.iter().enumerate() {
                let (gains, mean) = &lin.exits[k];
                for (j, gslot) in self.gain_carriers[ci].iter().enumerate() {
                    over.push((gslot[k], -gains[j]));
                }
                let affine: f64 = gains.iter().zip(&mu).map(|(n, m)| n * m).sum();
                over.push((self.bias_carriers[ci][k], -(mean - affine)));
                for (input, input_sigma, gain) in &lin.reported[k] {
                    report.push(EquivalentGain {
                        element: self.cone.elements[e].name.clone(),
                        input: input.clone(),
                        input_sigma: *input_sigma,
                        gain: *gain,
                        mean: *mean,
                    });
                }
            }
        }
        Ok((over, report))
    }

    /// One core's equivalent at an instant. Its shape decides the rule:
    ///
    /// - every read an affine function of the first (one Gaussian signal):
    ///   quadrature along it;
    /// - one comparator or limiter of several signals: quadrature along its
    ///   input sum, which is one Gaussian signal;
    /// - a switch and the comparator moving it: the closed form [`switch_gain`];
    /// - one product of two Gaussian signals: Stein's lemma.
    fn linearize_core(
        &mut self,
        t: f64,
        m: &DVector<f64>,
        p: &DMatrix<f64>,
        core: &Core,
        g: &[DVector<f64>],
        mu: &[f64],
    ) -> Result<CoreLinear, StatsError> {
        let nr = core.reads.len();
        let name = |me: &Self, i: usize| me.cone.elements[i].name.clone();
        // Every other read an affine function of the first: its gain row parallel.
        let g0 = &g[0];
        let nn = g0.dot(g0);
        let parallel = g.iter().all(|gr| {
            let lam = if nn > 0.0 { gr.dot(g0) / nn } else { 0.0 };
            (gr - g0 * lam).norm() <= 1e-9 * gr.norm().max(1e-300)
        });
        if parallel {
            let along = self.along_line(t, m, p, core, g0, mu[0])?;
            let sigma = along.0;
            let root = name(self, core.reads[0]);
            return Ok(CoreLinear {
                exits: along
                    .1
                    .iter()
                    .map(|&(mean, gain)| {
                        let mut gains = vec![0.0; nr];
                        gains[0] = gain;
                        (gains, mean)
                    })
                    .collect(),
                reported: along
                    .1
                    .iter()
                    .map(|&(_, gain)| vec![(root.clone(), sigma, gain)])
                    .collect(),
            });
        }
        // A single comparator or limiter of several signals.
        if let [e] = core.members[..] {
            if let (Part::Comparator { .. } | Part::Limiter { .. }, Some(args)) = (
                &self.cone.elements[e].part,
                argument(&self.cone.elements[e].part),
            ) {
                let coef = self.coefficients(core, &args);
                let h = g
                    .iter()
                    .zip(&coef)
                    .fold(DVector::zeros(m.len()), |acc, (gr, c)| acc + gr * *c);
                self.eval_at(t, m)?;
                let mu_r = self.argument_value(&args);
                let (sigma, exits) = self.along_line(t, m, p, core, &h, mu_r)?;
                let (mean, gain) = exits[0];
                let names: Vec<String> = core.reads.iter().map(|&r| name(self, r)).collect();
                return Ok(CoreLinear {
                    exits: vec![(coef.iter().map(|c| gain * c).collect(), mean)],
                    reported: vec![vec![(
                        format!("input sum of {}", names.join(", ")),
                        sigma,
                        gain,
                    )]],
                });
            }
        }
        // A switch moved by a comparator, both reading Gaussian signals.
        if let Some((sw, cmp, a, b)) = self.switch_pair(core) {
            let Some(cargs) = argument(&self.cone.elements[cmp].part) else {
                unreachable!("a comparator has an input sum")
            };
            let cc = self.coefficients(core, &cargs);
            let row = |src: usize| -> DVector<f64> {
                match core.reads.iter().position(|&r| r == src) {
                    Some(j) => g[j].clone(),
                    None => DVector::zeros(m.len()),
                }
            };
            let (ga, gb) = (row(a), row(b));
            let gc = g
                .iter()
                .zip(&cc)
                .fold(DVector::zeros(m.len()), |acc, (gr, c)| acc + gr * *c);
            self.eval_at(t, m)?;
            let (mu_a, mu_b) = (self.ws.values[a], self.ws.values[b]);
            let mu_c = self.argument_value(&cargs);
            let pc = p * &gc;
            let s_c = gc.dot(&pc).max(0.0).sqrt();
            let rule = switch_gain(mu_a, mu_b, mu_c, s_c, ga.dot(&pc), gb.dot(&pc));
            let mut exits = Vec::new();
            let mut reported = Vec::new();
            for &e in &core.exits {
                let mut gains = vec![0.0; nr];
                let (mean, on_c) = if e == sw {
                    for (j, &r) in core.reads.iter().enumerate() {
                        if r == a {
                            gains[j] += rule.on_a;
                        }
                        if r == b {
                            gains[j] += rule.on_b;
                        }
                    }
                    (rule.mean, rule.on_c)
                } else {
                    (rule.relay_mean, rule.relay_gain)
                };
                for (j, c) in cc.iter().enumerate() {
                    gains[j] += on_c * c;
                }
                reported.push(
                    core.reads
                        .iter()
                        .enumerate()
                        .map(|(j, &r)| {
                            (
                                name(self, r),
                                g[j].dot(&(p * &g[j])).max(0.0).sqrt(),
                                gains[j],
                            )
                        })
                        .collect(),
                );
                exits.push((gains, mean));
            }
            return Ok(CoreLinear { exits, reported });
        }
        // One multiplier of two Gaussian signals a, b: by Stein's lemma
        // E[ab] = μa μb + Cab and the gains are μb on a and μa on b.
        let single = core.exits.len() == 1
            && nr == 2
            && matches!(
                self.cone.elements[core.exits[0]].part,
                Part::Multiplier { a, b }
                    if a.index() == core.reads[0] && b.index() == core.reads[1]
                        || a.index() == core.reads[1] && b.index() == core.reads[0]
            );
        if !single {
            return Err(StatsError::UnsupportedNonlinearity {
                element: name(self, core.exits[0]),
                why: format!(
                    "its nonlinear elements read independent signals ({}): statistical linearization here takes one Gaussian input per group of nonlinear elements, one comparator or limiter of a sum of signals, one switch with its comparator, or one product of two",
                    core.reads
                        .iter()
                        .map(|&r| name(self, r))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            });
        }
        let cab = g[0].dot(&(p * &g[1]));
        let mean = mu[0] * mu[1] + cab;
        let gains = vec![mu[1], mu[0]];
        let reported = (0..2)
            .map(|j| {
                (
                    name(self, core.reads[j]),
                    g[j].dot(&(p * &g[j])).max(0.0).sqrt(),
                    gains[j],
                )
            })
            .collect();
        Ok(CoreLinear {
            exits: vec![(gains, mean)],
            reported: vec![reported],
        })
    }

    /// Each read's coefficient in a combination of signals (clocks, which
    /// are no reads, only shift its mean).
    fn coefficients(&self, core: &Core, args: &[(ElementId, f64)]) -> Vec<f64> {
        let mut coef = vec![0.0; core.reads.len()];
        for &(s, c) in args {
            if let Some(j) = core.reads.iter().position(|&r| r == s.index()) {
                coef[j] += c;
            }
        }
        coef
    }

    /// A core that is one switch and the comparator moving it, the switch's
    /// two signals read from outside the core: (switch, comparator, a, b).
    fn switch_pair(&self, core: &Core) -> Option<(usize, usize, usize, usize)> {
        let [x, y] = core.members[..] else {
            return None;
        };
        [(x, y), (y, x)].into_iter().find_map(|(sw, cmp)| {
            let Part::Switch { control, a, b } = self.cone.elements[sw].part else {
                return None;
            };
            let driven = control.index() == cmp
                && matches!(self.cone.elements[cmp].part, Part::Comparator { .. })
                && a.index() != cmp
                && b.index() != cmp;
            driven.then_some((sw, cmp, a.index(), b.index()))
        })
    }

    /// The value of a combination of signals from the last evaluation.
    fn argument_value(&self, args: &[(ElementId, f64)]) -> f64 {
        args.iter()
            .map(|&(s, c)| c * self.ws.values[s.index()])
            .sum()
    }

    /// Quadrature of a core's exits along one Gaussian signal ρ of gain row
    /// `h` and mean `mu_r`: the state is its conditional mean given ρ, and
    /// the quadrature splits at each kinked element's kinks mapped onto ρ
    /// (its argument is affine in ρ there). Returns σ_ρ and (E[y], N) per exit.
    fn along_line(
        &mut self,
        t: f64,
        m: &DVector<f64>,
        p: &DMatrix<f64>,
        core: &Core,
        h: &DVector<f64>,
        mu_r: f64,
    ) -> Result<(f64, Vec<(f64, f64)>), StatsError> {
        let ph = p * h;
        let s2 = h.dot(&ph);
        let sigma = s2.max(0.0).sqrt();
        let x_at = |rho: f64| -> DVector<f64> {
            if s2 > 0.0 {
                m + &ph * ((rho - mu_r) / s2)
            } else {
                m.clone()
            }
        };
        if core.inner_kinks && sigma > 0.0 {
            return Err(StatsError::UnsupportedNonlinearity {
                element: self.cone.elements[core.exits[0]].name.clone(),
                why: "an element with kinks (a function generator, comparator or limiter) reads the output of another nonlinear element, so its kinks in terms of the Gaussian input are unknown".into(),
            });
        }
        let mut cuts = Vec::new();
        if sigma > 0.0 {
            for &e in &core.kinked {
                let args = argument(&self.cone.elements[e].part).unwrap_or_default();
                self.eval_at(t, m)?;
                let a0 = self.argument_value(&args);
                self.eval_at(t, &x_at(mu_r + sigma))?;
                let slope = (self.argument_value(&args) - a0) / sigma;
                if slope != 0.0 && slope.is_finite() {
                    cuts.extend(
                        kinks(&self.cone.elements[e].part)
                            .into_iter()
                            .map(|k| mu_r + (k - a0) / slope),
                    );
                }
            }
        }
        let mut out = Vec::with_capacity(core.exits.len());
        for &e in &core.exits {
            let mut failed = None;
            let me = &mut *self;
            let y = |rho: f64| -> f64 {
                match me.eval_at(t, &x_at(rho)) {
                    Ok(()) => me.ws.values[e],
                    Err(err) => {
                        failed.get_or_insert(err);
                        f64::NAN
                    }
                }
            };
            let r = gaussian_gain(y, mu_r, sigma, &cuts);
            if let Some(err) = failed {
                return Err(err);
            }
            out.push(r);
        }
        Ok((sigma, out))
    }

    /// Evaluates the original cone at model state `x` and machine time `t`,
    /// every switching element by its static characteristic, every noise at zero.
    fn eval_at(&mut self, t: f64, x: &DVector<f64>) -> Result<(), StatsError> {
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
        self.prog
            .eval_static(&mut self.ws, &y)
            .map_err(|e| StatsError::Generated(e.to_string()))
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
    use anacomp_netlist::{validate, Characteristic, ValidateOptions};
    use std::f64::consts::PI;

    fn net(text: &str) -> Netlist {
        let p = anacomp_patch::load_str("t.yaml", text).unwrap();
        validate(&p, ValidateOptions::default()).unwrap().0
    }

    fn phi_cdf(z: f64) -> f64 {
        normal_cdf(z)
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

    fn pdf(z: f64) -> f64 {
        (-0.5 * z * z).exp() / (2.0 * PI).sqrt()
    }

    /// The comparator's and the limiter's rules, through their [`kinks`] and
    /// [`argument`] and the static characteristic the program evaluates,
    /// against their closed forms for r ~ N(μ, σ²): a relay ±1 has
    /// E = 2Φ(μ/σ) − 1 and N = 2φ(μ/σ)/σ (√(2/π)/σ at μ = 0); a clamp to
    /// [lo, hi] has N = Φ((hi − μ)/σ) − Φ((lo − μ)/σ) (erf(c/σ√2) for ±c at
    /// μ = 0) and E its truncated mean.
    #[test]
    fn relay_and_limiter_rules_are_their_closed_forms() {
        let x = ElementId(0);
        let cmp = Part::Comparator {
            inputs: vec![Input {
                source: x,
                gain: 1.0,
            }],
            hysteresis: 0.0,
        };
        let relay = cmp.characteristic().unwrap();
        assert_eq!(argument(&cmp), Some(vec![(x, 1.0)]));
        for (mu, sigma) in [
            (0.0, 0.5),
            (0.0, 0.013),
            (0.3, 0.4),
            (-1.2, 0.7),
            (2.0, 0.5),
        ] {
            let (mean, gain) = gaussian_gain(|r| relay.at(r), mu, sigma, &kinks(&cmp));
            let z = mu / sigma;
            let (want_mean, want_gain) = (2.0 * normal_cdf(z) - 1.0, 2.0 * pdf(z) / sigma);
            println!("relay μ {mu} σ {sigma}: N {gain:.12e} (closed form {want_gain:.12e}), E {mean:.12e} ({want_mean:.12e})");
            assert!(
                (gain - want_gain).abs() <= 1e-6 * want_gain,
                "relay μ {mu} σ {sigma}: gain {gain} against {want_gain}"
            );
            assert!(
                (mean - want_mean).abs() <= 1e-9,
                "relay mean {mean} against {want_mean}"
            );
        }
        assert!(
            (gaussian_gain(|r| relay.at(r), 0.0, 0.5, &[0.0]).1 - (2.0 / PI).sqrt() / 0.5).abs()
                < 1e-9
        );
        // A limiter reads −Σ gᵢxᵢ: with gain 2 its corners are at x = −hi/2, −lo/2.
        let lim = Part::Limiter {
            inputs: vec![Input {
                source: x,
                gain: 2.0,
            }],
            lo: -0.3,
            hi: 0.5,
        };
        let clamp = lim.characteristic().unwrap();
        assert_eq!(argument(&lim), Some(vec![(x, -2.0)]));
        for (mu, sigma) in [(0.0, 0.2), (0.1, 0.3), (-0.4, 0.25), (0.0, 2.0)] {
            // The rule as the estimator takes it: on the argument u.
            let (mean, gain) = gaussian_gain(|u| clamp.at(-u), mu, sigma, &kinks(&lim));
            let (a, b) = ((-0.3 - mu) / sigma, (0.5 - mu) / sigma);
            let want_gain = normal_cdf(b) - normal_cdf(a);
            let want_mean = -0.3 * normal_cdf(a)
                + 0.5 * (1.0 - normal_cdf(b))
                + mu * want_gain
                + sigma * (pdf(a) - pdf(b));
            println!("limiter μ {mu} σ {sigma}: N {gain:.12e} (closed form {want_gain:.12e}), E {mean:.12e} ({want_mean:.12e})");
            assert!(
                (gain - want_gain).abs() <= 1e-6 * want_gain,
                "limiter μ {mu} σ {sigma}: gain {gain} against {want_gain}"
            );
            assert!(
                (mean - want_mean).abs() <= 1e-9,
                "limiter mean {mean} against {want_mean}"
            );
        }
        // The symmetric clamp ±c at zero mean: the erf form.
        let sym = Characteristic::Clamp { lo: -0.2, hi: 0.2 };
        let (_, gain) = gaussian_gain(|u| sym.at(-u), 0.0, 0.3, &[-0.2, 0.2]);
        // erf(c/(σ√2)) = 2Φ(c/σ) − 1.
        let erf = 2.0 * normal_cdf(0.2 / 0.3) - 1.0;
        assert!((gain - erf).abs() < 1e-9, "{gain} against erf {erf}");
    }

    /// The switch's closed form against an independent triple quadrature of
    /// y = a·H(σc) + b·(1 − H(σc)) over (σc, a, b) = μ + L z, z ~ N(0, I):
    /// E[y], and the gains L⁻ᵀ E[z y] (the regression of y on (σc, a, b)).
    #[test]
    fn switch_rule_is_its_triple_quadrature() {
        for (mu, l) in [
            (
                [0.0, 0.0, 0.0],
                [[0.5, 0.0, 0.0], [0.2, 0.3, 0.0], [-0.1, 0.05, 0.4]],
            ),
            (
                [0.3, -0.2, 0.5],
                [[0.4, 0.0, 0.0], [0.1, 0.2, 0.0], [0.3, -0.2, 0.25]],
            ),
            (
                [-0.6, 1.0, 0.1],
                [[0.3, 0.0, 0.0], [-0.2, 0.5, 0.0], [0.0, 0.1, 0.2]],
            ),
        ] {
            let y = |z: [f64; 3]| -> f64 {
                let c = mu[0] + l[0][0] * z[0];
                let a = mu[1] + l[1][0] * z[0] + l[1][1] * z[1];
                let b = mu[2] + l[2][0] * z[0] + l[2][1] * z[1] + l[2][2] * z[2];
                if c >= 0.0 {
                    a
                } else {
                    b
                }
            };
            let kink = [-mu[0] / l[0][0]];
            // moment k: E[z_k y] (k = 0..2), and E[y] (k = 3).
            let moment = |k: usize| -> f64 {
                let outer = |z0: f64| {
                    let mid = |z1: f64| {
                        let inner = |z2: f64| y([z0, z1, z2]);
                        let (e, ez) = gaussian_gain(inner, 0.0, 1.0, &[]);
                        if k == 2 {
                            ez
                        } else {
                            e
                        }
                    };
                    let (e, ez) = gaussian_gain(mid, 0.0, 1.0, &[]);
                    if k == 1 {
                        ez
                    } else {
                        e
                    }
                };
                let (e, ez) = gaussian_gain(outer, 0.0, 1.0, &kink);
                if k == 0 {
                    ez
                } else {
                    e
                }
            };
            let ez = nalgebra::Vector3::new(moment(0), moment(1), moment(2));
            let lm = nalgebra::Matrix3::from_fn(|i, j| l[i][j]);
            let n = lm.transpose().try_inverse().unwrap() * ez;
            // Covariances with σc: C(a, σc) = L₁₀ L₀₀, C(b, σc) = L₂₀ L₀₀.
            let rule = switch_gain(
                mu[1],
                mu[2],
                mu[0],
                l[0][0],
                l[1][0] * l[0][0],
                l[2][0] * l[0][0],
            );
            let got = [rule.on_c, rule.on_a, rule.on_b];
            println!(
                "switch μ {mu:?}: gains {got:?} against {:?}, mean {} against {}",
                n.as_slice(),
                rule.mean,
                moment(3)
            );
            for (i, (g, want)) in got.iter().zip(n.iter()).enumerate() {
                assert!(
                    (g - want).abs() <= 1e-6 * want.abs().max(1e-3),
                    "gain {i}: {g} against the quadrature {want}"
                );
            }
            assert!((rule.mean - moment(3)).abs() < 1e-9);
        }
        // σc = 0: where the mean puts it.
        let r = switch_gain(1.0, -1.0, 0.2, 0.0, 0.0, 0.0);
        assert_eq!((r.mean, r.on_a, r.on_b, r.on_c), (1.0, 1.0, 0.0, 0.0));
    }

    fn loop_patch(feedback: &str, extra: &str) -> String {
        format!("title: t\nmachine: {{ preset: er1193 }}\nelements:\n  - {{id: U, kind: noise, intensity: 0.2, seed: 1}}\n  - {{id: X, kind: integrator, inputs: [{{from: PA}}, {{from: PK}}, {{from: PU}}]}}\n  - {{id: PU, kind: pot, setting: 1.0, input: U}}\n  - {{id: PK, kind: pot, setting: {feedback}}}\n{extra}recorder:\n  channels: [{{signal: X}}]\n")
    }

    /// Stationary scalar Booton: σ² = q / (2 (a + k N(σ))), iterated.
    fn booton(q: f64, a: f64, k: f64, n: impl Fn(f64) -> f64) -> f64 {
        let mut s2: f64 = q / (2.0 * (a + k));
        for _ in 0..5000 {
            s2 = 0.5 * s2 + 0.5 * q / (2.0 * (a + k * n(s2.sqrt())));
        }
        s2
    }

    /// Relay and limiter loops, dX/dt = −aX − k f(X) + U, on the patch: the
    /// estimator's stationary E[X²] is Booton's fixed point; for the relay
    /// alone (a = 0) that is the closed form π q²/(8k²).
    #[test]
    fn relay_and_limiter_loops_reach_bootons_fixed_point() {
        let q = 0.2;
        // The relay alone: X' = −0.4 sgn X + U.
        let relay = loop_patch(
            "0.4, input: C",
            "  - {id: PA, kind: pot, setting: 0.0, input: X}\n  - {id: C, kind: comparator, inputs: [{from: X}]}\n",
        );
        let mut sl = StatLin::new(&net(&relay), "U", &["X".into()]).unwrap();
        let ms = sl.along(q, &[40.0], 0.005).unwrap()[0].0[0];
        let want = PI * q * q / (8.0 * 0.4 * 0.4);
        println!("relay loop: E[X²] {ms:.12e}, π q²/8k² {want:.12e}");
        assert!((ms - want).abs() < 1e-6 * want, "{ms} against {want}");
        // Relay with a leak: X' = −X − 0.2 sgn X + U.
        let relay_leak = relay
            .replace("setting: 0.0, input: X", "setting: 1.0, input: X")
            .replace("setting: 0.4, input: C", "setting: 0.2, input: C");
        let mut sl = StatLin::new(&net(&relay_leak), "U", &["X".into()]).unwrap();
        let ms = sl.along(q, &[40.0], 0.005).unwrap()[0].0[0];
        let want = booton(q, 1.0, 0.2, |s| (2.0 / PI).sqrt() / s);
        assert!((ms - want).abs() < 1e-6 * want, "{ms} against {want}");
        // A limiter ±0.2 with a leak, through an inverter (it inverts):
        // X' = −0.5X − sat(X) + U.
        let limiter = loop_patch(
            "1.0, input: L",
            "  - {id: PA, kind: pot, setting: 0.5, input: X}\n  - {id: NX, kind: inverter, inputs: [{from: X}]}\n  - {id: L, kind: limiter, inputs: [{from: NX}], bounds: [-0.2, 0.2]}\n",
        );
        let mut sl = StatLin::new(&net(&limiter), "U", &["X".into()]).unwrap();
        let rows = sl.along(q, &[40.0], 0.005).unwrap();
        let ms = rows[0].0[0];
        let want = booton(q, 0.5, 1.0, |s| 2.0 * normal_cdf(0.2 / s) - 1.0);
        println!(
            "limiter loop: E[X²] {ms:.12e}, Booton {want:.12e}, gain {:?}",
            rows[0].1
        );
        assert!((ms - want).abs() < 1e-6 * want, "{ms} against {want}");
        let g = &rows[0].1[0];
        assert_eq!(g.element, "L");
        let erf = 2.0 * normal_cdf(0.2 / g.input_sigma) - 1.0;
        // It reads −X and inverts: its gain on NX is −erf(c/(σ√2)).
        assert!(
            (g.gain + erf).abs() < 1e-6 * erf,
            "{} against erf form −{erf}",
            g.gain
        );
    }

    /// |X| made by a switch (X or −X as a comparator of X says) times X is
    /// the cubic loop's X|X|: the same answer as the function generator's.
    #[test]
    fn a_switch_makes_the_same_abs_as_a_function_generator() {
        let by_switch = CUBIC.replace(
            "  - {id: ABS, kind: function, input: X, table: [[-5, 5], [0, 0], [5, 5]]}\n",
            "  - {id: C, kind: comparator, inputs: [{from: X}]}\n  - {id: NX, kind: inverter, inputs: [{from: X}]}\n  - {id: ABS, kind: switch, inputs: [{from: X}, {from: NX}], control: C}\n",
        );
        let mut a = StatLin::new(&net(CUBIC), "U", &["X".into()]).unwrap();
        let mut b = StatLin::new(&net(&by_switch), "U", &["X".into()]).unwrap();
        let ra = a.along(0.04, &[3.0, 20.0], 0.005).unwrap();
        let rb = b.along(0.04, &[3.0, 20.0], 0.005).unwrap();
        for (x, y) in ra.iter().zip(&rb) {
            assert!(
                (x.0[0] - y.0[0]).abs() < 1e-9 * x.0[0],
                "{} against {}",
                x.0[0],
                y.0[0]
            );
        }
        // A switch between two independent signals, moved by one of them:
        // the closed form's branch, linear gains 1/2 at zero means.
        let two = "title: t\nmachine: { preset: er1193 }\nelements:\n  - {id: U, kind: noise, intensity: 0.04, seed: 1}\n  - {id: X, kind: integrator, inputs: [{from: PA}, {from: PU}]}\n  - {id: Y, kind: integrator, inputs: [{from: PB}, {from: X}]}\n  - {id: PA, kind: pot, setting: 0.5, input: X}\n  - {id: PB, kind: pot, setting: 0.3, input: Y}\n  - {id: PU, kind: pot, setting: 1.0, input: U}\n  - {id: C, kind: comparator, inputs: [{from: X}]}\n  - {id: S, kind: switch, inputs: [{from: X}, {from: Y}], control: C}\n  - {id: Z, kind: integrator, inputs: [{from: S}, {from: PZ}]}\n  - {id: PZ, kind: pot, setting: 0.9, input: Z}\nrecorder:\n  channels: [{signal: Z}]\n";
        let mut sl = StatLin::new(&net(two), "U", &["Z".into()]).unwrap();
        let rows = sl.along(0.04, &[5.0], 0.01).unwrap();
        let gains = &rows[0].1;
        assert_eq!(gains.len(), 2, "{gains:?}");
        // At zero means the gains are Φ(0) = 1/2 on each signal, and the
        // comparator's term φ(0)/σc · E[X − Y | X = 0] is zero.
        for g in gains {
            assert_eq!(g.element, "S");
            assert!((g.gain - 0.5).abs() < 1e-12, "{g:?}");
        }
        let on_y = gains.iter().find(|g| g.input == "Y").unwrap();
        assert!((on_y.gain - 0.5).abs() < 1e-12, "{on_y:?}");
    }

    #[test]
    fn refuses_memory_by_name() {
        let hyst = loop_patch(
            "0.4, input: C",
            "  - {id: PA, kind: pot, setting: 0.0, input: X}\n  - {id: C, kind: comparator, hysteresis: 0.1, inputs: [{from: X}]}\n",
        );
        let e = StatLin::new(&net(&hyst), "U", &["X".into()])
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("`C`") && e.contains("hysteresis") && e.contains("memory"),
            "{e}"
        );
        let th = loop_patch(
            "0.4, input: H",
            "  - {id: PA, kind: pot, setting: 0.5, input: X}\n  - {id: C, kind: comparator, inputs: [{from: X}]}\n  - {id: H, kind: track_hold, input: X, control: C}\n",
        );
        let e = StatLin::new(&net(&th), "U", &["X".into()])
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("`H`") && e.contains("track-and-hold has memory"),
            "{e}"
        );
    }
}
