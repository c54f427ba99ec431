//! What a model-backed planner cost over a set of trials: requests, tokens, latency and price.

use crate::TrialRecord;
use homie_plugin_api::Usage;
use serde::{Deserialize, Serialize};

/// Planner usage summed over the trials that report one ([`TrialRecord::usage`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UsageSummary {
    /// Trials whose planner reported usage.
    pub trials: usize,
    /// Requests sent to the model, retries included.
    pub requests: u64,
    /// Prompt tokens in all.
    pub prompt_tokens: u64,
    /// Answer tokens in all.
    pub completion_tokens: u64,
    /// Mean prompt + answer tokens per trial.
    pub tokens_per_trial: f64,
    /// Mean planner latency per trial (the sum of its asks), ms.
    pub latency_ms_per_trial: f64,
    /// Mean latency per request, ms.
    pub latency_ms_per_request: f64,
    /// Total price, when the experiment prices tokens.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost: Option<f64>,
}

impl UsageSummary {
    /// The summary of `records`, or `None` when no trial reports usage.
    pub fn of<'a>(records: impl IntoIterator<Item = &'a TrialRecord>) -> Option<UsageSummary> {
        let mut tally = UsageTally::default();
        for record in records {
            tally.add(record);
        }
        tally.finish()
    }
}

/// The running sums behind a [`UsageSummary`].
#[derive(Debug, Clone, Default)]
pub(crate) struct UsageTally {
    trials: usize,
    total: Usage,
}

impl UsageTally {
    /// Adds one trial's usage, when it reports one.
    pub(crate) fn add(&mut self, record: &TrialRecord) {
        if let Some(usage) = record.usage {
            self.trials += 1;
            self.total = self.total.plus(usage);
        }
    }

    /// The summary of every reporting trial so far, or `None` when none reported.
    pub(crate) fn finish(&self) -> Option<UsageSummary> {
        let (trials, total) = (self.trials, self.total);
        if trials == 0 {
            return None;
        }
        let per_trial = |v: f64| v / trials as f64;
        Some(UsageSummary {
            trials,
            requests: u64::from(total.requests),
            prompt_tokens: total.prompt_tokens,
            completion_tokens: total.completion_tokens,
            tokens_per_trial: per_trial((total.prompt_tokens + total.completion_tokens) as f64),
            latency_ms_per_trial: per_trial(total.latency_ms),
            latency_ms_per_request: if total.requests == 0 {
                0.0
            } else {
                total.latency_ms / f64::from(total.requests)
            },
            cost: total.cost,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::{go, ok, record};

    fn with_usage(usage: Option<Usage>) -> TrialRecord {
        let mut r = record(
            "1",
            "train",
            &[],
            vec![vec![go("sofa")]],
            vec![ok(go("sofa"))],
        );
        r.usage = usage;
        r
    }

    #[test]
    fn no_usage_means_no_summary() {
        assert_eq!(UsageSummary::of(&[with_usage(None)]), None);
    }

    #[test]
    fn sums_and_means_over_reporting_trials_only() {
        let a = Usage {
            prompt_tokens: 1000,
            completion_tokens: 100,
            requests: 3,
            latency_ms: 900.0,
            cost: Some(0.5),
        };
        let b = Usage {
            prompt_tokens: 500,
            completion_tokens: 50,
            requests: 1,
            latency_ms: 100.0,
            cost: None,
        };
        let records = [with_usage(Some(a)), with_usage(None), with_usage(Some(b))];
        let summary = UsageSummary::of(&records).expect("two trials report usage");
        assert_eq!(summary.trials, 2);
        assert_eq!(summary.requests, 4);
        assert_eq!(
            (summary.prompt_tokens, summary.completion_tokens),
            (1500, 150)
        );
        assert!((summary.tokens_per_trial - 825.0).abs() < 1e-9);
        assert!((summary.latency_ms_per_trial - 500.0).abs() < 1e-9);
        assert!((summary.latency_ms_per_request - 250.0).abs() < 1e-9);
        assert_eq!(summary.cost, Some(0.5));
    }
}
