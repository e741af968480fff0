//! A progress counter that long work advances and a progress bar reads.
//!
//! The libraries know nothing of terminals: a run, a Monte Carlo or a sweep
//! adds what it finished to a [`Progress`] it was handed, and the command
//! line (which knows whether stderr is a terminal and whether `--json` was
//! given) draws it. An unwatched `Progress` costs one branch.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

#[derive(Debug, Clone, Default)]
pub struct Progress(Option<Arc<AtomicU64>>);

impl Progress {
    /// A counter someone will read.
    pub fn watched() -> Progress {
        Progress(Some(Arc::new(AtomicU64::new(0))))
    }

    /// Nobody reads it: every call is a no-op.
    pub fn none() -> Progress {
        Progress(None)
    }

    pub fn is_watched(&self) -> bool {
        self.0.is_some()
    }

    pub fn add(&self, n: u64) {
        if let Some(c) = &self.0 {
            c.fetch_add(n, Ordering::Relaxed);
        }
    }

    /// Replaces the count: for work that knows how far it is (a run's time)
    /// rather than how much it did since it last said.
    pub fn set(&self, n: u64) {
        if let Some(c) = &self.0 {
            c.store(n, Ordering::Relaxed);
        }
    }

    pub fn get(&self) -> u64 {
        self.0.as_ref().map_or(0, |c| c.load(Ordering::Relaxed))
    }
}
