//! The one number format of anacomp's printed tables and summaries, and the
//! aligned text table they are printed in. Every command that prints a
//! number for a person to read (the run's peak table, stats, sweeps, the
//! scaling passes, claims, the adjoint report) goes through [`eng`]; files
//! for programs (CSV, JSON) keep full precision and never use it.
//!
//! [`eng`] writes four significant digits: plain decimals between 0.001 and
//! 99 995, else engineering notation, a mantissa in [1, 1000) and an
//! exponent that is a multiple of 3 (`12.35e6`, `-480e-9`), so the exponent
//! reads as k, M, G or m, µ, n. No output is longer than [`ENG_WIDTH`]
//! characters: never the 160–309-digit decimal that `{:.4}` makes of 1e300.

/// Significant digits [`eng`] keeps.
pub const ENG_DIGITS: usize = 4;

/// The longest text [`eng`] returns: `-123.4e-306` (or `-0.001234`).
pub const ENG_WIDTH: usize = 11;

/// `v` in four significant digits, trailing zeros trimmed: `0`, `0.48`,
/// `12.5`, `31 416` as `31420`, `2.5e6`, `-480e-9`, `NaN`, `inf`, `-inf`.
pub fn eng(v: f64) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if v == 0.0 {
        return "0".into();
    }
    // Rust rounds `{:.3e}` correctly (9.9996 → 1.000e1), so the digits and
    // the exponent come from it and are only laid out again here.
    let s = format!("{:.*e}", ENG_DIGITS - 1, v.abs());
    let (mant, exp) = s.split_once('e').expect("{:e} has an exponent");
    let exp: i32 = exp.parse().expect("{:e} exponent is an integer");
    let digits: String = mant.chars().filter(char::is_ascii_digit).collect();
    let sign = if v < 0.0 { "-" } else { "" };
    let (point, e) = if (-3..5).contains(&exp) {
        // Plain: the decimal point sits exp + 1 digits in.
        (exp + 1, 0)
    } else {
        let e = exp.div_euclid(3) * 3;
        (exp - e + 1, e)
    };
    let body = place_point(&digits, point);
    if e == 0 {
        format!("{sign}{body}")
    } else {
        format!("{sign}{body}e{e}")
    }
}

/// `digits` (the significant digits, first one non-zero) with the decimal
/// point after `point` of them (before them when `point` ≤ 0, padded with
/// zeros), trailing fractional zeros trimmed.
fn place_point(digits: &str, point: i32) -> String {
    let n = digits.len() as i32;
    let s = if point <= 0 {
        format!("0.{}{digits}", "0".repeat((-point) as usize))
    } else if point >= n {
        format!("{digits}{}", "0".repeat((point - n) as usize))
    } else {
        let (a, b) = digits.split_at(point as usize);
        format!("{a}.{b}")
    };
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// How a column's cells line up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// Text: names, kinds, units.
    Left,
    /// Numbers: the digits line up from the right.
    Right,
}

/// A text table: a header row, then rows, each column as wide as its widest
/// cell (counted in characters, so `σ` and `·` count one and a combining
/// accent none), numbers right
/// aligned, two spaces between columns, no trailing blanks.
#[derive(Debug, Clone)]
pub struct Table {
    head: Vec<String>,
    align: Vec<Align>,
    rows: Vec<Vec<String>>,
    indent: usize,
}

impl Table {
    /// A table with these columns (header text and alignment).
    pub fn new(columns: &[(&str, Align)]) -> Table {
        Table {
            head: columns.iter().map(|c| c.0.to_string()).collect(),
            align: columns.iter().map(|c| c.1).collect(),
            rows: Vec::new(),
            indent: 0,
        }
    }

    /// Every line starts with `n` spaces.
    pub fn indent(mut self, n: usize) -> Table {
        self.indent = n;
        self
    }

    /// Adds a row; missing cells are blank, extra cells are dropped.
    pub fn row<S: Into<String>>(&mut self, cells: impl IntoIterator<Item = S>) {
        let mut r: Vec<String> = cells.into_iter().map(Into::into).collect();
        r.resize(self.head.len(), String::new());
        self.rows.push(r);
    }

    /// The rows added so far.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The table as lines joined by `\n`, with a final `\n`.
    pub fn render(&self) -> String {
        let width = |i: usize| {
            std::iter::once(&self.head[i])
                .chain(self.rows.iter().map(|r| &r[i]))
                .map(|c| columns(c))
                .max()
                .unwrap_or(0)
        };
        let widths: Vec<usize> = (0..self.head.len()).map(width).collect();
        let line = |cells: &[String]| {
            let mut s = " ".repeat(self.indent);
            for (i, c) in cells.iter().enumerate() {
                if i > 0 {
                    s.push_str("  ");
                }
                let pad = " ".repeat(widths[i] - columns(c));
                match self.align[i] {
                    Align::Left => {
                        s.push_str(c);
                        s.push_str(&pad);
                    }
                    Align::Right => {
                        s.push_str(&pad);
                        s.push_str(c);
                    }
                }
            }
            let mut s = s.trim_end().to_string();
            s.push('\n');
            s
        };
        let mut out = line(&self.head);
        for r in &self.rows {
            out.push_str(&line(r));
        }
        out
    }
}

/// Terminal columns of `s`: its chars, less the combining accents
/// (U+0300–U+036F), which sit on the letter before them (η̈, t̄).
fn columns(s: &str) -> usize {
    s.chars()
        .filter(|c| !('\u{0300}'..='\u{036f}').contains(c))
        .count()
}

impl std::fmt::Display for Table {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.render())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn examples() {
        for (v, s) in [
            (0.0, "0"),
            (-0.0, "0"),
            (0.48, "0.48"),
            (12.5, "12.5"),
            (1.0, "1"),
            (100.0, "100"),
            (31415.9, "31420"),
            (99995.0, "100e3"),
            (99994.0, "99990"),
            (2.5e6, "2.5e6"),
            (-4.8e-7, "-480e-9"),
            (0.001, "0.001"),
            (0.00099996, "0.001"),
            (0.0009999, "999.9e-6"),
            (1.2345e300, "1.234e300"),
            (-f64::MAX, "-179.8e306"),
            (5e-324, "4.941e-324"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
            (9.9996, "10"),
            (999.96, "1000"),
        ] {
            assert_eq!(eng(v), s, "eng({v:e})");
        }
    }

    #[test]
    fn tables_align_by_content() {
        let mut t = Table::new(&[("element", Align::Left), ("peak (MU)", Align::Right)]).indent(2);
        t.row(["A1", &eng(0.5)]);
        t.row(["BM_long", &eng(1.25e300)]);
        t.row(["η\u{0308}_1", "1"]);
        assert_eq!(
            t.render(),
            "  element  peak (MU)\n  A1             0.5\n  BM_long   1.25e300\n  η\u{0308}_1              1\n"
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Parses back to within half a unit of the fourth significant
        /// digit, is never longer than ENG_WIDTH, and is a plain decimal
        /// or a mantissa in [1, 1000) with an exponent a multiple of 3.
        #[test]
        fn round_trips_within_its_precision(bits in any::<u64>()) {
            let v = f64::from_bits(bits);
            let s = eng(v);
            prop_assert!(s.chars().count() <= ENG_WIDTH, "{v:e} → {s}");
            if v.is_nan() {
                prop_assert_eq!(s, "NaN");
                return Ok(());
            }
            let back: f64 = s.parse().unwrap();
            if v.is_infinite() || v == 0.0 {
                prop_assert_eq!(back, v);
                return Ok(());
            }
            // Half a unit in the 4th digit, relative to a leading digit ≥ 1.
            let rel = ((back - v) / v).abs();
            let tol = if v.abs() < 1e-300 { 1e-2 } else { 5e-4 * (1.0 + 1e-12) };
            prop_assert!(rel <= tol, "{v:e} → {s} → {back:e}: relative error {rel:e}");
            if let Some((m, e)) = s.split_once('e') {
                let e: i32 = e.parse().unwrap();
                prop_assert_eq!(e % 3, 0, "{}", s);
                let m: f64 = m.parse::<f64>().unwrap().abs();
                prop_assert!((1.0..1000.0).contains(&m), "{}", s);
            } else {
                prop_assert!((1e-3..1e5).contains(&back.abs()), "{v:e} → {s}");
            }
        }

        #[test]
        fn everyday_values_round_trip(m in 1.0f64..10.0, k in -12i32..13, neg in any::<bool>()) {
            let v = if neg { -m } else { m } * 10f64.powi(k);
            let back: f64 = eng(v).parse().unwrap();
            prop_assert!(((back - v) / v).abs() <= 5.0001e-4, "{v:e} → {}", eng(v));
        }
    }
}
