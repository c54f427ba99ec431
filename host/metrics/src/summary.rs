//! The headline metrics of a group of trials: SR, PLWSR, TP, SRR and SER.

use crate::ratio::{mean, ratio};
use crate::{TrialRecord, TrialScore};
use serde::{Deserialize, Serialize};

/// SR, PLWSR, TP, SRR and SER of a group of trials, with the counts behind them.
///
/// Aborted trials are ordinary trials here: they count in every mean (normally as failures).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Number of trials.
    pub trials: usize,
    /// Number of successful trials (TP = 1).
    pub successes: usize,
    /// Success rate: successes / trials; `None` without trials.
    pub sr: Option<f64>,
    /// Path-length weighted success rate: the mean of the per-trial PLWSR terms; `None` without
    /// trials.
    pub plwsr: Option<f64>,
    /// Mean task progress; `None` without trials.
    pub tp: Option<f64>,
    /// Success re-plan rate: re-plans inside successful trials / re-plans in all trials, pooled;
    /// `None` when no trial re-planned.
    pub srr: Option<f64>,
    /// Success end rate: successful trials that ended with the planner's own End / trials that
    /// ended with the planner's own End; `None` when no trial did. (Every consistent successful
    /// trial ends with the planner's End, so this is successes / planner-ended trials.)
    pub ser: Option<f64>,
    /// Trials that ended because the planner's own End executed.
    pub ended_by_planner: usize,
    /// Trials cut short by a plugin fault.
    pub aborted: usize,
}

impl Summary {
    /// Summarizes a group of trials.
    pub fn of<'a>(records: impl IntoIterator<Item = &'a TrialRecord>) -> Summary {
        let mut acc = Accumulator::default();
        for record in records {
            acc.add(record, &TrialScore::of(record));
        }
        acc.finish()
    }
}

/// Running sums behind a [`Summary`].
#[derive(Debug, Clone, Default)]
pub(crate) struct Accumulator {
    trials: usize,
    successes: usize,
    tp_sum: f64,
    plwsr_sum: f64,
    replans: usize,
    success_replans: usize,
    ended_by_planner: usize,
    ended_successes: usize,
    aborted: usize,
}

impl Accumulator {
    /// Adds one trial, already scored.
    pub(crate) fn add(&mut self, record: &TrialRecord, score: &TrialScore) {
        self.trials += 1;
        self.tp_sum += score.task_progress;
        self.plwsr_sum += score.plwsr;
        self.replans += score.replans;
        if score.success {
            self.successes += 1;
            self.success_replans += score.replans;
        }
        if record.ended_by_planner {
            self.ended_by_planner += 1;
            if score.success {
                self.ended_successes += 1;
            }
        }
        if record.aborted.is_some() {
            self.aborted += 1;
        }
    }

    /// The summary of everything added so far.
    pub(crate) fn finish(&self) -> Summary {
        Summary {
            trials: self.trials,
            successes: self.successes,
            sr: ratio(self.successes, self.trials),
            plwsr: mean(self.plwsr_sum, self.trials),
            tp: mean(self.tp_sum, self.trials),
            srr: ratio(self.success_replans, self.replans),
            ser: ratio(self.ended_successes, self.ended_by_planner),
            ended_by_planner: self.ended_by_planner,
            aborted: self.aborted,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Step;
    use crate::fixtures::{fail, go, ok, pick, record};
    use homie_plugin_api::Subtask;

    fn keypaths() -> Vec<Vec<Subtask>> {
        vec![vec![go("fridge"), pick("apple"), Subtask::end()]]
    }

    /// Succeeds in 5 rounds (expert 3) with 2 re-plans.
    fn success_with_replans() -> TrialRecord {
        record(
            "1",
            "train",
            &[],
            keypaths(),
            vec![
                fail(go("fridge")),
                ok(go("fridge")),
                fail(pick("apple")),
                ok(pick("apple")),
                Step::end(true),
            ],
        )
    }

    /// Succeeds in 3 rounds without re-plans.
    fn clean_success() -> TrialRecord {
        record(
            "1",
            "train",
            &[],
            keypaths(),
            vec![ok(go("fridge")), ok(pick("apple")), Step::end(true)],
        )
    }

    /// Ends by its own End without picking: TP 1/3, 3 re-plans (the last failure is followed
    /// by End).
    fn wrong_end() -> TrialRecord {
        record(
            "2",
            "train",
            &[],
            keypaths(),
            vec![
                ok(go("fridge")),
                fail(pick("apple")),
                fail(pick("apple")),
                fail(pick("apple")),
                Step::end(true),
            ],
        )
    }

    /// Hits the round cap after one failed step followed by another: TP 1/3, 1 re-plan.
    fn capped() -> TrialRecord {
        record(
            "2",
            "test",
            &[],
            keypaths(),
            vec![fail(go("table")), ok(go("fridge")), fail(pick("apple"))],
        )
    }

    fn close(actual: Option<f64>, expected: f64) {
        let value = actual.expect("defined");
        assert!((value - expected).abs() < 1e-12, "{value} != {expected}");
    }

    #[test]
    fn empty_group_is_all_undefined() {
        let summary = Summary::of(&[]);
        assert_eq!(
            summary,
            Summary {
                trials: 0,
                successes: 0,
                sr: None,
                plwsr: None,
                tp: None,
                srr: None,
                ser: None,
                ended_by_planner: 0,
                aborted: 0,
            }
        );
    }

    #[test]
    fn mixed_group() {
        let records = [
            success_with_replans(),
            clean_success(),
            wrong_end(),
            capped(),
        ];
        let summary = Summary::of(&records);
        assert_eq!(summary.trials, 4);
        assert_eq!(summary.successes, 2);
        assert_eq!(summary.sr, Some(0.5));
        // PLWSR: (3/5 + 3/3 + 0 + 0) / 4 = 0.4.
        close(summary.plwsr, 0.4);
        // TP: (1 + 1 + 1/3 + 1/3) / 4 = 2/3.
        close(summary.tp, 2.0 / 3.0);
        // SRR: 2 re-plans in successes / (2 + 0 + 3 + 1) = 1/3.
        close(summary.srr, 1.0 / 3.0);
        // SER: 2 successes / 3 trials that ended with End.
        close(summary.ser, 2.0 / 3.0);
        assert_eq!(summary.ended_by_planner, 3);
        assert_eq!(summary.aborted, 0);
    }

    #[test]
    fn srr_and_ser_are_undefined_for_zero_over_zero() {
        // No re-plans anywhere, no trial ended by the planner.
        let mut rec = capped();
        rec.steps = vec![ok(go("fridge")), ok(go("table"))];
        let summary = Summary::of([&rec]);
        assert_eq!(summary.srr, None);
        assert_eq!(summary.ser, None);
        assert_eq!(summary.sr, Some(0.0));
        close(summary.tp, 1.0 / 3.0);
    }

    #[test]
    fn srr_and_ser_are_zero_when_defined_without_successes() {
        let summary = Summary::of(&[wrong_end(), capped()]);
        assert_eq!(summary.srr, Some(0.0));
        assert_eq!(summary.ser, Some(0.0));
        assert_eq!(summary.plwsr, Some(0.0));
    }

    #[test]
    fn srr_is_one_when_only_successes_re_plan() {
        let summary = Summary::of(&[success_with_replans(), clean_success()]);
        assert_eq!(summary.srr, Some(1.0));
        assert_eq!(summary.ser, Some(1.0));
        close(summary.plwsr, 0.8);
    }

    #[test]
    fn aborted_trials_count_as_trials() {
        let mut rec = capped();
        rec.aborted = Some("skill plugin crashed".into());
        let summary = Summary::of(&[rec, clean_success()]);
        assert_eq!(summary.trials, 2);
        assert_eq!(summary.aborted, 1);
        assert_eq!(summary.sr, Some(0.5));
    }

    #[test]
    fn ser_ignores_successes_not_ended_by_the_planner() {
        // An inconsistent record (success, but flagged as not ended by the planner) cannot push
        // SER above 1.
        let mut rec = clean_success();
        rec.ended_by_planner = false;
        let summary = Summary::of(&[rec, wrong_end()]);
        assert_eq!(summary.successes, 1);
        assert_eq!(summary.ser, Some(0.0));
    }
}
