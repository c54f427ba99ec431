//! What the error-detection pipeline recorded about a subtask: the pre-check that rejected it,
//! or its execution attempt by attempt.

use homie_metrics::ErrorCode;
use homie_plugin_api::ObservationMode;
use serde::{Deserialize, Serialize};

/// Why a subtask was rejected before execution.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rejection {
    /// The error code.
    pub code: ErrorCode,
    /// The feedback sentence.
    pub feedback: String,
}

/// How one attempt ended, by the skill's account.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttemptEnd {
    /// The skill reported done.
    Done,
    /// The skill reported failure.
    Failed,
    /// The time budget ran out.
    Timeout,
    /// The skill returned an error or panicked.
    PluginError,
    /// A call of the skill ran past its deadline ([`homie_plugin_api::Skill::deadline`]): the
    /// plugin was killed, as for any fault.
    Unresponsive,
}

impl AttemptEnd {
    /// Whether the skill failed as a plugin (an error, a panic, a crash, a time-out), rather
    /// than by its own account or the host's verdict.
    pub fn is_fault(&self) -> bool {
        matches!(self, AttemptEnd::PluginError | AttemptEnd::Unresponsive)
    }
}

/// The record of one execution attempt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AttemptLog {
    /// Attempt number, from 1.
    pub attempt: u32,
    /// The skill that ran.
    pub skill: String,
    /// Control ticks the skill ran.
    pub ticks: u32,
    /// How it ended.
    pub end: AttemptEnd,
    /// The skill's or the host's reason, when it did not succeed.
    pub reason: Option<String>,
    /// The host's verdict.
    pub success: bool,
    /// Ticks whose command had to be clamped.
    pub clamped_ticks: u32,
    /// Control ticks spent returning the arm to rest.
    pub reset_ticks: u32,
    /// Base path length during the attempt, m.
    pub base_path: f64,
    /// When the attempt failed: the last grasp the host refused during it, and why (the arm
    /// through a door or drawer, something in the way), naming what was in the way.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refusal: Option<String>,
    /// What the skill observed: absent for privileged; `perception` when it was told no pose
    /// and no map.
    #[serde(default, skip_serializing_if = "ObservationMode::is_privileged")]
    pub observation: ObservationMode,
}

impl AttemptLog {
    /// Attempt `attempt` of `skill` before it runs: no ticks, ended by the budget (until told
    /// otherwise), no verdict yet.
    pub fn new(attempt: u32, skill: &str) -> AttemptLog {
        AttemptLog {
            attempt,
            skill: skill.to_string(),
            ticks: 0,
            end: AttemptEnd::Timeout,
            reason: None,
            success: false,
            clamped_ticks: 0,
            reset_ticks: 0,
            base_path: 0.0,
            refusal: None,
            observation: ObservationMode::default(),
        }
    }
}

/// The result of executing a subtask.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Execution {
    /// Every attempt.
    pub attempts: Vec<AttemptLog>,
    /// Whether the subtask succeeded.
    pub success: bool,
    /// The error of a failed subtask: E1 after three failed attempts, E when a single-attempt
    /// action (put) failed, E2 when a put lost the object. Retries are visible in `attempts`.
    pub error: Option<ErrorCode>,
    /// Feedback for the planner (`None` on success).
    pub feedback: Option<String>,
}
