//! RK4 at a fixed step as one matrix product a step: the matrix path of a
//! linear time-invariant patch, and of one whose only nonlinear part is a
//! *tail* nothing reads back from — the report's mean-square circuits, a
//! squarer of a linear output into its own integrator.
//!
//! RK4 on y′ = A y + B u with u held over the step is exactly the fixed map
//! y⁺ = M y + K u, M = I + hA + (hA)²/2 + (hA)³/6 + (hA)⁴/24 and
//! K = h (I + hA/2 + (hA)²/6 + (hA)³/24) B. A tail state z has
//! z′ = a·y + b·u + Σ_j e_j w_j, where w_j is a multiplier or function
//! generator of outputs that are linear in [y; u]. When nothing reads z or
//! w but z′ itself, RK4's stages of the rest never see them, so
//! z⁺ = (M y + K u)_z + h/6 Σ_j e_j (w_j¹ + 2w_j² + 2w_j³ + w_j⁴), where
//! w_jˢ is the op at the operands of stage s, and those operands are linear
//! in [y; u]: more rows of the same product. The operands at the step's end
//! are rows too; they give the multipliers' outputs the overload watch reads,
//! and they are the next step's first stage.

use nalgebra::DMatrix;

use crate::compile::{Entry, Program};
use crate::linear::FoldedOp;

/// One RK4 step as a matrix (see [`Program::lti_rk4`]): the same arithmetic
/// as four stage evaluations, summed in advance.
///
/// A step reads and writes buffers laid out as [y (n) | u (wu) | extra
/// amplifier outputs | tail operands at stages 2, 3, 4 and the end | tail op
/// outputs], u = [1, noise…]: the state, its held inputs and every other
/// amplifier the overload watch needs, side by side, so the run loop keeps
/// two of them and swaps.
#[derive(Debug, Clone)]
pub struct LtiRk4 {
    pub n: usize,
    /// Width of the input vector [1, noise…].
    pub wu: usize,
    pub h: f64,
    /// Slots of the amplifiers that are not states and get a row, in buffer order.
    pub extra: Vec<u32>,
    /// (inverter, source): amplifiers that are minus a state, a row or a tail op.
    pub mirrors: Vec<(u32, u32)>,
    /// Slots of the tail's multipliers and function generators, in buffer order.
    pub nl: Vec<u32>,
    tail: Tail,
    /// [M K; CM CK+D; the operand rows] over [y; u].
    step: Packed,
    /// The state rows [M K] again, for the batch kernel: tiles of rows with
    /// their zero columns left out.
    states: RowTiles,
}

/// The nonlinear tail of an [`LtiRk4`].
#[derive(Debug, Clone, Default)]
struct Tail {
    /// Per distinct operand (a row over [y; u], up to sign): the slot whose
    /// value it is, for the buffers filled from an evaluation.
    operands: Vec<u32>,
    ops: Vec<TailOp>,
    /// Per op: (tail state, coefficient of the op in its derivative).
    into: Vec<Vec<(usize, f64)>>,
}

/// The watched amplifiers besides the states: the slots with rows, and the
/// (inverter, source) mirrors.
pub(crate) type Watched = (Vec<u32>, Vec<(u32, u32)>);

/// An operand as (index into the tail's operands, sign).
type Operand = (usize, f64);

#[derive(Debug, Clone)]
enum TailOp {
    Mul {
        a: Operand,
        b: Operand,
    },
    Fun {
        src: Operand,
        table: Vec<(f64, f64)>,
    },
}

impl TailOp {
    /// The op at the operand values `o` of one stage.
    #[inline]
    fn at(&self, o: &[f64]) -> f64 {
        match self {
            TailOp::Mul { a, b } => (a.1 * o[a.0]) * (b.1 * o[b.0]),
            TailOp::Fun { src, table } => crate::eval::interpolate(table, src.1 * o[src.0]),
        }
    }
}

impl Program {
    /// RK4 at step `h` as one matrix, when the patch is linear and
    /// time-invariant but for a tail nothing reads back from (see the module
    /// notes), and small enough (at most 64 states) for a dense matrix to pay.
    pub fn lti_rk4(&self, h: f64) -> Option<LtiRk4> {
        // The size first: every RK4 run asks, and a large patch should not
        // pay for a fold it cannot use.
        let n = self.states.len();
        if n == 0 || n > 64 {
            return None;
        }
        self.fast_derivs.as_ref()?;
        let f = self.fold(true)?;
        let wu = 1 + f.n_noise;
        let cols = n + wu;
        let mut a = DMatrix::<f64>::zeros(n, n);
        let mut b = DMatrix::<f64>::zeros(n, wu);
        let mut into: Vec<Vec<(usize, f64)>> = vec![Vec::new(); f.nl.len()];
        for (r, row) in f.derivs.iter().enumerate() {
            for &(c, v) in row {
                let c = c as usize;
                if c < n {
                    a[(r, c)] += v;
                } else if c < cols {
                    b[(r, c - n)] += v;
                } else {
                    into[c - cols].push((r, v));
                }
            }
        }
        // Nothing may read a tail state: then the other states' stages, and
        // the operands, never see the ops.
        let mut tail = vec![false; n];
        for t in into.iter().flatten() {
            tail[t.0] = true;
        }
        if (0..n).any(|c| tail[c] && a.column(c).iter().any(|&v| v != 0.0)) {
            return None;
        }
        let linear = |row: &[(u32, f64)]| {
            row.iter()
                .all(|&(c, _)| (c as usize) < cols && (c as usize >= n || !tail[c as usize]))
        };
        // The ops' operands: rows over [y; u] that read no tail state, each
        // kept once up to its sign.
        let mut operand_rows: Vec<Vec<(u32, f64)>> = Vec::new();
        let mut operand_slots: Vec<u32> = Vec::new();
        let mut operand = |row: &[(u32, f64)], slot: u32| -> Option<Operand> {
            if !linear(row) {
                return None;
            }
            for (i, r) in operand_rows.iter().enumerate() {
                if r.as_slice() == row {
                    return Some((i, 1.0));
                }
                if r.len() == row.len() && r.iter().zip(row).all(|(p, q)| p.0 == q.0 && p.1 == -q.1)
                {
                    return Some((i, -1.0));
                }
            }
            operand_rows.push(row.to_vec());
            operand_slots.push(slot);
            Some((operand_rows.len() - 1, 1.0))
        };
        let mut ops = Vec::with_capacity(f.nl.len());
        for (_, op) in &f.nl {
            ops.push(match op {
                FoldedOp::Mul { a, b, slots } => TailOp::Mul {
                    a: operand(a, slots.0)?,
                    b: operand(b, slots.1)?,
                },
                FoldedOp::Fun {
                    src,
                    from,
                    start,
                    end,
                } => TailOp::Fun {
                    src: operand(src, *from)?,
                    table: self.tables[*start as usize..*end as usize].to_vec(),
                },
            });
        }
        let nl: Vec<u32> = f.nl.iter().map(|o| o.0).collect();
        let (extra, mirrors) = self.watched_rows(&f.rows, &nl, &linear)?;

        let id = DMatrix::<f64>::identity(n, n);
        let ha = &a * h;
        let ha2 = &ha * &ha;
        let ha3 = &ha2 * &ha;
        let ha4 = &ha3 * &ha;
        let m = &id + &ha + &ha2 / 2.0 + &ha3 / 6.0 + &ha4 / 24.0;
        let k = (&id + &ha / 2.0 + &ha2 / 6.0 + &ha3 / 24.0) * &b * h;
        // Rows over [y; u]: the state map [M K], the watched amplifiers
        // C [M K] + [0 D], the operands at stages 2, 3, 4 and at the end.
        let mut mk = DMatrix::<f64>::zeros(n, cols);
        mk.view_mut((0, 0), (n, n)).copy_from(&m);
        mk.view_mut((0, n), (n, wu)).copy_from(&k);
        let over = |rows: &[&Vec<(u32, f64)>]| {
            let mut c = DMatrix::<f64>::zeros(rows.len(), cols);
            for (i, row) in rows.iter().enumerate() {
                for &(col, v) in row.iter() {
                    c[(i, col as usize)] += v;
                }
            }
            c
        };
        // C [M K] + [0 D]: the y columns of C go through the step, the u
        // columns are read directly.
        let after = |c: &DMatrix<f64>, map: &DMatrix<f64>| {
            let mut out = c.columns(0, n) * map;
            let mut u = out.columns_mut(n, wu);
            u += c.columns(n, wu);
            out
        };
        let c_extra = over(
            &extra
                .iter()
                .map(|&s| &f.rows[s as usize])
                .collect::<Vec<_>>(),
        );
        let c_op = over(&operand_rows.iter().collect::<Vec<_>>());
        let mut full = vec![mk.clone(), after(&c_extra, &mk)];
        if !operand_rows.is_empty() {
            // The stage states Y_s = S_s [y; u]: Y₂ = y + h/2 k₁, Y₃ = y + h/2 k₂,
            // Y₄ = y + h k₃, with k_s = A Y_s + B u.
            let mut s1 = DMatrix::<f64>::zeros(n, cols);
            s1.view_mut((0, 0), (n, n)).copy_from(&id);
            let mut ab = DMatrix::<f64>::zeros(n, cols);
            ab.view_mut((0, 0), (n, n)).copy_from(&a);
            ab.view_mut((0, n), (n, wu)).copy_from(&b);
            let slope = |s: &DMatrix<f64>| {
                let mut k = &a * s;
                let mut u = k.columns_mut(n, wu);
                u += &b;
                k
            };
            let s2 = &s1 + slope(&s1) * (h / 2.0);
            let s3 = &s1 + slope(&s2) * (h / 2.0);
            let s4 = &s1 + slope(&s3) * h;
            for s in [&s2, &s3, &s4, &mk] {
                full.push(after(&c_op, s));
            }
        }
        let rows: usize = full.iter().map(|p| p.nrows()).sum();
        let mut col_major = vec![0.0; rows * cols];
        let mut r0 = 0;
        for part in &full {
            for c in 0..cols {
                for r in 0..part.nrows() {
                    col_major[c * rows + r0 + r] = part[(r, c)];
                }
            }
            r0 += part.nrows();
        }
        Some(LtiRk4 {
            n,
            wu,
            h,
            extra,
            mirrors,
            nl,
            tail: Tail {
                operands: operand_slots,
                ops,
                into,
            },
            step: Packed::from_col_major(&col_major, rows, cols),
            states: RowTiles::from_col_major(&col_major, rows, cols, n),
        })
    }

    /// The amplifiers the overload watch reads besides the states: a row
    /// each (linear in [y; u], no tail state), or a mirror (an inverter of a
    /// state, a row or a tail op, read from its source's place negated), or a
    /// tail op's own place. None when one reads the tail otherwise.
    pub(crate) fn watched_rows(
        &self,
        rows: &[Vec<(u32, f64)>],
        nl: &[u32],
        linear: &dyn Fn(&[Entry]) -> bool,
    ) -> Option<Watched> {
        use std::collections::{HashMap, HashSet};
        let is_state: HashSet<u32> = self.states.iter().map(|s| s.0).collect();
        let is_nl: HashSet<u32> = nl.iter().copied().collect();
        // An inverter of an amplifier is minus that amplifier exactly.
        let mut inverts: HashMap<u32, u32> = HashMap::new();
        for op in &self.tape {
            if let crate::compile::Op::Lin { out, start, end } = *op {
                if let [t] = &self.terms[start as usize..end as usize] {
                    if t.coef == -1.0 {
                        inverts.insert(out, t.src);
                    }
                }
            }
        }
        let amplifier: HashSet<u32> = self.amplifiers.iter().copied().collect();
        let mut extra: Vec<u32> = Vec::new();
        let mut mirrors: Vec<(u32, u32)> = Vec::new();
        for &s in self
            .amplifiers
            .iter()
            .filter(|s| !is_state.contains(s) && !is_nl.contains(s))
        {
            match inverts.get(&s) {
                Some(&src) if amplifier.contains(&src) => mirrors.push((s, src)),
                _ => extra.push(s),
            }
        }
        // A mirror's source must have a place in the buffer; minus a mirror
        // gets a row of its own.
        let placed: HashSet<u32> = extra.iter().copied().collect();
        mirrors.retain(|&(m, src)| {
            let ok = is_state.contains(&src) || placed.contains(&src) || is_nl.contains(&src);
            if !ok {
                extra.push(m);
            }
            ok
        });
        if extra.iter().all(|&s| linear(&rows[s as usize])) {
            Some((extra, mirrors))
        } else {
            None
        }
    }
}

impl LtiRk4 {
    /// Length of a step buffer.
    pub fn buf_len(&self) -> usize {
        self.nl_at() + self.nl.len()
    }

    /// Where u starts in a buffer.
    pub fn u_at(&self) -> usize {
        self.n
    }

    /// Where the extra amplifier outputs start in a buffer.
    pub fn extra_at(&self) -> usize {
        self.n + self.wu
    }

    /// Where the tail's operands start: stages 2, 3, 4, then the end.
    fn operands_at(&self) -> usize {
        self.extra_at() + self.extra.len()
    }

    /// Where the tail ops' outputs start in a buffer.
    pub fn nl_at(&self) -> usize {
        self.operands_at() + 4 * self.tail.operands.len()
    }

    /// One step: `to`'s state and amplifier outputs from `from`'s state and
    /// inputs (`to`'s u is left alone).
    #[inline]
    pub fn step(&self, from: &[f64], to: &mut [f64]) {
        self.step
            .gemv_split(&from[..self.n + self.wu], to, self.n, self.wu);
        if !self.tail.ops.is_empty() {
            self.tail_step(from, to);
        }
    }

    /// The tail's share of a step: each op at the four stages into its
    /// states, and at the end into its own place. The first stage's
    /// operands are the end operands of `from`.
    fn tail_step(&self, from: &[f64], to: &mut [f64]) {
        let no = self.tail.operands.len();
        let o = self.operands_at();
        let end = o + 3 * no;
        let w = self.nl_at();
        let h6 = self.h / 6.0;
        for (j, op) in self.tail.ops.iter().enumerate() {
            let w1 = op.at(&from[end..end + no]);
            let w2 = op.at(&to[o..o + no]);
            let w3 = op.at(&to[o + no..o + 2 * no]);
            let w4 = op.at(&to[o + 2 * no..o + 3 * no]);
            let inc = h6 * (w1 + 2.0 * (w2 + w3) + w4);
            for &(r, e) in &self.tail.into[j] {
                to[r] += e * inc;
            }
            to[w + j] = op.at(&to[end..end + no]);
        }
    }

    /// Whether the patch has a nonlinear tail (its states need the ops, which
    /// [`LtiRk4::step_states_batch`] does not compute).
    pub fn has_tail(&self) -> bool {
        !self.tail.ops.is_empty()
    }

    /// One step of `lanes` paths side by side: the states of `to` (n × lanes)
    /// from the states and inputs of `from` ((n + wu) × lanes), each row's
    /// values of the paths contiguous (`x[row * lanes + path]`). Only the
    /// state rows are computed; each (row, path) takes the same
    /// multiply-adds in the same order as [`LtiRk4::step`], so every path
    /// gets the bits it gets alone, whatever `lanes` is. Needs no tail
    /// ([`LtiRk4::has_tail`]).
    ///
    /// The kernel leaves out the step matrix's zeros, which changes no bit
    /// of a finite result: a sum that starts at +0.0 is never −0.0, so adding
    /// the ±0.0 of a zero coefficient times a finite value leaves it as it
    /// is. (A non-finite value is still caught: M's diagonal is 1 + O(h), so
    /// a state that is not finite stays so in its own row.)
    #[inline]
    pub fn step_states_batch(&self, from: &[f64], to: &mut [f64], lanes: usize) {
        debug_assert!(!self.has_tail());
        self.states.gemm(from, lanes, to);
    }

    /// Two step buffers for `lanes` paths side by side, all zero, laid out
    /// for [`LtiRk4::step_batch`].
    pub fn batch_states(&self, lanes: usize) -> BatchStates {
        BatchStates::new((self.n + self.wu) * lanes, lanes)
    }

    /// [`LtiRk4::step_states_batch`] from the current buffer of `b` into
    /// the other, which becomes the current one.
    #[inline]
    pub fn step_batch(&self, b: &mut BatchStates) {
        let lanes = b.lanes;
        let (from, to) = b.split();
        self.step_states_batch(from, to, lanes);
        b.cur ^= 1;
    }

    /// Fills the outputs of buffer `b` (the extra amplifiers, the end
    /// operands, the tail ops) from the slot values of an evaluation at `b`'s
    /// state.
    pub fn store_outputs(&self, values: &[f64], b: &mut [f64]) {
        let ea = self.extra_at();
        for (j, &s) in self.extra.iter().enumerate() {
            b[ea + j] = values[s as usize];
        }
        let end = self.operands_at() + 3 * self.tail.operands.len();
        for (j, &s) in self.tail.operands.iter().enumerate() {
            b[end + j] = values[s as usize];
        }
        let w = self.nl_at();
        for (j, &s) in self.nl.iter().enumerate() {
            b[w + j] = values[s as usize];
        }
    }
}

/// The two step buffers of paths stepped side by side (see
/// [`LtiRk4::step_states_batch`]), (n + wu) × lanes each, in one
/// allocation, each starting on a 64-byte line: with a multiple of 8
/// lanes, every row starts on a line, so none of the kernel's four-wide
/// loads and stores straddles two lines, wherever the allocator put the
/// vector. The pair also keeps which of the two is the current step.
#[derive(Debug, Clone)]
pub struct BatchStates {
    data: Vec<f64>,
    /// Where each buffer starts in `data`.
    at: [usize; 2],
    /// (n + wu) × lanes.
    len: usize,
    lanes: usize,
    /// The buffer that holds the current step.
    cur: usize,
}

impl BatchStates {
    /// Doubles to a 64-byte line.
    const LINE: usize = 8;

    fn new(len: usize, lanes: usize) -> BatchStates {
        let stride = len.div_ceil(Self::LINE) * Self::LINE;
        let data = vec![0.0; 2 * stride + Self::LINE];
        // A Vec<f64> is 8-byte aligned, so some index below LINE is on a line.
        let a0 = (0..Self::LINE)
            .find(|&i| (data.as_ptr() as usize + 8 * i).is_multiple_of(64))
            .unwrap_or(0);
        BatchStates {
            data,
            at: [a0, a0 + stride],
            len,
            lanes,
            cur: 0,
        }
    }

    /// The current step's buffer, `x[row * lanes + path]`.
    pub fn current(&self) -> &[f64] {
        &self.data[self.at[self.cur]..self.at[self.cur] + self.len]
    }

    /// The current step's buffer, to set its inputs before a step.
    pub fn current_mut(&mut self) -> &mut [f64] {
        let a = self.at[self.cur];
        &mut self.data[a..a + self.len]
    }

    /// Sets row `row` of both buffers to `v` for every path: the initial
    /// states, and inputs that never change.
    pub fn fill_row(&mut self, row: usize, v: f64) {
        let w = self.lanes;
        for a in self.at {
            self.data[a + row * w..a + (row + 1) * w].fill(v);
        }
    }

    /// (the current buffer, the other one).
    fn split(&mut self) -> (&[f64], &mut [f64]) {
        let [a, b] = self.at;
        let (lo, hi) = self.data.split_at_mut(b);
        let (first, second) = (&mut lo[a..a + self.len], &mut hi[..self.len]);
        if self.cur == 0 {
            (first, second)
        } else {
            (second, first)
        }
    }
}

/// Paths per tile of the batch kernel with SSE2 (two registers a row; AVX
/// takes twice as many): a tile of [`TILE_ROWS`] rows keeps its partial
/// sums in registers with room for the operands.
const LANES: usize = 4;

/// Rows per tile of the batch kernel. Three rather than four: a tile only
/// skips a column that all its rows have zero, and small tiles find more
/// of them (Figure 16's first three states read only each other), at the
/// same multiply-adds a cycle.
const TILE_ROWS: usize = 3;

/// Rows per block of [`Packed`]: eight partial sums are four independent
/// two-wide chains, enough to hide the adder's latency.
const BLOCK: usize = 8;

/// A matrix packed for its product with a vector: blocks of eight rows, each
/// block stored column after column, so the kernel streams through it with
/// the partial sums in registers and no bounds checks in the inner loop.
#[derive(Debug, Clone)]
struct Packed {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

impl Packed {
    /// From a column-major rows × cols matrix.
    fn from_col_major(m: &[f64], rows: usize, cols: usize) -> Packed {
        let blocks = rows.div_ceil(BLOCK);
        let mut data = vec![0.0; blocks * BLOCK * cols];
        for blk in 0..blocks {
            for c in 0..cols {
                for j in 0..BLOCK {
                    let r = blk * BLOCK + j;
                    if r < rows {
                        data[(blk * cols + c) * BLOCK + j] = m[c * rows + r];
                    }
                }
            }
        }
        Packed { rows, cols, data }
    }

    /// The product P x, with rows below `split` written to `out[r]` and the
    /// rest `gap` places further on.
    #[inline]
    fn gemv_split(&self, x: &[f64], out: &mut [f64], split: usize, gap: usize) {
        let x = &x[..self.cols];
        for (blk, chunk) in self.data.chunks_exact(BLOCK * self.cols).enumerate() {
            let mut acc = [0.0f64; BLOCK];
            for (col, &xc) in chunk.chunks_exact(BLOCK).zip(x) {
                for j in 0..BLOCK {
                    acc[j] += col[j] * xc;
                }
            }
            let r0 = blk * BLOCK;
            let end = (r0 + BLOCK).min(self.rows);
            for (r, &a) in (r0..end).zip(&acc) {
                out[if r < split { r } else { r + gap }] = a;
            }
        }
    }
}

/// The first rows of a matrix for its product with many vectors at once:
/// tiles of [`TILE_ROWS`] consecutive rows, each with the columns where one
/// of its rows is not zero, in order, and their coefficients.
#[derive(Debug, Clone)]
struct RowTiles {
    rows: usize,
    cols: usize,
    tiles: Vec<RowTile>,
}

#[derive(Debug, Clone)]
struct RowTile {
    /// The first row and how many (the last tile may be short; its missing
    /// rows have zero coefficients and are not written).
    r0: usize,
    nr: usize,
    /// (column, the tile's coefficients in it), columns ascending.
    entries: Vec<(usize, [f64; TILE_ROWS])>,
}

impl RowTiles {
    /// The first `keep` rows of a column-major rows × cols matrix.
    fn from_col_major(m: &[f64], rows: usize, cols: usize, keep: usize) -> RowTiles {
        let keep = keep.min(rows);
        let tiles = (0..keep)
            .step_by(TILE_ROWS)
            .map(|r0| {
                let nr = (keep - r0).min(TILE_ROWS);
                let entries = (0..cols)
                    .filter_map(|c| {
                        let mut e = [0.0; TILE_ROWS];
                        for (j, v) in e.iter_mut().enumerate().take(nr) {
                            *v = m[c * rows + r0 + j];
                        }
                        e.iter().any(|&v| v != 0.0).then_some((c, e))
                    })
                    .collect();
                RowTile { r0, nr, entries }
            })
            .collect();
        RowTiles {
            rows: keep,
            cols,
            tiles,
        }
    }

    /// The rows times X for `lanes` columns of X: `x` is cols × lanes and
    /// `out` rows × lanes, each row's lanes contiguous. Per (row, lane) the
    /// sum runs over the tile's columns in order from 0.0 with one rounded
    /// product and one rounded add each, as in [`Packed::gemv_split`] but
    /// for the columns all the tile's rows have zero: the same bits (see
    /// [`LtiRk4::step_states_batch`]), with SSE2's two-wide registers or
    /// AVX's four-wide ones (Rust never fuses a multiply and an add).
    fn gemm(&self, x: &[f64], lanes: usize, out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx") {
            // SAFETY: the processor has AVX, checked just above.
            return unsafe { self.gemm_avx(x, lanes, out) };
        }
        self.gemm_tiled::<LANES>(x, lanes, out)
    }

    /// [`RowTiles::gemm`] compiled for AVX: tiles twice as wide.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn gemm_avx(&self, x: &[f64], lanes: usize, out: &mut [f64]) {
        self.gemm_tiled::<{ 2 * LANES }>(x, lanes, out)
    }

    /// [`RowTiles::gemm`] in tiles of [`TILE_ROWS`] rows × `L` lanes, the
    /// lanes past the last whole tile one at a time.
    #[inline(always)]
    fn gemm_tiled<const L: usize>(&self, x: &[f64], lanes: usize, out: &mut [f64]) {
        let x = &x[..self.cols * lanes];
        let out = &mut out[..self.rows * lanes];
        for t in &self.tiles {
            // Every column of the tile is below `cols` and every row below
            // `rows` (`from_col_major`), so the lanes l0 .. l0 + L of each are
            // in `x` and `out` when l0 + L ≤ lanes.
            debug_assert!(t.entries.iter().all(|e| e.0 < self.cols));
            debug_assert!(t.r0 + t.nr <= self.rows);
            let mut l0 = 0;
            while l0 + L <= lanes {
                // SAFETY: l0 + L ≤ lanes, see just above.
                unsafe {
                    Self::tile_lanes::<L>(t, x.as_ptr().add(l0), lanes, out.as_mut_ptr().add(l0))
                };
                l0 += L;
            }
            for l in l0..lanes {
                let mut acc = [0.0f64; TILE_ROWS];
                for &(c, ref m) in &t.entries {
                    let xc = x[c * lanes + l];
                    for j in 0..TILE_ROWS {
                        acc[j] += m[j] * xc;
                    }
                }
                for (j, &a) in acc.iter().enumerate().take(t.nr) {
                    out[(t.r0 + j) * lanes + l] = a;
                }
            }
        }
    }

    /// One tile's rows for the `L` lanes at `x` and `out` (the tile's
    /// first lane of row 0): the partial sums in registers, no bounds
    /// checks.
    ///
    /// # Safety
    /// For each of the tile's columns c and rows r, `x + c·lanes .. + L`
    /// and `out + r·lanes .. + L` are in bounds.
    #[inline(always)]
    unsafe fn tile_lanes<const L: usize>(t: &RowTile, x: *const f64, lanes: usize, out: *mut f64) {
        let mut acc = [[0.0f64; L]; TILE_ROWS];
        for &(c, ref m) in &t.entries {
            // SAFETY: the caller's bounds.
            let xv = unsafe { std::ptr::read_unaligned(x.add(c * lanes) as *const [f64; L]) };
            for j in 0..TILE_ROWS {
                for l in 0..L {
                    acc[j][l] += m[j] * xv[l];
                }
            }
        }
        for (j, a) in acc.iter().enumerate().take(t.nr) {
            // SAFETY: the caller's bounds.
            unsafe { std::ptr::write_unaligned(out.add((t.r0 + j) * lanes) as *mut [f64; L], *a) };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The batch kernel gives each lane the single-path kernel's bits, for
    /// any number of lanes (whole tiles, a remainder, one lane) and rows
    /// that end inside a block or a half block.
    #[test]
    fn batch_kernel_is_the_single_path_kernel_bit_for_bit() {
        let mut z = 0x1234_5678_9abc_def0u64;
        let mut next = || {
            z ^= z << 13;
            z ^= z >> 7;
            z ^= z << 17;
            (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        // Dense and sparse matrices: zeros (+0.0 and −0.0) the tiles skip,
        // and inputs with zeros of either sign, which must not turn a sum
        // into −0.0 where the full sum is +0.0.
        for (rows, cols, zeros) in [
            (1, 3, 0.0),
            (5, 7, 0.0),
            (8, 9, 0.3),
            (13, 15, 0.6),
            (20, 22, 0.9),
            (12, 14, 0.45),
        ] {
            let m: Vec<f64> = (0..rows * cols)
                .map(|_| {
                    let v = next();
                    if v + 0.5 < zeros / 2.0 {
                        0.0
                    } else if v + 0.5 < zeros {
                        -0.0
                    } else {
                        v
                    }
                })
                .collect();
            let p = Packed::from_col_major(&m, rows, cols);
            for keep in [rows, (rows - 1).max(1)] {
                let t = RowTiles::from_col_major(&m, rows, cols, keep);
                for lanes in [1, 3, 4, 5, 8, 64] {
                    let x: Vec<f64> = (0..cols * lanes)
                        .map(|_| match next() {
                            v if v < -0.45 => -0.0,
                            v if v > 0.45 => 0.0,
                            v => v * 1e3,
                        })
                        .collect();
                    let mut out = vec![f64::NAN; keep * lanes];
                    t.gemm(&x, lanes, &mut out);
                    // The SSE2 tiles and the AVX ones, whichever the machine runs.
                    for tiled in [
                        RowTiles::gemm_tiled::<LANES> as fn(&RowTiles, &[f64], usize, &mut [f64]),
                        RowTiles::gemm_tiled::<{ 2 * LANES }>,
                    ] {
                        let mut o = vec![f64::NAN; keep * lanes];
                        tiled(&t, &x, lanes, &mut o);
                        assert!(o.iter().zip(&out).all(|(a, b)| a.to_bits() == b.to_bits()));
                    }
                    for l in 0..lanes {
                        let xl: Vec<f64> = (0..cols).map(|c| x[c * lanes + l]).collect();
                        let mut one = vec![0.0; rows];
                        p.gemv_split(&xl, &mut one, rows, 0);
                        for r in 0..keep {
                            assert_eq!(
                                out[r * lanes + l].to_bits(),
                                one[r].to_bits(),
                                "{rows}×{cols}, {lanes} lanes, row {r} lane {l}"
                            );
                        }
                    }
                }
            }
        }
    }

    /// The buffer pair starts each buffer on a 64-byte line, keeps the two
    /// apart, and steps from the current one into the other, swapping: the
    /// same bits as the kernel on two separate vectors.
    #[test]
    fn a_pair_of_step_buffers_steps_and_swaps() {
        let m: Vec<f64> = (0..12 * 14)
            .map(|i| ((i * 37 % 23) as f64 - 11.0) / 64.0)
            .collect();
        let t = RowTiles::from_col_major(&m, 12, 14, 12);
        for lanes in [1, 5, 8, 32] {
            let mut b = BatchStates::new(14 * lanes, lanes);
            for a in b.at {
                assert!((b.data.as_ptr() as usize + 8 * a).is_multiple_of(64));
            }
            assert!(b.at[1] >= b.at[0] + 14 * lanes);
            for r in 0..14 {
                b.fill_row(r, r as f64 - 6.5);
            }
            let mut x = b.current().to_vec();
            for step in 0..3 {
                b.current_mut()[12 * lanes] = step as f64;
                x[12 * lanes] = step as f64;
                let mut y = vec![f64::NAN; 12 * lanes];
                t.gemm(&x, lanes, &mut y);
                let (from, to) = b.split();
                t.gemm(from, lanes, to);
                b.cur ^= 1;
                // The kernel writes the 12 state rows; the inputs stay.
                let states = 12 * lanes;
                assert!(b.current()[..states]
                    .iter()
                    .zip(&y)
                    .all(|(p, q)| p.to_bits() == q.to_bits()));
                x[..states].copy_from_slice(&y);
            }
        }
    }
}
