//! The linear form of a patch without multipliers or function generators:
//! every slot as a linear combination of the states, the constant one and
//! the noise inputs, v = C·[y; 1; n], and so the derivatives dy = F·[y; 1; n].
//!
//! The compiler uses F as a fast path for the intermediate stages of a step
//! (which need only derivatives): a sparse matrix–vector product has no
//! dependency chain, where the tape's ops wait on one another. The same
//! matrices are the state-space model (A, B, C) that the statistics read.

use crate::compile::{Op, Program};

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
    /// Whether an instruction is a linear combination of its inputs.
    fn is_linear(&self, op: &Op) -> bool {
        match op {
            Op::Lin { .. } => true,
            Op::Mul { .. } | Op::Fun { .. } | Op::Sel { .. } | Op::Lim { .. } | Op::Th { .. } => {
                false
            }
            Op::Loop { index } => self.loops[*index as usize]
                .ops
                .iter()
                .all(|m| self.is_linear(m)),
        }
    }

    /// The linear form, or None when the patch has a multiplier or a
    /// function generator (then it is not linear in its states). Every
    /// instruction of the tape decides: only [`Op::Lin`] has a row.
    pub fn linear_form(&self) -> Option<LinearForm> {
        // A quick look first: most nonlinear patches are refused here.
        if !self.comparators.is_empty() || !self.tape.iter().all(|op| self.is_linear(op)) {
            return None;
        }
        let n_states = self.states.len();
        let n_noise = self.noises.len();
        let one = n_states as u32;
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
        for op in &self.tape {
            match *op {
                Op::Lin { out, start, end } => rows[out as usize] = combine(&rows, start, end),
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
        Some(LinearForm {
            n_states,
            n_noise,
            rows,
            derivs,
        })
    }
}
