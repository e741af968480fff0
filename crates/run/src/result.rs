//! What a run produces: sampled traces, the overload log, peaks, the stop reason.

use serde::Serialize;

/// An overload latch: the first time an output passed the machine's limit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Overload {
    pub element: String,
    /// Problem seconds, at the interpolated crossing.
    pub first_time: f64,
    /// Largest |output| seen over the whole run, machine units.
    pub peak: f64,
}

/// The largest |output| of an amplifier over the run: the operator's scaling check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Peak {
    pub element: String,
    /// Machine units (|value|).
    pub peak: f64,
    /// Signed value at the peak, machine units.
    pub value: f64,
    /// Problem seconds.
    pub time: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "reason", rename_all = "kebab-case")]
pub enum StopReason {
    /// The mode sequence (or `--until`) ran to its end.
    Completed { time: f64 },
    /// `--halt-on-overload`: stopped at the first overload, as the hardware did.
    HaltedOnOverload { time: f64, element: String },
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct RunStats {
    pub steps: usize,
    pub rejected: usize,
    pub rhs_evals: usize,
}

#[derive(Debug, Clone)]
pub struct Run {
    /// Sample times, problem seconds.
    pub time: Vec<f64>,
    /// Recorded element slots and names, in column order.
    pub signals: Vec<(u32, String)>,
    /// One trace per recorded signal, machine units.
    pub traces: Vec<Vec<f64>>,
    pub overloads: Vec<Overload>,
    /// Every amplifier and multiplier, in patch order.
    pub peaks: Vec<Peak>,
    pub stop: StopReason,
    pub stats: RunStats,
}

impl Run {
    /// The trace of a recorded element, by name.
    pub fn trace(&self, name: &str) -> Option<&[f64]> {
        self.signals
            .iter()
            .position(|(_, n)| n == name)
            .map(|i| self.traces[i].as_slice())
    }
}
