//! Machine profiles: reference voltage, offered input gains, overload limit.
//!
//! A patch names a preset or spells the profile out; the netlist resolves it
//! to a [`MachineProfile`]. The report's machine offered input gains 1, 4 and
//! 10 on a ±100 V reference (the pot table's "POT GAIN" column), which is the
//! layout of 100-volt machines of the period such as the EAI 231R.

/// A resolved machine profile.
#[derive(Debug, Clone, PartialEq)]
pub struct MachineProfile {
    pub name: String,
    pub reference_volts: f64,
    pub gains: Vec<f64>,
    /// |output| in machine units beyond which an amplifier is overloaded.
    pub overload: f64,
}

/// Named presets: (name, reference volts, gains, overload in machine units, description).
pub const PRESETS: &[(&str, f64, &[f64], f64, &str)] = &[
    (
        "er1193",
        100.0,
        &[1.0, 4.0, 10.0],
        1.0,
        "the ER-1193 machine: ±100 V reference, input gains 1, 4, 10",
    ),
    (
        "100v-1-4-10",
        100.0,
        &[1.0, 4.0, 10.0],
        1.0,
        "a 100-volt machine with input gains 1, 4, 10 (EAI 231R layout)",
    ),
    (
        "10v-1-10",
        10.0,
        &[1.0, 10.0],
        1.0,
        "a 10-volt transistorised machine with input gains 1 and 10",
    ),
];

impl MachineProfile {
    pub fn preset(name: &str) -> Option<MachineProfile> {
        PRESETS
            .iter()
            .find(|p| p.0 == name)
            .map(|&(name, v, gains, ov, _)| MachineProfile {
                name: name.to_string(),
                reference_volts: v,
                gains: gains.to_vec(),
                overload: ov,
            })
    }

    pub fn offers_gain(&self, g: f64) -> bool {
        self.gains
            .iter()
            .any(|&o| (o - g).abs() <= 1e-12 * o.abs().max(1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn er1193_preset_offers_1_4_10() {
        let m = MachineProfile::preset("er1193").unwrap();
        assert_eq!(m.reference_volts, 100.0);
        assert!(m.offers_gain(4.0) && m.offers_gain(10.0) && m.offers_gain(1.0));
        assert!(!m.offers_gain(2.0));
        assert!(MachineProfile::preset("nope").is_none());
    }
}
