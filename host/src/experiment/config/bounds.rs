//! The range of every number `config.toml` may hold, and the one check they all go through: a
//! value outside its range (or not finite) is refused with the file, line and field, never
//! clamped in silence.

use crate::source::{Source, SourceError};
use std::fmt::Display;
use std::ops::RangeInclusive;
use toml::Spanned;

/// Trials per task.
pub const TRIALS: RangeInclusive<u32> = 1..=1000;
/// Trials in one run (tasks × trials), checked before anything is allocated for them.
pub const MAX_RUN_TRIALS: u64 = 1_000_000;
/// `experiment.workers` (0: one per core).
pub const WORKERS: RangeInclusive<u32> = 0..=256;
/// `limits.max_rounds`.
pub const ROUNDS: RangeInclusive<u32> = 1..=1000;
/// `limits.max_format_failures`.
pub const FORMAT_FAILURES: RangeInclusive<u32> = 1..=100;
/// `limits.attempts` and `limits.put_attempts`.
pub const ATTEMPTS: RangeInclusive<u32> = 1..=100;
/// `limits.far` (D1), metres; `limits.near` (D2) lies in `[0, far]`.
pub const FAR: RangeInclusive<f64> = 0.01..=50.0;
/// `limits.start_jitter`, metres.
pub const START_JITTER: RangeInclusive<f64> = 0.0..=1.0;
/// `limits.navigation_seconds` and `limits.manipulation_seconds` (simulated).
pub const ATTEMPT_SECONDS: RangeInclusive<f64> = 0.05..=3600.0;
/// `images.size`, pixels.
pub const IMAGE_SIZE: RangeInclusive<u32> = 16..=1024;

/// `value` when it lies in `range` (a NaN lies in none), else an error at its position naming
/// `field`.
pub(super) fn checked<T>(
    source: &Source,
    value: &Spanned<T>,
    field: &str,
    range: RangeInclusive<T>,
) -> Result<T, SourceError>
where
    T: PartialOrd + Copy + Display,
{
    let number = *value.get_ref();
    if range.contains(&number) {
        Ok(number)
    } else {
        Err(source.error(
            value,
            field,
            format!("must be in [{}, {}]", range.start(), range.end()),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_outside_or_not_numbers_are_refused_with_their_field() {
        let source = Source::inline("c.toml", "x = 1\n");
        let at = |v: f64| Spanned::new(4..5, v);
        assert_eq!(checked(&source, &at(0.5), "limits.far", FAR), Ok(0.5));
        for bad in [f64::NAN, f64::INFINITY, -1.0, 1e9] {
            let error = checked(&source, &at(bad), "limits.far", FAR).expect_err("refused");
            assert_eq!((error.line, error.field.as_str()), (1, "limits.far"));
            assert_eq!(error.message, "must be in [0.01, 50]");
        }
    }
}
