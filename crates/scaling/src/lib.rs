//! anacomp-scaling: amplitude and time scaling of an analog program.
//!
//! Place in the pipeline: a pass between the validated netlist and the
//! compiled program. It turns physical coefficients into pot settings and
//! input gains, and back. For now it is standalone. It reads only its own
//! YAML sheets under `scaling/` and knows nothing about patch files.
//!
//! The pieces:
//! - [`MaxValues`]: the physical size of one machine unit on each variable
//!   (sheet `*-max-values.yaml`), and [`suggest_max_values`] to rescale after
//!   a run.
//! - [`PotSheet`]: every pot as printed and as read, with its definition as a
//!   coefficient monomial times a max-value ratio (sheet `*-pots.yaml`).
//! - [`CoefficientSheet`] / [`Coefficients`]: the physical coefficients
//!   (sheet `*-coefficients.yaml`).
//! - [`forward()`]: coefficients + max values → (setting, gain, sign) per pot,
//!   under a [`GainRule`].
//! - [`reverse()`]: pot sheet + max values → coefficients, fitted so that every
//!   pot is reproduced within its printed precision where that is possible.
//! - [`TimeScale`]: β machine seconds per problem second.
//!
//! See `docs/scaling.md` for the method and `docs/er1193-readings.md` for the
//! ER-1193 sheets.

pub mod assign;
pub mod coefficients;
pub mod error;
pub mod forward;
pub mod gain;
pub mod max_values;
pub mod monomial;
pub mod patch_pass;
pub mod pots;
pub mod reverse;
mod sheet_io;
pub mod time_scale;

pub use assign::parse_assignment;
pub use coefficients::{
    CoefficientEntry, CoefficientSheet, Coefficients, CrossCheck, DerivedEntry,
};
pub use error::PassError;
pub use error::{NotANumber, ScalingError, SheetProblem};
pub use forward::{
    forward, forward_on_sheet_gains, forward_pot, forward_pot_on_gain, pot_value, ForwardResult,
    PotSetting, Unsettable,
};
pub use gain::{GainChoice, GainRule, LOW_SETTING};
pub use max_values::{
    round_up_nice, suggest_max_values, suggest_max_values_with, MaxValue, MaxValues, Reading,
    NICE_MANTISSAS, TARGET_PEAK,
};
pub use monomial::Monomial;
pub use patch_pass::{
    apply_settings, apply_settings_to_netlist, rescale_amplitudes, time_scale_patch,
};
pub use pots::{Pot, PotExpression, PotSheet, PotStatus, PrintedNumber, Sign};
pub use reverse::{reverse, PotFit, Reverse};
pub use time_scale::{integrator_gain_multiplier, time_multiplier, TimeScale};
