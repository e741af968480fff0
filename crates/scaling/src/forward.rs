//! The forward pass: physical coefficients and max values → pot settings and input gains.
//!
//! Pipeline: part of `anacomp-scaling`, the scaling pass between the
//! validated netlist and the compiled program (standalone for now).
//!
//! This is the step a scaling engineer does by hand before patching. For
//! each pot it evaluates `coefficient × ratio` and asks the [`GainRule`] for
//! an input. The sign of the term is reported separately: it comes from the
//! pot sheet's sign times the sign of the coefficient value. Pots that cannot
//! be set are collected rather than failing the whole pass, because a
//! scaling engineer wants the full list before choosing new max values.

use crate::coefficients::Coefficients;
use crate::error::ScalingError;
use crate::gain::{GainChoice, GainRule};
use crate::max_values::MaxValues;
use crate::pots::{Pot, PotExpression, PotSheet, PrintedNumber, Sign};

/// One pot as the forward pass sets it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PotSetting {
    pub number: u32,
    /// coefficient × ratio, signed (= sign × setting × gain).
    pub value: f64,
    /// Dial position, a magnitude in [0, max_setting].
    pub setting: f64,
    pub gain: f64,
    /// Sign of the term in its scaled equation.
    pub sign: Sign,
    /// The setting is below the rule's low limit, and no offered gain fixes that.
    pub low: bool,
}

/// A pot whose coefficient is too large for every offered gain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unsettable {
    pub number: u32,
    /// coefficient × ratio, signed.
    pub value: f64,
    /// The gain it would need at the largest allowed setting.
    pub needed_gain: f64,
    /// The largest gain that was offered.
    pub max_gain: f64,
}

/// The result of a forward pass over a sheet.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ForwardResult {
    pub settings: Vec<PotSetting>,
    pub unsettable: Vec<Unsettable>,
}

impl ForwardResult {
    pub fn setting(&self, number: u32) -> Option<&PotSetting> {
        self.settings.iter().find(|s| s.number == number)
    }

    /// The sheet with these settings written in as an operator would print
    /// them: magnitudes with `decimals` decimals, and the sign on the pot.
    /// Pots not set here keep their entries.
    pub fn write_into(&self, sheet: &PotSheet, decimals: u32) -> PotSheet {
        let pots = sheet
            .pots()
            .iter()
            .map(|p| match self.setting(p.number) {
                Some(s) => {
                    // Settings are printed as magnitudes; the sign goes on the pot.
                    let mut q = p.with_setting(PrintedNumber::rounded(s.setting, decimals), s.gain);
                    q.sign = Some(s.sign);
                    q
                }
                None => p.clone(),
            })
            .collect();
        PotSheet::from_pots(&sheet.file, pots)
    }
}

/// `sign × coefficient × ratio` of one pot: the signed number that
/// setting × gain must equal.
pub fn pot_value(
    pot: &Pot,
    expression: &PotExpression,
    file: &str,
    coefficients: &Coefficients,
    max: &MaxValues,
) -> Result<f64, ScalingError> {
    let value = |context: &str| -> Result<f64, ScalingError> {
        let c = coefficients.eval(&expression.coefficient, context)?;
        let r = max.ratio(&expression.ratio, context)?;
        Ok(pot.sign.unwrap_or(Sign::Plus).value() * c * r)
    };
    // The context names the pot in an error, so it is written only for one
    // (a sweep sets every pot at each of its points).
    value("").or_else(|_| value(&pot.context(file)))
}

fn to_setting(
    number: u32,
    value: f64,
    sheet_sign: Sign,
    choice: GainChoice,
) -> Result<PotSetting, Unsettable> {
    match choice {
        GainChoice::Set { gain, setting, low } => Ok(PotSetting {
            number,
            value,
            setting,
            gain,
            sign: Sign::of(value),
            low,
        }),
        // A zero coefficient has no sign of its own; the wiring keeps the
        // sheet's, ready for when the coefficient moves off zero.
        GainChoice::Zero { gain } => Ok(PotSetting {
            number,
            value,
            setting: 0.0,
            gain,
            sign: sheet_sign,
            low: false,
        }),
        GainChoice::TooLarge {
            needed_gain,
            max_gain,
        } => Err(Unsettable {
            number,
            value,
            needed_gain,
            max_gain,
        }),
    }
}

fn sheet_sign(pot: &Pot) -> Sign {
    pot.sign.unwrap_or(Sign::Plus)
}

/// Set one pot by the rule.
pub fn forward_pot(
    pot: &Pot,
    expression: &PotExpression,
    file: &str,
    coefficients: &Coefficients,
    max: &MaxValues,
    rule: &GainRule,
) -> Result<Result<PotSetting, Unsettable>, ScalingError> {
    let value = pot_value(pot, expression, file, coefficients, max)?;
    let choice = rule.choose(value, expression.is_time_scale());
    Ok(to_setting(pot.number, value, sheet_sign(pot), choice))
}

/// Set one pot on a given input gain: the patch has already fixed which
/// input the pot drives.
pub fn forward_pot_on_gain(
    pot: &Pot,
    expression: &PotExpression,
    file: &str,
    coefficients: &Coefficients,
    max: &MaxValues,
    rule: &GainRule,
    gain: f64,
) -> Result<Result<PotSetting, Unsettable>, ScalingError> {
    let value = pot_value(pot, expression, file, coefficients, max)?;
    Ok(to_setting(
        pot.number,
        value,
        sheet_sign(pot),
        rule.on_gain(value, gain),
    ))
}

/// Set every defined pot of the sheet (status `ok` or `inconsistent`; blank
/// pots have no definition) by the rule.
pub fn forward(
    sheet: &PotSheet,
    coefficients: &Coefficients,
    max: &MaxValues,
    rule: &GainRule,
) -> Result<ForwardResult, ScalingError> {
    let mut out = ForwardResult::default();
    for (pot, expr) in sheet.defined() {
        match forward_pot(pot, expr, &sheet.file, coefficients, max, rule)? {
            Ok(s) => out.settings.push(s),
            Err(u) => out.unsettable.push(u),
        }
    }
    Ok(out)
}

/// [`forward`], but every pot keeps the gain the sheet gives it (its `gain`
/// field). Use it to check the settings of an existing patch.
pub fn forward_on_sheet_gains(
    sheet: &PotSheet,
    coefficients: &Coefficients,
    max: &MaxValues,
    rule: &GainRule,
) -> Result<ForwardResult, ScalingError> {
    let mut out = ForwardResult::default();
    for (pot, expr) in sheet.defined() {
        let r = match pot.gain {
            Some(g) => forward_pot_on_gain(pot, expr, &sheet.file, coefficients, max, rule, g)?,
            None => forward_pot(pot, expr, &sheet.file, coefficients, max, rule)?,
        };
        match r {
            Ok(s) => out.settings.push(s),
            Err(u) => out.unsettable.push(u),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SHEET: &str = r#"
pots:
  - number: 1
    setting_printed: "0.264"
    setting: 0.264
    gain_printed: "4"
    gain: 4
    definition_printed: 'g phi/Ydd'
    coefficient: { num: [g] }
    ratio: { num: [phi], den: [Ydd] }
    sign: +1
    sign_reason: r
    status: ok
  - number: 9
    setting_printed: "0.607"
    setting: 0.607
    gain_printed: "4"
    gain: 4
    definition_printed: 'FsXE/I beta/phidd'
    coefficient: { num: [FsXE_over_I] }
    ratio: { num: [beta], den: [phidd] }
    sign: -1
    sign_reason: r
    status: ok
  - number: 29
    setting_printed: "0"
    setting: 0
    gain_printed: "1"
    gain: 1
    definition_printed: 'x'
    coefficient: { num: [X_A] }
    ratio: { num: [phidd], den: [Ydd] }
    sign: -1
    sign_reason: r
    status: ok
  - number: 3
    setting_printed: ""
    gain_printed: ""
    definition_printed: ""
    status: blank
"#;

    fn fixtures() -> (PotSheet, MaxValues, Coefficients) {
        let sheet = PotSheet::from_yaml_str(SHEET, "f.yaml").unwrap();
        let max =
            MaxValues::from_pairs(&[("phi", 0.01), ("Ydd", 0.2), ("beta", 0.02), ("phidd", 0.01)])
                .unwrap();
        let c: Coefficients = [("g", 21.12), ("FsXE_over_I", 1.214), ("X_A", 0.0)]
            .into_iter()
            .collect();
        (sheet, max, c)
    }

    #[test]
    fn sets_pots_with_signs_and_gains() {
        let (sheet, max, c) = fixtures();
        let f = forward(&sheet, &c, &max, &GainRule::default()).unwrap();
        assert_eq!(f.settings.len(), 3);
        let p1 = f.setting(1).unwrap();
        assert_eq!(p1.gain, 4.0);
        assert!((p1.setting - 0.264).abs() < 1e-12);
        assert_eq!(p1.sign, Sign::Plus);
        let p9 = f.setting(9).unwrap();
        assert_eq!(p9.sign, Sign::Minus);
        assert!((p9.value + 2.428).abs() < 1e-12);
        let p29 = f.setting(29).unwrap();
        assert_eq!((p29.setting, p29.gain), (0.0, 1.0));
        assert_eq!(p29.sign, Sign::Minus);
    }

    #[test]
    fn negative_coefficient_flips_the_sign() {
        let (sheet, max, mut c) = fixtures();
        c.insert("X_A", -5.0);
        let f = forward(&sheet, &c, &max, &GainRule::default()).unwrap();
        let p29 = f.setting(29).unwrap();
        // -1 (sheet) x -5 x 0.05 = +0.25
        assert_eq!(p29.sign, Sign::Plus);
        assert!((p29.setting - 0.25).abs() < 1e-12);
    }

    #[test]
    fn unsettable_pots_are_listed_not_fatal() {
        let (sheet, max, mut c) = fixtures();
        c.insert("g", 500.0); // 500 x 0.05 = 25 > 10
        let f = forward(&sheet, &c, &max, &GainRule::default()).unwrap();
        assert_eq!(f.unsettable.len(), 1);
        assert_eq!(f.unsettable[0].number, 1);
        assert!((f.unsettable[0].needed_gain - 25.0).abs() < 1e-9);
        assert_eq!(f.settings.len(), 2);
    }

    #[test]
    fn missing_symbols_name_the_pot_and_line() {
        let (sheet, max, _) = fixtures();
        let c: Coefficients = [("g", 21.0)].into_iter().collect();
        let e = forward(&sheet, &c, &max, &GainRule::default()).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("FsXE_over_I") && msg.contains("pot 9 (f.yaml:14)"),
            "{msg}"
        );
    }

    #[test]
    fn sheet_gains_and_writing_back() {
        let (sheet, max, c) = fixtures();
        let f = forward_on_sheet_gains(&sheet, &c, &max, &GainRule::default()).unwrap();
        assert_eq!(f.setting(9).unwrap().gain, 4.0);
        let written = f.write_into(&sheet, 3);
        let p9 = written.pot(9).unwrap();
        assert_eq!(p9.setting_printed, "0.607");
        assert_eq!(p9.sign, Some(Sign::Minus));
        assert_eq!(p9.gain, Some(4.0));
        assert_eq!(written.pot(3).unwrap().setting, None);
    }
}
