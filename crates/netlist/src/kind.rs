//! The kinds of element, as one field-less enum: the names a patch file may
//! write after `kind:`, the fields each kind takes, and the properties every
//! later stage asks of a kind (is it an amplifier? a state? linear?).
//!
//! Every question about a kind is an exhaustive `match` here or at the place
//! that asks it, never a string comparison or a catch-all arm, so a new kind
//! fails to compile until each stage has decided what it does with it.

use std::fmt;
use std::str::FromStr;

use anacomp_patch::{ElementSpec, Loc};

/// What an element is. [`crate::Part`] is the same choice with the element's
/// checked wiring and settings; this is the bare name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ElementKind {
    Integrator,
    Summer,
    Inverter,
    Pot,
    Multiplier,
    Function,
    Noise,
    Reference,
    TimeBase,
    Comparator,
    Switch,
    Limiter,
    TrackHold,
}

/// A kind-specific field of an element in a patch file (the fields every kind
/// takes, such as `id`, `variable` and the provenance, are not listed).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Field {
    Number,
    Inputs,
    Input,
    Setting,
    Ic,
    IcFrom,
    Table,
    Intensity,
    Seed,
    Value,
    Start,
    Rate,
    Max,
    Hysteresis,
    Control,
    Bounds,
}

impl Field {
    /// In the order the validator reports them.
    pub const ALL: [Field; 16] = [
        Field::Number,
        Field::Inputs,
        Field::Input,
        Field::Setting,
        Field::Ic,
        Field::IcFrom,
        Field::Table,
        Field::Intensity,
        Field::Seed,
        Field::Value,
        Field::Start,
        Field::Rate,
        Field::Max,
        Field::Hysteresis,
        Field::Control,
        Field::Bounds,
    ];

    /// The key in the patch file.
    pub fn name(self) -> &'static str {
        match self {
            Field::Number => "number",
            Field::Inputs => "inputs",
            Field::Input => "input",
            Field::Setting => "setting",
            Field::Ic => "ic",
            Field::IcFrom => "ic_from",
            Field::Table => "table",
            Field::Intensity => "intensity",
            Field::Seed => "seed",
            Field::Value => "value",
            Field::Start => "start",
            Field::Rate => "rate",
            Field::Max => "max",
            Field::Hysteresis => "hysteresis",
            Field::Control => "control",
            Field::Bounds => "bounds",
        }
    }

    /// Where `e` gives this field, if it does.
    pub fn loc_in(self, e: &ElementSpec) -> Option<Loc> {
        match self {
            Field::Number => e.number.as_ref().map(|x| x.loc),
            Field::Inputs => e.inputs.as_ref().map(|x| x.loc),
            Field::Input => e.input.as_ref().map(|x| x.loc),
            Field::Setting => e.setting.as_ref().map(|x| x.loc),
            Field::Ic => e.ic.as_ref().map(|x| x.loc),
            Field::IcFrom => e.ic_from.as_ref().map(|x| x.loc),
            Field::Table => e.table.as_ref().map(|x| x.loc),
            Field::Intensity => e.intensity.as_ref().map(|x| x.loc),
            Field::Seed => e.seed.as_ref().map(|x| x.loc),
            Field::Value => e.value.as_ref().map(|x| x.loc),
            Field::Start => e.start.as_ref().map(|x| x.loc),
            Field::Rate => e.rate.as_ref().map(|x| x.loc),
            Field::Max => e.max.as_ref().map(|x| x.loc),
            Field::Hysteresis => e.hysteresis.as_ref().map(|x| x.loc),
            Field::Control => e.control.as_ref().map(|x| x.loc),
            Field::Bounds => e.bounds.as_ref().map(|x| x.loc),
        }
    }
}

impl ElementKind {
    /// Every kind, in the order of an operator's sheet: amplifiers, pots,
    /// nonlinear units, sources.
    pub const ALL: [ElementKind; 13] = [
        ElementKind::Integrator,
        ElementKind::Summer,
        ElementKind::Inverter,
        ElementKind::Pot,
        ElementKind::Multiplier,
        ElementKind::Function,
        ElementKind::Limiter,
        ElementKind::TrackHold,
        ElementKind::Comparator,
        ElementKind::Switch,
        ElementKind::Noise,
        ElementKind::Reference,
        ElementKind::TimeBase,
    ];

    /// The name a patch file writes after `kind:`.
    pub fn name(self) -> &'static str {
        match self {
            ElementKind::Integrator => "integrator",
            ElementKind::Summer => "summer",
            ElementKind::Inverter => "inverter",
            ElementKind::Pot => "pot",
            ElementKind::Multiplier => "multiplier",
            ElementKind::Function => "function",
            ElementKind::Noise => "noise",
            ElementKind::Reference => "reference",
            ElementKind::TimeBase => "timebase",
            ElementKind::Comparator => "comparator",
            ElementKind::Switch => "switch",
            ElementKind::Limiter => "limiter",
            ElementKind::TrackHold => "track_hold",
        }
    }

    /// What the kind is called in a sentence ("a function generator").
    pub fn noun(self) -> &'static str {
        match self {
            ElementKind::Integrator => "integrator",
            ElementKind::Summer => "summer",
            ElementKind::Inverter => "inverter",
            ElementKind::Pot => "pot",
            ElementKind::Multiplier => "multiplier",
            ElementKind::Function => "function generator",
            ElementKind::Noise => "noise generator",
            ElementKind::Reference => "reference",
            ElementKind::TimeBase => "time base",
            ElementKind::Comparator => "comparator",
            ElementKind::Switch => "electronic switch",
            ElementKind::Limiter => "limiter",
            ElementKind::TrackHold => "track-and-hold unit",
        }
    }

    /// The kind-specific fields this kind takes in a patch file.
    pub fn fields(self) -> &'static [Field] {
        use Field::*;
        match self {
            ElementKind::Summer | ElementKind::Inverter => &[Number, Inputs, Max],
            ElementKind::Integrator => &[Number, Inputs, Ic, IcFrom, Max],
            ElementKind::Pot => &[Number, Input, Setting],
            ElementKind::Multiplier => &[Number, Inputs, Max],
            ElementKind::Function => &[Number, Input, Table, Max],
            ElementKind::Noise => &[Number, Intensity, Seed, Max],
            ElementKind::Reference => &[Number, Value],
            ElementKind::TimeBase => &[Number, Start, Rate, Max],
            ElementKind::Comparator => &[Number, Inputs, Hysteresis],
            ElementKind::Switch => &[Number, Inputs, Control],
            ElementKind::Limiter => &[Number, Inputs, Bounds, Max],
            ElementKind::TrackHold => &[Number, Input, Control, Max],
        }
    }

    /// Elements with an operational amplifier (or a multiplier's output
    /// stage), whose outputs can overload and whose peaks the operator reads.
    /// A time base is an integrator of the reference on the real machine, so
    /// it counts.
    pub fn is_amplifier(self) -> bool {
        match self {
            ElementKind::Summer
            | ElementKind::Inverter
            | ElementKind::Integrator
            | ElementKind::Multiplier
            | ElementKind::TimeBase
            | ElementKind::Limiter
            | ElementKind::TrackHold => true,
            ElementKind::Pot
            | ElementKind::Function
            | ElementKind::Switch
            | ElementKind::Comparator
            | ElementKind::Noise
            | ElementKind::Reference => false,
        }
    }

    /// Operational amplifiers with an input resistor network (summer,
    /// inverter, integrator): a scaling pass can rescale them, and their
    /// adjoints are summing points.
    pub fn is_summing(self) -> bool {
        match self {
            ElementKind::Summer | ElementKind::Inverter | ElementKind::Integrator => true,
            ElementKind::Pot
            | ElementKind::Multiplier
            | ElementKind::Function
            | ElementKind::Comparator
            | ElementKind::Switch
            | ElementKind::Limiter
            | ElementKind::TrackHold
            | ElementKind::Noise
            | ElementKind::Reference
            | ElementKind::TimeBase => false,
        }
    }

    /// Elements whose output is a state of the machine: it cannot change
    /// instantly with its inputs, so it cuts algebraic paths.
    pub fn is_state(self) -> bool {
        match self {
            ElementKind::Integrator | ElementKind::TimeBase => true,
            ElementKind::Summer
            | ElementKind::Inverter
            | ElementKind::Pot
            | ElementKind::Multiplier
            | ElementKind::Function
            | ElementKind::Comparator
            | ElementKind::Switch
            | ElementKind::Limiter
            | ElementKind::TrackHold
            | ElementKind::Noise
            | ElementKind::Reference => false,
        }
    }

    /// Elements whose output changes only at switching events, held
    /// between them: a comparator's output is one of two levels, so it cuts
    /// algebraic paths like a state although it holds no ODE state.
    pub fn is_switched(self) -> bool {
        match self {
            ElementKind::Comparator => true,
            // A switch and a track-and-hold follow their inputs between
            // events (the comparator driving them holds): not cut.
            ElementKind::Integrator
            | ElementKind::Summer
            | ElementKind::Inverter
            | ElementKind::Pot
            | ElementKind::Multiplier
            | ElementKind::Function
            | ElementKind::Switch
            | ElementKind::Limiter
            | ElementKind::TrackHold
            | ElementKind::Noise
            | ElementKind::Reference
            | ElementKind::TimeBase => false,
        }
    }

    /// How the output depends on the input signals, for algebraic loops and
    /// the adjoint.
    pub fn linearity(self) -> Linearity {
        match self {
            ElementKind::Integrator
            | ElementKind::Summer
            | ElementKind::Inverter
            | ElementKind::Pot => Linearity::Linear,
            ElementKind::Multiplier => Linearity::Product,
            ElementKind::Function
            | ElementKind::Comparator
            | ElementKind::Switch
            | ElementKind::Limiter
            | ElementKind::TrackHold => Linearity::Nonlinear,
            ElementKind::Noise | ElementKind::Reference | ElementKind::TimeBase => {
                Linearity::Source
            }
        }
    }
}

/// How an element's output depends on its input signals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Linearity {
    /// A fixed linear combination (summer, inverter, integrator, pot).
    Linear,
    /// The product of two inputs: linear in either one when the other is a
    /// coefficient that does not depend on the signal.
    Product,
    /// Any other function of its inputs.
    Nonlinear,
    /// No signal inputs: a source.
    Source,
}

impl fmt::Display for ElementKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A `kind:` that names no kind.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown element kind `{0}`")]
pub struct UnknownKind(pub String);

impl FromStr for ElementKind {
    type Err = UnknownKind;
    fn from_str(s: &str) -> Result<Self, UnknownKind> {
        ElementKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownKind(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_distinct() {
        for k in ElementKind::ALL {
            assert_eq!(k.name().parse::<ElementKind>(), Ok(k));
            assert_eq!(k.to_string(), k.name());
        }
        let mut names: Vec<&str> = ElementKind::ALL.iter().map(|k| k.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), ElementKind::ALL.len());
        assert_eq!(
            "integrater".parse::<ElementKind>(),
            Err(UnknownKind("integrater".into()))
        );
    }

    #[test]
    fn every_field_is_taken_by_some_kind_and_listed_once() {
        for f in Field::ALL {
            assert!(
                ElementKind::ALL.iter().any(|k| k.fields().contains(&f)),
                "{} belongs to no kind",
                f.name()
            );
        }
        for k in ElementKind::ALL {
            let fs = k.fields();
            for (i, f) in fs.iter().enumerate() {
                assert!(!fs[i + 1..].contains(f), "{k}: {} twice", f.name());
            }
        }
    }

    #[test]
    fn states_are_amplifiers() {
        for k in ElementKind::ALL.into_iter().filter(|k| k.is_state()) {
            assert!(k.is_amplifier(), "{k}");
        }
    }
}
