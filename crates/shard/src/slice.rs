//! `--shard K/N`: which contiguous slice of the numbered work items (Monte
//! Carlo paths, sweep grid points) shard K of N computes.

use std::fmt;
use std::ops::Range;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// Shard `index` of `count`, counted from 0 like `SLURM_ARRAY_TASK_ID`.
/// Read from a file it is checked as `--shard` is: a count of 0 or an
/// index past the count is an error, not a division by zero later.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(try_from = "ShardFields")]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

/// A shard as a file spells it, before [`Shard::new`] has checked it.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ShardFields {
    index: u32,
    count: u32,
}

impl TryFrom<ShardFields> for Shard {
    type Error = ShardError;

    fn try_from(f: ShardFields) -> Result<Shard, ShardError> {
        Shard::new(f.index, f.count)
    }
}

/// The most shards one run may be cut into (a Slurm array is usually capped
/// near this by `MaxArraySize`).
pub const MAX_SHARDS: u32 = 1_000_000;

impl Shard {
    /// The whole run as one shard.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    pub fn new(index: u32, count: u32) -> Result<Shard, ShardError> {
        if count == 0 || count > MAX_SHARDS {
            return Err(ShardError::Count { count });
        }
        if index >= count {
            return Err(ShardError::Index { index, count });
        }
        Ok(Shard { index, count })
    }

    /// Items ⌊total·K/N⌋ .. ⌊total·(K+1)/N⌋: contiguous, in order, sizes
    /// differing by at most one, and together exactly 0..total.
    pub fn range(&self, total: u64) -> Range<u64> {
        let at = |k: u32| (u128::from(total) * u128::from(k) / u128::from(self.count)) as u64;
        at(self.index)..at(self.index + 1)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    #[error("--shard `{text}`: expected K/N, shard K of N counted from 0 (e.g. 0/4 … 3/4)")]
    Syntax { text: String },
    #[error("--shard: the shard count must be 1 … {MAX_SHARDS}, got {count}")]
    Count { count: u32 },
    #[error("--shard {index}/{count}: shards count from 0, so K must be below N (0/{count} … {}/{count})", count - 1)]
    Index { index: u32, count: u32 },
}

impl FromStr for Shard {
    type Err = ShardError;

    fn from_str(s: &str) -> Result<Shard, ShardError> {
        let syntax = || ShardError::Syntax {
            text: s.to_string(),
        };
        let (k, n) = s.split_once('/').ok_or_else(syntax)?;
        let num = |t: &str| {
            if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
                return Err(syntax());
            }
            t.parse::<u32>().map_err(|_| syntax())
        };
        Shard::new(num(k.trim())?, num(n.trim())?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shard_read_from_a_file_is_checked_like_the_flag() {
        // Found by the `partial` fuzz target: a count of 0 divided by zero in range().
        let e = serde_json::from_str::<Shard>(r#"{"index": 1, "count": 0}"#).unwrap_err();
        assert!(e.to_string().contains("shard count must be 1"), "{e}");
        let e = serde_json::from_str::<Shard>(r#"{"index": 4, "count": 4}"#).unwrap_err();
        assert!(e.to_string().contains("K must be below N"), "{e}");
        let s: Shard = serde_json::from_str(r#"{"index": 3, "count": 4}"#).unwrap();
        assert_eq!(s.range(8), 6..8);
    }
    use proptest::prelude::*;

    #[test]
    fn parse() {
        assert_eq!("2/4".parse::<Shard>(), Ok(Shard { index: 2, count: 4 }));
        assert_eq!("0/1".parse::<Shard>(), Ok(Shard::WHOLE));
        assert!(matches!(
            "4/4".parse::<Shard>(),
            Err(ShardError::Index { .. })
        ));
        assert!(matches!(
            "0/0".parse::<Shard>(),
            Err(ShardError::Count { .. })
        ));
        for bad in ["", "3", "a/4", "1/", "-1/4", "1/4/5", "+1/4"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert_eq!(
            "4/4".parse::<Shard>().unwrap_err().to_string(),
            "--shard 4/4: shards count from 0, so K must be below N (0/4 … 3/4)"
        );
    }

    #[test]
    fn ranges_of_4000_in_4() {
        let r: Vec<_> = (0..4)
            .map(|k| Shard::new(k, 4).unwrap().range(4000))
            .collect();
        assert_eq!(r, vec![0..1000, 1000..2000, 2000..3000, 3000..4000]);
        let r: Vec<_> = (0..3)
            .map(|k| Shard::new(k, 3).unwrap().range(36))
            .collect();
        assert_eq!(r, vec![0..12, 12..24, 24..36]);
    }

    proptest! {
        /// The slices tile 0..total in order, balanced within one item.
        #[test]
        fn slices_tile_the_work(total in 0u64..1_000_000, count in 1u32..500) {
            let mut next = 0;
            let (mut lo, mut hi) = (u64::MAX, 0);
            for k in 0..count {
                let r = Shard::new(k, count).unwrap().range(total);
                prop_assert_eq!(r.start, next);
                next = r.end;
                lo = lo.min(r.end - r.start);
                hi = hi.max(r.end - r.start);
            }
            prop_assert_eq!(next, total);
            prop_assert!(hi - lo <= 1);
        }
    }
}
