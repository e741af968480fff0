//! The folded form of a patch: every slot as a linear combination of the
//! states, the constant one, the noise inputs and the outputs of its
//! multipliers and function generators, v = C·x with x = [y; 1; n; w], and
//! so the derivatives dy = F·x. Each nonlinear output w_j is itself its op
//! applied to rows over the inputs before it.
//!
//! The compiler uses F as a fast path for the intermediate stages of a step
//! (which need only derivatives): a few sparse dot products have no
//! dependency chain, where the tape's ops wait on one another. For a patch
//! without multipliers or function generators (no w), the same matrices are
//! the state-space model (A, B, C) that the statistics read: its
//! [`LinearForm`].
//!
//! A chain of summers fills the rows in (each reads the one before, so its
//! row grows with the chain). For the fast paths the fold therefore cuts
//! ([`Fold::Cut`]): a linear element whose folded row would be much longer
//! than its own inputs becomes a column of w too, computed from its inputs'
//! short rows, and its readers see one entry. Every row then stays about as
//! long as its element's inputs, and a whole step is a sequence of short
//! dot products over one buffer in topological order.

use crate::compile::{Entry, Op, Program};

/// Sparse rows over the inputs [states, one, noise generators].
#[derive(Debug, Clone, PartialEq)]
pub struct LinearForm {
    pub n_states: usize,
    pub n_noise: usize,
    /// Per slot (element order): (input column, coefficient), sorted by column.
    pub rows: Vec<Vec<(u32, f64)>>,
    /// Per state: its derivative's row.
    pub derivs: Vec<Vec<(u32, f64)>>,
}

impl LinearForm {
    /// Column of the constant one.
    pub fn one_col(&self) -> u32 {
        self.n_states as u32
    }

    /// Column of noise generator `j` (in patch order).
    pub fn noise_col(&self, j: usize) -> u32 {
        (self.n_states + 1 + j) as u32
    }

    pub fn width(&self) -> usize {
        self.n_states + 1 + self.n_noise
    }
}

/// A multiplier or function generator of the folded form: its output is an
/// input column, computed from rows over the columns before it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum FoldedOp {
    /// (row a · x)(row b · x); `slots` are the slots the rows are of.
    Mul {
        a: Vec<Entry>,
        b: Vec<Entry>,
        slots: (u32, u32),
    },
    /// The table `tables[start..end]` at (row · x), the row of slot `from`.
    Fun {
        src: Vec<Entry>,
        from: u32,
        start: u32,
        end: u32,
    },
}

/// What the fold makes a column of x, beyond the states, the one and the
/// noise inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Fold {
    /// Nothing: a multiplier or function generator makes the fold None (the
    /// linear form, rows over the inputs alone).
    Linear,
    /// The multipliers and function generators; every linear element is
    /// folded into its readers however long its row grows (the matrix
    /// path's form, whose columns past the inputs are its tail's ops).
    Nonlinear,
    /// As `Nonlinear`, and also every linear element whose folded row would
    /// have more than `factor` entries per input it has: it becomes a column,
    /// computed from its inputs' rows, and its readers read that one column.
    Cut { factor: u32 },
}

impl Fold {
    /// The rule of the evaluator's fast paths and the folded RK4 (measured
    /// in docs/performance.md, "Nonlinear patches against their
    /// hand-compiled floors").
    pub(crate) const FAST: Fold = Fold::Cut { factor: 2 };
}

/// A column of w: an op's output, or a linear element that was cut.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Column {
    /// The nonlinear op `nl[index]`.
    Op(usize),
    /// A cut linear element: its row over the columns before it.
    Lin(Vec<Entry>),
}

/// The folded form with its columns: x = [states, 1, noise, w].
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Folded {
    pub n_states: usize,
    pub n_noise: usize,
    /// Per nonlinear op, in column order: (its slot, its op).
    pub nl: Vec<(u32, FoldedOp)>,
    /// Per column of w, in order: (its slot, what computes it). Without cuts
    /// these are the ops of `nl`, one for one.
    pub columns: Vec<(u32, Column)>,
    /// Per slot (element order): its row over x.
    pub rows: Vec<Vec<Entry>>,
    /// Per state: its derivative's row over x.
    pub derivs: Vec<Vec<Entry>>,
}

fn axpy(acc: &mut Vec<(u32, f64)>, coef: f64, row: &[(u32, f64)]) {
    // Merge two sorted sparse rows; rows are short, so a merge beats a map.
    let mut out = Vec::with_capacity(acc.len() + row.len());
    let (mut i, mut j) = (0, 0);
    while i < acc.len() || j < row.len() {
        if j == row.len() || (i < acc.len() && acc[i].0 < row[j].0) {
            out.push(acc[i]);
            i += 1;
        } else if i == acc.len() || row[j].0 < acc[i].0 {
            out.push((row[j].0, coef * row[j].1));
            j += 1;
        } else {
            out.push((acc[i].0, acc[i].1 + coef * row[j].1));
            i += 1;
            j += 1;
        }
    }
    out.retain(|e| e.1 != 0.0);
    *acc = out;
}

impl Program {
    /// The linear form, or None when the patch has a multiplier, a function
    /// generator or a switching element (then it is not linear in its
    /// states).
    pub fn linear_form(&self) -> Option<LinearForm> {
        let f = self.fold(false)?;
        debug_assert!(f.columns.is_empty());
        Some(LinearForm {
            n_states: f.n_states,
            n_noise: f.n_noise,
            rows: f.rows,
            derivs: f.derivs,
        })
    }

    /// The folded form. With `nonlinear`, multipliers and function
    /// generators become columns of x; without, they make it None. No linear
    /// element is cut.
    pub(crate) fn fold(&self, nonlinear: bool) -> Option<Folded> {
        self.fold_by(if nonlinear {
            Fold::Nonlinear
        } else {
            Fold::Linear
        })
    }

    /// The folded form by `rule`. Switching elements (held state, events)
    /// and nonlinear loops always make it None. Every instruction of the
    /// tape decides.
    pub(crate) fn fold_by(&self, rule: Fold) -> Option<Folded> {
        let nonlinear = match rule {
            Fold::Linear => false,
            Fold::Nonlinear | Fold::Cut { .. } => true,
        };
        if !self.comparators.is_empty() {
            return None;
        }
        let n_states = self.states.len();
        let n_noise = self.noises.len();
        let one = n_states as u32;
        let base = one + 1 + n_noise as u32;
        let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); self.n_values];
        for (k, &(s, _)) in self.states.iter().enumerate() {
            rows[s as usize] = vec![(k as u32, 1.0)];
        }
        for &(s, v) in &self.constants {
            rows[s as usize] = if v == 0.0 { Vec::new() } else { vec![(one, v)] };
        }
        for (j, &(s, _, _)) in self.noises.iter().enumerate() {
            rows[s as usize] = vec![(one + 1 + j as u32, 1.0)];
        }
        let combine = |rows: &Vec<Vec<(u32, f64)>>, start: u32, end: u32| {
            let mut acc = Vec::new();
            for t in &self.terms[start as usize..end as usize] {
                axpy(&mut acc, t.coef, &rows[t.src as usize]);
            }
            acc
        };
        let mut nl: Vec<(u32, FoldedOp)> = Vec::new();
        let mut columns: Vec<(u32, Column)> = Vec::new();
        for op in &self.tape {
            match *op {
                Op::Lin { out, start, end } => {
                    let row = combine(&rows, start, end);
                    let cut = match rule {
                        Fold::Cut { factor } => row.len() > (factor * (end - start)) as usize,
                        Fold::Linear | Fold::Nonlinear => false,
                    };
                    rows[out as usize] = if cut {
                        let col = base + columns.len() as u32;
                        columns.push((out, Column::Lin(row)));
                        vec![(col, 1.0)]
                    } else {
                        row
                    };
                }
                Op::Mul { out, a, b } if nonlinear => {
                    let f = FoldedOp::Mul {
                        a: rows[a as usize].clone(),
                        b: rows[b as usize].clone(),
                        slots: (a, b),
                    };
                    rows[out as usize] = vec![(base + columns.len() as u32, 1.0)];
                    columns.push((out, Column::Op(nl.len())));
                    nl.push((out, f));
                }
                Op::Fun {
                    out,
                    src,
                    start,
                    end,
                } if nonlinear => {
                    let f = FoldedOp::Fun {
                        src: rows[src as usize].clone(),
                        from: src,
                        start,
                        end,
                    };
                    rows[out as usize] = vec![(base + columns.len() as u32, 1.0)];
                    columns.push((out, Column::Op(nl.len())));
                    nl.push((out, f));
                }
                Op::Loop { index } => {
                    let block = &self.loops[index as usize];
                    // A loop with a nonlinear member has no inverse.
                    let inv = block.inverse.as_ref()?;
                    let k = block.ops.len();
                    for m in &block.ops {
                        rows[m.out() as usize].clear();
                    }
                    let mut us: Vec<Vec<(u32, f64)>> = Vec::with_capacity(k);
                    for m in &block.ops {
                        match *m {
                            Op::Lin { start, end, .. } => us.push(combine(&rows, start, end)),
                            Op::Mul { .. }
                            | Op::Fun { .. }
                            | Op::Sel { .. }
                            | Op::Lim { .. }
                            | Op::Th { .. }
                            | Op::Loop { .. } => return None,
                        }
                    }
                    for (r, m) in block.ops.iter().enumerate() {
                        let mut acc = Vec::new();
                        for (c, u) in us.iter().enumerate() {
                            axpy(&mut acc, inv[r * k + c], u);
                        }
                        rows[m.out() as usize] = acc;
                    }
                }
                Op::Mul { .. }
                | Op::Fun { .. }
                | Op::Sel { .. }
                | Op::Lim { .. }
                | Op::Th { .. } => return None,
            }
        }
        let derivs = self
            .derivs
            .iter()
            .map(|&(s, e)| combine(&rows, s, e))
            .collect();
        rows.truncate(self.n_elements);
        Some(Folded {
            n_states,
            n_noise,
            nl,
            columns,
            rows,
            derivs,
        })
    }
}
