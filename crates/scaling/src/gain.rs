//! Choosing an amplifier input gain for each pot.
//!
//! Pipeline: part of `anacomp-scaling`, the scaling pass between the
//! validated netlist and the compiled program (standalone for now).
//!
//! A coefficient c (setting × gain) reaches the machine as a pot setting in
//! [0, 1] feeding an input of fixed gain. The forward pass asks this module
//! which gain to use. The rule:
//!
//! 1. c = 0: setting 0 on the smallest gain ([`GainChoice::Zero`]).
//! 2. A time-scale pot (unity coefficient), when the rule has a
//!    `time_scale_gain` that keeps the setting ≤ `max_setting`, goes on that
//!    gain. ER-1193 feeds all five of its integrator time-scale pots through
//!    the ×10 input (0.040, 0.100, 0.100, 0.400, 0.400), even where ×1 would
//!    do. An operator wires every integrator the same way, so that a
//!    time-scale change is made on the pots alone.
//! 3. Otherwise, the smallest offered gain g with |c|/g ≤ `max_setting`.
//!    This gives the largest setting that fits, i.e. the best resolution, so
//!    the setting is never left below ~0.1 when another offered gain could
//!    raise it. With gains ≥ 1 only a coefficient below 0.1 × (smallest
//!    gain) ends up under 0.1. Nothing can help such a pot; it is set
//!    anyway and flagged `low` (ER-1193 pot 21 = 0.00475, pot 41 = 0.0167).
//! 4. If even the largest gain leaves |c|/g > `max_setting`, the pot cannot
//!    be set ([`GainChoice::TooLarge`], with the gain it would need). The
//!    answer is a new max value, not a bigger pot.
//!
//! The sign never enters: settings are magnitudes, and the forward pass
//! carries the sign separately.

use crate::error::ScalingError;

/// Below this a setting is poorly resolved on a ten-turn pot: 0.1 % of
/// full scale is already 1 % of the coefficient.
pub const LOW_SETTING: f64 = 0.1;

/// The machine's offered input gains and the operator's conventions.
#[derive(Debug, Clone, PartialEq)]
pub struct GainRule {
    gains: Vec<f64>,
    /// Largest setting allowed (1.0: a pot cannot exceed its input).
    pub max_setting: f64,
    /// Settings below this are flagged `low`.
    pub low_setting: f64,
    /// Input gain used for integrator time-scale pots, if the operator has
    /// such a convention.
    pub time_scale_gain: Option<f64>,
}

/// What the rule decided for one coefficient magnitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GainChoice {
    /// Set `setting` (≤ max_setting) on `gain`.
    Set { gain: f64, setting: f64, low: bool },
    /// The coefficient is zero: pot at 0 on the smallest gain.
    Zero { gain: f64 },
    /// Needs more than the largest gain offered.
    TooLarge { needed_gain: f64, max_gain: f64 },
}

impl Default for GainRule {
    /// Gains 1, 4 and 10 with no time-scale convention.
    fn default() -> Self {
        GainRule::new(&[1.0, 4.0, 10.0]).expect("default gains are valid")
    }
}

impl GainRule {
    /// A rule over the offered gains (any order; duplicates are dropped).
    pub fn new(gains: &[f64]) -> Result<Self, ScalingError> {
        if gains.is_empty() {
            return Err(ScalingError::BadGainRule {
                reason: "no gains offered".into(),
            });
        }
        if let Some(g) = gains.iter().find(|g| !(g.is_finite() && **g > 0.0)) {
            return Err(ScalingError::BadGainRule {
                reason: format!("gain {g} is not positive and finite"),
            });
        }
        let mut gains = gains.to_vec();
        gains.sort_by(f64::total_cmp);
        gains.dedup();
        Ok(GainRule {
            gains,
            max_setting: 1.0,
            low_setting: LOW_SETTING,
            time_scale_gain: None,
        })
    }

    /// The ER-1193 machine and operator: gains 1, 4, 10, with time-scale
    /// pots on the ×10 input.
    pub fn er1193() -> Self {
        GainRule::default()
            .with_time_scale_gain(Some(10.0))
            .expect("10 is offered")
    }

    /// Set or clear the time-scale convention. The gain must be offered.
    pub fn with_time_scale_gain(mut self, gain: Option<f64>) -> Result<Self, ScalingError> {
        if let Some(g) = gain {
            if !self.gains.contains(&g) {
                return Err(ScalingError::BadGainRule {
                    reason: format!(
                        "time-scale gain {g} is not among the offered {:?}",
                        self.gains
                    ),
                });
            }
        }
        self.time_scale_gain = gain;
        Ok(self)
    }

    /// Change the largest allowed setting (0 < max ≤ 1). An operator who
    /// wants headroom for a parameter study might use 0.9.
    pub fn with_max_setting(mut self, max_setting: f64) -> Result<Self, ScalingError> {
        if !(max_setting.is_finite() && max_setting > 0.0 && max_setting <= 1.0) {
            return Err(ScalingError::BadGainRule {
                reason: format!("max setting {max_setting} is not in (0, 1]"),
            });
        }
        self.max_setting = max_setting;
        Ok(self)
    }

    /// The offered gains, ascending.
    pub fn gains(&self) -> &[f64] {
        &self.gains
    }

    pub fn max_gain(&self) -> f64 {
        *self.gains.last().expect("a rule has at least one gain")
    }

    /// Apply the rule to a coefficient of magnitude `magnitude` (the sign is
    /// ignored). `time_scale` marks an integrator time-scale pot.
    pub fn choose(&self, magnitude: f64, time_scale: bool) -> GainChoice {
        let c = magnitude.abs();
        if c == 0.0 {
            return GainChoice::Zero {
                gain: self.gains[0],
            };
        }
        if time_scale {
            if let Some(g) = self.time_scale_gain {
                if c / g <= self.max_setting {
                    return self.set(g, c);
                }
            }
        }
        match self.gains.iter().find(|&&g| c / g <= self.max_setting) {
            Some(&g) => self.set(g, c),
            None => GainChoice::TooLarge {
                needed_gain: c / self.max_setting,
                max_gain: self.max_gain(),
            },
        }
    }

    /// The setting `magnitude` needs on a given gain, whether or not the rule
    /// would choose that gain. Use it when the patch already fixes the input.
    pub fn on_gain(&self, magnitude: f64, gain: f64) -> GainChoice {
        let c = magnitude.abs();
        if c == 0.0 {
            return GainChoice::Zero { gain };
        }
        if c / gain > self.max_setting {
            return GainChoice::TooLarge {
                needed_gain: c / self.max_setting,
                max_gain: gain,
            };
        }
        self.set(gain, c)
    }

    /// Whether `gain` is an acceptable choice for `magnitude`: the setting
    /// fits, and it is not below the low limit unless every gain would leave
    /// it there. This is weaker than [`GainRule::choose`]. An operator may
    /// pick any acceptable gain; the rule picks one of them.
    pub fn admissible(&self, magnitude: f64, gain: f64) -> bool {
        let c = magnitude.abs();
        if c == 0.0 {
            return true;
        }
        let s = c / gain;
        let best = self
            .gains
            .iter()
            .map(|g| c / g)
            .filter(|s| *s <= self.max_setting)
            .fold(0.0, f64::max);
        s <= self.max_setting && (s >= self.low_setting || s >= best)
    }

    fn set(&self, gain: f64, c: f64) -> GainChoice {
        let setting = c / gain;
        GainChoice::Set {
            gain,
            setting,
            low: setting < self.low_setting,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gain_of(choice: GainChoice) -> f64 {
        match choice {
            GainChoice::Set { gain, .. } | GainChoice::Zero { gain } => gain,
            GainChoice::TooLarge { .. } => f64::NAN,
        }
    }

    #[test]
    fn smallest_gain_that_fits() {
        let r = GainRule::default();
        assert_eq!(gain_of(r.choose(0.532, false)), 1.0);
        assert_eq!(gain_of(r.choose(1.0, false)), 1.0);
        assert_eq!(gain_of(r.choose(1.056, false)), 4.0);
        assert_eq!(gain_of(r.choose(4.0, false)), 4.0);
        assert_eq!(gain_of(r.choose(5.14, false)), 10.0);
        match r.choose(-1.772, false) {
            GainChoice::Set { gain, setting, low } => {
                assert_eq!(gain, 4.0);
                assert!((setting - 0.443).abs() < 1e-12);
                assert!(!low);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn small_and_large_and_zero() {
        let r = GainRule::default();
        assert!(matches!(
            r.choose(0.00475, false),
            GainChoice::Set { gain, low: true, .. } if gain == 1.0
        ));
        assert_eq!(r.choose(0.0, false), GainChoice::Zero { gain: 1.0 });
        assert_eq!(
            r.choose(25.0, false),
            GainChoice::TooLarge {
                needed_gain: 25.0,
                max_gain: 10.0
            }
        );
    }

    #[test]
    fn time_scale_convention() {
        let r = GainRule::er1193();
        assert!(matches!(r.choose(0.4, true), GainChoice::Set { gain, .. } if gain == 10.0));
        assert!(matches!(r.choose(0.4, false), GainChoice::Set { gain, .. } if gain == 1.0));
        // Too big for x10: falls back to the ordinary rule, which also fails.
        assert!(matches!(r.choose(40.0, true), GainChoice::TooLarge { .. }));
        assert!(GainRule::default().with_time_scale_gain(Some(3.0)).is_err());
    }

    #[test]
    fn gains_below_one_lift_small_coefficients() {
        // With an attenuating input on offer the rule uses it, so that
        // the setting is not left below 0.1.
        let r = GainRule::new(&[10.0, 1.0, 0.1, 4.0, 1.0]).unwrap();
        assert_eq!(r.gains(), &[0.1, 1.0, 4.0, 10.0]);
        assert!(matches!(
            r.choose(0.0475, false),
            GainChoice::Set { gain, low: false, .. } if gain == 0.1
        ));
    }

    #[test]
    fn admissible_choices() {
        let r = GainRule::default();
        // 2.22 on x10 gives 0.222: fine, though the rule picks x4 (0.555).
        assert!(r.admissible(2.22, 10.0));
        assert!(r.admissible(2.22, 4.0));
        assert!(!r.admissible(2.22, 1.0));
        // 0.4 on x10 is 0.04: below 0.1 while x1 gives 0.4.
        assert!(!r.admissible(0.4, 10.0));
        // 0.00475 is low everywhere; x1 is the best there is.
        assert!(r.admissible(0.00475, 1.0));
    }

    #[test]
    fn bad_rules() {
        assert!(GainRule::new(&[]).is_err());
        assert!(GainRule::new(&[1.0, -4.0]).is_err());
        assert!(GainRule::default().with_max_setting(1.5).is_err());
        let r = GainRule::default().with_max_setting(0.9).unwrap();
        assert!(matches!(r.choose(3.7, false), GainChoice::Set { gain, .. } if gain == 10.0));
    }
}
