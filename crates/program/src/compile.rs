//! Lowering a netlist to the tape.

use anacomp_netlist::{ElementId, ElementKind, Ic, Netlist};
use petgraph::algo::tarjan_scc;

/// One instruction of the tape. `out` and sources are slots: slot i holds
/// the output of element i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Op {
    /// out = −Σ gain·x over terms[start..end].
    Sum { out: u32, start: u32, end: u32 },
    /// out = −x.
    Neg { out: u32, src: u32 },
    /// out = k·x (a pot).
    Scale { out: u32, src: u32, k: f64 },
    /// out = a·b.
    Mul { out: u32, a: u32, b: u32 },
    /// out = table(x) over tables[start..end].
    Fun { out: u32, src: u32, start: u32, end: u32 },
    /// Solve algebraic loop block `index`.
    Loop { index: u32 },
}

impl Op {
    pub(crate) fn out(&self) -> u32 {
        match *self {
            Op::Sum { out, .. } | Op::Neg { out, .. } | Op::Scale { out, .. } | Op::Mul { out, .. } | Op::Fun { out, .. } => out,
            Op::Loop { .. } => u32::MAX,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Term {
    pub src: u32,
    pub gain: f64,
}

/// An algebraic loop on the tape.
#[derive(Debug, Clone)]
pub(crate) struct LoopBlock {
    /// The members' own ops (none of them a Loop).
    pub ops: Vec<Op>,
    /// (I − M)⁻¹, row-major, for a linear loop x = M x + u.
    pub inverse: Option<Vec<f64>>,
    /// "A3 → P7 → A3", for errors.
    pub name: String,
}

/// What a state variable is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StateKind {
    /// dy/dt = −Σ gain·x over the terms; IC from a value or a signal.
    Integrator { start: u32, end: u32, ic: StateIc },
    /// dy/dt = rate; reset to start in IC.
    TimeBase { start: f64, rate: f64 },
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StateIc {
    Value(f64),
    /// Minus the value of this slot in IC mode.
    From(u32),
}

#[derive(Debug, Clone)]
pub struct Program {
    pub(crate) n_slots: usize,
    pub(crate) tape: Vec<Op>,
    pub(crate) terms: Vec<Term>,
    pub(crate) tables: Vec<(f64, f64)>,
    pub(crate) loops: Vec<LoopBlock>,
    /// (slot, value) of reference sources.
    pub(crate) constants: Vec<(u32, f64)>,
    /// (slot, √q, seed) of noise generators.
    pub(crate) noises: Vec<(u32, f64, u64)>,
    /// State index → (slot, kind).
    pub(crate) states: Vec<(u32, StateKind)>,
    /// Slots of amplifiers and multipliers, for overload checks.
    pub(crate) amplifiers: Vec<u32>,
    pub(crate) names: Vec<String>,
    /// Largest scratch a loop block needs.
    pub(crate) scratch_len: usize,
}

#[derive(Debug, thiserror::Error)]
pub enum CompileError {
    #[error(
        "the linear algebraic loop {cycle} has no unique solution (its loop gain is exactly 1): \
         the amplifiers in it would run to their limits"
    )]
    SingularLoop { cycle: String },
}

impl Program {
    pub fn compile(net: &Netlist) -> Result<Program, CompileError> {
        let n = net.elements.len();
        let slot = |id: ElementId| id.0;
        let mut terms = Vec::new();
        let mut tables = Vec::new();
        let mut constants = Vec::new();
        let mut noises = Vec::new();
        let mut states = Vec::new();
        let mut amplifiers = Vec::new();
        // Each non-state element's op, before ordering.
        let mut ops: Vec<Option<Op>> = vec![None; n];
        for (i, e) in net.elements.iter().enumerate() {
            let out = i as u32;
            if e.kind.is_amplifier() {
                amplifiers.push(out);
            }
            match &e.kind {
                ElementKind::Summer { inputs } => {
                    let start = terms.len() as u32;
                    terms.extend(inputs.iter().map(|x| Term { src: slot(x.source), gain: x.gain }));
                    ops[i] = Some(Op::Sum { out, start, end: terms.len() as u32 });
                }
                ElementKind::Inverter { input } => ops[i] = Some(Op::Neg { out, src: slot(*input) }),
                ElementKind::Pot { setting, input, .. } => {
                    ops[i] = Some(Op::Scale { out, src: slot(*input), k: *setting })
                }
                ElementKind::Multiplier { a, b } => ops[i] = Some(Op::Mul { out, a: slot(*a), b: slot(*b) }),
                ElementKind::Function { input, table } => {
                    let start = tables.len() as u32;
                    tables.extend_from_slice(table);
                    ops[i] = Some(Op::Fun { out, src: slot(*input), start, end: tables.len() as u32 });
                }
                ElementKind::Integrator { inputs, ic } => {
                    let start = terms.len() as u32;
                    terms.extend(inputs.iter().map(|x| Term { src: slot(x.source), gain: x.gain }));
                    let ic = match ic {
                        Ic::Value(v) => StateIc::Value(*v),
                        Ic::From(s) => StateIc::From(slot(*s)),
                    };
                    states.push((out, StateKind::Integrator { start, end: terms.len() as u32, ic }));
                }
                ElementKind::TimeBase { start, rate } => {
                    states.push((out, StateKind::TimeBase { start: *start, rate: *rate }))
                }
                ElementKind::Reference { value } => constants.push((out, *value)),
                ElementKind::Noise { intensity, seed } => noises.push((out, intensity.sqrt(), *seed)),
            }
        }

        // Order: strongly connected components of the instantaneous graph, in
        // topological order. Singletons without a self-edge are plain ops.
        let mut g = petgraph::graph::DiGraph::<(), ()>::with_capacity(n, terms.len());
        for _ in 0..n {
            g.add_node(());
        }
        for (i, e) in net.elements.iter().enumerate() {
            if e.kind.is_state() {
                continue;
            }
            for s in e.kind.sources() {
                g.add_edge(s.0.into(), (i as u32).into(), ());
            }
        }
        let mut sccs = tarjan_scc(&g);
        sccs.reverse();
        let mut tape = Vec::with_capacity(n);
        let mut loops = Vec::new();
        let mut scratch_len = 0;
        for scc in sccs {
            let self_loop = scc.len() == 1 && g.contains_edge(scc[0], scc[0]);
            if scc.len() == 1 && !self_loop {
                if let Some(op) = ops[scc[0].index()] {
                    tape.push(op);
                }
                continue;
            }
            let mut members: Vec<usize> = scc.iter().map(|x| x.index()).collect();
            members.sort_unstable();
            let block_ops: Vec<Op> = members.iter().map(|&m| ops[m].expect("loop members are computed elements")).collect();
            let name = net
                .loops
                .iter()
                .find(|l| l.members.iter().any(|m| m.index() == members[0]))
                .map(|l| l.describe(&net.elements))
                .unwrap_or_else(|| members.iter().map(|&m| net.elements[m].name.clone()).collect::<Vec<_>>().join(", "));
            let k = members.len();
            let linear = block_ops.iter().all(|op| matches!(op, Op::Sum { .. } | Op::Neg { .. } | Op::Scale { .. }));
            let inverse = if linear {
                // x_i = Σ_j M_ij x_j + u_i; build I − M and invert it once.
                let pos = |s: u32| members.iter().position(|&m| m as u32 == s);
                let mut a = nalgebra::DMatrix::<f64>::identity(k, k);
                for (r, op) in block_ops.iter().enumerate() {
                    match *op {
                        Op::Sum { start, end, .. } => {
                            for t in &terms[start as usize..end as usize] {
                                if let Some(c) = pos(t.src) {
                                    a[(r, c)] += t.gain;
                                }
                            }
                        }
                        Op::Neg { src, .. } => {
                            if let Some(c) = pos(src) {
                                a[(r, c)] += 1.0;
                            }
                        }
                        Op::Scale { src, k: s, .. } => {
                            if let Some(c) = pos(src) {
                                a[(r, c)] -= s;
                            }
                        }
                        _ => unreachable!("linear loop"),
                    }
                }
                let inv = a.clone().try_inverse().filter(|inv| {
                    // Reject numerically singular systems, not just exact zeros.
                    let cond = a.norm() * inv.norm();
                    cond.is_finite() && cond < 1e12
                });
                match inv {
                    Some(inv) => {
                        let mut flat = Vec::with_capacity(k * k);
                        for r in 0..k {
                            for c in 0..k {
                                flat.push(inv[(r, c)]);
                            }
                        }
                        Some(flat)
                    }
                    None => return Err(CompileError::SingularLoop { cycle: name }),
                }
            } else {
                None
            };
            scratch_len = scratch_len.max(k * k + 4 * k);
            tape.push(Op::Loop { index: loops.len() as u32 });
            loops.push(LoopBlock { ops: block_ops, inverse, name });
        }

        Ok(Program {
            n_slots: n,
            tape,
            terms,
            tables,
            loops,
            constants,
            noises,
            states,
            amplifiers,
            names: net.elements.iter().map(|e| e.name.clone()).collect(),
            scratch_len,
        })
    }

    pub fn n_slots(&self) -> usize {
        self.n_slots
    }

    pub fn n_states(&self) -> usize {
        self.states.len()
    }

    /// Slot of each state variable, in state order.
    pub fn state_slots(&self) -> impl Iterator<Item = u32> + '_ {
        self.states.iter().map(|s| s.0)
    }

    pub fn state_kind(&self, k: usize) -> StateKind {
        self.states[k].1
    }

    pub fn amplifier_slots(&self) -> &[u32] {
        &self.amplifiers
    }

    pub fn name(&self, slot: u32) -> &str {
        &self.names[slot as usize]
    }

    pub fn has_noise(&self) -> bool {
        !self.noises.is_empty()
    }

    /// The order in which computed slots are written (loop members in block order).
    pub fn evaluation_order(&self) -> Vec<u32> {
        let mut v = Vec::with_capacity(self.n_slots);
        for op in &self.tape {
            match op {
                Op::Loop { index } => v.extend(self.loops[*index as usize].ops.iter().map(|o| o.out())),
                other => v.push(other.out()),
            }
        }
        v
    }

    /// Number of ops on the tape (a loop block counts its members).
    pub fn tape_len(&self) -> usize {
        self.evaluation_order().len()
    }
}
