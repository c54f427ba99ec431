//! Ratios that are `None` instead of NaN when undefined.

/// `numerator / denominator`, or `None` when the denominator is zero.
pub(crate) fn ratio(numerator: usize, denominator: usize) -> Option<f64> {
    (denominator > 0).then(|| numerator as f64 / denominator as f64)
}

/// `sum / count` (a mean), or `None` when nothing was counted.
pub(crate) fn mean(sum: f64, count: usize) -> Option<f64> {
    (count > 0).then(|| sum / count as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_denominators_are_none() {
        assert_eq!(ratio(0, 0), None);
        assert_eq!(ratio(3, 0), None);
        assert_eq!(mean(1.5, 0), None);
    }

    #[test]
    fn defined_ratios_are_exact() {
        assert_eq!(ratio(1, 4), Some(0.25));
        assert_eq!(ratio(0, 7), Some(0.0));
        assert_eq!(mean(1.5, 3), Some(0.5));
    }
}
