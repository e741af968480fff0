//! The resource budget: how many integration steps, bytes of memory and grid
//! points one command may use. Every size that follows from a user's number
//! (t2/dt, samples × channels, chart pixels, runs × steps, grid points) is
//! checked against it *before* the work starts, so an over-large request is
//! an error that names the number, the limit and the option that raises it,
//! never an abort in the allocator or a hang.
//!
//! The budget is process-wide: the command line sets it once
//! ([`Budget::install`]) and every stage reads it ([`Budget::current`]),
//! so a run deep inside the adjoint's trial run is held to the same limits
//! as the command that asked for it without every signature carrying it.

use std::sync::atomic::{AtomicU64, Ordering};

/// What a budget limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resource {
    /// Integration steps, summed over every run the command makes.
    Steps,
    /// Bytes held at once: traces, charts, decks, tables.
    Memory,
    /// Points of a sweep's grid.
    Points,
    /// Bytes of one patch file, and with them the YAML parser's node and
    /// event budgets, which scale with it.
    PatchSize,
}

impl Resource {
    /// The command-line option that raises this limit.
    pub fn option(self) -> &'static str {
        match self {
            Resource::Steps => "--max-steps",
            Resource::Memory => "--max-memory",
            Resource::Points => "--max-points",
            Resource::PatchSize => "--max-patch-size",
        }
    }

    fn unit(self) -> &'static str {
        match self {
            Resource::Steps => "integration steps",
            Resource::Memory => "of memory",
            Resource::Points => "grid points",
            Resource::PatchSize => "of patch text",
        }
    }

    /// `n` of this resource as a person reads it (`1.0e12`, `2.0 GiB`).
    pub fn show(self, n: f64) -> String {
        match self {
            Resource::Memory | Resource::PatchSize => show_bytes(n),
            Resource::Steps | Resource::Points => show_count(n),
        }
    }
}

/// The limits of one command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    pub max_steps: u64,
    pub max_memory: u64,
    pub max_points: u64,
    /// The largest patch file, in bytes (`--max-patch-size`).
    pub max_patch_bytes: u64,
}

impl Default for Budget {
    fn default() -> Self {
        Budget::DEFAULT
    }
}

/// Over budget: `what` needs `need` of `resource`, more than `limit`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{what} needs {} {}, over the budget of {} (raise it with {} {}{})",
    resource.show(*need), resource.unit(), resource.show(*limit as f64), resource.option(),
    suggest(*resource, *need), hint.as_deref().map(|h| format!(", or {h}")).unwrap_or_default()
)]
pub struct BudgetError {
    pub resource: Resource,
    pub need: f64,
    pub limit: u64,
    pub what: String,
    /// Another way out: a larger step, fewer channels…
    pub hint: Option<String>,
}

fn suggest(r: Resource, need: f64) -> String {
    match r {
        Resource::Memory | Resource::PatchSize => {
            // A round number of MiB above the need.
            let mib = (need / (1u64 << 20) as f64).ceil().max(1.0);
            if mib.is_finite() && mib < 1e15 {
                format!("{}M", mib as u64)
            } else {
                "N".into()
            }
        }
        _ if need.is_finite() && need < 1e18 => show_count(need.ceil()),
        _ => "N".into(),
    }
}

impl BudgetError {
    /// Adds another way to stay within the budget.
    pub fn hint(mut self, h: impl Into<String>) -> Self {
        self.hint = Some(h.into());
        self
    }
}

static STEPS: AtomicU64 = AtomicU64::new(Budget::DEFAULT.max_steps);
static MEMORY: AtomicU64 = AtomicU64::new(Budget::DEFAULT.max_memory);
static POINTS: AtomicU64 = AtomicU64::new(Budget::DEFAULT.max_points);
static PATCH_BYTES: AtomicU64 = AtomicU64::new(Budget::DEFAULT.max_patch_bytes);

impl Budget {
    /// About five minutes of a Figure 16-sized patch on two cores, 1 GiB,
    /// and 10⁵ grid points: far above every study the report made, far
    /// below what would abort or hang the machine. A patch file of at most
    /// 32 MiB: about 190,000 elements written as the shipped patchboards
    /// are (Figure 16 is 33 KB), whose load, validation and compilation
    /// hold 15 to 25 bytes of memory per byte of text
    /// (docs/performance.md, "Large patches").
    pub const DEFAULT: Budget = Budget {
        max_steps: 2_000_000_000,
        max_memory: 1 << 30,
        max_points: 100_000,
        max_patch_bytes: 32 << 20,
    };

    /// The budget in force.
    pub fn current() -> Budget {
        Budget {
            max_steps: STEPS.load(Ordering::Relaxed),
            max_memory: MEMORY.load(Ordering::Relaxed),
            max_points: POINTS.load(Ordering::Relaxed),
            max_patch_bytes: PATCH_BYTES.load(Ordering::Relaxed),
        }
    }

    /// Makes this the budget of the process (the command line does this once).
    pub fn install(self) {
        STEPS.store(self.max_steps, Ordering::Relaxed);
        MEMORY.store(self.max_memory, Ordering::Relaxed);
        POINTS.store(self.max_points, Ordering::Relaxed);
        PATCH_BYTES.store(self.max_patch_bytes, Ordering::Relaxed);
    }

    pub fn limit(&self, r: Resource) -> u64 {
        match r {
            Resource::Steps => self.max_steps,
            Resource::Memory => self.max_memory,
            Resource::Points => self.max_points,
            Resource::PatchSize => self.max_patch_bytes,
        }
    }

    /// Checks that `need` of `r` fits; NaN and infinity never do.
    pub fn check(
        &self,
        r: Resource,
        need: f64,
        what: impl Into<String>,
    ) -> Result<(), BudgetError> {
        let limit = self.limit(r);
        if need.is_finite() && need <= limit as f64 {
            Ok(())
        } else {
            Err(BudgetError {
                resource: r,
                need,
                limit,
                what: what.into(),
                hint: None,
            })
        }
    }

    pub fn steps(&self, need: f64, what: impl Into<String>) -> Result<(), BudgetError> {
        self.check(Resource::Steps, need, what)
    }

    pub fn memory(&self, need: f64, what: impl Into<String>) -> Result<(), BudgetError> {
        self.check(Resource::Memory, need, what)
    }

    pub fn points(&self, need: f64, what: impl Into<String>) -> Result<(), BudgetError> {
        self.check(Resource::Points, need, what)
    }
}

/// A count as a person reads it: exact below a million, else `1.2e12`.
pub fn show_count(n: f64) -> String {
    if !n.is_finite() {
        return "an unbounded number of".into();
    }
    if n.abs() < 1e6 && n == n.trunc() {
        format!("{n}")
    } else {
        format!("{n:.1e}")
    }
}

/// Bytes as a person reads them (`512 MiB`, `4.6 GB` style, binary units).
pub fn show_bytes(n: f64) -> String {
    if !n.is_finite() {
        return "unbounded".into();
    }
    let units = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut v = n;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < units.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 || v >= 100.0 || v == v.trunc() {
        format!("{v:.0} {}", units[u])
    } else {
        format!("{v:.1} {}", units[u])
    }
}

/// Parses a size: a number of bytes, with an optional `K`, `M`, `G`, `T`
/// suffix (binary: `512M` is 512 MiB; `KiB`, `MiB`… and a trailing `B` are
/// accepted too). A plain number may be written `1e9`.
pub fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let t = t
        .strip_suffix("iB")
        .or_else(|| t.strip_suffix('B'))
        .unwrap_or(t);
    let (num, mul) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => {
            let m: u64 = match c.to_ascii_uppercase() {
                'K' => 1 << 10,
                'M' => 1 << 20,
                'G' => 1 << 30,
                'T' => 1 << 40,
                _ => return Err(format!("`{s}`: the suffixes are K, M, G and T")),
            };
            (&t[..i], m)
        }
        _ => (t, 1),
    };
    parse_count(num)
        .map_err(|_| format!("`{s}` is not a size (e.g. 512M, 2G, 1000000)"))
        .and_then(|n| {
            n.checked_mul(mul)
                .ok_or_else(|| format!("`{s}` is more bytes than can be counted"))
        })
}

/// Parses a whole count, also written `1e9` or `2_000_000`.
pub fn parse_count(s: &str) -> Result<u64, String> {
    let t: String = s.trim().chars().filter(|&c| c != '_').collect();
    if let Ok(n) = t.parse::<u64>() {
        return Ok(n);
    }
    match t.parse::<f64>() {
        Ok(v) if v >= 0.0 && v.is_finite() && v == v.trunc() && v < 1.8e19 => Ok(v as u64),
        _ => Err(format!("`{s}` is not a whole number ≥ 0")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_names_the_number_the_limit_and_the_option() {
        let b = Budget::DEFAULT;
        let e = b
            .steps(1e12, "a run of 1e9 s at dt = 0.001 s")
            .unwrap_err()
            .hint("use a larger dt");
        let m = e.to_string();
        assert_eq!(
            m,
            "a run of 1e9 s at dt = 0.001 s needs 1.0e12 integration steps, over the budget of \
             2.0e9 (raise it with --max-steps 1.0e12, or use a larger dt)"
        );
        let e = b.memory(800e9, "the traces").unwrap_err().to_string();
        assert!(e.contains("745 GiB of memory"), "{e}");
        assert!(e.contains("--max-memory 762940M"), "{e}");
        assert!(b.steps(f64::INFINITY, "x").is_err());
        assert!(b.steps(f64::NAN, "x").is_err());
        assert!(b.points(100_000.0, "x").is_ok());
        assert!(b.points(100_001.0, "x").is_err());
    }

    #[test]
    fn sizes_and_counts_parse() {
        assert_eq!(parse_bytes("512M"), Ok(512 << 20));
        assert_eq!(parse_bytes("2G"), Ok(2 << 30));
        assert_eq!(parse_bytes("2GiB"), Ok(2 << 30));
        assert_eq!(parse_bytes("1e9"), Ok(1_000_000_000));
        assert_eq!(parse_bytes("100"), Ok(100));
        assert!(parse_bytes("12Q").is_err());
        assert!(parse_bytes("-1").is_err());
        assert!(parse_bytes("99999999999T").is_err());
        assert_eq!(parse_count("2e9"), Ok(2_000_000_000));
        assert_eq!(parse_count("2_000"), Ok(2000));
        assert!(parse_count("1.5").is_err());
        assert!(parse_count("inf").is_err());
    }

    #[test]
    fn shown_sizes() {
        assert_eq!(show_bytes(1024.0 * 1024.0 * 512.0), "512 MiB");
        assert_eq!(show_bytes(1.5 * 1024.0 * 1024.0 * 1024.0), "1.5 GiB");
        assert_eq!(show_count(2000.0), "2000");
        assert_eq!(show_count(2e9), "2.0e9");
    }
}
