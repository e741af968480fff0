//! RK4 on the folded form of a patch: each stage is the columns w of
//! x = [y; 1; u; w] (nonlinear ops and cut linear elements) from their
//! rows, then the derivative rows over x, with no tape, no dispatch per
//! element of the rows and no copy of the state. At a step's end the watched amplifiers are rows over
//! the same x, and the derivatives there are the next step's first stage.
//!
//! The run crate's `FoldedStepper` drives it when a fixed-step RK4 patch is
//! not linear and time-invariant with at most 64 states (so has no
//! [`crate::LtiRk4`]) but folds: multipliers, function generators and linear
//! elements, no switching elements. A linear element whose row would fill
//! in is a column of its own ([`crate::linear::Fold::Cut`]).

use crate::compile::{Columns, Program};
use crate::eval::Rows;

/// The folded form laid out for RK4. Buffers are [y (n) | 1, u (wu) | w (k)
/// | extra amplifier outputs]; the first n + wu + k values are x.
#[derive(Debug, Clone)]
pub struct FoldedRk4 {
    pub n: usize,
    /// Width of [1, noise…].
    pub wu: usize,
    /// Slots of the columns w in buffer order: multipliers, function
    /// generators and the linear elements cut out of their readers' rows.
    pub nl: Vec<u32>,
    /// Slots of the amplifiers that are not states or ops and get a row.
    pub extra: Vec<u32>,
    /// (inverter, source): amplifiers read from their source's place, negated.
    pub mirrors: Vec<(u32, u32)>,
    columns: Columns,
    derivs: Rows,
    outputs: Rows,
    tables: Vec<(f64, f64)>,
}

impl Program {
    /// The folded RK4 of a patch whose rows fold (both fast paths set) and
    /// that has no switching elements; None otherwise.
    pub fn folded_rk4(&self) -> Option<FoldedRk4> {
        let derivs = self.fast_derivs.clone()?;
        self.fast_values.as_ref()?;
        let f = self.fold_by(self.fast_fold)?;
        let nl: Vec<u32> = f.columns.iter().map(|c| c.0).collect();
        let (extra, mirrors) = self.watched_rows(&f.rows, &nl, &|_| true)?;
        let rows: Vec<&[(u32, f64)]> = extra
            .iter()
            .map(|&s| f.rows[s as usize].as_slice())
            .collect();
        let outputs = Rows::by_length(&rows);
        let width = self.folded_width();
        assert!(
            outputs.width() <= width && derivs.width() <= width && nl.len() == self.fast_nl.count,
            "row column out of range"
        );
        Some(FoldedRk4 {
            n: f.n_states,
            wu: 1 + f.n_noise,
            nl,
            extra,
            mirrors,
            columns: self.fast_nl.clone(),
            derivs,
            outputs,
            tables: self.tables.clone(),
        })
    }
}

impl FoldedRk4 {
    /// Length of x = [y; 1; u; w].
    pub fn x_len(&self) -> usize {
        self.n + self.wu + self.nl.len()
    }

    /// Entries of the rows a step reads: (derivative rows, column rows,
    /// watched-amplifier rows).
    pub fn nnz(&self) -> (usize, usize, usize) {
        (
            self.derivs.nnz(),
            self.columns.entries.len(),
            self.outputs.nnz(),
        )
    }

    pub fn buf_len(&self) -> usize {
        self.x_len() + self.extra.len()
    }

    pub fn u_at(&self) -> usize {
        self.n
    }

    pub fn nl_at(&self) -> usize {
        self.n + self.wu
    }

    pub fn extra_at(&self) -> usize {
        self.x_len()
    }

    /// The nonlinear columns of `x` from its [y; 1; u] part.
    #[inline(always)]
    pub fn fill_nl(&self, x: &mut [f64]) {
        assert!(x.len() >= self.x_len());
        crate::eval::fill_nl(&self.columns, &self.tables, self.nl_at(), x);
    }

    /// dy = F x.
    #[inline(always)]
    pub fn derivs(&self, x: &[f64], dy: &mut [f64]) {
        assert!(x.len() >= self.x_len());
        self.derivs.apply(x, dy);
    }

    /// The extra amplifiers' outputs of buffer `b` from its x.
    #[inline(always)]
    pub fn outputs(&self, b: &mut [f64]) {
        assert!(b.len() >= self.x_len());
        let (x, out) = b.split_at_mut(self.x_len());
        self.outputs.apply(x, out);
    }
}
