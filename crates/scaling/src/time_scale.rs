//! Time scaling: running the problem slower or faster than real time.
//!
//! Pipeline: part of `anacomp-scaling`, the scaling pass between the
//! validated netlist and the compiled program (standalone for now).
//!
//! With β machine seconds per problem second (τ = β t), every integrator
//! computes d/dτ = (1/β) d/dt. Each integrator input gain is multiplied by
//! 1/β: its time-scale pot, or the pots that feed it when there is none.
//! Durations stretch by β and frequencies shrink by 1/β. β > 1 slows the
//! run, e.g. for a pen recorder; β < 1 speeds it up, e.g. for repetitive
//! operation. ER-1193 ran in real time (β = 1), as its 10-second weighting
//! functions show. Algebraic pots (summers, coefficient pots) do not change.
//! Only the integrators know about time.

use crate::error::ScalingError;

/// Integrator gain multiplier for time-scale factor `beta`: 1/β.
pub fn integrator_gain_multiplier(beta: f64) -> f64 {
    1.0 / beta
}

/// Time multiplier for time-scale factor `beta`: machine time = β × problem time.
pub fn time_multiplier(beta: f64) -> f64 {
    beta
}

/// A validated time-scale factor β (machine seconds per problem second).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeScale {
    beta: f64,
}

impl Default for TimeScale {
    fn default() -> Self {
        TimeScale::real_time()
    }
}

impl TimeScale {
    pub fn new(beta: f64) -> Result<Self, ScalingError> {
        if beta.is_finite() && beta > 0.0 {
            Ok(TimeScale { beta })
        } else {
            Err(ScalingError::BadTimeScale { beta })
        }
    }

    /// β = 1.
    pub fn real_time() -> Self {
        TimeScale { beta: 1.0 }
    }

    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// 1/β: multiply every integrator input gain by this.
    pub fn integrator_gain_multiplier(&self) -> f64 {
        integrator_gain_multiplier(self.beta)
    }

    /// β: multiply every problem duration by this.
    pub fn time_multiplier(&self) -> f64 {
        time_multiplier(self.beta)
    }

    /// Machine time of problem time `t`.
    pub fn machine_time(&self, t: f64) -> f64 {
        self.beta * t
    }

    /// Problem time of machine time `tau`.
    pub fn problem_time(&self, tau: f64) -> f64 {
        tau / self.beta
    }

    /// Machine angular frequency of a problem frequency (rad/s in each time).
    pub fn machine_frequency(&self, omega: f64) -> f64 {
        omega / self.beta
    }

    /// The time-scaled value of an integrator's coefficient (setting × gain).
    pub fn scale_integrator_coefficient(&self, coefficient: f64) -> f64 {
        coefficient * self.integrator_gain_multiplier()
    }

    /// Two time scalings in a row (β₁ then β₂) are one of β₁β₂.
    pub fn then(&self, other: TimeScale) -> TimeScale {
        TimeScale {
            beta: self.beta * other.beta,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pure_functions() {
        assert_eq!(integrator_gain_multiplier(10.0), 0.1);
        assert_eq!(time_multiplier(10.0), 10.0);
        assert_eq!(integrator_gain_multiplier(1.0), 1.0);
        assert_eq!(integrator_gain_multiplier(0.5), 2.0);
    }

    #[test]
    fn slowing_down_by_ten() {
        let ts = TimeScale::new(10.0).unwrap();
        // ER-1193's 10 s weighting functions would take 100 s on the machine.
        assert_eq!(ts.machine_time(10.0), 100.0);
        assert_eq!(ts.problem_time(100.0), 10.0);
        // Bending mode 1 at 6.69 rad/s becomes 0.669 rad/s on the machine.
        assert!((ts.machine_frequency(6.693) - 0.6693).abs() < 1e-12);
        // Pot 40 (0.400 on x10 = 4) would need 0.4: on x1 that is 0.400.
        assert!((ts.scale_integrator_coefficient(4.0) - 0.4).abs() < 1e-12);
    }

    #[test]
    fn a_scaled_integrator_keeps_the_solution() {
        // x' = -k x. On the machine, dx/dtau = -(k/beta) x; after machine
        // time beta*T the state equals the problem's state after T.
        let k = 2.0_f64;
        let t = 1.5_f64;
        for beta in [0.1, 1.0, 4.0, 10.0] {
            let ts = TimeScale::new(beta).unwrap();
            let machine_rate = ts.scale_integrator_coefficient(k);
            let tau = ts.machine_time(t);
            let x_machine = (-machine_rate * tau).exp();
            let x_problem = (-k * t).exp();
            assert!((x_machine - x_problem).abs() < 1e-12, "beta {beta}");
        }
    }

    #[test]
    fn composition_and_validation() {
        let a = TimeScale::new(2.0).unwrap();
        let b = TimeScale::new(5.0).unwrap();
        assert_eq!(a.then(b).beta(), 10.0);
        assert_eq!(TimeScale::default().beta(), 1.0);
        assert!(TimeScale::new(0.0).is_err());
        assert!(TimeScale::new(-1.0).is_err());
        assert!(TimeScale::new(f64::INFINITY).is_err());
    }
}
