//! Confidence intervals of success rates: Wilson's score interval, which stays inside [0, 1] and
//! is honest at small counts and at rates near 0 or 1 (where the normal approximation is not).

use serde::{Deserialize, Serialize};

/// The normal quantile of a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// A success rate with its 95 % Wilson score interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rate {
    /// Successes.
    pub successes: u64,
    /// Trials.
    pub n: u64,
    /// `successes / n`.
    pub rate: f64,
    /// Lower end of the interval.
    pub low: f64,
    /// Upper end of the interval.
    pub high: f64,
}

impl Rate {
    /// The rate of `successes` in `n` with its interval, or `None` when `n` is 0 or fewer than
    /// `successes`.
    pub fn of(successes: u64, n: u64) -> Option<Rate> {
        let (low, high) = wilson(successes, n, Z95)?;
        Some(Rate {
            successes,
            n,
            rate: successes as f64 / n as f64,
            low,
            high,
        })
    }

    /// Whether this interval lies wholly below `other`'s (the two rates differ clearly).
    pub fn clearly_below(&self, other: &Rate) -> bool {
        self.high < other.low
    }
}

/// Wilson's score interval for `successes` in `n` at normal quantile `z`: `(low, high)`, or
/// `None` when `n` is 0 or fewer than `successes`.
pub fn wilson(successes: u64, n: u64, z: f64) -> Option<(f64, f64)> {
    if n == 0 || successes > n {
        return None;
    }
    let n = n as f64;
    let p = successes as f64 / n;
    let z2 = z * z;
    let denominator = 1.0 + z2 / n;
    let center = (p + z2 / (2.0 * n)) / denominator;
    let half = z / denominator * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    Some(((center - half).max(0.0), (center + half).min(1.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_published_values() {
        // 8 of 10: the textbook 95 % Wilson interval is (0.490, 0.943).
        let (low, high) = wilson(8, 10, Z95).expect("defined");
        assert!((low - 0.4902).abs() < 1e-4, "{low}");
        assert!((high - 0.9433).abs() < 1e-4, "{high}");
    }

    #[test]
    fn extremes_stay_in_the_unit_interval() {
        let (low, high) = wilson(0, 20, Z95).expect("defined");
        assert_eq!(low, 0.0);
        assert!(high > 0.1 && high < 0.2, "{high}");
        let (low, high) = wilson(20, 20, Z95).expect("defined");
        assert!(low > 0.8 && low < 0.9, "{low}");
        assert_eq!(high, 1.0);
    }

    #[test]
    fn undefined_counts_are_none() {
        assert_eq!(wilson(0, 0, Z95), None);
        assert_eq!(wilson(3, 2, Z95), None);
        assert_eq!(Rate::of(1, 0), None);
    }

    #[test]
    fn separated_intervals_are_clearly_below() {
        let low = Rate::of(20, 200).expect("defined");
        let high = Rate::of(120, 200).expect("defined");
        assert!(low.clearly_below(&high));
        assert!(!high.clearly_below(&low));
        let close = Rate::of(24, 200).expect("defined");
        assert!(!low.clearly_below(&close));
    }
}
