//! Skill calls that fail, and time-outs above all: a failed call that took the skill's deadline
//! ([`homie_plugin_api::Skill::deadline`]) is a time-out, recorded as
//! [`AttemptEnd::Unresponsive`]. Time-outs are given up on: a subtask gets no more attempts after
//! [`MAX_UNRESPONSIVE_ATTEMPTS`] of them, and a skill that timed out in
//! [`MAX_UNRESPONSIVE_SUBTASKS`] subtasks of a trial is not called again in it, so a hanging skill
//! costs a trial a few deadlines, not one per attempt of every round.

use super::contained;
use super::feedback::sentence;
use crate::journal::{AttemptEnd, AttemptLog, Execution};
use homie_metrics::ErrorCode;
use homie_plugin_api::Action;
use std::time::{Duration, Instant};

/// Timed-out attempts after which a subtask gets no more attempts.
pub const MAX_UNRESPONSIVE_ATTEMPTS: usize = 2;

/// Timed-out subtasks after which a skill is not called again in the trial.
pub const MAX_UNRESPONSIVE_SUBTASKS: u32 = 2;

/// Whether the attempts so far timed out often enough ([`MAX_UNRESPONSIVE_ATTEMPTS`]) to give
/// up on the subtask; if so, the last attempt's reason says so.
pub(super) fn stop_unresponsive(execution: &mut Execution) -> bool {
    let timed_out = execution
        .attempts
        .iter()
        .filter(|a| a.end == AttemptEnd::Unresponsive)
        .count();
    let stop = timed_out >= MAX_UNRESPONSIVE_ATTEMPTS;
    if let Some(last) = execution.attempts.last_mut().filter(|_| stop) {
        let reason = last.reason.take().unwrap_or_default();
        last.reason = Some(format!(
            "{reason}; no more attempts: the skill timed out in {timed_out} attempts"
        ));
    }
    stop
}

/// Whether `execution` had a timed-out attempt.
pub fn timed_out(execution: &Execution) -> bool {
    execution
        .attempts
        .iter()
        .any(|a| a.end == AttemptEnd::Unresponsive)
}

/// The execution of a subtask whose skill is not called: it timed out in `subtasks` subtasks
/// of the trial already ([`MAX_UNRESPONSIVE_SUBTASKS`]). One attempt of no ticks records why.
pub fn skipped_unresponsive(action: Action, skill_name: &str, subtasks: u32) -> Execution {
    Execution {
        attempts: vec![AttemptLog {
            end: AttemptEnd::Unresponsive,
            reason: Some(format!(
                "not called: the skill timed out in {subtasks} subtasks of this trial"
            )),
            ..AttemptLog::new(1, skill_name)
        }],
        success: false,
        error: Some(ErrorCode::E),
        feedback: Some(sentence(ErrorCode::E, action.lower(), "")),
    }
}

/// A failed skill call: why, and whether it ran past the skill's deadline.
pub(super) struct CallFault {
    /// Why it failed (bounded).
    pub(super) reason: String,
    /// Whether it failed at the skill's deadline.
    pub(super) timed_out: bool,
}

impl CallFault {
    /// Records the fault as the end of the attempt.
    pub(super) fn record(self, log: &mut AttemptLog) {
        log.end = if self.timed_out {
            AttemptEnd::Unresponsive
        } else {
            AttemptEnd::PluginError
        };
        log.reason = Some(self.reason);
    }
}

/// Runs one call of a skill whose calls have `deadline`: its error or panic, and whether it
/// failed only at the deadline (a time-out; within a tenth of it, since a transport's clock
/// ticks coarsely).
pub(super) fn call_skill<T>(
    deadline: Option<Duration>,
    call: impl FnOnce() -> Result<T, homie_plugin_api::PluginError>,
) -> Result<T, CallFault> {
    let started = Instant::now();
    contained(call).map_err(|reason| CallFault {
        reason,
        timed_out: deadline.is_some_and(|d| started.elapsed() + d / 10 >= d),
    })
}
