//! Error statistics, reported separately for successful and failed trials (as in the paper).

use crate::ErrorCode;
use crate::TrialRecord;
use crate::ratio::ratio;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Error counts of one group of trials (the successful ones or the failed ones).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ErrorGroup {
    /// Trials in the group.
    pub trials: usize,
    /// Executed steps in those trials.
    pub steps: usize,
    /// Errors in those trials.
    pub total: usize,
    /// Errors per code; every one of the 11 codes is present.
    pub by_code: BTreeMap<ErrorCode, usize>,
    /// Errors per paper bucket ([`ErrorCode::paper_bucket`]); every one of the 10 buckets is
    /// present.
    pub by_bucket: BTreeMap<ErrorCode, usize>,
    /// total / steps; `None` without steps.
    pub per_step: Option<f64>,
    /// Errors per step for each paper bucket; every value is `None` without steps.
    pub by_bucket_per_step: BTreeMap<ErrorCode, Option<f64>>,
}

impl ErrorGroup {
    /// The group of `records`.
    pub fn of<'a>(records: impl IntoIterator<Item = &'a TrialRecord>) -> ErrorGroup {
        let mut tally = ErrorTally::default();
        for record in records {
            tally.add(record);
        }
        tally.finish()
    }
}

/// The running counts behind an [`ErrorGroup`].
#[derive(Debug, Clone, Default)]
pub(crate) struct ErrorTally {
    trials: usize,
    steps: usize,
    by_code: BTreeMap<ErrorCode, usize>,
}

impl ErrorTally {
    /// Counts one trial's steps and errors.
    pub(crate) fn add(&mut self, record: &TrialRecord) {
        self.trials += 1;
        self.steps += record.steps.len();
        for event in &record.errors {
            *self.by_code.entry(event.code).or_insert(0) += 1;
        }
    }

    /// The group of every trial counted so far.
    pub(crate) fn finish(&self) -> ErrorGroup {
        let mut by_code: BTreeMap<ErrorCode, usize> =
            ErrorCode::ALL.iter().map(|&code| (code, 0)).collect();
        for (&code, &count) in &self.by_code {
            *by_code.entry(code).or_insert(0) += count;
        }
        let mut by_bucket: BTreeMap<ErrorCode, usize> =
            ErrorCode::BUCKETS.iter().map(|&code| (code, 0)).collect();
        for (code, count) in &by_code {
            *by_bucket.entry(code.paper_bucket()).or_insert(0) += count;
        }
        let total = by_code.values().sum();
        let steps = self.steps;
        let by_bucket_per_step = by_bucket
            .iter()
            .map(|(&code, &count)| (code, ratio(count, steps)))
            .collect();
        ErrorGroup {
            trials: self.trials,
            steps,
            total,
            by_code,
            by_bucket,
            per_step: ratio(total, steps),
            by_bucket_per_step,
        }
    }
}

/// Error statistics of successful and of failed trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ErrorStats {
    /// The trials with TP = 1.
    pub successful: ErrorGroup,
    /// All other trials (aborted ones included).
    pub failed: ErrorGroup,
}

impl ErrorStats {
    /// Splits `records` by `success` (one flag per record, in order) and counts each side.
    pub(crate) fn split(records: &[TrialRecord], success: &[bool]) -> ErrorStats {
        let pairs = || records.iter().zip(success.iter().copied());
        ErrorStats {
            successful: ErrorGroup::of(pairs().filter(|(_, s)| *s).map(|(r, _)| r)),
            failed: ErrorGroup::of(pairs().filter(|(_, s)| !*s).map(|(r, _)| r)),
        }
    }

    /// Scores each record's success and splits by it.
    pub fn of(records: &[TrialRecord]) -> ErrorStats {
        let success: Vec<bool> = records
            .iter()
            .map(|r| crate::is_success(&r.keypaths, &r.steps))
            .collect();
        ErrorStats::split(records, &success)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ErrorEvent;
    use crate::Step;
    use crate::fixtures::{fail, go, ok, record};
    use homie_plugin_api::Subtask;

    fn with_errors(steps: Vec<Step>, codes: &[ErrorCode]) -> TrialRecord {
        let keypaths = vec![vec![go("fridge"), Subtask::end()]];
        let mut rec = record("1", "train", &[], keypaths, steps);
        rec.errors = codes
            .iter()
            .enumerate()
            .map(|(i, &code)| ErrorEvent {
                round: u32::try_from(i + 1).unwrap_or(u32::MAX),
                code,
            })
            .collect();
        rec
    }

    #[test]
    fn errors_are_split_by_trial_success() {
        let records = [
            // Success in 4 steps with a D1 and a time-out (E).
            with_errors(
                vec![
                    fail(go("fridge")),
                    fail(go("fridge")),
                    ok(go("fridge")),
                    Step::end(true),
                ],
                &[ErrorCode::D1, ErrorCode::E],
            ),
            // Failure in 3 steps: two time-outs and an E1.
            with_errors(
                vec![fail(go("fridge")), fail(go("fridge")), fail(go("fridge"))],
                &[ErrorCode::E, ErrorCode::E, ErrorCode::E1],
            ),
            // Failure in 2 steps: F2 and E2.
            with_errors(
                vec![fail(go("sofa")), fail(go("fridge"))],
                &[ErrorCode::F2, ErrorCode::E2],
            ),
        ];
        let stats = ErrorStats::of(&records);

        let s = &stats.successful;
        assert_eq!((s.trials, s.steps, s.total), (1, 4, 2));
        assert_eq!(s.by_code[&ErrorCode::D1], 1);
        assert_eq!(s.by_code[&ErrorCode::E], 1);
        assert_eq!(s.by_code[&ErrorCode::E2], 0);
        assert_eq!(s.by_bucket[&ErrorCode::E2], 1);
        assert_eq!(s.by_bucket[&ErrorCode::D1], 1);
        assert_eq!(s.per_step, Some(0.5));
        assert_eq!(s.by_bucket_per_step[&ErrorCode::D1], Some(0.25));
        assert_eq!(s.by_bucket_per_step[&ErrorCode::F1], Some(0.0));

        let f = &stats.failed;
        assert_eq!((f.trials, f.steps, f.total), (2, 5, 5));
        assert_eq!(f.by_code[&ErrorCode::E], 2);
        assert_eq!(f.by_code[&ErrorCode::E1], 1);
        assert_eq!(f.by_code[&ErrorCode::E2], 1);
        assert_eq!(f.by_code[&ErrorCode::F2], 1);
        assert_eq!(f.by_bucket[&ErrorCode::E2], 3);
        assert_eq!(f.by_bucket[&ErrorCode::E1], 1);
        assert_eq!(f.by_bucket[&ErrorCode::F2], 1);
        assert_eq!(f.per_step, Some(1.0));
        assert_eq!(f.by_bucket_per_step[&ErrorCode::E2], Some(0.6));
    }

    #[test]
    fn every_code_and_bucket_is_present() {
        let stats = ErrorStats::of(&[]);
        assert_eq!(stats.failed.by_code.len(), 11);
        assert_eq!(stats.failed.by_bucket.len(), 10);
        assert!(!stats.failed.by_bucket.contains_key(&ErrorCode::E));
        assert_eq!(stats.successful.total, 0);
    }

    #[test]
    fn per_step_is_undefined_without_steps() {
        let rec = with_errors(vec![], &[ErrorCode::F1]);
        let stats = ErrorStats::of(&[rec]);
        assert_eq!(stats.failed.total, 1);
        assert_eq!(stats.failed.per_step, None);
        assert_eq!(stats.failed.by_bucket_per_step[&ErrorCode::F1], None);
        assert_eq!(stats.successful.per_step, None);
    }

    #[test]
    fn serializes_codes_as_map_keys() {
        let stats = ErrorStats::of(&[with_errors(vec![], &[ErrorCode::L2])]);
        let json = serde_json::to_value(&stats).expect("serialize");
        assert_eq!(json["failed"]["by_code"]["L2"], 1);
        assert_eq!(json["failed"]["by_bucket"]["E2"], 0);
        assert!(json["failed"]["per_step"].is_null());
        let back: ErrorStats = serde_json::from_value(json).expect("deserialize");
        assert_eq!(back, stats);
    }
}
