//! Property tests: the reverse pass inverts the forward pass.
//!
//! Pipeline: tests of `anacomp-scaling`, the scaling pass between the
//! validated netlist and the compiled program (standalone for now).
//!
//! For random coefficients and max values the test runs forward
//! (coefficients → settings and gains), writes the settings down as an
//! operator would, runs reverse (settings → coefficients), then forward
//! again. The settings and gains must come back unchanged. That makes the
//! two passes consistent with each other whatever the numbers. The ER-1193
//! round trip in `er1193.rs` then only has to test the numbers.

use std::path::PathBuf;
use std::sync::OnceLock;

use anacomp_scaling::{
    forward, reverse, Coefficients, GainRule, MaxValues, Monomial, Pot, PotSheet, PotStatus,
    PrintedNumber,
};
use proptest::prelude::*;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scaling")
}

/// ER-1193's 36 defined pots, all marked `ok`, for their expression shapes
/// (shared symbols, powers, factors, time-scale pots). Loaded once: parsing
/// the sheets for every case would dominate the test time.
fn er1193_shapes() -> (PotSheet, MaxValues, Coefficients) {
    static SHAPES: OnceLock<(PotSheet, MaxValues, Coefficients)> = OnceLock::new();
    SHAPES.get_or_init(load_shapes).clone()
}

fn load_shapes() -> (PotSheet, MaxValues, Coefficients) {
    let sheet = PotSheet::load(dir().join("er1193-pots.yaml")).unwrap();
    let max = MaxValues::load(dir().join("er1193-max-values.yaml")).unwrap();
    let coef = anacomp_scaling::CoefficientSheet::load(dir().join("er1193-coefficients.yaml"))
        .unwrap()
        .coefficients();
    let pots: Vec<Pot> = sheet
        .pots()
        .iter()
        .filter(|p| p.expression.is_some())
        .cloned()
        .map(|mut p| {
            p.status = PotStatus::Ok;
            p
        })
        .collect();
    (PotSheet::from_pots("shapes", pots), max, coef)
}

/// A wide set of gains so that random coefficients stay settable.
fn wide_rule() -> GainRule {
    GainRule::new(&[1.0, 4.0, 10.0, 40.0, 100.0, 400.0, 1000.0])
        .unwrap()
        .with_time_scale_gain(Some(10.0))
        .unwrap()
}

const DECIMALS: u32 = 12;

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// forward ∘ reverse is the identity on settings and gains, with
    /// ER-1193's expressions and random values.
    #[test]
    fn forward_reverse_forward_is_identity(
        coef_scale in prop::collection::vec(0.3f64..3.0, 32),
        max_scale in prop::collection::vec(0.3f64..3.0, 32),
        x_a in prop_oneof![-12.0f64..-1.0, 1.0f64..12.0],
    ) {
        let (shapes, base_max, base_coef) = er1193_shapes();
        let rule = wide_rule();

        let coef: Coefficients = base_coef
            .iter()
            .enumerate()
            .map(|(i, (s, v))| {
                let v = if s == "X_A" { x_a } else { v * coef_scale[i % coef_scale.len()] };
                (s.to_string(), v)
            })
            .collect();
        let pairs: Vec<(String, f64)> = base_max
            .iter()
            .enumerate()
            .map(|(i, e)| (e.symbol.clone(), e.value * max_scale[i % max_scale.len()]))
            .collect();
        let max = MaxValues::from_pairs(&pairs).unwrap();

        let first = forward(&shapes, &coef, &max, &rule).unwrap();
        prop_assume!(first.unsettable.is_empty());
        let written = first.write_into(&shapes, DECIMALS);

        let rev = reverse(&written, &max).unwrap();
        prop_assert!(rev.failures().is_empty(), "failures {:?}", rev.failures());
        let second = forward(&written, &rev.coefficients, &max, &rule).unwrap();
        prop_assert!(second.unsettable.is_empty());

        for a in &first.settings {
            let b = second.setting(a.number).unwrap();
            prop_assert_eq!(a.gain, b.gain, "pot {}", a.number);
            prop_assert_eq!(a.sign, b.sign, "pot {}", a.number);
            let printed = written.pot(a.number).unwrap().setting.unwrap();
            prop_assert!(printed.reproduces(b.setting), "pot {}: {} vs {}", a.number, b.setting, a.setting);
        }
        // The coefficients themselves come back, since every one is seen by
        // some pot. Signs live on the pots, so compare magnitudes.
        for (s, v) in coef.iter() {
            let got = rev.coefficients.get(s).unwrap();
            prop_assert!(close(got, v.abs(), 1e-6), "{}: {} vs {}", s, got, v);
        }
    }

    /// A single pot: any setting in (0, 1] on any offered gain reads back as
    /// itself, and the rule then puts it back on the smallest gain that fits.
    #[test]
    fn one_pot_reads_back(
        setting in 0.001f64..1.0,
        gain_index in 0usize..3,
        a in 0.01f64..100.0,
        b in 0.01f64..100.0,
    ) {
        let gains = [1.0, 4.0, 10.0];
        let gain = gains[gain_index];
        let max = MaxValues::from_pairs(&[("a", a), ("b", b)]).unwrap();
        let text = format!(
            "pots:\n  - number: 1\n    setting_printed: \"{s}\"\n    setting: {s}\n    \
             gain_printed: \"{gain}\"\n    gain: {gain}\n    definition_printed: ''\n    \
             coefficient: {{ num: [k] }}\n    ratio: {{ num: [a], den: [b] }}\n    \
             sign: -1\n    sign_reason: r\n    status: ok\n",
            s = PrintedNumber::rounded(setting, 6).to_text(),
        );
        let sheet = PotSheet::from_yaml_str(&text, "one.yaml").unwrap();
        let rev = reverse(&sheet, &max).unwrap();
        let k = rev.coefficients.get("k").unwrap();
        let printed = sheet.pot(1).unwrap().setting.unwrap();
        prop_assert!(close(k * a / b, printed.value * gain, 1e-12));

        let f = forward(&sheet, &rev.coefficients, &max, &GainRule::default()).unwrap();
        let s = f.setting(1).unwrap();
        let c = printed.value * gain;
        let want_gain = gains.iter().copied().find(|g| c / g <= 1.0).unwrap();
        prop_assert_eq!(s.gain, want_gain);
        prop_assert!(close(s.setting * s.gain, c, 1e-12));
        prop_assert!(s.setting <= 1.0 + 1e-12);
    }
}

#[test]
fn monomial_shapes_in_the_er1193_sheet() {
    // The property test above is only as good as the variety of shapes it
    // runs on. Make sure the sheet still has powers, factors, quotients and
    // shared symbols.
    let (shapes, _, _) = er1193_shapes();
    let exprs: Vec<&Monomial> = shapes.defined().map(|(_, e)| &e.coefficient).collect();
    assert!(exprs
        .iter()
        .any(|m| m.exponents().values().any(|&e| e == 2)));
    assert!(exprs.iter().any(|m| m.factor != 1.0));
    assert!(exprs.iter().any(|m| !m.den.is_empty()));
    assert!(exprs.iter().any(|m| m.is_unity()));
    let g_users = exprs
        .iter()
        .filter(|m| m.num.iter().any(|s| s == "g"))
        .count();
    assert!(g_users >= 3);
}
