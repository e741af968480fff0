//! The compiled program: the third stage of anacomp's pipeline.
//!
//! [`Program::compile`] lowers a validated [`anacomp_netlist::Netlist`] to a
//! flat tape. The state of the machine is the outputs of its integrators and
//! time bases; every other output is computed from the state, in the order of
//! the tape, which is a topological order of the signal graph cut at the
//! states. Algebraic loops become blocks on the tape: linear loops are solved
//! with a matrix inverted once at compile time, nonlinear ones by Newton
//! iteration. Evaluating the tape touches only flat arrays in a
//! [`Workspace`]: no allocation, hashing or dynamic dispatch.

mod compile;
mod eval;
mod floor;
mod folded;
mod linear;
mod lti;
mod noise;
mod switching;

pub use compile::{CompileError, Program, StateIc, StateKind};
pub use eval::{EvalError, Workspace};
pub use floor::FloorError;
pub use folded::FoldedRk4;
pub use linear::LinearForm;
pub use lti::{BatchStates, LtiRk4};
pub use noise::{gaussian, gaussian_block, gaussian_grid, pair_hashes};
