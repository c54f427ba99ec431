//! Shards: a run's (task, trial) pairs split into N deterministic, disjoint, balanced slices, so
//! N machines can run one experiment. Pair `i` (in task and trial order) belongs to shard
//! `i mod N + 1`: the slices interleave, so each mixes long tasks and short ones, and with as
//! many shards as trials per task each holds one trial of every task.

use serde::{Deserialize, Serialize};
use std::fmt;

/// The most shards a run may be split into.
pub const MAX_SHARDS: u32 = 100_000;

/// The scheduler variables `--shard auto/N` reads its shard's index from, in order: Slurm job
/// arrays, Kubernetes Indexed Jobs, HyperQueue. Each holds a 0-based index.
pub const INDEX_VARIABLES: [&str; 3] =
    ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX", "HQ_TASK_ID"];

/// One of a run's shards: the `index`-th (from 1) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, from 1.
    pub index: u32,
    /// How many shards the run is split into.
    pub count: u32,
}

/// Why a `--shard` value is not a shard.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// Not `K/N` or `auto/N` with whole numbers.
    #[error("--shard takes K/N or auto/N (K from 1 to N, N from 1 to {MAX_SHARDS}), not {0:?}")]
    Syntax(String),
    /// `auto/N` with no scheduler variable set.
    #[error(
        "--shard auto/N takes its index from SLURM_ARRAY_TASK_ID, JOB_COMPLETION_INDEX or \
         HQ_TASK_ID, and none is set"
    )]
    NoScheduler,
    /// The scheduler's index is not a number below N.
    #[error(
        "{variable} is {value:?}, not a shard index from 0 to {last} (number the array from 0, \
         e.g. sbatch --array=0-{last})"
    )]
    BadIndex {
        /// The variable.
        variable: &'static str,
        /// Its value.
        value: String,
        /// The largest index allowed, N - 1.
        last: u32,
    },
}

impl Shard {
    /// Reads `K/N`, or `auto/N` with K taken from the first of [`INDEX_VARIABLES`] that `env`
    /// knows (its 0-based index plus one).
    pub fn parse(text: &str, env: impl Fn(&str) -> Option<String>) -> Result<Shard, ShardError> {
        let syntax = || ShardError::Syntax(text.to_string());
        let (index, count) = text.trim().split_once('/').ok_or_else(syntax)?;
        let count: u32 = count.trim().parse().map_err(|_| syntax())?;
        if !(1..=MAX_SHARDS).contains(&count) {
            return Err(syntax());
        }
        let index = match index.trim() {
            "auto" => auto_index(count, env)?,
            k => k.parse().map_err(|_| syntax())?,
        };
        if !(1..=count).contains(&index) {
            return Err(syntax());
        }
        Ok(Shard { index, count })
    }

    /// Whether pair `position` (in task and trial order) is this shard's.
    pub fn holds(&self, position: usize) -> bool {
        position % self.count as usize == (self.index - 1) as usize
    }

    /// The shard's folder name under `<run>/shards/`: `K-of-N`.
    pub fn folder(&self) -> String {
        format!("{}-of-{}", self.index, self.count)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "shard {} of {}", self.index, self.count)
    }
}

/// The 1-based index from the first scheduler variable set.
fn auto_index(count: u32, env: impl Fn(&str) -> Option<String>) -> Result<u32, ShardError> {
    let (variable, value) = INDEX_VARIABLES
        .iter()
        .find_map(|&name| env(name).map(|value| (name, value)))
        .ok_or(ShardError::NoScheduler)?;
    let bad = || ShardError::BadIndex {
        variable,
        value: value.clone(),
        last: count - 1,
    };
    let index: u32 = value.trim().parse().map_err(|_| bad())?;
    if index >= count {
        return Err(bad());
    }
    Ok(index + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn none(_: &str) -> Option<String> {
        None
    }

    #[test]
    fn shards_are_written_k_of_n_or_taken_from_the_scheduler() {
        assert_eq!(Shard::parse("2/4", none), Ok(Shard { index: 2, count: 4 }));
        for bad in ["0/4", "5/4", "2", "a/4", "1/0", "1/-1", "1/100001"] {
            assert!(
                matches!(Shard::parse(bad, none), Err(ShardError::Syntax(_))),
                "{bad}"
            );
        }
        assert_eq!(Shard::parse("auto/4", none), Err(ShardError::NoScheduler));
        let k8s = |name: &str| (name == "JOB_COMPLETION_INDEX").then(|| "3".to_string());
        assert_eq!(
            Shard::parse("auto/4", k8s),
            Ok(Shard { index: 4, count: 4 })
        );
        let slurm = |name: &str| (name == "SLURM_ARRAY_TASK_ID").then(|| "4".to_string());
        let err = Shard::parse("auto/4", slurm).expect_err("past the end");
        assert!(err.to_string().contains("--array=0-3"), "{err}");
    }

    #[test]
    fn shards_are_disjoint_interleaved_and_cover_every_pair() {
        // Every shard count up to 40 over every run size up to 120 pairs.
        for count in 1u32..=40 {
            let shards: Vec<Shard> = (1..=count).map(|index| Shard { index, count }).collect();
            for pairs in 0..=120usize {
                for position in 0..pairs {
                    let holders = shards.iter().filter(|s| s.holds(position)).count();
                    assert_eq!(holders, 1, "pair {position} of {count} shards");
                }
                let sizes: Vec<usize> = shards
                    .iter()
                    .map(|s| (0..pairs).filter(|&p| s.holds(p)).count())
                    .collect();
                let (min, max) = (sizes.iter().min(), sizes.iter().max());
                assert!(max.zip(min).is_some_and(|(a, b)| a - b <= 1), "{sizes:?}");
            }
        }
    }
}
