//! Running a compiled program: the fourth stage of anacomp's pipeline.
//!
//! [`run`] drives an [`anacomp_program::Program`] through the patch's mode
//! sequence (IC, OP, HOLD) with fixed-step RK4 or adaptive Dormand–Prince,
//! samples the recorded signals on a grid independent of the step, latches
//! overloads as the machine's overload lamps did, tracks every amplifier's
//! peak, and stops with a [`StopReason`]. The result is a [`Run`], which the
//! recorder and the statistics read. [`Recording`] is a run as the
//! recorder puts it on paper: columns in physical units, chart lanes and
//! X-Y sheets.

mod engine;
mod folded;
mod lti;
mod machine;
mod recording;
mod result;
mod samples;
mod watch;

pub use anacomp_ode::{positive, Settings, Solver, SolverArgs, SolverError, SolverKind};
pub use engine::{modes_until, run, Record, RunError, RunOptions};
pub use recording::{chart_slots, recorded_slots, Column, Curve, Recording, Sheet};
pub use result::{Overload, Peak, Run, RunStats, StopReason};

#[cfg(test)]
mod tests;
