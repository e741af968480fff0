//! Evaluating the tape: the inner loop of every run.

use anacomp_netlist::Mode;

use crate::compile::{Chain, Columns, LoopBlock, NlStep, Op, Program, StateIc, StateKind};
use crate::noise::gaussian;

/// The mutable side of a program: one value per slot and loop scratch.
/// Several workspaces can share one program (parallel sweeps).
#[derive(Debug, Clone)]
pub struct Workspace {
    pub values: Vec<f64>,
    scratch: Vec<f64>,
    /// [states, 1, noise] for the folded linear form.
    inputs: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    #[error(
        "the nonlinear algebraic loop {cycle} did not converge in {iterations} Newton iterations \
         (residual {residual:.3e}); the loop may have no solution at this point, \
         or it may need an integrator to break it"
    )]
    LoopDidNotConverge {
        cycle: String,
        iterations: usize,
        residual: f64,
    },
    #[error(
        "the IC inputs depend on each other through the integrators {names}; IC mode cannot settle"
    )]
    IcLoop { names: String },
    #[error(
        "the switching elements {names} switch back and forth without end at one instant: \
         a comparator's (or limiter's) input depends on its own output through no integrator; \
         give it a hysteresis band wider than that jump, or put an integrator in the path"
    )]
    Chatter { names: String },
}

const NEWTON_MAX_ITER: usize = 50;

impl Program {
    pub fn new_workspace(&self) -> Workspace {
        let mut values = vec![0.0; self.n_values];
        for &(s, v) in &self.constants {
            values[s as usize] = v;
        }
        for c in &self.comparators {
            values[c.slot as usize] = 1.0;
        }
        Workspace {
            values,
            scratch: vec![0.0; self.scratch_len],
            inputs: vec![0.0; self.folded_width()],
        }
    }

    /// Sets every noise generator to its value for noise period `tick` of
    /// length `clock`: a held Gaussian of variance q/clock, whose integral
    /// over time has the variance of white noise of intensity q.
    pub fn set_noise(&self, ws: &mut Workspace, tick: u64, clock: f64) {
        let inv = 1.0 / clock.sqrt();
        for &(s, sq, seed) in &self.noises {
            ws.values[s as usize] = sq * inv * gaussian(seed, tick);
        }
    }

    /// Computes every slot from the state vector `y`.
    pub fn eval(&self, ws: &mut Workspace, y: &[f64]) -> Result<(), EvalError> {
        if let Some((ends, entries)) = &self.fast_values {
            self.gather_inputs(ws, y);
            let v = &mut ws.values;
            for (k, &(s, _)) in self.states.iter().enumerate() {
                v[s as usize] = y[k];
            }
            let x = &ws.inputs[..];
            let mut start = 0usize;
            for &(slot, end) in ends {
                v[slot as usize] = dot(&entries[start..end as usize], x);
                start = end as usize;
            }
            return Ok(());
        }
        let v = &mut ws.values;
        for (k, &(s, _)) in self.states.iter().enumerate() {
            v[s as usize] = y[k];
        }
        for op in &self.tape {
            // The linear combination is most of every tape: one compare
            // ahead of the dispatch over the rarer ops keeps its cost what it
            // was before the switching ops joined the match.
            if let Op::Lin { out, start, end } = *op {
                v[out as usize] = lin(&self.terms[start as usize..end as usize], v);
                continue;
            }
            match *op {
                Op::Loop { index } => {
                    self.solve_loop(&self.loops[index as usize], v, &mut ws.scratch)?
                }
                op => {
                    let x = self.op_value(op, v);
                    v[op.out() as usize] = x;
                }
            }
        }
        Ok(())
    }

    #[inline(always)]
    fn op_value(&self, op: Op, v: &[f64]) -> f64 {
        match op {
            Op::Lin { start, end, .. } => lin(&self.terms[start as usize..end as usize], v),
            Op::Mul { a, b, .. } => v[a as usize] * v[b as usize],
            Op::Fun {
                src, start, end, ..
            } => interpolate(&self.tables[start as usize..end as usize], v[src as usize]),
            Op::Sel { ctrl, a, b, .. } => {
                if v[ctrl as usize] > 0.0 {
                    v[a as usize]
                } else {
                    v[b as usize]
                }
            }
            Op::Lim { start, end, k, .. } => {
                let l = &self.limiters[k as usize];
                let r = v[l.regime as usize];
                if r > 0.0 {
                    l.hi
                } else if r < 0.0 {
                    l.lo
                } else {
                    lin(&self.terms[start as usize..end as usize], v)
                }
            }
            Op::Th {
                src, ctrl, held, ..
            } => {
                if v[ctrl as usize] > 0.0 {
                    v[src as usize]
                } else {
                    v[held as usize]
                }
            }
            Op::Loop { .. } => unreachable!("loops are solved as blocks"),
        }
    }

    fn solve_loop(
        &self,
        block: &LoopBlock,
        v: &mut [f64],
        scratch: &mut [f64],
    ) -> Result<(), EvalError> {
        let k = block.ops.len();
        if let Some(inv) = &block.inverse {
            // u = the members evaluated with the loop opened (members read as 0).
            let (u, _) = scratch.split_at_mut(k);
            for op in &block.ops {
                v[op.out() as usize] = 0.0;
            }
            for (i, op) in block.ops.iter().enumerate() {
                u[i] = self.op_value(*op, v);
            }
            for (r, op) in block.ops.iter().enumerate() {
                let row = &inv[r * k..(r + 1) * k];
                let x: f64 = row.iter().zip(u.iter()).map(|(a, b)| a * b).sum();
                v[op.out() as usize] = x;
            }
            return Ok(());
        }
        // Newton on r(x) = x − f(x), warm-started from the previous values.
        let (x, rest) = scratch.split_at_mut(k);
        let (r, rest) = rest.split_at_mut(k);
        let (dx, rest) = rest.split_at_mut(k);
        let (fx, rest) = rest.split_at_mut(k);
        let jac = &mut rest[..k * k];
        for (i, op) in block.ops.iter().enumerate() {
            x[i] = v[op.out() as usize];
        }
        let mut residual = f64::INFINITY;
        let mut iterations = 0;
        for it in 0..=NEWTON_MAX_ITER {
            iterations = it;
            self.loop_residual(block, v, x, fx, r);
            residual = r.iter().fold(0.0f64, |m, e| m.max(e.abs()));
            let scale = x.iter().fold(1.0f64, |m, e| m.max(e.abs()));
            if residual <= 1e-13 * scale {
                for (i, op) in block.ops.iter().enumerate() {
                    v[op.out() as usize] = x[i];
                }
                return Ok(());
            }
            if it == NEWTON_MAX_ITER {
                break;
            }
            // Forward-difference Jacobian of r.
            for c in 0..k {
                let h = 1e-7 * x[c].abs().max(1.0);
                let keep = x[c];
                x[c] = keep + h;
                self.loop_residual(block, v, x, fx, dx);
                x[c] = keep;
                for row in 0..k {
                    jac[row * k + c] = (dx[row] - r[row]) / h;
                }
            }
            for i in 0..k {
                dx[i] = -r[i];
            }
            if !solve_in_place(jac, dx, k) {
                break;
            }
            for i in 0..k {
                x[i] += dx[i];
            }
            if x.iter().any(|e| !e.is_finite()) {
                break;
            }
        }
        Err(EvalError::LoopDidNotConverge {
            cycle: block.name.clone(),
            iterations,
            residual,
        })
    }

    fn loop_residual(
        &self,
        block: &LoopBlock,
        v: &mut [f64],
        x: &[f64],
        fx: &mut [f64],
        r: &mut [f64],
    ) {
        for (i, op) in block.ops.iter().enumerate() {
            v[op.out() as usize] = x[i];
        }
        for (i, op) in block.ops.iter().enumerate() {
            fx[i] = self.op_value(*op, v);
        }
        for i in 0..x.len() {
            r[i] = x[i] - fx[i];
        }
    }

    /// State derivatives in `mode`, from values computed by [`Program::eval`].
    pub fn derivs(&self, ws: &Workspace, mode: Mode, dy: &mut [f64]) {
        if mode != Mode::Op {
            dy.fill(0.0);
            return;
        }
        let v = ws.values.as_slice();
        for (d, &(start, end)) in dy.iter_mut().zip(&self.derivs) {
            *d = lin(&self.terms[start as usize..end as usize], v);
        }
    }

    /// Only the state derivatives at `y`, the work of a solver's inner
    /// stages. Uses the folded linear form when the patch has one (the slot
    /// values in `ws` are then not updated), else the tape.
    pub fn derivs_at(
        &self,
        ws: &mut Workspace,
        mode: Mode,
        y: &[f64],
        dy: &mut [f64],
    ) -> Result<(), EvalError> {
        let Some(rows) = &self.fast_derivs else {
            return self.rhs(ws, mode, y, dy);
        };
        if mode != Mode::Op {
            dy.fill(0.0);
            return Ok(());
        }
        self.gather_inputs(ws, y);
        rows.apply(&ws.inputs, dy);
        Ok(())
    }

    /// Copies the noise generators' current values from one workspace to
    /// another (drawing them once per noise period, not once per workspace).
    pub fn copy_noise(&self, from: &Workspace, to: &mut Workspace) {
        for &(s, _, _) in &self.noises {
            to.values[s as usize] = from.values[s as usize];
        }
    }

    /// Writes the held noise values into `u[1..]` (u = [1, noise…] of
    /// [`LtiRk4`]'s buffers).
    pub fn lti_noise(&self, ws: &Workspace, u: &mut [f64]) {
        for (j, &(s, _, _)) in self.noises.iter().enumerate() {
            u[1 + j] = ws.values[s as usize];
        }
    }

    /// Gathers the inputs [y, 1, noise] of the folded form and computes its
    /// nonlinear columns, so its rows are plain dot products.
    #[inline]
    fn gather_inputs(&self, ws: &mut Workspace, y: &[f64]) {
        // The rows read their columns unchecked: a workspace of another
        // program must not reach them.
        assert!(
            ws.inputs.len() >= self.folded_width(),
            "a workspace of another program"
        );
        let n = y.len();
        let x = &mut ws.inputs;
        x[..n].copy_from_slice(y);
        x[n] = 1.0;
        for (j, &(s, _, _)) in self.noises.iter().enumerate() {
            x[n + 1 + j] = ws.values[s as usize];
        }
        fill_nl(&self.fast_nl, &self.tables, n + 1 + self.noises.len(), x);
    }

    /// The right-hand side in one call: eval then derivs.
    pub fn rhs(
        &self,
        ws: &mut Workspace,
        mode: Mode,
        y: &[f64],
        dy: &mut [f64],
    ) -> Result<(), EvalError> {
        self.eval(ws, y)?;
        self.derivs(ws, mode, dy);
        Ok(())
    }

    /// The state in IC mode: numeric ICs directly, IC inputs by letting the
    /// IC network settle (each pass fixes at least one more integrator when
    /// the IC inputs do not depend on one another).
    pub fn initial_state(&self, ws: &mut Workspace, y: &mut [f64]) -> Result<(), EvalError> {
        for (k, &(_, kind)) in self.states.iter().enumerate() {
            y[k] = match kind {
                StateKind::Integrator {
                    ic: StateIc::Value(v),
                    ..
                } => v,
                StateKind::Integrator {
                    ic: StateIc::From(_),
                    ..
                } => 0.0,
                StateKind::TimeBase { start, .. } => start,
            };
        }
        let dependent: Vec<(usize, u32)> = self
            .states
            .iter()
            .enumerate()
            .filter_map(|(k, &(_, kind))| match kind {
                StateKind::Integrator {
                    ic: StateIc::From(s),
                    ..
                } => Some((k, s)),
                StateKind::Integrator {
                    ic: StateIc::Value(_),
                    ..
                }
                | StateKind::TimeBase { .. } => None,
            })
            .collect();
        if dependent.is_empty() {
            return self.settle_switches(ws, y);
        }
        for _ in 0..=dependent.len() + 1 {
            self.eval(ws, y)?;
            let mut changed = false;
            for &(k, s) in &dependent {
                let new = -ws.values[s as usize];
                if new.to_bits() != y[k].to_bits() {
                    y[k] = new;
                    changed = true;
                }
            }
            if !changed {
                return self.settle_switches(ws, y);
            }
        }
        let names = dependent
            .iter()
            .map(|&(k, _)| self.names[self.states[k].0 as usize].clone())
            .collect::<Vec<_>>()
            .join(", ");
        Err(EvalError::IcLoop { names })
    }

    /// The first slot, in evaluation order (states first), holding a NaN or
    /// infinity; used to name the culprit when a run goes non-finite.
    pub fn first_non_finite(&self, ws: &Workspace) -> Option<u32> {
        let v = &ws.values;
        self.states
            .iter()
            .map(|s| s.0)
            .chain(self.evaluation_order())
            .find(|&s| !v[s as usize].is_finite())
    }
}

/// Σ coef·v[src]: the one inner loop of a linear patch.
#[inline(always)]
pub(crate) fn lin(terms: &[crate::compile::Term], v: &[f64]) -> f64 {
    let mut acc = 0.0;
    for t in terms {
        debug_assert!((t.src as usize) < v.len());
        // SAFETY: `Program::compile` only emits sources that are slots of the
        // netlist, and every workspace has exactly `n_values` values
        // (`Program::check_indices` asserts both at compile time).
        acc += t.coef * unsafe { *v.get_unchecked(t.src as usize) };
    }
    acc
}

/// The columns of the folded form's x from `base` on: each cut linear
/// element's row, or each op of `steps` at the rows of its operands (ranges
/// of `entries`), over the columns before it. Shared by the evaluator's fast paths and
/// [`crate::FoldedRk4`].
#[inline(always)]
pub(crate) fn fill_nl(cols: &Columns, tables: &[(f64, f64)], base: usize, x: &mut [f64]) {
    debug_assert!(x.len() >= base + cols.count);
    let entries = &cols.entries[..];
    let row = |r: (u32, u32), x: &[f64]| dot(&entries[r.0 as usize..r.1 as usize], x);
    let mut j = base;
    for step in &cols.steps {
        match *step {
            NlStep::Lin {
                len,
                count,
                start,
                chain,
            } => {
                let (len, count, start) = (len as usize, count as usize, start as usize);
                j = fill_lin(
                    &entries[start..start + len * count],
                    (len, count),
                    chain,
                    j,
                    x,
                );
            }
            NlStep::Mul { a, b } => {
                x[j] = row(a, x) * row(b, x);
                j += 1;
            }
            NlStep::Fun { src, start, end } => {
                x[j] = interpolate(&tables[start as usize..end as usize], row(src, x));
                j += 1;
            }
        }
    }
}

/// A run of `count` cut columns from column `j` on, rows of `len` entries
/// packed in `e`; returns the column after the run. Out of line, like
/// [`Rows::apply`]'s kernels.
#[inline(never)]
fn fill_lin(
    e: &[(u32, f64)],
    (len, count): (usize, usize),
    chain: Chain,
    mut j: usize,
    x: &mut [f64],
) -> usize {
    // Each row reads only the columns before its own
    // (`Program::check_indices`), so the run is computed in order.
    macro_rules! fixed {
        ($l:literal) => {
            match chain {
                Chain::Memory => {
                    for r in e.chunks_exact($l) {
                        let r: &[(u32, f64); $l] = r.try_into().unwrap();
                        x[j] = dot_fixed(r, x);
                        j += 1;
                    }
                }
                // The last entry is x[j − 1], just computed: the
                // same sum, its last term from a register.
                Chain::Previous => {
                    let mut prev = x[j - 1];
                    for r in e.chunks_exact($l) {
                        let r: &[(u32, f64); $l] = r.try_into().unwrap();
                        let (head, last) = r.split_at($l - 1);
                        let mut acc = 0.0;
                        for &(c, coef) in head {
                            // SAFETY: as in `dot_fixed`.
                            acc += coef * unsafe { *x.get_unchecked(c as usize) };
                        }
                        acc += last[0].1 * prev;
                        x[j] = acc;
                        prev = acc;
                        j += 1;
                    }
                }
            }
        };
    }
    match len {
        1 => fixed!(1),
        2 => fixed!(2),
        3 => fixed!(3),
        4 => fixed!(4),
        5 => fixed!(5),
        6 => fixed!(6),
        7 => fixed!(7),
        8 => fixed!(8),
        // Empty rows (a summer of nothing) and long ones.
        _ => {
            for r in 0..count {
                x[j] = dot(&e[r * len..(r + 1) * len], x);
                j += 1;
            }
        }
    }
    j
}

/// Sparse rows grouped by their length, each with the place its value goes:
/// a run of rows of one length is one loop of a kernel of that fixed length,
/// with no branch per entry and one predictable branch per row (a row loop
/// of varying length mispredicts its exit at nearly every row).
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Rows {
    /// (row length, number of rows) per run, in order.
    runs: Vec<(u32, u32)>,
    /// Per row, in run order: the index of its value in the output.
    targets: Vec<u32>,
    entries: Vec<(u32, f64)>,
    /// One more than the largest column and the largest target.
    width: usize,
    n_out: usize,
    dispatch: Dispatch,
}

/// How [`Rows::apply`] runs its rows.
#[derive(Debug, Clone, Default, PartialEq)]
enum Dispatch {
    /// One fixed-length kernel per run: for many rows of few lengths.
    #[default]
    ByLength,
    /// One loop per row, in row order (`ends` holds each row's end): for a
    /// small patch, whose runs are a row or two each, a jump per run would
    /// cost more than the row loop's exit.
    PerRow { ends: Vec<u32> },
}

impl Rows {
    /// `rows[r]` to `out[r]`, grouped by length (the sums are the same; only
    /// the order in which the rows are computed changes).
    pub(crate) fn by_length(rows: &[&[(u32, f64)]]) -> Rows {
        let width = |e: &[(u32, f64)]| e.iter().map(|e| e.0 as usize + 1).max().unwrap_or(0);
        let mut lengths: Vec<usize> = rows.iter().map(|r| r.len()).collect();
        lengths.sort_unstable();
        lengths.dedup();
        if rows.len() < 16 || rows.len() < 4 * lengths.len() {
            let mut entries = Vec::new();
            let mut ends = Vec::with_capacity(rows.len());
            for row in rows {
                entries.extend_from_slice(row);
                ends.push(entries.len() as u32);
            }
            return Rows {
                n_out: rows.len(),
                width: width(&entries),
                entries,
                dispatch: Dispatch::PerRow { ends },
                ..Rows::default()
            };
        }
        let mut order: Vec<usize> = (0..rows.len()).collect();
        order.sort_by_key(|&r| rows[r].len());
        let mut out = Rows {
            n_out: rows.len(),
            ..Rows::default()
        };
        for r in order {
            let row = rows[r];
            match out.runs.last_mut() {
                Some((len, count)) if *len as usize == row.len() => *count += 1,
                _ => out.runs.push((row.len() as u32, 1)),
            }
            out.targets.push(r as u32);
            out.entries.extend_from_slice(row);
        }
        out.width = out
            .entries
            .iter()
            .map(|e| e.0 as usize + 1)
            .max()
            .unwrap_or(0);
        out
    }

    /// Number of entries.
    pub(crate) fn nnz(&self) -> usize {
        self.entries.len()
    }

    /// The largest column read plus one.
    pub(crate) fn width(&self) -> usize {
        self.width
    }

    /// out[target] = row · x for every row.
    #[inline(always)]
    pub(crate) fn apply(&self, x: &[f64], out: &mut [f64]) {
        debug_assert!(x.len() >= self.width && out.len() >= self.n_out);
        match &self.dispatch {
            Dispatch::PerRow { ends } => {
                let mut start = 0usize;
                for (o, &end) in out.iter_mut().zip(ends) {
                    *o = dot(&self.entries[start..end as usize], x);
                    start = end as usize;
                }
            }
            Dispatch::ByLength => self.apply_by_length(x, out),
        }
    }

    /// The kernels of [`Rows::apply`], out of line: a small patch's step
    /// (which never comes here) stays small enough to inline.
    #[inline(never)]
    fn apply_by_length(&self, x: &[f64], out: &mut [f64]) {
        assert!(x.len() >= self.width && out.len() >= self.n_out);
        let (mut e0, mut t0) = (0usize, 0usize);
        for &(len, count) in &self.runs {
            let (len, count) = (len as usize, count as usize);
            let e = &self.entries[e0..e0 + len * count];
            let t = &self.targets[t0..t0 + count];
            // SAFETY (each arm): every target is below `n_out` and every
            // column below `width` (by construction), both asserted above.
            macro_rules! fixed {
                ($l:literal) => {
                    for (row, &t) in e.chunks_exact($l).zip(t) {
                        let row: &[(u32, f64); $l] = row.try_into().unwrap();
                        unsafe { *out.get_unchecked_mut(t as usize) = dot_fixed(row, x) }
                    }
                };
            }
            match len {
                0 => {
                    for &t in t {
                        out[t as usize] = 0.0;
                    }
                }
                1 => fixed!(1),
                2 => fixed!(2),
                3 => fixed!(3),
                4 => fixed!(4),
                5 => fixed!(5),
                6 => fixed!(6),
                7 => fixed!(7),
                8 => fixed!(8),
                _ => {
                    for (row, &t) in e.chunks_exact(len).zip(t) {
                        unsafe { *out.get_unchecked_mut(t as usize) = dot(row, x) }
                    }
                }
            }
            e0 += len * count;
            t0 += count;
        }
    }
}

/// [`dot`] for a row of a length known at compile time: the same sum in
/// the same order, unrolled.
#[inline(always)]
fn dot_fixed<const L: usize>(row: &[(u32, f64); L], x: &[f64]) -> f64 {
    let mut acc = 0.0;
    for &(c, coef) in row {
        // SAFETY: the callers' rows read only columns below `x.len()`
        // (asserted by `Rows::apply` and `Program::check_indices`).
        acc += coef * unsafe { *x.get_unchecked(c as usize) };
    }
    acc
}

/// Σ coef·x[col] over sparse entries, for the folded form.
#[inline(always)]
pub(crate) fn dot(entries: &[(u32, f64)], x: &[f64]) -> f64 {
    let mut acc = 0.0;
    for &(c, coef) in entries {
        debug_assert!((c as usize) < x.len());
        // SAFETY: every column of the folded form is below its width
        // (`Program::check_indices` asserts it at compile time), and every
        // x passed here is at least that wide: a workspace's inputs are
        // sized to it, and `FoldedRk4`'s methods assert it.
        acc += coef * unsafe { *x.get_unchecked(c as usize) };
    }
    acc
}

pub(crate) use anacomp_netlist::interpolate;

/// Gaussian elimination with partial pivoting on a row-major k×k matrix;
/// the solution replaces `b`. Returns false on a singular matrix.
fn solve_in_place(a: &mut [f64], b: &mut [f64], k: usize) -> bool {
    for col in 0..k {
        let mut piv = col;
        for r in col + 1..k {
            if a[r * k + col].abs() > a[piv * k + col].abs() {
                piv = r;
            }
        }
        if a[piv * k + col].abs() < 1e-300 {
            return false;
        }
        if piv != col {
            for c in 0..k {
                a.swap(piv * k + c, col * k + c);
            }
            b.swap(piv, col);
        }
        let d = a[col * k + col];
        for r in col + 1..k {
            let f = a[r * k + col] / d;
            if f != 0.0 {
                for c in col..k {
                    a[r * k + c] -= f * a[col * k + c];
                }
                b[r] -= f * b[col];
            }
        }
    }
    for col in (0..k).rev() {
        let mut s = b[col];
        for c in col + 1..k {
            s -= a[col * k + c] * b[c];
        }
        b[col] = s / a[col * k + col];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::CompileError;
    use anacomp_netlist::{validate, ValidateOptions};

    fn program(yaml: &str) -> Program {
        let p = anacomp_patch::load_str("t.yaml", yaml).unwrap();
        let (n, _) = validate(&p, ValidateOptions::default()).unwrap();
        Program::compile(&n).unwrap()
    }

    const HEAD: &str = "title: t\nmachine: { preset: er1193 }\nelements:\n";

    #[test]
    fn interpolation_is_linear_and_clamped() {
        let t = [(0.0, 0.0), (1.0, 2.0), (3.0, -2.0)];
        assert_eq!(interpolate(&t, -1.0), 0.0);
        assert_eq!(interpolate(&t, 0.5), 1.0);
        assert_eq!(interpolate(&t, 1.0), 2.0);
        assert!((interpolate(&t, 2.0) - 0.0).abs() < 1e-15);
        assert_eq!(interpolate(&t, 9.0), -2.0);
    }

    #[test]
    fn linear_loop_is_solved_exactly() {
        // x = −(r + 4·p), p = 0.5·x  ⇒  x = −r − 2x  ⇒  x = −r/3.
        let y = format!(
            "{HEAD}  - {{id: R, kind: reference, value: 1}}\n  - {{id: X, kind: summer, inputs: [{{from: R}}, {{from: P, gain: 4}}]}}\n  - {{id: P, kind: pot, setting: 0.5, input: X}}\n"
        );
        let prog = program(&y);
        let mut ws = prog.new_workspace();
        prog.eval(&mut ws, &[]).unwrap();
        assert!(
            (ws.values[1] + 1.0 / 3.0).abs() < 1e-15,
            "x = {}",
            ws.values[1]
        );
        assert!((ws.values[2] + 1.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn nonlinear_loop_by_newton() {
        // x = −(m − r)·… : x = −(x·x) + 0.5 ⇒ x² + x − 0.5 = 0, root near 0.366.
        let y = format!(
            "{HEAD}  - {{id: R, kind: reference, value: -1}}\n  - {{id: H, kind: pot, setting: 0.5, input: R}}\n  - {{id: M, kind: multiplier, inputs: [{{from: X}}, {{from: X}}]}}\n  - {{id: X, kind: summer, inputs: [{{from: M}}, {{from: H}}]}}\n"
        );
        let prog = program(&y);
        let mut ws = prog.new_workspace();
        prog.eval(&mut ws, &[]).unwrap();
        let want = (-1.0 + 3.0f64.sqrt()) / 2.0;
        assert!(
            (ws.values[3] - want).abs() < 1e-12,
            "x = {} want {want}",
            ws.values[3]
        );
    }

    #[test]
    fn nonconvergent_loop_is_reported() {
        // X = −(N + R) with N = −x², R = −1: x = x² + 1 has no real root.
        let y = format!(
            "{HEAD}  - {{id: R, kind: reference, value: -1}}\n  - {{id: M, kind: multiplier, inputs: [{{from: X}}, {{from: X}}]}}\n  - {{id: N, kind: inverter, inputs: [{{from: M}}]}}\n  - {{id: X, kind: summer, inputs: [{{from: N}}, {{from: R}}]}}\n"
        );
        let prog = program(&y);
        let mut ws = prog.new_workspace();
        let e = prog.eval(&mut ws, &[]).unwrap_err();
        assert!(matches!(e, EvalError::LoopDidNotConverge { .. }), "{e}");
        assert!(e.to_string().contains("→"), "{e}");
    }

    #[test]
    fn singular_linear_loop_is_a_compile_error() {
        let y = format!(
            "{HEAD}  - {{id: R, kind: reference, value: 1}}\n  - {{id: X, kind: summer, inputs: [{{from: R}}, {{from: N}}]}}\n  - {{id: N, kind: inverter, inputs: [{{from: X}}]}}\n"
        );
        let p = anacomp_patch::load_str("t.yaml", &y).unwrap();
        let (n, _) = validate(&p, ValidateOptions::default()).unwrap();
        let e = Program::compile(&n).unwrap_err();
        assert!(matches!(e, CompileError::SingularLoop { .. }));
        // Its diagnostic points at the loop's first member, where the patch writes it.
        let d = e.diagnostic(&n);
        assert_eq!((d.code, d.element.as_deref()), ("singular-loop", Some("X")));
        assert_eq!(d.loc, n.element(n.find("X").unwrap()).loc);
        assert!(d.loc.line > 0 && d.hint.is_some());
    }

    #[test]
    fn ic_from_settles() {
        let y = format!(
            "{HEAD}  - {{id: R, kind: reference, value: 1}}\n  - {{id: P, kind: pot, setting: 0.25, input: R}}\n  - {{id: I, kind: integrator, ic_from: P, inputs: [{{from: R}}]}}\n  - {{id: J, kind: integrator, ic_from: I, inputs: [{{from: I}}]}}\n"
        );
        let prog = program(&y);
        let mut ws = prog.new_workspace();
        let mut st = vec![0.0; prog.n_states()];
        prog.initial_state(&mut ws, &mut st).unwrap();
        assert_eq!(st, vec![-0.25, 0.25]);
    }
}
