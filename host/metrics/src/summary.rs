//! The headline metrics of a group of trials: SR, PLWSR, TP, SRR and SER, each with its 95 %
//! interval (Wilson's for SR and SER, the bootstrap by task for PLWSR, TP and SRR).

use crate::bootstrap::{Additive, percentile_intervals};
use crate::interval::Estimate;
use crate::ratio::{mean, ratio};
use crate::tasks::TaskOutcomes;
use crate::{TrialRecord, TrialScore};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// SR, PLWSR, TP, SRR and SER of a group of trials, with their intervals and the counts behind
/// them (`docs/metrics.md`).
///
/// Aborted trials are ordinary trials here: they count in every mean (normally as failures).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Number of trials.
    pub trials: usize,
    /// Number of successful trials (TP = 1).
    pub successes: usize,
    /// Success rate: successes / trials (Wilson interval); `None` without trials.
    pub sr: Option<Estimate>,
    /// Path-length weighted success rate: the mean of the per-trial PLWSR terms (bootstrap
    /// interval); `None` without trials.
    pub plwsr: Option<Estimate>,
    /// Mean task progress (bootstrap interval); `None` without trials.
    pub tp: Option<Estimate>,
    /// Success re-plan rate: re-plans inside successful trials / re-plans in all trials, pooled
    /// (bootstrap interval); `None` when no trial re-planned.
    pub srr: Option<Estimate>,
    /// Success end rate: successful trials that ended with the planner's own End / trials that
    /// ended with the planner's own End (Wilson interval); `None` when no trial did. (Every
    /// consistent successful trial ends with the planner's End, so this is successes /
    /// planner-ended trials.)
    pub ser: Option<Estimate>,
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

/// Sums over some trials: a group's, or one task's within it.
#[derive(Debug, Clone, Default)]
pub(crate) struct Tally {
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

impl Tally {
    /// Adds one trial, already scored.
    pub(crate) fn add_trial(&mut self, record: &TrialRecord, score: &TrialScore) {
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

    /// Trials added.
    pub(crate) fn trials(&self) -> usize {
        self.trials
    }

    /// Successful trials added.
    pub(crate) fn successes(&self) -> usize {
        self.successes
    }

    /// SR of the trials added.
    pub(crate) fn sr(&self) -> Option<f64> {
        ratio(self.successes, self.trials)
    }

    /// PLWSR of the trials added.
    pub(crate) fn plwsr(&self) -> Option<f64> {
        mean(self.plwsr_sum, self.trials)
    }

    /// TP of the trials added.
    pub(crate) fn tp(&self) -> Option<f64> {
        mean(self.tp_sum, self.trials)
    }

    /// SRR of the trials added.
    pub(crate) fn srr(&self) -> Option<f64> {
        ratio(self.success_replans, self.replans)
    }

    /// SER of the trials added.
    pub(crate) fn ser(&self) -> Option<f64> {
        ratio(self.ended_successes, self.ended_by_planner)
    }
}

impl Additive for Tally {
    fn add(&mut self, other: &Tally) {
        self.trials += other.trials;
        self.successes += other.successes;
        self.tp_sum += other.tp_sum;
        self.plwsr_sum += other.plwsr_sum;
        self.replans += other.replans;
        self.success_replans += other.success_replans;
        self.ended_by_planner += other.ended_by_planner;
        self.ended_successes += other.ended_successes;
        self.aborted += other.aborted;
    }
}

/// A group's running sums: over all its trials in the order added (the values) and per task (the
/// clusters the bootstrap resamples).
#[derive(Debug, Clone, Default)]
pub(crate) struct Accumulator {
    total: Tally,
    by_task: BTreeMap<String, Tally>,
}

impl Accumulator {
    /// Adds one trial, already scored.
    pub(crate) fn add(&mut self, record: &TrialRecord, score: &TrialScore) {
        self.total.add_trial(record, score);
        match self.by_task.get_mut(&record.task_id) {
            Some(task) => task.add_trial(record, score),
            None => {
                let mut task = Tally::default();
                task.add_trial(record, score);
                self.by_task.insert(record.task_id.clone(), task);
            }
        }
    }

    /// Every task's trials and successes.
    pub(crate) fn task_outcomes(&self) -> BTreeMap<String, TaskOutcomes> {
        self.by_task
            .iter()
            .map(|(id, tally)| {
                let outcomes = TaskOutcomes {
                    trials: tally.trials,
                    successes: tally.successes,
                };
                (id.clone(), outcomes)
            })
            .collect()
    }

    /// The summary of everything added so far.
    pub(crate) fn finish(&self) -> Summary {
        let tasks: Vec<Tally> = self.by_task.values().cloned().collect();
        let [plwsr, tp, srr] = percentile_intervals(&tasks, [Tally::plwsr, Tally::tp, Tally::srr]);
        let total = &self.total;
        Summary {
            trials: total.trials,
            successes: total.successes,
            sr: Estimate::wilson(total.successes, total.trials),
            plwsr: Estimate::bootstrap(total.plwsr(), plwsr),
            tp: Estimate::bootstrap(total.tp(), tp),
            srr: Estimate::bootstrap(total.srr(), srr),
            ser: Estimate::wilson(total.ended_successes, total.ended_by_planner),
            ended_by_planner: total.ended_by_planner,
            aborted: total.aborted,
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

    /// Two successes of task 1 and two failures of task 2.
    fn mixed() -> [TrialRecord; 4] {
        [
            success_with_replans(),
            clean_success(),
            wrong_end(),
            capped(),
        ]
    }

    fn close(actual: Option<Estimate>, expected: f64) {
        let value = actual.expect("defined").value;
        assert!((value - expected).abs() < 1e-12, "{value} != {expected}");
    }

    /// The value of an estimate.
    fn value(estimate: Option<Estimate>) -> Option<f64> {
        estimate.map(|e| e.value)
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
        let records = mixed();
        let summary = Summary::of(&records);
        assert_eq!(summary.trials, 4);
        assert_eq!(summary.successes, 2);
        assert_eq!(value(summary.sr), Some(0.5));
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
    fn values_carry_their_intervals() {
        use crate::interval::{IntervalMethod, Z95, wilson};
        // Task 1 succeeds twice, task 2 never (TP 1/3 twice): resampling the two tasks gives
        // TP 1, 2/3 or 1/3 with chances 1/4, 1/2, 1/4, so the interval reaches both extremes.
        let records = mixed();
        let summary = Summary::of(&records);
        let sr = summary.sr.expect("defined");
        assert_eq!(sr.method, IntervalMethod::Wilson);
        assert_eq!(Some((sr.low, sr.high)), wilson(2, 4, Z95));
        let tp = summary.tp.expect("defined");
        assert_eq!(tp.method, IntervalMethod::Bootstrap);
        assert!((tp.low - 1.0 / 3.0).abs() < 1e-12, "{tp:?}");
        assert!((tp.high - 1.0).abs() < 1e-12, "{tp:?}");
        assert!(summary.plwsr.expect("defined").low <= summary.plwsr.expect("defined").high);
        // One task: the bootstrap has nothing to resample, its interval is the point.
        let one = Summary::of(&records[..2]);
        let plwsr = one.plwsr.expect("defined");
        assert_eq!((plwsr.low, plwsr.high), (plwsr.value, plwsr.value));
    }

    #[test]
    fn srr_and_ser_are_undefined_for_zero_over_zero() {
        // No re-plans anywhere, no trial ended by the planner.
        let mut rec = capped();
        rec.steps = vec![ok(go("fridge")), ok(go("table"))];
        let summary = Summary::of([&rec]);
        assert_eq!(summary.srr, None);
        assert_eq!(summary.ser, None);
        assert_eq!(value(summary.sr), Some(0.0));
        close(summary.tp, 1.0 / 3.0);
    }

    #[test]
    fn srr_and_ser_are_zero_when_defined_without_successes() {
        let summary = Summary::of(&[wrong_end(), capped()]);
        assert_eq!(value(summary.srr), Some(0.0));
        assert_eq!(value(summary.ser), Some(0.0));
        assert_eq!(value(summary.plwsr), Some(0.0));
    }

    #[test]
    fn srr_is_one_when_only_successes_re_plan() {
        let summary = Summary::of(&[success_with_replans(), clean_success()]);
        assert_eq!(value(summary.srr), Some(1.0));
        assert_eq!(value(summary.ser), Some(1.0));
        close(summary.plwsr, 0.8);
    }

    #[test]
    fn aborted_trials_count_as_trials() {
        let mut rec = capped();
        rec.aborted = Some("skill plugin crashed".into());
        let summary = Summary::of(&[rec, clean_success()]);
        assert_eq!(summary.trials, 2);
        assert_eq!(summary.aborted, 1);
        assert_eq!(value(summary.sr), Some(0.5));
    }

    #[test]
    fn ser_ignores_successes_not_ended_by_the_planner() {
        // An inconsistent record (success, but flagged as not ended by the planner) cannot push
        // SER above 1.
        let mut rec = clean_success();
        rec.ended_by_planner = false;
        let summary = Summary::of(&[rec, wrong_end()]);
        assert_eq!(summary.successes, 1);
        assert_eq!(value(summary.ser), Some(0.0));
    }
}
