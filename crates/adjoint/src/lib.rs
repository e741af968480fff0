//! The modified adjoint patch: a pass between the validated netlist and the
//! compiled program.
//!
//! [`adjoint`] applies the report's six rules (Laning and Battin's method) to
//! a linear patch and returns a new patch whose single run gives the
//! weighting function W(t₂, t₂ − t̄) for every t̄ in [0, t₂]:
//!
//! 1. the input of the system becomes the output of the adjoint;
//! 2. the outputs of each summer or integrator become the inputs of that
//!    amplifier (a fan-out becomes a sum, a sum a fan-out);
//! 3. input and output are exchanged on every potentiometer;
//! 4. time-varying coefficients (multipliers driven by a coefficient network
//!    of time bases and function generators) are driven by t̄ = t₂ − t: the
//!    time bases start at their final values and run backward;
//! 5. a unit impulse goes into the integrator the output was taken from, as
//!    initial conditions (through the reversed algebraic paths when the
//!    output is an algebraic combination);
//! 6. the weighting function is measured where the input was introduced.
//!
//! In signal-flow terms the adjoint is the transposed graph: every weighted
//! edge u → v becomes v* → u* with the same weight, so the adjoint's state
//! matrix is Aᵀ(t₂ − t̄). A pot (or multiplier) and the amplifier input it
//! feeds form one compound edge, which is why rule 3 moves the pot and keeps
//! the input gain on the amplifier it now feeds: the adjoint runs on the same
//! machine, with the same gains, signs and inverters.
//!
//! The pass is a [`Builder`](rules) whose phases, one per rule or check, run in
//! order in [`adjoint`].

mod rules;

pub use rules::TIME_AXIS;

use anacomp_netlist::Netlist;
use anacomp_patch::PatchFile;

/// What to compute the adjoint of.
#[derive(Debug, Clone)]
pub struct Request {
    /// The element where the input enters (a noise generator or reference).
    pub input: String,
    /// The amplifier whose output is of interest.
    pub output: String,
    /// Observation time t₂, problem seconds.
    pub t2: f64,
    /// Also square and integrate the weighting function (eq. 12).
    pub mean_square: bool,
    /// Also integrate the weighting function: ∫₀^t̄ W is the response at t₂
    /// to a unit step applied at the input from t₂ − t̄ on.
    pub step_response: bool,
}

/// The generated patch and what a user needs to read it.
#[derive(Debug, Clone)]
pub struct Adjoint {
    pub file: PatchFile,
    /// Id of the summer that carries the weighting function (rule 6).
    pub w_id: String,
    /// Id of the mean-square integrator, with `mean_square`.
    pub ms_id: Option<String>,
    /// Id of the integrator of W, with `step_response`.
    pub step_id: Option<String>,
    /// Physical weighting function per machine unit of `w_id`.
    pub w_per_mu: f64,
    /// Physical mean square per machine unit of `ms_id`.
    pub ms_per_mu: f64,
    /// The uniform factor applied to the impulse so every IC fits the machine.
    pub impulse_scale: f64,
    /// Direct feedthrough D of W (an impulse D·δ(t₂ − t₁) in W that no run can
    /// record); 0 for a strictly proper system such as filter + vehicle.
    pub direct: f64,
    /// ICs of the adjoint integrators (machine units, after `impulse_scale`).
    pub ics: Vec<(String, f64)>,
    /// Original element → adjoint elements made from it.
    pub origin: Vec<(String, Vec<String>)>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AdjointError {
    #[error("no element `{name}` (the {role})")]
    NotFound { role: &'static str, name: String },
    #[error("the input `{name}` is a {kind}; the input point is the signal where the input enters the system (a noise generator, or the output that carries the input)")]
    InputKind { name: String, kind: &'static str },
    #[error("the output `{name}` is a {kind}; the output of interest must be an amplifier (summer, inverter or integrator)")]
    OutputKind { name: String, kind: &'static str },
    #[error("the output `{output}` does not depend on the input `{input}`: its weighting function is zero")]
    Unreachable { input: String, output: String },
    #[error("the adjoint is not defined at `{element}`: {why}")]
    Nonlinear { element: String, why: String },
    #[error("`{name}` is both the input point and the output: choose the signal where the input enters and the amplifier you want to observe")]
    SameElement { name: String },
    #[error("t2 = {t2} must be a positive time")]
    BadTime { t2: f64 },
    #[error("the impulse cannot be propagated through the adjoint's algebraic loops at `{element}` (singular loop)")]
    SingularLoop { element: String },
}

/// The adjoint of `net` for `req`. The ICs are the unit impulse times
/// [`Adjoint::impulse_scale`] (chosen so every IC is within ±0.5 machine
/// units); the amplitudes are otherwise those of the original patch. The
/// statistics crate rescales the result from a trial run.
pub fn adjoint(net: &Netlist, req: &Request) -> Result<Adjoint, AdjointError> {
    let mut b = rules::Builder::new(net, req)?;
    b.reach()?;
    b.check_linear()?;
    b.coefficient_networks()?;
    b.compound_edges();
    b.reverse_passes();
    b.adjoint_amplifiers()?;
    b.reverse_coefficients()?;
    b.impulse()?;
    b.prune_dead_output()?;
    b.scale_impulse();
    Ok(b.finish())
}

#[cfg(test)]
mod tests;
