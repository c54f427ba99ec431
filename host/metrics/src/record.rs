//! What the host records about one trial: the input of scoring.

use crate::ErrorCode;
use homie_plugin_api::{Action, Subtask};
use serde::{Deserialize, Serialize};

/// One executed round of a trajectory: the subtask the planner chose and whether it succeeded.
///
/// Names are already canonical (the host resolves aliases before scoring) and are compared as
/// plain strings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Step {
    /// The action executed.
    pub action: Action,
    /// The canonical name of the object acted on (absent for End).
    #[serde(default)]
    pub target: Option<String>,
    /// The canonical name of the place a Put used (absent for every other action).
    #[serde(default)]
    pub place: Option<String>,
    /// Whether the round succeeded.
    pub success: bool,
}

impl Step {
    /// A step with one target (Go to, Pick, Open, Close).
    pub fn new(action: Action, target: impl Into<String>, success: bool) -> Step {
        Step {
            action,
            target: Some(target.into()),
            place: None,
            success,
        }
    }

    /// A Put of `object` on or into `place`.
    pub fn put(object: impl Into<String>, place: impl Into<String>, success: bool) -> Step {
        Step {
            action: Action::Put,
            target: Some(object.into()),
            place: Some(place.into()),
            success,
        }
    }

    /// An End step.
    pub fn end(success: bool) -> Step {
        Step {
            action: Action::End,
            target: None,
            place: None,
            success,
        }
    }

    /// The step of executing `subtask` (whose names must already be canonical).
    pub fn from_subtask(subtask: &Subtask, success: bool) -> Step {
        Step {
            action: subtask.action,
            target: subtask.target.clone(),
            place: subtask.place.clone(),
            success,
        }
    }

    /// The subtask this step executed.
    pub fn subtask(&self) -> Subtask {
        Subtask {
            action: self.action,
            target: self.target.clone(),
            place: self.place.clone(),
        }
    }
}

/// An error detected in one round.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ErrorEvent {
    /// Round number, from 1.
    pub round: u32,
    /// The error code.
    pub code: ErrorCode,
}

/// One execution attempt of a skill (a subtask may be attempted several times).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct AttemptRecord {
    /// The action the skill performed.
    pub action: Action,
    /// Whether this attempt succeeded.
    pub success: bool,
}

/// Everything scoring needs about one trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// Task identifier.
    pub task_id: String,
    /// Trial index within the task.
    pub trial: u32,
    /// The split the task belongs to (`train`, `test`, …).
    pub split: String,
    /// The task's attributes (`short-horizon`, `logical`, …).
    #[serde(default)]
    pub attributes: Vec<String>,
    /// The task's keypaths with canonical names; each normally ends in `[End]`.
    pub keypaths: Vec<Vec<Subtask>>,
    /// Number of subtasks of the expert demonstration, End included (L_expert).
    pub expert_length: usize,
    /// The executed steps, in order.
    pub steps: Vec<Step>,
    /// Planner rounds used, End included (L_agent).
    pub rounds_used: u32,
    /// The trial finished because the planner's own End executed (false for the round cap or a
    /// forced end).
    pub ended_by_planner: bool,
    /// Whether the scene's goal predicate held at the end, when the task defines one.
    #[serde(default)]
    pub goal_satisfied: Option<bool>,
    /// Errors detected during the trial.
    #[serde(default)]
    pub errors: Vec<ErrorEvent>,
    /// Every skill execution attempt.
    #[serde(default)]
    pub attempts: Vec<AttemptRecord>,
    /// Why the trial was cut short by a plugin fault, if it was.
    #[serde(default)]
    pub aborted: Option<String>,
    /// What the planner's answers cost, summed over the trial, when the planner reports usage
    /// (model-backed planners).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub usage: Option<homie_plugin_api::Usage>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_constructors_fill_the_right_fields() {
        assert_eq!(
            Step::put("apple", "table", false),
            Step {
                action: Action::Put,
                target: Some("apple".into()),
                place: Some("table".into()),
                success: false,
            }
        );
        let go = Step::new(Action::GoTo, "fridge", true);
        assert_eq!(go.subtask(), Subtask::new(Action::GoTo, "fridge"));
        assert_eq!(Step::from_subtask(&Subtask::end(), true), Step::end(true));
    }

    #[test]
    fn record_json_round_trip_and_defaults() {
        let json = r#"{
            "task_id": "7", "trial": 1, "split": "train",
            "keypaths": [[{"action": "Go to", "target": "fridge"}, {"action": "End"}]],
            "expert_length": 2,
            "steps": [{"action": "Go to", "target": "fridge", "success": true},
                      {"action": "End", "success": true}],
            "rounds_used": 2, "ended_by_planner": true,
            "errors": [{"round": 1, "code": "D1"}]
        }"#;
        let record: TrialRecord = serde_json::from_str(json).expect("deserialize");
        assert_eq!(record.attributes, Vec::<String>::new());
        assert_eq!(record.goal_satisfied, None);
        assert_eq!(record.aborted, None);
        assert_eq!(record.attempts, Vec::new());
        assert_eq!(
            record.errors,
            vec![ErrorEvent {
                round: 1,
                code: ErrorCode::D1
            }]
        );
        assert_eq!(
            record.keypaths,
            vec![vec![Subtask::new(Action::GoTo, "fridge"), Subtask::end()]]
        );
        assert_eq!(record.steps[1], Step::end(true));
        let again: TrialRecord =
            serde_json::from_str(&serde_json::to_string(&record).expect("serialize"))
                .expect("deserialize again");
        assert_eq!(again, record);
    }
}
