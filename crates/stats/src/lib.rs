//! Statistics of a patch: the fifth stage of the pipeline, beside the
//! recorder, reading runs.
//!
//! [`scaled_adjoint`] turns the adjoint pass's output into a patch an
//! operator could run: a trial run measures every adjoint amplifier's peak,
//! and the scaling crate's amplitude pass gives each its own max value so the
//! whole patch runs near 80 % of reference without overload.
//! [`output_stats`] gives the mean square, σ and 3σ of outputs in white
//! noise by the adjoint, by the Lyapunov equation of the extracted
//! state-space model ([`LinearModel`]), or by Monte Carlo runs.
//!
//! Monte Carlo and sweeps can be cut into shards ([`monte_carlo_sums`] over a
//! slice of the paths; [`SweepPoints`] for a slice of the grid) whose
//! payloads merge exactly through `anacomp-shard`.

mod adjoint_run;
mod axis;
mod dense;
mod direct;
mod estimators;
mod exact;
mod linear;
mod montecarlo;
mod nonlinear;
mod sweep_part;

pub use adjoint_run::{
    scaled_adjoint, weighting_function, ScaledAdjoint, StatsError, WeightingFunction,
};
pub use axis::{grid, grid_size, parse_axes, parse_vary, Axis, MAX_AXIS_VALUES};
pub use direct::direct_weighting;
pub use estimators::{
    adjoint_output_stats, adjoint_output_stats_fine, check_budget, monte_carlo_partial,
    monte_carlo_sums, monte_carlo_sums_at, monte_carlo_sums_by, output_stats, output_stats_along,
    output_stats_fine, statistical_linearization, Estimator, MonteCarloSums, OutputStats,
    OutputSums, StatLinAt, StatsRequest,
};
pub use exact::ExactModel;
pub use linear::{
    lyapunov, lyapunov_along, slowest_root, AffineStateSpace, LinearModel, StateSpace,
};
pub use montecarlo::{PathRun, DEFAULT_LANES};
pub use nonlinear::{
    argument, first_nonlinear, gaussian_gain, kinks, normal_cdf, role, roles, switch_gain,
    EquivalentGain, Role, StatLin, SwitchGain,
};
pub use sweep_part::{PointResult, PointRow, SweepPoints};
