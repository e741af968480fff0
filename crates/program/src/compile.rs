//! Lowering a netlist to the tape.

use crate::eval::Rows;
use crate::linear::{Column, Fold, FoldedOp};
use anacomp_netlist::{ElementId, Ic, Netlist, Part};
use anacomp_patch::Diagnostic;
use petgraph::algo::tarjan_scc;

/// One instruction of the tape. `out` and sources are slots: slot i holds
/// the output of element i. Summers, inverters and pots all lower to
/// [`Op::Lin`] (a signed linear combination), so a linear patch runs one
/// kind of instruction and the branch predictor is never surprised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Op {
    /// out = Σ coef·x over terms[start..end] (signs already folded in).
    Lin { out: u32, start: u32, end: u32 },
    /// out = a·b.
    Mul { out: u32, a: u32, b: u32 },
    /// out = table(x) over tables[start..end].
    Fun {
        out: u32,
        src: u32,
        start: u32,
        end: u32,
    },
    /// out = x while the comparator in slot `ctrl` is at +1, else y (a switch).
    Sel { out: u32, ctrl: u32, a: u32, b: u32 },
    /// out = Σ coef·x over terms[start..end], or limiter `k`'s bound when
    /// its held regime says it is clamped.
    Lim {
        out: u32,
        start: u32,
        end: u32,
        k: u32,
    },
    /// out = src while the comparator in slot `ctrl` is at +1, else the
    /// value held in slot `held` (a track-and-hold).
    Th {
        out: u32,
        src: u32,
        ctrl: u32,
        held: u32,
    },
    /// Solve algebraic loop block `index`.
    Loop { index: u32 },
}

impl Op {
    /// A linear combination of its inputs (a loop block is judged by its members).
    pub(crate) fn is_lin(&self) -> bool {
        match self {
            Op::Lin { .. } => true,
            Op::Mul { .. }
            | Op::Fun { .. }
            | Op::Sel { .. }
            | Op::Lim { .. }
            | Op::Th { .. }
            | Op::Loop { .. } => false,
        }
    }

    pub(crate) fn out(&self) -> u32 {
        match *self {
            Op::Lin { out, .. }
            | Op::Mul { out, .. }
            | Op::Fun { out, .. }
            | Op::Sel { out, .. }
            | Op::Lim { out, .. }
            | Op::Th { out, .. } => out,
            Op::Loop { .. } => u32::MAX,
        }
    }
}

/// A sparse matrix entry of the folded linear form: (input column, coefficient).
pub(crate) type Entry = (u32, f64);
/// (slot, end of its row in the entries).
pub(crate) type SlotEnd = (u32, u32);

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Term {
    pub src: u32,
    pub coef: f64,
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

/// A comparator on the tape's side: it has no instruction, since its
/// output is held between events. Its slot holds its output, ±1, set by
/// [`Program::switch`]; σ = Σ coef·x over terms[start..end].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Comparator {
    pub slot: u32,
    pub start: u32,
    pub end: u32,
    /// Half-width h of the hysteresis band.
    pub band: f64,
}

/// A limiter: its bounds and the slot of its held regime (−1 at `lo`,
/// 0 between, +1 at `hi`); its unclamped output is its op's terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Limiter {
    pub out: u32,
    pub start: u32,
    pub end: u32,
    pub lo: f64,
    pub hi: f64,
    pub regime: u32,
}

/// A track-and-hold: its input, the comparator driving it and the slot of
/// its held value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TrackHold {
    pub src: u32,
    pub ctrl: u32,
    pub held: u32,
}

#[derive(Debug, Clone)]
pub struct Program {
    /// Element slots, the constant-one slot, then the switching elements'
    /// held values (limiter regimes, track-and-hold values).
    pub(crate) n_values: usize,
    pub(crate) n_elements: usize,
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
    /// State index → its derivative as a linear combination, terms[start..end]
    /// (a time base reads the constant-one slot).
    pub(crate) derivs: Vec<(u32, u32)>,
    /// Slots of amplifiers and multipliers, for overload checks.
    pub(crate) amplifiers: Vec<u32>,
    /// The switching elements, whose event functions the solver watches.
    pub(crate) comparators: Vec<Comparator>,
    pub(crate) limiters: Vec<Limiter>,
    pub(crate) track_holds: Vec<TrackHold>,
    pub(crate) names: Vec<String>,
    /// Largest scratch a loop block needs.
    pub(crate) scratch_len: usize,
    /// Derivatives as one flat sparse matrix over [states, one, noise], when
    /// the patch is linear and the matrix is no larger than the tape work it
    /// replaces: (row ends, (column, coefficient)).
    pub(crate) fast_derivs: Option<Rows>,
    /// Every computed slot the same way, for evaluations that need all values:
    /// (slot, row end) and the entries.
    pub(crate) fast_values: Option<(Vec<SlotEnd>, Vec<Entry>)>,
    /// The columns both fast paths read, computed first, in order: the
    /// nonlinear ops with the rows of their operands, and the cut linear
    /// elements with their rows.
    pub(crate) fast_nl: Columns,
    /// The fold the fast paths were built from (the folded RK4 rebuilds it).
    pub(crate) fast_fold: Fold,
}

/// The columns w of the folded form's x, as the fast paths compute them.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Columns {
    pub steps: Vec<NlStep>,
    /// The rows the steps read, as ranges.
    pub entries: Vec<Entry>,
    /// Number of columns (a step of cut elements computes several).
    pub count: usize,
}

/// A column of the fast paths past the inputs: its operands' rows as
/// ranges of the entries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum NlStep {
    /// `count` consecutive columns, linear elements cut out of their
    /// readers' rows ([`Fold::Cut`]), each a row of `len` entries; the rows
    /// are packed from `start`.
    Lin {
        len: u32,
        count: u32,
        start: u32,
        chain: Chain,
    },
    Mul {
        a: (u32, u32),
        b: (u32, u32),
    },
    Fun {
        src: (u32, u32),
        start: u32,
        end: u32,
    },
}

/// Whether each row of a run of cut elements reads the column just before
/// its own, as its last entry (a chain of summers, each reading the one
/// before): the kernel then carries that value in a register, where a load
/// would wait on the store just made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Chain {
    Memory,
    Previous,
}

#[derive(Debug, thiserror::Error)]
pub enum CompileError {
    #[error(
        "the linear algebraic loop {cycle} has no unique solution (its loop gain is 1, or numerically so): \
         the amplifiers in it would run to their limits"
    )]
    SingularLoop {
        cycle: String,
        /// The loop's first member, where the diagnostic points.
        element: String,
        id: ElementId,
    },
}

impl CompileError {
    /// The error as a located diagnostic: at the element it names in `net`
    /// (the netlist it was compiled from), with its code and a hint.
    pub fn diagnostic(&self, net: &Netlist) -> Diagnostic {
        match self {
            CompileError::SingularLoop { element, id, .. } => {
                let loc = net
                    .elements
                    .get(id.index())
                    .map(|e| e.loc)
                    .unwrap_or_default();
                Diagnostic::error("singular-loop", self.to_string(), loc)
                    .element(element.clone())
                    .hint("change a pot or gain in the loop, or break it with an integrator")
            }
        }
    }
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
        let mut comparators = Vec::new();
        let mut limiters = Vec::new();
        let mut track_holds = Vec::new();
        // Held values of switching elements, in slots after the constant one.
        let mut extra = n as u32 + 1;
        let mut held_slot = || {
            extra += 1;
            extra - 1
        };
        // Each non-state element's op, before ordering.
        let mut ops: Vec<Option<Op>> = vec![None; n];
        let one = n as u32;
        let lin = |terms: &mut Vec<Term>, out: u32, list: &[(u32, f64)]| {
            let start = terms.len() as u32;
            terms.extend(list.iter().map(|&(src, coef)| Term { src, coef }));
            Op::Lin {
                out,
                start,
                end: terms.len() as u32,
            }
        };
        let mut deriv_terms: Vec<Vec<(u32, f64)>> = Vec::new();
        for (i, e) in net.elements.iter().enumerate() {
            let out = i as u32;
            if e.kind().is_amplifier() {
                amplifiers.push(out);
            }
            match &e.part {
                Part::Summer { inputs } => {
                    let l: Vec<(u32, f64)> =
                        inputs.iter().map(|x| (slot(x.source), -x.gain)).collect();
                    ops[i] = Some(lin(&mut terms, out, &l));
                }
                Part::Inverter { input } => {
                    ops[i] = Some(lin(&mut terms, out, &[(slot(*input), -1.0)]))
                }
                Part::Pot { setting, input, .. } => {
                    ops[i] = Some(lin(&mut terms, out, &[(slot(*input), *setting)]))
                }
                Part::Multiplier { a, b } => {
                    ops[i] = Some(Op::Mul {
                        out,
                        a: slot(*a),
                        b: slot(*b),
                    })
                }
                Part::Function { input, table } => {
                    let start = tables.len() as u32;
                    tables.extend_from_slice(table);
                    ops[i] = Some(Op::Fun {
                        out,
                        src: slot(*input),
                        start,
                        end: tables.len() as u32,
                    });
                }
                Part::Integrator { inputs, ic } => {
                    let ic = match ic {
                        Ic::Value(v) => StateIc::Value(*v),
                        Ic::From(s) => StateIc::From(slot(*s)),
                    };
                    let start = terms.len() as u32;
                    deriv_terms.push(inputs.iter().map(|x| (slot(x.source), -x.gain)).collect());
                    states.push((
                        out,
                        StateKind::Integrator {
                            start,
                            end: start,
                            ic,
                        },
                    ));
                }
                Part::TimeBase { start, rate } => {
                    deriv_terms.push(vec![(one, *rate)]);
                    states.push((
                        out,
                        StateKind::TimeBase {
                            start: *start,
                            rate: *rate,
                        },
                    ))
                }
                Part::Reference { value } => constants.push((out, *value)),
                Part::Noise { intensity, seed } => noises.push((out, intensity.sqrt(), *seed)),
                Part::Switch { control, a, b } => {
                    ops[i] = Some(Op::Sel {
                        out,
                        ctrl: slot(*control),
                        a: slot(*a),
                        b: slot(*b),
                    })
                }
                Part::Limiter { inputs, lo, hi } => {
                    let l: Vec<(u32, f64)> =
                        inputs.iter().map(|x| (slot(x.source), -x.gain)).collect();
                    let Op::Lin { start, end, .. } = lin(&mut terms, out, &l) else {
                        unreachable!("lin makes a Lin")
                    };
                    ops[i] = Some(Op::Lim {
                        out,
                        start,
                        end,
                        k: limiters.len() as u32,
                    });
                    limiters.push(Limiter {
                        out,
                        start,
                        end,
                        lo: *lo,
                        hi: *hi,
                        regime: held_slot(),
                    });
                }
                Part::TrackHold { input, control } => {
                    let th = TrackHold {
                        src: slot(*input),
                        ctrl: slot(*control),
                        held: held_slot(),
                    };
                    ops[i] = Some(Op::Th {
                        out,
                        src: th.src,
                        ctrl: th.ctrl,
                        held: th.held,
                    });
                    track_holds.push(th);
                }
                Part::Comparator { inputs, hysteresis } => {
                    let start = terms.len() as u32;
                    terms.extend(inputs.iter().map(|x| Term {
                        src: slot(x.source),
                        coef: x.gain,
                    }));
                    comparators.push(Comparator {
                        slot: out,
                        start,
                        end: terms.len() as u32,
                        band: *hysteresis,
                    });
                }
            }
        }
        // Derivative terms after the tape's, contiguous, in state order.
        let mut derivs = Vec::with_capacity(states.len());
        for (k, dt) in deriv_terms.iter().enumerate() {
            let start = terms.len() as u32;
            terms.extend(dt.iter().map(|&(src, coef)| Term { src, coef }));
            let end = terms.len() as u32;
            derivs.push((start, end));
            if let StateKind::Integrator { ic, .. } = states[k].1 {
                states[k].1 = StateKind::Integrator { start, end, ic };
            }
        }
        constants.push((one, 1.0));

        // Order: strongly connected components of the instantaneous graph, in
        // topological order. Singletons without a self-edge are plain ops.
        let mut g = petgraph::graph::DiGraph::<(), ()>::with_capacity(n, terms.len());
        for _ in 0..n {
            g.add_node(());
        }
        for (i, e) in net.elements.iter().enumerate() {
            if e.kind().is_state() || e.kind().is_switched() {
                continue;
            }
            for s in e.part.sources() {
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
            let block_ops: Vec<Op> = members
                .iter()
                .map(|&m| ops[m].expect("loop members are computed elements"))
                .collect();
            let name = net
                .loops
                .iter()
                .find(|l| l.members.iter().any(|m| m.index() == members[0]))
                .map(|l| l.describe(&net.elements))
                .unwrap_or_else(|| {
                    members
                        .iter()
                        .map(|&m| net.elements[m].name.clone())
                        .collect::<Vec<_>>()
                        .join(", ")
                });
            let k = members.len();
            let linear = block_ops.iter().all(Op::is_lin);
            let inverse = if linear {
                // x_i = Σ_j M_ij x_j + u_i; build I − M and invert it once.
                let pos = |s: u32| members.iter().position(|&m| m as u32 == s);
                let mut a = nalgebra::DMatrix::<f64>::identity(k, k);
                for (r, op) in block_ops.iter().enumerate() {
                    let Op::Lin { start, end, .. } = *op else {
                        unreachable!("linear loop")
                    };
                    for t in &terms[start as usize..end as usize] {
                        if let Some(c) = pos(t.src) {
                            a[(r, c)] -= t.coef;
                        }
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
                    None => {
                        return Err(CompileError::SingularLoop {
                            cycle: name,
                            element: net.elements[members[0]].name.clone(),
                            id: ElementId(members[0] as u32),
                        })
                    }
                }
            } else {
                None
            };
            scratch_len = scratch_len.max(k * k + 4 * k);
            tape.push(Op::Loop {
                index: loops.len() as u32,
            });
            loops.push(LoopBlock {
                ops: block_ops,
                inverse,
                name,
            });
        }

        let n_slots = extra as usize;
        let tape = order_by_level(tape, &loops, &terms, &tables, n_slots);
        let mut prog = Program {
            n_values: n_slots,
            n_elements: n,
            derivs,
            tape,
            terms,
            tables,
            loops,
            constants,
            noises,
            states,
            amplifiers,
            comparators,
            limiters,
            track_holds,
            names: net
                .elements
                .iter()
                .map(|e| e.name.clone())
                .chain(std::iter::once("(one)".to_string()))
                .collect(),
            scratch_len,
            fast_derivs: None,
            fast_values: None,
            fast_nl: Columns::default(),
            fast_fold: Fold::FAST,
        };
        // The uncut rows where they fit, so a patch whose rows never filled
        // in computes exactly what it did before cutting existed; else the
        // cut rows. (Both are the same fold when nothing is cut.)
        if let Some(f) = prog.fold_by(Fold::FAST) {
            let cut = f.columns.len() > f.nl.len();
            let uncut = if cut {
                prog.fold_by(Fold::Nonlinear)
            } else {
                None
            };
            if let Some(u) = uncut {
                prog.set_fast_paths(&u);
                if prog.fast_derivs.is_some() && prog.fast_values.is_some() {
                    prog.fast_fold = Fold::Nonlinear;
                } else {
                    prog.fast_derivs = None;
                    prog.fast_values = None;
                    prog.fast_nl = Columns::default();
                    prog.set_fast_paths(&f);
                }
            } else {
                prog.set_fast_paths(&f);
            }
        }
        prog.check_indices();
        Ok(prog)
    }

    /// The folded form's rows as the evaluator's fast paths, each only when
    /// its rows are no larger than the tape work they replace (the rows of a
    /// chain of summers fill in). The tape costs about one dependent
    /// multiply-add per term; a row one independent multiply-add per entry,
    /// several in flight at once.
    fn set_fast_paths(&mut self, f: &crate::linear::Folded) {
        let work = 4 * (self.terms.len() + f.nl.len());
        let mut nl_entries: Vec<Entry> = Vec::new();
        let mut nl_steps = Vec::with_capacity(f.nl.len());
        let push = |row: &[Entry], entries: &mut Vec<Entry>| {
            let start = entries.len() as u32;
            entries.extend_from_slice(row);
            (start, entries.len() as u32)
        };
        let base = (self.states.len() + 1 + self.noises.len()) as u32;
        for (c, (_, col)) in f.columns.iter().enumerate() {
            let op = match col {
                Column::Lin(row) => {
                    let own = base + c as u32;
                    let link = match row.last() {
                        Some(&(last, _)) if last + 1 == own => Chain::Previous,
                        _ => Chain::Memory,
                    };
                    // Consecutive cut elements of one kind and length are one step.
                    let start = push(row, &mut nl_entries).0;
                    match nl_steps.last_mut() {
                        Some(NlStep::Lin {
                            len, count, chain, ..
                        }) if *len as usize == row.len() && *chain == link => *count += 1,
                        _ => nl_steps.push(NlStep::Lin {
                            len: row.len() as u32,
                            count: 1,
                            start,
                            chain: link,
                        }),
                    }
                    continue;
                }
                Column::Op(j) => &f.nl[*j].1,
            };
            nl_steps.push(match op {
                FoldedOp::Mul { a, b, .. } => NlStep::Mul {
                    a: push(a, &mut nl_entries),
                    b: push(b, &mut nl_entries),
                },
                FoldedOp::Fun {
                    src, start, end, ..
                } => NlStep::Fun {
                    src: push(src, &mut nl_entries),
                    start: *start,
                    end: *end,
                },
            });
        }
        let nnz_nl = nl_entries.len();
        let nnz: usize = f.derivs.iter().map(|r| r.len()).sum();
        if nnz + nnz_nl <= work {
            let rows: Vec<&[Entry]> = f.derivs.iter().map(|r| r.as_slice()).collect();
            self.fast_derivs = Some(Rows::by_length(&rows));
        }
        let computed = self.evaluation_order();
        let nnz_v: usize = computed.iter().map(|&s| f.rows[s as usize].len()).sum();
        if nnz_v + nnz_nl <= work {
            let mut ends = Vec::with_capacity(computed.len());
            let mut entries = Vec::with_capacity(nnz_v);
            for &s in &computed {
                entries.extend_from_slice(&f.rows[s as usize]);
                ends.push((s, entries.len() as u32));
            }
            self.fast_values = Some((ends, entries));
        }
        if self.fast_derivs.is_some() || self.fast_values.is_some() {
            self.fast_nl = Columns {
                steps: nl_steps,
                entries: nl_entries,
                count: f.columns.len(),
            };
        }
    }

    /// The same program with no fast paths: every evaluation runs the tape,
    /// so the folded rows (and the paths built on them) can be checked
    /// against it.
    pub fn tape_only(&self) -> Program {
        Program {
            fast_derivs: None,
            fast_values: None,
            fast_nl: Columns::default(),
            ..self.clone()
        }
    }

    /// Width of the folded form's inputs [states, 1, noise, columns].
    pub(crate) fn folded_width(&self) -> usize {
        self.states.len() + 1 + self.noises.len() + self.fast_nl.count
    }

    /// The invariant the evaluator's unchecked indexing relies on: every
    /// source is a slot, every folded column an input.
    fn check_indices(&self) {
        assert!(
            self.terms.iter().all(|t| (t.src as usize) < self.n_values),
            "term source out of range"
        );
        let width = self.folded_width();
        let base = self.states.len() + 1 + self.noises.len();
        // A column reads only the columns before it.
        let e = &self.fast_nl.entries;
        let reads_before = |r: (u32, u32), col: usize| {
            e[r.0 as usize..r.1 as usize]
                .iter()
                .all(|&(c, _)| (c as usize) < col)
        };
        let mut col = base;
        for step in &self.fast_nl.steps {
            match *step {
                NlStep::Lin {
                    len,
                    count,
                    start,
                    chain,
                } => {
                    for r in 0..count {
                        let s = start + r * len;
                        assert!(reads_before((s, s + len), col), "a column reads ahead");
                        match chain {
                            Chain::Memory => {}
                            Chain::Previous => assert!(
                                len > 0 && e[(s + len - 1) as usize].0 as usize + 1 == col,
                                "a chained row's last entry is the column before it"
                            ),
                        }
                        col += 1;
                    }
                }
                NlStep::Mul { a, b } => {
                    assert!(
                        reads_before(a, col) && reads_before(b, col),
                        "a column reads ahead"
                    );
                    col += 1;
                }
                NlStep::Fun { src, start, end } => {
                    assert!(start < end && (end as usize) <= self.tables.len());
                    assert!(reads_before(src, col), "a column reads ahead");
                    col += 1;
                }
            }
        }
        assert_eq!(col, width, "the steps compute every column");
        if let Some(rows) = &self.fast_derivs {
            assert!(rows.width() <= width, "folded column out of range");
        }
        if let Some((ends, e)) = &self.fast_values {
            assert!(
                e.iter().all(|&(c, _)| (c as usize) < width),
                "folded column out of range"
            );
            assert!(ends.iter().all(|&(s, _)| (s as usize) < self.n_values));
        }
    }

    /// Number of element slots (slot i = element i).
    pub fn n_slots(&self) -> usize {
        self.n_elements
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
        let mut v = Vec::with_capacity(self.n_values);
        for op in &self.tape {
            match op {
                Op::Loop { index } => {
                    v.extend(self.loops[*index as usize].ops.iter().map(|o| o.out()))
                }
                other => v.push(other.out()),
            }
        }
        v
    }
}

/// Reorders a topologically sorted tape by dependency level, and within a
/// level by instruction kind and length: the order stays valid (every op's
/// sources lie at lower levels) while runs of alike instructions keep the
/// branch predictor on track and independent ops overlap in the pipeline.
fn order_by_level(
    tape: Vec<Op>,
    loops: &[LoopBlock],
    terms: &[Term],
    tables: &[(f64, f64)],
    n_slots: usize,
) -> Vec<Op> {
    let _ = tables;
    let mut level = vec![0u32; n_slots];
    let sources = |op: &Op, out: &mut Vec<u32>| {
        out.clear();
        match *op {
            Op::Lin { start, end, .. } => {
                out.extend(terms[start as usize..end as usize].iter().map(|t| t.src))
            }
            Op::Mul { a, b, .. } => out.extend([a, b]),
            Op::Fun { src, .. } => out.push(src),
            Op::Sel { ctrl, a, b, .. } => out.extend([ctrl, a, b]),
            Op::Lim { start, end, .. } => {
                out.extend(terms[start as usize..end as usize].iter().map(|t| t.src))
            }
            Op::Th { src, ctrl, .. } => out.extend([src, ctrl]),
            Op::Loop { .. } => {}
        }
    };
    let mut buf = Vec::new();
    let mut keyed: Vec<(u32, u8, u32, usize, Op)> = Vec::with_capacity(tape.len());
    for (i, op) in tape.iter().enumerate() {
        let members: Vec<Op> = match op {
            Op::Loop { index } => loops[*index as usize].ops.clone(),
            other => vec![*other],
        };
        let mut lv = 0;
        for m in &members {
            sources(m, &mut buf);
            for &s in &buf {
                if !members.iter().any(|x| x.out() == s) {
                    lv = lv.max(level[s as usize] + 1);
                }
            }
        }
        for m in &members {
            level[m.out() as usize] = lv;
        }
        let (kind, len) = match *op {
            Op::Lin { start, end, .. } => (0u8, end - start),
            Op::Mul { .. } => (1, 0),
            Op::Fun { .. } => (2, 0),
            Op::Sel { .. } => (3, 0),
            Op::Lim { start, end, .. } => (4, end - start),
            Op::Th { .. } => (5, 0),
            Op::Loop { .. } => (6, 0),
        };
        keyed.push((lv, kind, len, i, *op));
    }
    keyed.sort_by_key(|k| (k.0, k.1, k.2, k.3));
    keyed.into_iter().map(|k| k.4).collect()
}

#[cfg(test)]
mod fast_path_tests {
    use super::*;
    use anacomp_netlist::{validate, ValidateOptions};

    /// Figure 16's summers cut out of their readers' rows by `Fold::FAST`.
    const CUT_FIG16: usize = 0;

    fn compiled(rel: &str) -> Program {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(rel);
        let p = anacomp_patch::load_file(&path).unwrap();
        let (n, _) = validate(&p, ValidateOptions::default()).unwrap();
        Program::compile(&n).unwrap()
    }

    /// The nonlinear bench patches take both folded paths, with their
    /// multipliers as columns (their rows fit uncut, so none is cut): the
    /// tape is left for what cannot be folded.
    #[test]
    fn multipliers_are_folded_columns() {
        for (rel, muls, cut) in [
            ("patchboards/er1193-fig16.yaml", 2, CUT_FIG16),
            ("crates/run/benches/patches/van-der-pol.yaml", 2, 0),
            ("crates/run/benches/patches/lorenz.yaml", 2, 0),
        ] {
            let p = compiled(rel);
            let ops = p
                .fast_nl
                .steps
                .iter()
                .filter(|s| matches!(s, NlStep::Mul { .. } | NlStep::Fun { .. }))
                .count();
            assert_eq!(ops, muls, "{rel}");
            assert_eq!(p.fast_nl.count, muls + cut, "{rel}");
            assert!(p.fast_derivs.is_some(), "{rel}: derivatives folded");
            assert!(p.fast_values.is_some(), "{rel}: values folded");
            let (ends, e) = p.fast_values.as_ref().unwrap();
            eprintln!(
                "{rel}: {} terms, {} value entries over {} slots, {} derivative entries, {} nonlinear entries",
                p.terms.len(),
                e.len(),
                ends.len(),
                p.fast_derivs.as_ref().unwrap().nnz(),
                p.fast_nl.entries.len()
            );
        }
    }
}
