//! The scored [`TrialRecord`] of a trial, derived from its journal: the rounds say what was
//! asked, parsed, rejected and executed; the task adds what it is (split, attributes, keypaths,
//! the expert's length). Nothing is counted beside the journal, so a record recomputed from a
//! committed journal equals the one written with it.

use super::{EndReason, JournalLine, RoundRecord, rounds};
use crate::goals::GoalResult;
use crate::ground::normalize;
use crate::task::Task;
use homie_metrics::{AttemptRecord, ErrorCode, ErrorEvent, Step, TrialRecord};

/// The record of trial `trial` of `task` whose rounds were `rounds` and which ended for `end`
/// with the goal conditions `goals` on its final world.
pub fn derive<'a>(
    task: &Task,
    trial: u32,
    rounds: impl IntoIterator<Item = &'a RoundRecord>,
    end: &EndReason,
    goals: &[GoalResult],
) -> TrialRecord {
    let mut record = TrialRecord {
        task_id: task.id.clone(),
        trial,
        split: task.split.clone(),
        attributes: task.attributes.clone(),
        keypaths: task.keypaths.clone(),
        expert_length: task.expert.len(),
        steps: Vec::new(),
        rounds_used: 0,
        ended_by_planner: *end == EndReason::PlannerEnd,
        goal_satisfied: (!goals.is_empty()).then(|| goals.iter().all(|g| g.satisfied)),
        errors: Vec::new(),
        attempts: Vec::new(),
        aborted: match end {
            EndReason::PlannerFault(reason) => Some(reason.clone()),
            _ => None,
        },
        usage: None,
    };
    for round in rounds {
        add_round(&mut record, round);
    }
    record
}

/// The record of a whole journal (start, rounds and end) of `task`; `None` when the journal has
/// no start or no end line.
pub fn of_journal(task: &Task, journal: &[JournalLine]) -> Option<TrialRecord> {
    let trial = journal.iter().find_map(|line| match line {
        JournalLine::Start { trial, .. } => Some(*trial),
        _ => None,
    })?;
    let (end, goals) = journal.iter().find_map(|line| match line {
        JournalLine::End { end, goals, .. } => Some((end, goals)),
        _ => None,
    })?;
    Some(derive(task, trial, rounds(journal), end, goals))
}

/// Adds one round: its usage, its errors in the order they were found (unparseable answers,
/// then the rejection or the execution's error), its attempts and its step.
fn add_round(record: &mut TrialRecord, round: &RoundRecord) {
    let error = |code| ErrorEvent {
        round: round.round,
        code,
    };
    for ask in &round.asks {
        if let Some(usage) = ask.usage {
            record.usage = Some(record.usage.unwrap_or_default().plus(usage));
        }
        if ask.parse_error.is_some() {
            record.errors.push(error(ErrorCode::F1));
        }
    }
    let Some(parsed) = &round.parsed else {
        return;
    };
    record.rounds_used = round.round;
    if let Some(rejection) = &round.rejection {
        record.errors.push(error(rejection.code));
    }
    if let (Some(execution), Some(action)) = (&round.execution, parsed.action) {
        record
            .attempts
            .extend(execution.attempts.iter().map(|attempt| AttemptRecord {
                action,
                success: attempt.success,
            }));
        record.errors.extend(execution.error.map(error));
    }
    if let Some(subtask) = parsed.subtask() {
        let grounding = round.grounding.as_ref();
        // A name that resolved counts by its scene name; one that did not, by its normal form.
        let canonical = |resolved: Option<&String>, written: Option<&String>| {
            resolved
                .cloned()
                .or_else(|| written.map(|name| normalize(name)))
        };
        record.steps.push(Step {
            action: subtask.action,
            target: canonical(
                grounding.and_then(|g| g.target.as_ref()),
                subtask.target.as_ref(),
            ),
            place: canonical(
                grounding.and_then(|g| g.place.as_ref()),
                subtask.place.as_ref(),
            ),
            success: round.success,
        });
    }
}
