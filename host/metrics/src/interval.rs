//! Confidence intervals: a metric's value with its 95 % interval ([`Estimate`]), Wilson's score
//! interval for success rates ([`wilson`], which stays inside [0, 1] and is honest at small counts
//! and at rates near 0 or 1, where the normal approximation is not), and the percentile bootstrap
//! by task ([`crate::bootstrap`]) for means and pooled ratios. `docs/metrics.md` gives the
//! formulas.

use serde::{Deserialize, Serialize};

/// The normal quantile of a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// How an [`Estimate`]'s interval was computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IntervalMethod {
    /// Wilson's score interval of successes out of trials.
    Wilson,
    /// The percentile bootstrap over tasks ([`crate::bootstrap`]).
    Bootstrap,
}

/// A metric's value with its 95 % interval (`low ≤ high`, all finite).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// The value over all trials.
    pub value: f64,
    /// Lower end of the interval.
    pub low: f64,
    /// Upper end of the interval.
    pub high: f64,
    /// How the interval was computed.
    pub method: IntervalMethod,
}

impl Estimate {
    /// `successes / n` with its Wilson interval, or `None` when `n` is 0 or fewer than
    /// `successes`.
    pub fn wilson(successes: usize, n: usize) -> Option<Estimate> {
        let (successes, n) = (successes as u64, n as u64);
        let (low, high) = wilson(successes, n, Z95)?;
        Some(Estimate {
            value: successes as f64 / n as f64,
            low,
            high,
            method: IntervalMethod::Wilson,
        })
    }

    /// `value` with its bootstrap `interval`; an interval the bootstrap could not give (no
    /// resample defined the metric) is the point itself. `None` when `value` is.
    pub fn bootstrap(value: Option<f64>, interval: Option<(f64, f64)>) -> Option<Estimate> {
        let value = value?;
        let (low, high) = interval.unwrap_or((value, value));
        Some(Estimate {
            value,
            low,
            high,
            method: IntervalMethod::Bootstrap,
        })
    }
}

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
    // At 0 and at n the bound is exactly the rate (the formula's rounding could leave it a hair
    // inside or outside).
    let low = if successes == 0 {
        0.0
    } else {
        (center - half).max(0.0)
    };
    let high = if p == 1.0 {
        1.0
    } else {
        (center + half).min(1.0)
    };
    Some((low, high))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn matches_published_values() {
        // 8 of 10: the textbook 95 % Wilson interval is (0.490, 0.943).
        let (low, high) = wilson(8, 10, Z95).expect("defined");
        assert!((low - 0.4902).abs() < 1e-4, "{low}");
        assert!((high - 0.9433).abs() < 1e-4, "{high}");
    }

    #[test]
    fn five_of_ten_is_the_documented_interval() {
        let estimate = Estimate::wilson(5, 10).expect("defined");
        assert_eq!(estimate.value, 0.5);
        assert!((estimate.low - 0.2366).abs() < 1e-4, "{estimate:?}");
        assert!((estimate.high - 0.7634).abs() < 1e-4, "{estimate:?}");
        assert_eq!(estimate.method, IntervalMethod::Wilson);
        let json = serde_json::to_value(estimate).expect("serialize");
        assert_eq!(json["method"], "wilson");
        assert_eq!(json["value"], 0.5);
    }

    #[test]
    fn a_bootstrap_without_an_interval_is_the_point() {
        let estimate = Estimate::bootstrap(Some(0.4), None).expect("defined");
        assert_eq!((estimate.low, estimate.high), (0.4, 0.4));
        assert_eq!(Estimate::bootstrap(None, Some((0.1, 0.2))), None);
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

    /// Wilson's interval by its definition: the `p` whose score statistic `|p̂ − p| / sqrt(p(1−p)/n)`
    /// equals `z`, found by bisection on each side of `p̂`.
    fn wilson_by_definition(successes: u64, n: u64) -> (f64, f64) {
        let (s, n) = (successes as f64, n as f64);
        let phat = s / n;
        let score = |p: f64| (phat - p).abs() / (p * (1.0 - p) / n).sqrt();
        let solve = |mut inside: f64, mut outside: f64| {
            for _ in 0..200 {
                let mid = (inside + outside) / 2.0;
                if score(mid) < Z95 {
                    inside = mid;
                } else {
                    outside = mid;
                }
            }
            inside
        };
        let low = if successes == 0 {
            0.0
        } else {
            solve(phat, 0.0)
        };
        let high = if successes as f64 == n {
            1.0
        } else {
            solve(phat, 1.0)
        };
        (low, high)
    }

    proptest! {
        #[test]
        fn wilson_agrees_with_its_definition(n in 1u64..2000, share in 0.0..=1.0f64) {
            let successes = ((n as f64) * share).round() as u64;
            let (low, high) = wilson(successes, n, Z95).expect("defined");
            let (want_low, want_high) = wilson_by_definition(successes, n);
            prop_assert!((low - want_low).abs() < 1e-9, "{low} vs {want_low}");
            prop_assert!((high - want_high).abs() < 1e-9, "{high} vs {want_high}");
            prop_assert!(low <= successes as f64 / n as f64 && successes as f64 / n as f64 <= high);
        }
    }
}
