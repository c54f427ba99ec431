//! Percentile bootstrap intervals over clusters of trials.
//!
//! The trials of one task are not independent (same scene, same instruction, same planner), so
//! the bootstrap resamples whole tasks: each of [`RESAMPLES`] resamples draws as many clusters as
//! there are, with replacement, adds up their sums ([`Additive`]) and evaluates each statistic on
//! the total. The interval is the 2.5 % and 97.5 % [`quantile`] of the statistic's resampled
//! values. Resamples on which a statistic is undefined (a ratio over zero, e.g. SRR when no drawn
//! task re-planned) are left out of that statistic's distribution. The generator
//! ([`SplitMix64`]) starts from [`SEED`] for every call, so the same trials give the same
//! interval, bit for bit, on every machine.

/// Resamples per interval.
pub const RESAMPLES: usize = 2000;

/// The generator's seed for every bootstrap.
pub const SEED: u64 = 0x686f_6d69_6520_6273;

/// Sums that the clusters of a resample add up to.
pub trait Additive: Default + Clone {
    /// Adds `other`'s sums to these.
    fn add(&mut self, other: &Self);
}

/// SplitMix64 (Steele, Lea and Flood, 2014): a small, fast generator whose output is fixed by
/// its seed, which is all a reproducible bootstrap needs.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator starting from `seed`.
    pub fn new(seed: u64) -> SplitMix64 {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A number in `0..n` (`n` > 0), by Lemire's multiply-shift (its bias, under 2⁻⁵⁰ for the
    /// cluster counts of a run, is far below the bootstrap's own noise).
    pub fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }
}

/// The `q` quantile (`0 ≤ q ≤ 1`) of `sorted` (ascending, not empty) by linear interpolation
/// between order statistics: position `q (n − 1)`, Hyndman and Fan's definition 7 (R's and
/// NumPy's default).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let Some(&last) = sorted.last() else {
        return f64::NAN;
    };
    let position = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let below = position.floor() as usize;
    let Some(&next) = sorted.get(below + 1) else {
        return last;
    };
    let low = sorted[below];
    low + (position - below as f64) * (next - low)
}

/// The percentile bootstrap 95 % interval `(low, high)` of each of `statistics` (each a statistic
/// of a resample's summed clusters, `None` where it is undefined) over `clusters` (see the module
/// documentation), or `None` for a statistic undefined on every resample, and for all of them
/// without clusters.
pub fn percentile_intervals<C, F, const N: usize>(
    clusters: &[C],
    statistics: [F; N],
) -> [Option<(f64, f64)>; N]
where
    C: Additive,
    F: Fn(&C) -> Option<f64>,
{
    let mut values: [Vec<f64>; N] = std::array::from_fn(|_| Vec::with_capacity(RESAMPLES));
    if !clusters.is_empty() {
        let mut random = SplitMix64::new(SEED);
        for _ in 0..RESAMPLES {
            let mut total = C::default();
            for _ in 0..clusters.len() {
                total.add(&clusters[random.below(clusters.len())]);
            }
            for (statistic, values) in statistics.iter().zip(values.iter_mut()) {
                values.extend(statistic(&total).filter(|v| v.is_finite()));
            }
        }
    }
    values.map(|mut values| {
        if values.is_empty() {
            return None;
        }
        values.sort_by(f64::total_cmp);
        Some((quantile(&values, 0.025), quantile(&values, 0.975)))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Successes over trials, summed.
    #[derive(Debug, Clone, Copy, Default, PartialEq)]
    struct Count {
        successes: u32,
        trials: u32,
    }

    impl Additive for Count {
        fn add(&mut self, other: &Count) {
            self.successes += other.successes;
            self.trials += other.trials;
        }
    }

    fn rate(count: &Count) -> Option<f64> {
        (count.trials > 0).then(|| f64::from(count.successes) / f64::from(count.trials))
    }

    fn count(successes: u32, trials: u32) -> Count {
        Count { successes, trials }
    }

    #[test]
    fn the_generator_is_splitmix64() {
        // The reference outputs of SplitMix64 seeded with 1234567.
        let mut random = SplitMix64::new(1_234_567);
        let first: Vec<u64> = (0..3).map(|_| random.next_u64()).collect();
        assert_eq!(
            first,
            [
                6_457_827_717_110_365_317,
                3_203_168_211_198_807_973,
                9_817_491_932_198_370_423
            ]
        );
    }

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let sorted = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&sorted, 0.0), 1.0);
        assert_eq!(quantile(&sorted, 1.0), 5.0);
        assert_eq!(quantile(&sorted, 0.5), 3.0);
        assert_eq!(quantile(&sorted, 0.125), 1.5);
        assert_eq!(quantile(&[7.0], 0.975), 7.0);
        assert!(quantile(&[], 0.5).is_nan());
    }

    #[test]
    fn identical_clusters_give_a_point_interval() {
        let clusters = vec![count(2, 3); 10];
        let [interval] = percentile_intervals(&clusters, [rate]);
        assert_eq!(interval, Some((2.0 / 3.0, 2.0 / 3.0)));
    }

    #[test]
    fn no_clusters_or_no_defined_resample_give_none() {
        assert_eq!(percentile_intervals::<Count, _, 1>(&[], [rate]), [None]);
        let [interval] = percentile_intervals(&[count(0, 0), count(0, 0)], [rate]);
        assert_eq!(interval, None);
    }

    #[test]
    fn two_clusters_reach_both_extremes() {
        // Resampled totals are (0/3, 3/6, 3/3) with chances (1/4, 1/2, 1/4): the 2.5 % and
        // 97.5 % quantiles of 2000 draws are the extremes.
        let [interval] = percentile_intervals(&[count(0, 3), count(3, 3)], [rate]);
        assert_eq!(interval, Some((0.0, 1.0)));
    }

    #[test]
    fn the_interval_matches_the_exact_bootstrap_distribution() {
        // Three clusters of rates 0, 1/2 and 1 (two trials each): every resample's rate is the
        // mean of three draws, so the exact distribution has atoms k/6 for k = 0..6 with the
        // chances below (out of 27); 2000 resamples put the 2.5 % and 97.5 % quantiles on the
        // extremes, each of chance 1/27 > 2.5 %.
        let clusters = [count(0, 2), count(1, 2), count(2, 2)];
        let [interval] = percentile_intervals(&clusters, [rate]);
        assert_eq!(interval, Some((0.0, 1.0)));
        // With ten clusters of each kind the exact distribution is approximately normal with
        // mean 1/2 and standard deviation sqrt(1/6 / 30) ≈ 0.0745: the interval is about
        // ±1.96 σ ≈ ±0.146.
        let many: Vec<Count> = clusters.iter().flat_map(|c| [*c; 10]).collect();
        let [interval] = percentile_intervals(&many, [rate]);
        let (low, high) = interval.expect("defined");
        assert!((low - (0.5 - 0.146)).abs() < 0.02, "{low}");
        assert!((high - (0.5 + 0.146)).abs() < 0.02, "{high}");
    }

    proptest! {
        #[test]
        fn intervals_are_ordered_and_inside_the_clusters_range(
            clusters in prop::collection::vec((0u32..5, 1u32..5), 1..30)
        ) {
            let clusters: Vec<Count> = clusters
                .into_iter()
                .map(|(s, extra)| count(s, s + extra))
                .collect();
            let [interval] = percentile_intervals(&clusters, [rate]);
            let (low, high) = interval.expect("every cluster has trials");
            // A pooled ratio of clusters lies between their smallest and largest ratio.
            let rates: Vec<f64> = clusters.iter().filter_map(rate).collect();
            let min = rates.iter().copied().fold(f64::INFINITY, f64::min);
            let max = rates.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            prop_assert!(low <= high);
            prop_assert!(low >= min - 1e-12 && high <= max + 1e-12, "{low} {high} {min} {max}");
            // The same clusters give the same interval.
            prop_assert_eq!(percentile_intervals(&clusters, [rate]), [interval]);
        }
    }
}
