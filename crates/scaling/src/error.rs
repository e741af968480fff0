//! Errors of the scaling pass.
//!
//! Pipeline: part of `anacomp-scaling`, the scaling pass between the
//! validated netlist and the compiled program (standalone for now).
//!
//! They cover loading the scaling sheets, the forward pass (coefficients ->
//! pot settings), the reverse pass (pot settings -> coefficients) and the
//! helpers. A mistake in a sheet carries the file, line and column of the
//! entry at fault, because the sheets are edited by hand and the person fixing
//! one needs to find the line.

use std::fmt;

/// Everything that can go wrong in this crate.
#[derive(Debug, thiserror::Error)]
pub enum ScalingError {
    /// A scaling pass could not rewrite a patch.
    #[error(transparent)]
    Pass(#[from] PassError),
    /// A sheet could not be read from disk.
    #[error("cannot read {path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// A sheet is too large, a directory, or not text.
    #[error(transparent)]
    Read(#[from] anacomp_guard::ReadError),

    /// A sheet is not valid YAML, or does not have the expected shape.
    #[error("{}: {message}", Place { file, line: *line, column: *column })]
    Yaml {
        file: String,
        line: u64,
        column: u64,
        message: String,
    },

    /// A sheet parses but says something inconsistent, such as a changed
    /// reading without a reason.
    #[error("{}: {problem}", Place { file, line: *line, column: *column })]
    Sheet {
        file: String,
        line: u64,
        column: u64,
        problem: SheetProblem,
    },

    /// An expression names a max value that the max-value sheet does not have.
    #[error("`{symbol}` is not a max value (needed by {context})")]
    UnknownMaxValue { symbol: String, context: String },

    /// An expression names a coefficient that was not supplied.
    #[error("`{symbol}` is not a known coefficient (needed by {context})")]
    UnknownCoefficient { symbol: String, context: String },

    /// A max value must be a positive, finite number of physical units.
    #[error("max value `{symbol}` = {value} must be positive and finite")]
    BadMaxValue { symbol: String, value: f64 },

    /// The pots used by the reverse pass do not pin these coefficients down.
    #[error(
        "the reverse pass cannot determine {symbols:?} from the pots it may use \
         (they appear only in pots left out, only together, or only in zero pots)"
    )]
    Underdetermined { symbols: Vec<String> },

    /// A time-scale factor must be a positive, finite number.
    #[error(
        "time scale factor {beta} must be positive and finite (machine seconds per problem second)"
    )]
    BadTimeScale { beta: f64 },

    /// A gain rule must offer at least one positive, finite gain, and its
    /// setting bounds must make sense.
    #[error("gain rule: {reason}")]
    BadGainRule { reason: String },

    /// A measured peak cannot be used to rescale a max value.
    #[error("peak of `{symbol}` is {peak} machine units; a rescale needs a nonzero finite peak")]
    BadPeak { symbol: String, peak: f64 },
}

/// What is wrong with one entry of a sheet. The surrounding
/// [`ScalingError::Sheet`] says where the entry is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SheetProblem {
    #[error("pot {pot} is listed twice (first at line {first_line})")]
    DuplicatePot { pot: u32, first_line: u64 },

    #[error("`{symbol}` is listed twice (first at line {first_line})")]
    DuplicateSymbol { symbol: String, first_line: u64 },

    #[error("pot {pot}: printed setting {printed:?} is not a number")]
    UnparsableSetting { pot: u32, printed: String },

    #[error("pot {pot}: `setting: {parsed:?}` is not what {printed:?} says")]
    SettingMismatch {
        pot: u32,
        printed: String,
        parsed: Option<f64>,
    },

    #[error("pot {pot}: printed gain {printed:?} is not a number")]
    UnparsableGain { pot: u32, printed: String },

    #[error(
        "pot {pot}: gain {used:?} differs from the printed {printed:?} and no gain_reason says why"
    )]
    GainWithoutReason {
        pot: u32,
        printed: String,
        used: Option<f64>,
    },

    #[error("pot {pot}: gain {gain} must be positive and finite")]
    BadGain { pot: u32, gain: f64 },

    #[error("pot {pot}: status `{status}` needs the field `{field}`")]
    MissingField {
        pot: u32,
        status: &'static str,
        field: &'static str,
    },

    #[error("pot {pot}: sign must be +1 or -1, not {sign}")]
    BadSign { pot: u32, sign: i64 },

    #[error("pot {pot}: the setting is printed negative, so the sign must be -1")]
    SignContradictsPrint { pot: u32 },

    #[error("`{symbol}`: printed value {printed:?} is not a number")]
    UnparsableMaxValue { symbol: String, printed: String },

    #[error(
        "`{symbol}`: used {used} differs from the printed {printed} but the reading \
         is `as_printed` or has no reason"
    )]
    CorrectionWithoutReason {
        symbol: String,
        printed: f64,
        used: f64,
    },

    #[error("`{symbol}`: reading `{reading}` needs a reason")]
    ReadingWithoutReason {
        symbol: String,
        reading: &'static str,
    },

    #[error("`{symbol}`: {value} must be positive and finite")]
    NotPositive { symbol: String, value: f64 },

    #[error("`{symbol}`: {value} is not finite")]
    NotFinite { symbol: String, value: f64 },
}

/// A string that is not a number the way the report prints numbers.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{text:?} is not a number as the report prints them")]
pub struct NotANumber {
    pub text: String,
}

/// `file:line:column`, or just `file` when the position is unknown (0).
struct Place<'a> {
    file: &'a str,
    line: u64,
    column: u64,
}

impl fmt::Display for Place<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.line, self.column) {
            (0, _) => write!(f, "{}", self.file),
            (l, 0) => write!(f, "{}:{l}", self.file),
            (l, c) => write!(f, "{}:{l}:{c}", self.file),
        }
    }
}

impl ScalingError {
    /// The line of the sheet the error points at, when it points at one.
    pub fn line(&self) -> Option<u64> {
        match self {
            ScalingError::Yaml { line, .. } | ScalingError::Sheet { line, .. } if *line > 0 => {
                Some(*line)
            }
            _ => None,
        }
    }

    /// The sheet problem behind a [`ScalingError::Sheet`], for tests and tools.
    pub fn sheet_problem(&self) -> Option<&SheetProblem> {
        match self {
            ScalingError::Sheet { problem, .. } => Some(problem),
            _ => None,
        }
    }
}

/// Why a pass could not rewrite a patch.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PassError {
    #[error(
        "amplifier {integrator}: its input from {source_id} would need an effective gain of {needed}, \
         more than the machine can give with parallel inputs of gain {max_gain} (limit 8 inputs)"
    )]
    GainTooLarge {
        integrator: String,
        source_id: String,
        needed: f64,
        max_gain: f64,
    },
    #[error("no element `{id}` to rescale")]
    NoSuchElement { id: String },
    #[error("rescale factor {factor} of `{id}` must be a positive number")]
    BadFactor { id: String, factor: f64 },
    #[error("the nonlinear element `{id}` (a function generator, limiter, switch or track-and-hold) is driven by a rescaled signal; a nonlinear element cannot be rescaled through")]
    ThroughFunction { id: String },
    #[error("pot {id} (number {number}) feeds no amplifier input, so its gain cannot be set")]
    PotFeedsNothing { id: String, number: u32 },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn place_omits_unknown_parts() {
        let e = ScalingError::Sheet {
            file: "a.yaml".into(),
            line: 0,
            column: 0,
            problem: SheetProblem::DuplicatePot {
                pot: 3,
                first_line: 7,
            },
        };
        assert_eq!(
            e.to_string(),
            "a.yaml: pot 3 is listed twice (first at line 7)"
        );
        let e = ScalingError::Yaml {
            file: "a.yaml".into(),
            line: 4,
            column: 2,
            message: "boom".into(),
        };
        assert_eq!(e.to_string(), "a.yaml:4:2: boom");
        assert_eq!(e.line(), Some(4));
    }
}
