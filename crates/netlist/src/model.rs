//! The checked objects of a netlist: elements in an arena addressed by
//! [`ElementId`], their resolved inputs, the machine, recorder and run.

use anacomp_patch::{Loc, MachineProfile, SourceFile};
use petgraph::graph::{DiGraph, NodeIndex};

use anacomp_ode::{Solver, SolverArgs};

use crate::kind::ElementKind;

/// A handle to an element of one netlist (an index into [`Netlist::elements`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ElementId(pub u32);

impl ElementId {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One amplifier input: a source signal through an input resistor of `gain`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Input {
    pub source: ElementId,
    pub gain: f64,
}

/// An integrator's initial condition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ic {
    /// The output starts at this value (machine units).
    Value(f64),
    /// The output starts at minus this signal's value in IC mode, as the
    /// hardware's IC input does.
    From(ElementId),
}

/// What an element is, with its checked wiring and settings: each variant
/// carries exactly the fields of its kind ([`ElementKind`] is the bare name).
#[derive(Debug, Clone, PartialEq)]
pub enum Part {
    /// Output = −Σ gᵢ·xᵢ.
    Summer { inputs: Vec<Input> },
    /// Output = −x (a unit-gain summer with one input).
    Inverter { input: ElementId },
    /// Output = −∫ Σ gᵢ·xᵢ dt, starting from its IC.
    Integrator { inputs: Vec<Input>, ic: Ic },
    /// Output = setting · x.
    Pot {
        number: Option<u32>,
        setting: f64,
        input: ElementId,
    },
    /// Output = x · y (machine units).
    Multiplier { a: ElementId, b: ElementId },
    /// Output = piecewise-linear table(x), constant beyond the end points.
    Function {
        input: ElementId,
        table: Vec<(f64, f64)>,
    },
    /// White Gaussian noise of two-sided intensity q (MU²·s), held over each noise clock period.
    Noise { intensity: f64, seed: u64 },
    /// A constant ±1 machine unit.
    Reference { value: f64 },
    /// A ramp start + rate·t that follows the modes like an integrator:
    /// reset in IC, frozen in HOLD.
    TimeBase { start: f64, rate: f64 },
    /// Output = +1 MU while σ = Σ gᵢ·xᵢ is positive, −1 MU while it is
    /// negative (not inverted); with `hysteresis` h > 0 it rises to +1 only
    /// when σ passes +h and falls to −1 only below −h. It switches at
    /// events located by the solver and holds its output between them.
    Comparator { inputs: Vec<Input>, hysteresis: f64 },
    /// Output = `a` while the comparator `control` is at +1, `b` while it
    /// is at −1: relay contacts, no gain, switching at its events.
    Switch {
        control: ElementId,
        a: ElementId,
        b: ElementId,
    },
    /// Output = −Σ gᵢ·xᵢ clamped to [lo, hi]: a summer with diode bounds.
    /// Reaching and leaving a bound are events.
    Limiter {
        inputs: Vec<Input>,
        lo: f64,
        hi: f64,
    },
    /// Output = x while the comparator `control` is at +1 (track); while it
    /// is at −1 the value x had when it fell (hold).
    TrackHold {
        input: ElementId,
        control: ElementId,
    },
}

impl Part {
    pub fn kind(&self) -> ElementKind {
        match self {
            Part::Summer { .. } => ElementKind::Summer,
            Part::Inverter { .. } => ElementKind::Inverter,
            Part::Integrator { .. } => ElementKind::Integrator,
            Part::Pot { .. } => ElementKind::Pot,
            Part::Multiplier { .. } => ElementKind::Multiplier,
            Part::Function { .. } => ElementKind::Function,
            Part::Noise { .. } => ElementKind::Noise,
            Part::Reference { .. } => ElementKind::Reference,
            Part::TimeBase { .. } => ElementKind::TimeBase,
            Part::Comparator { .. } => ElementKind::Comparator,
            Part::Switch { .. } => ElementKind::Switch,
            Part::Limiter { .. } => ElementKind::Limiter,
            Part::TrackHold { .. } => ElementKind::TrackHold,
        }
    }

    /// The signals this element reads while computing, in input order
    /// (IC inputs are not included: they are read only in IC mode).
    pub fn sources(&self) -> Vec<ElementId> {
        self.inputs().into_iter().map(|i| i.source).collect()
    }

    /// The signals this element reads, each with the gain of its input
    /// resistor (1 where the element has none), in input order.
    pub fn inputs(&self) -> Vec<Input> {
        let unit = |source: ElementId| Input { source, gain: 1.0 };
        match self {
            Part::Summer { inputs }
            | Part::Integrator { inputs, .. }
            | Part::Comparator { inputs, .. }
            | Part::Limiter { inputs, .. } => inputs.clone(),
            Part::Switch { control, a, b } => vec![unit(*a), unit(*b), unit(*control)],
            Part::TrackHold { input, control } => vec![unit(*input), unit(*control)],
            Part::Inverter { input } | Part::Pot { input, .. } | Part::Function { input, .. } => {
                vec![unit(*input)]
            }
            Part::Multiplier { a, b } => vec![unit(*a), unit(*b)],
            Part::Noise { .. } | Part::Reference { .. } | Part::TimeBase { .. } => vec![],
        }
    }

    /// The signal read in IC mode to set the output, if any.
    pub fn ic_source(&self) -> Option<ElementId> {
        match self {
            Part::Integrator {
                ic: Ic::From(s), ..
            } => Some(*s),
            Part::Integrator {
                ic: Ic::Value(_), ..
            }
            | Part::Summer { .. }
            | Part::Inverter { .. }
            | Part::Pot { .. }
            | Part::Multiplier { .. }
            | Part::Function { .. }
            | Part::Noise { .. }
            | Part::Reference { .. }
            | Part::TimeBase { .. }
            | Part::Comparator { .. }
            | Part::Switch { .. }
            | Part::Limiter { .. }
            | Part::TrackHold { .. } => None,
        }
    }

    /// Rewrites every signal this element reads, IC input included, through `f`.
    pub fn map_sources(&mut self, mut f: impl FnMut(ElementId) -> ElementId) {
        match self {
            Part::Summer { inputs }
            | Part::Comparator { inputs, .. }
            | Part::Limiter { inputs, .. } => {
                for x in inputs.iter_mut() {
                    x.source = f(x.source);
                }
            }
            Part::Integrator { inputs, ic } => {
                for x in inputs.iter_mut() {
                    x.source = f(x.source);
                }
                if let Ic::From(s) = ic {
                    *s = f(*s);
                }
            }
            Part::Inverter { input } | Part::Pot { input, .. } | Part::Function { input, .. } => {
                *input = f(*input)
            }
            Part::Multiplier { a, b } => {
                *a = f(*a);
                *b = f(*b);
            }
            Part::Switch { control, a, b } => {
                *a = f(*a);
                *b = f(*b);
                *control = f(*control);
            }
            Part::TrackHold { input, control } => {
                *input = f(*input);
                *control = f(*control);
            }
            Part::Noise { .. } | Part::Reference { .. } | Part::TimeBase { .. } => {}
        }
    }
}

/// The static characteristic of a switching element, as a function of the
/// sum σ = Σ gᵢ·xᵢ of its weighted inputs: what an equivalent-gain rule (the
/// statistics' linearization) needs to know of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Characteristic {
    /// Output `high` while σ > +hysteresis, `low` while σ < −hysteresis,
    /// and inside the band the level it had (a comparator: ±1 MU).
    Relay {
        low: f64,
        high: f64,
        hysteresis: f64,
    },
    /// Output −σ clamped to [lo, hi] (a limiter: an inverting summer with
    /// diode bounds).
    Clamp { lo: f64, hi: f64 },
}

impl Characteristic {
    /// The output at σ with no history: in a band, the level of σ's sign.
    pub fn at(&self, sigma: f64) -> f64 {
        match *self {
            Characteristic::Relay { low, high, .. } => {
                if sigma >= 0.0 {
                    high
                } else {
                    low
                }
            }
            Characteristic::Clamp { lo, hi } => (-sigma).clamp(lo, hi),
        }
    }

    /// The output levels it can take (low, high).
    pub fn levels(&self) -> (f64, f64) {
        match *self {
            Characteristic::Relay { low, high, .. } => (low, high),
            Characteristic::Clamp { lo, hi } => (lo, hi),
        }
    }
}

impl Part {
    /// The characteristic of a switching element (None for the others).
    pub fn characteristic(&self) -> Option<Characteristic> {
        match self {
            Part::Comparator { hysteresis, .. } => Some(Characteristic::Relay {
                low: -1.0,
                high: 1.0,
                hysteresis: *hysteresis,
            }),
            Part::Limiter { lo, hi, .. } => Some(Characteristic::Clamp { lo: *lo, hi: *hi }),
            // Relay contacts and a track-and-hold are linear in their
            // signal between the events of the comparator driving them.
            Part::Switch { .. }
            | Part::TrackHold { .. }
            | Part::Summer { .. }
            | Part::Inverter { .. }
            | Part::Integrator { .. }
            | Part::Pot { .. }
            | Part::Multiplier { .. }
            | Part::Function { .. }
            | Part::Noise { .. }
            | Part::Reference { .. }
            | Part::TimeBase { .. } => None,
        }
    }
}

/// An algebraic loop: a cycle of the signal graph through no integrator,
/// found by the validator (`loops.rs`) and solved by the compiler.
#[derive(Debug, Clone, PartialEq)]
pub struct AlgebraicLoop {
    /// The elements of the strongly connected component, sorted by id.
    pub members: Vec<ElementId>,
    /// One cycle through the loop, for the message: `[a, b, c]` means a → b → c → a.
    pub cycle: Vec<ElementId>,
    /// True when every member is linear (summers, inverters, pots), so the
    /// loop is a linear equation solved exactly.
    pub linear: bool,
}

impl AlgebraicLoop {
    pub fn describe(&self, elements: &[Element]) -> String {
        let mut names: Vec<&str> = self
            .cycle
            .iter()
            .map(|id| elements[id.index()].name.as_str())
            .collect();
        if let Some(first) = names.first().copied() {
            names.push(first);
        }
        names.join(" → ")
    }
}

/// What the patch says an element represents: kept through every pass so a
/// pot sheet or an adjoint patch can still say where each number came from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Provenance {
    pub definition: Option<String>,
    pub equation: Option<String>,
    pub note: Option<String>,
}

/// The amplitude scaling of an output: the problem variable it carries and
/// the physical value of one machine unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Scale {
    pub variable: Option<String>,
    pub max: f64,
    pub units: String,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    pub name: String,
    /// The output's scaling, when the patch gives it.
    pub scale: Option<Scale>,
    pub part: Part,
    pub provenance: Provenance,
    /// Where the element is written in the patch file.
    pub loc: Loc,
    /// The amplifier or pot number printed on the sheet, if any.
    pub number: Option<u32>,
}

impl Element {
    pub fn kind(&self) -> ElementKind {
        self.part.kind()
    }
}

/// A recorder pen.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    pub signal: ElementId,
    pub label: String,
    pub units: String,
    /// Physical value of one machine unit.
    pub max: f64,
    pub per_division: Option<f64>,
}

/// One axis of an X-Y plotter: the signal and how to label and scale it.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub signal: ElementId,
    /// What the axis carries, e.g. "x".
    pub name: String,
    /// The label with its units, e.g. "x (m)".
    pub label: String,
    /// Physical value of one machine unit.
    pub max: f64,
}

/// The axis of a plotter that `id` drives: labelled and scaled like the
/// channel recording the same signal, else by the output's own scale, else
/// in machine units.
/// What an axis or lane of a physical value (one with a `max:`) says when
/// the patch gives no `units:` for it; `anacomp check` hints to add them.
pub const UNITS_NOT_DECLARED: &str = "physical value, units not declared";

pub fn axis_of(elements: &[Element], channels: &[Channel], id: ElementId) -> Axis {
    let name = elements
        .get(id.index())
        .map(|e| e.name.clone())
        .unwrap_or_default();
    if let Some(c) = channels.iter().find(|c| c.signal == id) {
        return Axis {
            signal: id,
            name: c.label.clone(),
            label: if c.units.is_empty() {
                format!("{} ({UNITS_NOT_DECLARED})", c.label)
            } else {
                format!("{} ({})", c.label, c.units)
            },
            max: c.max,
        };
    }
    match elements.get(id.index()).and_then(|e| e.scale.clone()) {
        Some(sc) => {
            let var = sc.variable.unwrap_or(name);
            // A `max:` makes the value physical whether or not its units
            // were declared: the label says which it is, never "MU".
            let units = if sc.units.is_empty() {
                UNITS_NOT_DECLARED.into()
            } else {
                sc.units
            };
            Axis {
                signal: id,
                label: format!("{var} ({units})"),
                name: var,
                max: sc.max,
            }
        }
        None => Axis {
            signal: id,
            label: format!("{name} (MU)"),
            name,
            max: 1.0,
        },
    }
}

/// An X-Y plotter: `y` against `x` through the run.
#[derive(Debug, Clone, PartialEq)]
pub struct Plotter {
    pub x: Axis,
    pub y: Axis,
    pub title: String,
    /// File name without `.png`.
    pub name: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Integrators held at their initial conditions.
    Ic,
    /// Compute.
    Op,
    /// Integrators frozen, outputs held.
    Hold,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::Ic => "IC",
            Mode::Op => "OP",
            Mode::Hold => "HOLD",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeSegment {
    pub mode: Mode,
    /// Machine seconds.
    pub duration: f64,
}

/// The run settings with every default filled in.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// The patch's solver, checked.
    pub solver: Solver,
    /// The patch's solver settings with their defaults filled in (`max_step`
    /// only when given), whichever method they belong to: a command line
    /// that switches method goes over them ([`SolverArgs::over`]).
    pub solver_args: SolverArgs,
    /// Recorder sampling interval, machine seconds.
    pub sample: f64,
    /// Machine seconds per problem second.
    pub time_scale: f64,
    /// Noise hold interval, machine seconds.
    pub noise_clock: f64,
    pub modes: Vec<ModeSegment>,
    /// The strip chart's caption for the run's time (`None`: "time, s").
    pub time_axis: Option<String>,
}

impl RunConfig {
    pub const DEFAULT_SAMPLE: f64 = 1e-2;
    pub const DEFAULT_OP_SECONDS: f64 = 10.0;

    /// Total machine time of the mode sequence.
    pub fn duration(&self) -> f64 {
        self.modes.iter().map(|m| m.duration).sum()
    }

    /// The patch's RK4 step (its `dt`, or the default), whatever its method.
    pub fn dt(&self) -> f64 {
        self.solver_args.dt.unwrap_or(SolverArgs::DEFAULT_DT)
    }
}

/// A validated patch.
#[derive(Debug, Clone)]
pub struct Netlist {
    pub title: String,
    pub source: Option<String>,
    pub notes: Option<String>,
    pub machine: MachineProfile,
    pub elements: Vec<Element>,
    pub channels: Vec<Channel>,
    pub plotters: Vec<Plotter>,
    pub run: RunConfig,
    /// Every algebraic loop, in the order found.
    pub loops: Vec<AlgebraicLoop>,
    /// Signal flow: an edge from each source to each element reading it
    /// (IC inputs included, marked by [`Edge::Ic`]).
    pub graph: DiGraph<ElementId, Edge>,
    /// The file the netlist came from, for diagnostics of later passes.
    pub file: SourceFile,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Edge {
    /// The `index`-th input of the consumer, through `gain` (1 for pots,
    /// multipliers and function generators).
    Input { index: usize, gain: f64 },
    /// An integrator's IC input.
    Ic,
}

/// Elements compared by every [`Netlist::find`] of the process so far.
static NAME_SCAN_WORK: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// The work of name lookups so far (elements compared, over every
/// [`Netlist::find`] of the process): the large-patch test measures a
/// pipeline's lookups with it, since one scan per element is quadratic.
pub fn name_scan_work() -> u64 {
    NAME_SCAN_WORK.load(std::sync::atomic::Ordering::Relaxed)
}

impl Netlist {
    pub fn element(&self, id: ElementId) -> &Element {
        &self.elements[id.index()]
    }

    /// A plotter axis driven by `id` (see [`axis_of`]).
    pub fn axis(&self, id: ElementId) -> Axis {
        axis_of(&self.elements, &self.channels, id)
    }

    pub fn ids(&self) -> impl Iterator<Item = ElementId> + '_ {
        (0..self.elements.len() as u32).map(ElementId)
    }

    /// Looks an element up by name (a linear scan: for set-up code, not loops).
    /// The elements it compares are counted ([`name_scan_work`]), so that a
    /// test can show that no stage calls it once per element.
    pub fn find(&self, name: &str) -> Option<ElementId> {
        let at = self.elements.iter().position(|e| e.name == name);
        let scanned = at.map_or(self.elements.len(), |i| i + 1);
        NAME_SCAN_WORK.fetch_add(scanned as u64, std::sync::atomic::Ordering::Relaxed);
        at.map(|i| ElementId(i as u32))
    }

    pub fn node(&self, id: ElementId) -> NodeIndex {
        NodeIndex::new(id.index())
    }

    pub fn name(&self, id: ElementId) -> &str {
        &self.elements[id.index()].name
    }
}

/// The signal-flow graph of `elements`: an edge from each source to each
/// element reading it, IC inputs included.
pub(crate) fn build_graph(elements: &[Element]) -> DiGraph<ElementId, Edge> {
    let mut g = DiGraph::with_capacity(elements.len(), elements.len() * 2);
    for i in 0..elements.len() {
        g.add_node(ElementId(i as u32));
    }
    for (i, e) in elements.iter().enumerate() {
        let to = (i as u32).into();
        for (index, inp) in e.part.inputs().into_iter().enumerate() {
            let edge = Edge::Input {
                index,
                gain: inp.gain,
            };
            g.add_edge(inp.source.0.into(), to, edge);
        }
        if let Some(s) = e.part.ic_source() {
            g.add_edge(s.0.into(), to, Edge::Ic);
        }
    }
    g
}

/// A function generator's table at `x`: piecewise linear between the
/// breakpoints and held constant beyond the end points, as a diode function
/// generator saturates. Shared by the compiled program and the passes that
/// evaluate coefficient networks.
#[inline]
pub fn interpolate(table: &[(f64, f64)], x: f64) -> f64 {
    let n = table.len();
    if x <= table[0].0 {
        return table[0].1;
    }
    if x >= table[n - 1].0 {
        return table[n - 1].1;
    }
    let i = table.partition_point(|p| p.0 <= x);
    let (x0, y0) = table[i - 1];
    let (x1, y1) = table[i];
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}
