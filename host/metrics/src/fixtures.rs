//! Builders for hand-made trajectories in tests.

use crate::{Step, TrialRecord};
use homie_plugin_api::{Action, Subtask};

/// `[Go to, target]`.
pub(crate) fn go(target: &str) -> Subtask {
    Subtask::new(Action::GoTo, target)
}

/// `[Pick, target]`.
pub(crate) fn pick(target: &str) -> Subtask {
    Subtask::new(Action::Pick, target)
}

/// `[Put, object, place]`.
pub(crate) fn put(object: &str, place: &str) -> Subtask {
    Subtask::put(object, place)
}

/// A successful step executing `subtask`.
pub(crate) fn ok(subtask: Subtask) -> Step {
    Step::from_subtask(&subtask, true)
}

/// A failed step executing `subtask`.
pub(crate) fn fail(subtask: Subtask) -> Step {
    Step::from_subtask(&subtask, false)
}

/// A record with the given trajectory; `rounds_used` = steps, `expert_length` = the first
/// keypath's length, `ended_by_planner` = the last step is a successful End, no errors, no
/// attempts.
pub(crate) fn record(
    task_id: &str,
    split: &str,
    attributes: &[&str],
    keypaths: Vec<Vec<Subtask>>,
    steps: Vec<Step>,
) -> TrialRecord {
    let ended = steps
        .last()
        .is_some_and(|s| s.success && s.action == Action::End);
    TrialRecord {
        task_id: task_id.to_string(),
        trial: 0,
        split: split.to_string(),
        attributes: attributes.iter().map(|a| a.to_string()).collect(),
        expert_length: keypaths.first().map_or(0, Vec::len),
        keypaths,
        rounds_used: u32::try_from(steps.len()).unwrap_or(u32::MAX),
        steps,
        ended_by_planner: ended,
        goal_satisfied: None,
        errors: Vec::new(),
        attempts: Vec::new(),
        aborted: None,
        usage: None,
    }
}
