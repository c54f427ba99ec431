//! The full report over many trials: [`score`].

use crate::tasks::{PassK, TaskOutcomes};
use crate::{ErrorStats, Scorer, SkillStat, Summary, TrialRecord, UsageSummary};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Every metric of a set of trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricsReport {
    /// All trials.
    pub overall: Summary,
    /// Trials grouped by [`TrialRecord::split`].
    pub by_split: BTreeMap<String, Summary>,
    /// Trials grouped by each of their [`TrialRecord::attributes`] (a trial is in every group it
    /// names, once).
    pub by_attribute: BTreeMap<String, Summary>,
    /// Skill success rates per action name (`"Go to"`, …), from the exact attempt logs.
    pub skills: BTreeMap<String, SkillStat>,
    /// Error statistics of successful and of failed trials.
    pub errors: ErrorStats,
    /// Share of the trials reporting a goal predicate whose goal held; `None` when none reports
    /// one.
    pub goal_satisfied: Option<f64>,
    /// pass^k for k = 1 up to the most trials of a task.
    pub pass_k: Vec<PassK>,
    /// Every task's trials and successes, by task id.
    pub tasks: BTreeMap<String, TaskOutcomes>,
    /// What a model-backed planner cost; `None` when no trial reports usage.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub usage: Option<UsageSummary>,
}

/// Scores a set of trials (normally every trial of a run: 3 per task); [`Scorer`] does the same
/// one trial at a time.
pub fn score(records: &[TrialRecord]) -> MetricsReport {
    let mut scorer = Scorer::default();
    for record in records {
        scorer.add(record);
    }
    scorer.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::{fail, go, ok, pick, record};
    use crate::{AttemptRecord, ErrorCode, ErrorEvent, Step};
    use homie_plugin_api::{Action, Subtask};

    fn keypaths() -> Vec<Vec<Subtask>> {
        vec![vec![go("fridge"), pick("apple"), Subtask::end()]]
    }

    fn success(task: &str, split: &str, attributes: &[&str]) -> TrialRecord {
        let steps = vec![ok(go("fridge")), ok(pick("apple")), Step::end(true)];
        record(task, split, attributes, keypaths(), steps)
    }

    fn failure(task: &str, split: &str, attributes: &[&str]) -> TrialRecord {
        let steps = vec![ok(go("fridge")), fail(pick("apple")), Step::end(true)];
        record(task, split, attributes, keypaths(), steps)
    }

    #[test]
    fn empty_input_gives_an_all_undefined_report() {
        let report = score(&[]);
        assert_eq!(report.overall, Summary::of(&[]));
        assert!(report.by_split.is_empty());
        assert!(report.by_attribute.is_empty());
        assert_eq!(report.skills.len(), 5);
        assert_eq!(report.goal_satisfied, None);
        let json = serde_json::to_value(&report).expect("serialize");
        assert!(json["overall"]["sr"].is_null());
        assert!(json["overall"]["srr"].is_null());
        assert_eq!(json["overall"]["trials"], 0);
    }

    #[test]
    fn groups_by_split_and_attribute() {
        let records = [
            success("1", "train", &["short-horizon", "logical"]),
            failure("1", "train", &["short-horizon", "logical"]),
            failure("1", "train", &["short-horizon", "logical"]),
            success("95", "test", &["long-horizon", "logical", "logical"]),
        ];
        let report = score(&records);
        assert_eq!(report.overall.trials, 4);
        assert_eq!(report.overall.sr.map(|e| e.value), Some(0.5));

        let splits: Vec<&str> = report.by_split.keys().map(String::as_str).collect();
        assert_eq!(splits, ["test", "train"]);
        let train = &report.by_split["train"];
        assert_eq!((train.trials, train.successes), (3, 1));
        assert_eq!(train.sr.map(|e| e.value), Some(1.0 / 3.0));
        assert_eq!(train.ser.map(|e| e.value), Some(1.0 / 3.0));
        assert_eq!(report.by_split["test"].sr.map(|e| e.value), Some(1.0));

        let attrs: Vec<&str> = report.by_attribute.keys().map(String::as_str).collect();
        assert_eq!(attrs, ["logical", "long-horizon", "short-horizon"]);
        // The duplicated `logical` of the last record counts once.
        assert_eq!(report.by_attribute["logical"].trials, 4);
        assert_eq!(
            report.by_attribute["logical"].sr.map(|e| e.value),
            Some(0.5)
        );
        assert_eq!(report.by_attribute["short-horizon"].trials, 3);
        assert_eq!(report.by_attribute["long-horizon"].successes, 1);
        let task = report.tasks["1"];
        assert_eq!((task.trials, task.successes), (3, 1));
        assert_eq!(report.tasks.len(), 2);
        let pass: Vec<(usize, usize)> = report.pass_k.iter().map(|p| (p.k, p.tasks)).collect();
        assert_eq!(pass, [(1, 2), (2, 1), (3, 1)]);
        assert_eq!(report.pass_k[2].value, Some(0.0));
    }

    #[test]
    fn report_wires_skills_errors_and_goal() {
        let mut good = success("1", "train", &[]);
        good.attempts = vec![
            AttemptRecord {
                action: Action::GoTo,
                success: true,
            },
            AttemptRecord {
                action: Action::Pick,
                success: true,
            },
        ];
        good.goal_satisfied = Some(true);
        good.errors = vec![ErrorEvent {
            round: 1,
            code: ErrorCode::D1,
        }];
        let mut bad = failure("1", "train", &[]);
        bad.attempts = vec![
            AttemptRecord {
                action: Action::Pick,
                success: false,
            };
            3
        ];
        bad.goal_satisfied = Some(false);
        bad.errors = vec![ErrorEvent {
            round: 2,
            code: ErrorCode::E1,
        }];
        let unreported = failure("2", "test", &[]);
        let report = score(&[good, bad, unreported]);

        assert_eq!(report.skills["Pick"].attempts, 4);
        assert_eq!(report.skills["Pick"].sr.map(|e| e.value), Some(0.25));
        assert_eq!(report.skills["Go to"].sr.map(|e| e.value), Some(1.0));
        assert_eq!(report.errors.successful.by_code[&ErrorCode::D1], 1);
        assert_eq!(report.errors.successful.trials, 1);
        assert_eq!(report.errors.failed.by_code[&ErrorCode::E1], 1);
        assert_eq!(report.errors.failed.trials, 2);
        assert_eq!(report.errors.failed.steps, 6);
        assert_eq!(report.goal_satisfied, Some(0.5));
    }

    #[test]
    fn report_round_trips_through_json() {
        let records = [
            success("1", "train", &["logical"]),
            failure("2", "test", &[]),
        ];
        let report = score(&records);
        let json = serde_json::to_string(&report).expect("serialize");
        let back: MetricsReport = serde_json::from_str(&json).expect("deserialize");
        assert_eq!(back, report);
    }
}
