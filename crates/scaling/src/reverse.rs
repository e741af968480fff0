//! The reverse pass: pot sheet + max values → physical coefficients.
//!
//! Pipeline: part of `anacomp-scaling`, the scaling pass between the
//! validated netlist and the compiled program (standalone for now).
//!
//! This recovers the model behind a printed pot table, such as ER-1193's,
//! whose scaling worksheets are lost. Each pot `ok` in the sheet says
//!
//! ```text
//! |setting| × gain = |factor| × Π coefficient^e × ratio
//! ```
//!
//! In logarithms that is one linear equation in the unknowns ln(coefficient),
//! with a tolerance from the printed precision: half a unit in the last digit,
//! relative to the setting. Coefficients seen by one pot are fixed exactly.
//! Coefficients shared by several pots (g in pots 1 and 30, ω_A in 24, 25,
//! 26, 27, 30) are overdetermined, and must satisfy all of those pots within
//! their tolerances at once. The pass first solves weighted least squares.
//! If some pot is still out of tolerance, it runs Lawson's iteration towards
//! the minimax (Chebyshev) solution, which finds a point inside every
//! tolerance whenever one exists. A pot set to exactly 0 fixes at zero the
//! one coefficient that no nonzero pot determines (ER-1193 pot 29: X_A = 0).
//!
//! Pots marked `inconsistent` are left out, but still evaluated afterwards,
//! so that a report can show what they should read.

use std::collections::{BTreeMap, BTreeSet};

use crate::coefficients::Coefficients;
use crate::error::ScalingError;
use crate::forward::pot_value;
use crate::max_values::MaxValues;
use crate::pots::{PotSheet, PotStatus, PrintedNumber};

/// How well the recovered coefficients reproduce one pot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PotFit {
    pub number: u32,
    pub printed: PrintedNumber,
    /// The gain the setting was read against (the sheet's `gain`).
    pub gain: f64,
    /// The setting the recovered coefficients give on that gain; `None` when
    /// the pot needs a coefficient that only left-out pots mention.
    pub fitted_setting: Option<f64>,
    /// |fitted − printed| in units of half the last printed digit: ≤ 1 means
    /// the fitted setting prints as the printed one.
    pub normalized_residual: f64,
    /// Whether the pot took part in the fit (status `ok`).
    pub used: bool,
}

impl PotFit {
    pub fn reproduced(&self) -> bool {
        self.fitted_setting
            .is_some_and(|s| self.printed.reproduces(s))
    }
}

/// The outcome of a reverse pass.
#[derive(Debug, Clone, PartialEq)]
pub struct Reverse {
    pub coefficients: Coefficients,
    /// One entry per pot with a definition, in sheet order.
    pub fits: Vec<PotFit>,
}

impl Reverse {
    pub fn fit(&self, number: u32) -> Option<&PotFit> {
        self.fits.iter().find(|f| f.number == number)
    }

    /// Used pots that the coefficients do not reproduce. Empty when the sheet
    /// is self-consistent.
    pub fn failures(&self) -> Vec<u32> {
        self.fits
            .iter()
            .filter(|f| f.used && !f.reproduced())
            .map(|f| f.number)
            .collect()
    }
}

/// One pot's equation in log space.
struct Row {
    /// Index into the unknowns, with exponent.
    terms: Vec<(usize, f64)>,
    y: f64,
    sigma: f64,
}

/// A row before its symbols are numbered.
struct Pending {
    exps: Vec<(String, i32)>,
    y: f64,
    sigma: f64,
}

/// Recover the coefficients from a sheet's `ok` pots.
pub fn reverse(sheet: &PotSheet, max: &MaxValues) -> Result<Reverse, ScalingError> {
    let mut unknowns: BTreeMap<String, usize> = BTreeMap::new();
    let mut pending: Vec<Pending> = Vec::new();
    let mut zero_pots: Vec<BTreeSet<String>> = Vec::new();

    for (pot, expr) in sheet.defined() {
        if pot.status != PotStatus::Ok {
            continue;
        }
        let (Some(printed), Some(gain)) = (pot.setting, pot.gain) else {
            continue;
        };
        let context = pot.context(&sheet.file);
        let ratio = max.ratio(&expr.ratio, &context)?;
        let exps: Vec<(String, i32)> = expr
            .coefficient
            .exponents()
            .into_iter()
            .map(|(s, e)| (s.to_string(), e))
            .collect();
        let s = printed.magnitude();
        if s == 0.0 {
            zero_pots.push(exps.iter().map(|(s, _)| s.clone()).collect());
            continue;
        }
        if exps.is_empty() {
            // A pure check of the max values (time-scale pots): nothing to solve.
            continue;
        }
        let target = s * gain / (expr.coefficient.factor.abs() * ratio);
        let sigma = printed.half_unit() / s;
        for (sym, _) in &exps {
            let n = unknowns.len();
            unknowns.entry(sym.clone()).or_insert(n);
        }
        pending.push(Pending {
            exps,
            y: target.ln(),
            sigma,
        });
    }

    let rows: Vec<Row> = pending
        .into_iter()
        .map(|p| Row {
            terms: p
                .exps
                .iter()
                .map(|(s, e)| (unknowns[s], f64::from(*e)))
                .collect(),
            y: p.y,
            sigma: p.sigma,
        })
        .collect();
    let names: Vec<String> = {
        let mut v = vec![String::new(); unknowns.len()];
        for (s, &i) in &unknowns {
            v[i] = s.clone();
        }
        v
    };

    let x = solve_minimax(&rows, names.len()).map_err(|cols| ScalingError::Underdetermined {
        symbols: cols.into_iter().map(|i| names[i].clone()).collect(),
    })?;

    let mut coefficients: Coefficients = names
        .iter()
        .zip(&x)
        .map(|(s, v)| (s.clone(), v.exp()))
        .collect();

    // Zero pots: the coefficient that nothing else fixes must be the zero.
    let mut zeros: BTreeSet<String> = BTreeSet::new();
    for syms in &zero_pots {
        let free: Vec<&String> = syms.iter().filter(|s| !unknowns.contains_key(*s)).collect();
        if free.len() > 1 {
            return Err(ScalingError::Underdetermined {
                symbols: free.into_iter().cloned().collect(),
            });
        }
        if let Some(s) = free.first() {
            zeros.insert((*s).clone());
        }
    }
    for s in zeros {
        coefficients.insert(s, 0.0);
    }

    let mut fits = Vec::new();
    for (pot, expr) in sheet.defined() {
        let (Some(printed), Some(gain)) = (pot.setting, pot.gain) else {
            continue;
        };
        let fitted = pot_value(pot, expr, &sheet.file, &coefficients, max)
            .ok()
            .map(|v| v.abs() / gain);
        let normalized_residual = match fitted {
            Some(f) => {
                let h = printed.half_unit();
                let d = (f - printed.magnitude()).abs();
                if h > 0.0 {
                    d / h
                } else if d == 0.0 {
                    0.0
                } else {
                    f64::INFINITY
                }
            }
            None => f64::INFINITY,
        };
        fits.push(PotFit {
            number: pot.number,
            printed,
            gain,
            fitted_setting: fitted,
            normalized_residual,
            used: pot.status == PotStatus::Ok,
        });
    }

    Ok(Reverse { coefficients, fits })
}

/// Lawson's algorithm: weighted least squares, reweighted towards the
/// minimax solution of the log-space equations. It returns the solution
/// with the smallest worst normalized residual seen. `Err` lists the unknowns
/// that the rows do not determine.
fn solve_minimax(rows: &[Row], n: usize) -> Result<Vec<f64>, Vec<usize>> {
    if n == 0 {
        return Ok(Vec::new());
    }
    let mut u = vec![1.0; rows.len()];
    let mut x = weighted_least_squares(rows, n, &u)?;
    let mut best = (worst(rows, &x), x.clone());
    if best.0 <= 1.0 {
        return Ok(best.1);
    }
    for _ in 0..2000 {
        let rho: Vec<f64> = rows.iter().map(|r| residual(r, &x).abs()).collect();
        let total: f64 = u.iter().zip(&rho).map(|(u, r)| u * r).sum();
        if total == 0.0 {
            break;
        }
        for (ui, ri) in u.iter_mut().zip(&rho) {
            *ui *= ri / total;
        }
        // A row that is met exactly gets weight zero in pure Lawson. That
        // would leave a once-seen coefficient without an equation, so keep
        // a floor.
        let top = u.iter().copied().fold(0.0, f64::max);
        for ui in u.iter_mut() {
            *ui = ui.max(1e-9 * top);
        }
        x = weighted_least_squares(rows, n, &u)?;
        let w = worst(rows, &x);
        if w < best.0 - 1e-12 {
            best = (w, x.clone());
        } else if w > best.0 * (1.0 + 1e-9) && best.0 <= 1.0 {
            break;
        }
    }
    Ok(best.1)
}

fn residual(r: &Row, x: &[f64]) -> f64 {
    (r.y - r.terms.iter().map(|(i, e)| e * x[*i]).sum::<f64>()) / r.sigma
}

fn worst(rows: &[Row], x: &[f64]) -> f64 {
    rows.iter()
        .map(|r| residual(r, x).abs())
        .fold(0.0, f64::max)
}

/// Minimize Σ u_i ((y_i − a_i·x)/σ_i)² through the normal equations, by
/// Gaussian elimination with partial pivoting. The systems are small (tens
/// of unknowns) and well scaled in log space, so nothing better is needed.
fn weighted_least_squares(rows: &[Row], n: usize, u: &[f64]) -> Result<Vec<f64>, Vec<usize>> {
    let mut a = vec![vec![0.0; n + 1]; n];
    for (r, ui) in rows.iter().zip(u) {
        let w = ui / (r.sigma * r.sigma);
        for &(i, ei) in &r.terms {
            for &(j, ej) in &r.terms {
                a[i][j] += w * ei * ej;
            }
            a[i][n] += w * ei * r.y;
        }
    }
    // Each column is judged against its own size. Lawson's weights and the
    // printed precisions spread the rows over many decades, so a global
    // threshold would call a lightly weighted, exactly determined
    // coefficient "dependent".
    let col_scale: Vec<f64> = (0..n).map(|i| a[i][i].abs()).collect();
    let mut dependent = Vec::new();
    let mut pivot_row_of = vec![usize::MAX; n];
    let mut next = 0;
    for col in 0..n {
        let best = (next..n).max_by(|&p, &q| a[p][col].abs().total_cmp(&a[q][col].abs()));
        let Some(p) = best.filter(|&p| a[p][col].abs() > 1e-10 * col_scale[col]) else {
            dependent.push(col);
            continue;
        };
        a.swap(next, p);
        let pivot_row = a[next].clone();
        let pivot = pivot_row[col];
        for (r, row) in a.iter_mut().enumerate() {
            if r != next && row[col] != 0.0 {
                let f = row[col] / pivot;
                for (x, p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                    *x -= f * p;
                }
            }
        }
        pivot_row_of[col] = next;
        next += 1;
    }
    if !dependent.is_empty() {
        return Err(dependent);
    }
    Ok((0..n)
        .map(|col| {
            let r = pivot_row_of[col];
            a[r][n] / a[r][col]
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pot(number: u32, setting: &str, gain: u32, coef: &str, ratio: &str, status: &str) -> String {
        format!(
            "  - number: {number}\n    setting_printed: \"{setting}\"\n    setting: {setting}\n    \
             gain_printed: \"{gain}\"\n    gain: {gain}\n    definition_printed: ''\n    \
             coefficient: {coef}\n    ratio: {ratio}\n    sign: +1\n    sign_reason: r\n    \
             status: {status}\n{}",
            if status == "inconsistent" {
                "    status_reason: r\n    expected_setting: 0\n"
            } else {
                ""
            }
        )
    }

    fn sheet(pots: &[String]) -> PotSheet {
        PotSheet::from_yaml_str(&format!("pots:\n{}", pots.concat()), "t.yaml").unwrap()
    }

    fn max() -> MaxValues {
        MaxValues::from_pairs(&[
            ("phi", 0.01),
            ("Ydd", 0.2),
            ("Yd", 0.5),
            ("A1dd", 400.0),
            ("phidd", 0.01),
        ])
        .unwrap()
    }

    #[test]
    fn single_pot_coefficients_are_exact() {
        let s = sheet(&[pot(
            1,
            "0.264",
            4,
            "{ num: [g] }",
            "{ num: [phi], den: [Ydd] }",
            "ok",
        )]);
        let r = reverse(&s, &max()).unwrap();
        assert!((r.coefficients.get("g").unwrap() - 21.12).abs() < 1e-9);
        assert!(r.failures().is_empty());
        assert!(r.fit(1).unwrap().normalized_residual < 1e-6);
    }

    #[test]
    fn shared_coefficients_meet_every_tolerance() {
        // ER-1193 pots 1, 24 and 30: g from pot 1 alone is 21.12, from
        // pots 24 and 30 it is 21.065. Both prints hold for g in about
        // [21.08, 21.13], and the fit must find a point there.
        let s = sheet(&[
            pot(
                1,
                "0.264",
                4,
                "{ num: [g] }",
                "{ num: [phi], den: [Ydd] }",
                "ok",
            ),
            pot(
                24,
                "0.338",
                4,
                "{ num: [w, w] }",
                "{ num: [Ydd], den: [A1dd] }",
                "ok",
            ),
            pot(
                30,
                "0.356",
                4,
                "{ num: [w, w, g] }",
                "{ num: [phi], den: [A1dd] }",
                "ok",
            ),
        ]);
        let r = reverse(&s, &max()).unwrap();
        assert!(r.failures().is_empty(), "{:?}", r.fits);
        let g = r.coefficients.get("g").unwrap();
        assert!((21.07..21.14).contains(&g), "g = {g}");
    }

    #[test]
    fn contradictory_pots_fail_visibly() {
        // Two pots for the same 1/V, 2.3 % apart, far outside 0.05 %.
        let m = MaxValues::from_pairs(&[("Yd", 0.5), ("alpha", 0.2), ("Vw", 100.0)]).unwrap();
        let s = sheet(&[
            pot(
                21,
                "0.00475",
                1,
                "{ den: [V] }",
                "{ num: [Yd], den: [alpha] }",
                "ok",
            ),
            pot(
                22,
                "0.929",
                1,
                "{ den: [V] }",
                "{ num: [Vw], den: [alpha] }",
                "ok",
            ),
        ]);
        let r = reverse(&s, &m).unwrap();
        assert!(!r.failures().is_empty());
        // Marked inconsistent, pot 22 is left out and pot 21 wins.
        let s = sheet(&[
            pot(
                21,
                "0.00475",
                1,
                "{ den: [V] }",
                "{ num: [Yd], den: [alpha] }",
                "ok",
            ),
            pot(
                22,
                "0.929",
                1,
                "{ den: [V] }",
                "{ num: [Vw], den: [alpha] }",
                "inconsistent",
            ),
        ]);
        let r = reverse(&s, &m).unwrap();
        assert!(r.failures().is_empty());
        assert!((1.0 / r.coefficients.get("V").unwrap() - 0.0019).abs() < 1e-12);
        let f22 = r.fit(22).unwrap();
        assert!(!f22.used && !f22.reproduced());
        assert!((f22.fitted_setting.unwrap() - 0.95).abs() < 1e-9);
    }

    #[test]
    fn zero_pot_sets_its_free_coefficient_to_zero() {
        let s = sheet(&[
            pot(
                24,
                "0.338",
                4,
                "{ num: [w, w] }",
                "{ num: [Ydd], den: [A1dd] }",
                "ok",
            ),
            pot(
                29,
                "0",
                1,
                "{ num: [w, w, X_A] }",
                "{ num: [phidd], den: [A1dd] }",
                "ok",
            ),
        ]);
        let r = reverse(&s, &max()).unwrap();
        assert_eq!(r.coefficients.get("X_A"), Some(0.0));
        assert!(r.fit(29).unwrap().reproduced());
    }

    #[test]
    fn underdetermined_symbols_are_named() {
        // a and b only ever appear as the product a*b.
        let s = sheet(&[pot(
            1,
            "0.264",
            4,
            "{ num: [a, b] }",
            "{ num: [phi], den: [Ydd] }",
            "ok",
        )]);
        match reverse(&s, &max()) {
            Err(ScalingError::Underdetermined { symbols }) => {
                assert_eq!(symbols.len(), 1);
                assert!(symbols[0] == "a" || symbols[0] == "b");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn lawson_finds_the_feasible_point_least_squares_misses() {
        // x = 0 +/- 0.1 and x = 2.05 +/- 2: feasible for x in [0.05, 0.1].
        // Least squares, dominated by the tight row, lands near 0.005 and
        // violates the loose one; the minimax iteration must get inside both.
        let rows = vec![
            Row {
                terms: vec![(0, 1.0)],
                y: 0.0,
                sigma: 0.1,
            },
            Row {
                terms: vec![(0, 1.0)],
                y: 2.05,
                sigma: 2.0,
            },
        ];
        let ls = weighted_least_squares(&rows, 1, &[1.0, 1.0]).unwrap();
        assert!(worst(&rows, &ls) > 1.0);
        let x = solve_minimax(&rows, 1).unwrap();
        assert!(worst(&rows, &x) <= 1.0, "x = {x:?}");
        assert!((0.05..=0.1).contains(&x[0]), "x = {x:?}");
    }

    #[test]
    fn unknown_max_values_are_errors() {
        let s = sheet(&[pot(
            1,
            "0.264",
            4,
            "{ num: [g] }",
            "{ num: [nope], den: [Ydd] }",
            "ok",
        )]);
        assert!(matches!(
            reverse(&s, &max()),
            Err(ScalingError::UnknownMaxValue { .. })
        ));
    }
}
