//! The `replay` planner: answers every ask with the response recorded in an earlier run's
//! journal for the same task and trial, in order. Re-executing one plan with other skills (or
//! another seed) separates planner failures from skill failures.
//!
//! ```toml
//! [planner]
//! name = "replay"
//! [planner.options]
//! run = "runs/default"      # an earlier run directory, relative to the config file
//! ```
//!
//! When the trial goes differently from the recording (a subtask that failed there succeeds
//! here), the recorded answers still come in their recorded order; when they run out, the
//! planner answers with an error, which ends that trial with the reason recorded.

use crate::journal::JournalLine;
use homie_plugin_api::{
    API_VERSION, PlanRequest, PlanResponse, Planner, PlannerInfo, PluginError, TrialStart,
};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};

/// Name of the planner in configurations.
pub const NAME: &str = "replay";

/// Replays the answers of a recorded run.
#[derive(Debug, Clone)]
pub struct ReplayPlanner {
    run: PathBuf,
    /// The recorded answers of the current trial, oldest first (`None`: the planner failed).
    answers: VecDeque<Option<String>>,
    journal: PathBuf,
}

impl ReplayPlanner {
    /// A planner replaying the run directory `run`.
    pub fn new(run: impl Into<PathBuf>) -> ReplayPlanner {
        ReplayPlanner {
            run: run.into(),
            answers: VecDeque::new(),
            journal: PathBuf::new(),
        }
    }

    /// The journal of one trial (0-based `trial`).
    fn journal_path(&self, task: &str, trial: u32) -> PathBuf {
        self.run
            .join("journals")
            .join(format!("{task}-{}.jsonl", trial + 1))
    }
}

/// Every ask's recorded response in a journal, in order.
fn recorded_answers(path: &Path) -> Result<VecDeque<Option<String>>, PluginError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        PluginError::InvalidRequest(format!("replay: cannot read {}: {e}", path.display()))
    })?;
    let mut answers = VecDeque::new();
    for (index, line) in text.lines().enumerate() {
        let entry: JournalLine = serde_json::from_str(line).map_err(|e| {
            PluginError::InvalidRequest(format!(
                "replay: {}:{}: not a journal line: {e}",
                path.display(),
                index + 1
            ))
        })?;
        if let JournalLine::Round(round) = entry {
            answers.extend(round.asks.into_iter().map(|ask| ask.response));
        }
    }
    Ok(answers)
}

impl Planner for ReplayPlanner {
    fn info(&self) -> PlannerInfo {
        PlannerInfo {
            name: NAME.to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            api_version: API_VERSION,
            privileged: false,
            goal_informed: false,
        }
    }

    fn begin_trial(&mut self, start: &TrialStart) -> Result<(), PluginError> {
        self.journal = self.journal_path(&start.task_id, start.trial);
        self.answers = recorded_answers(&self.journal)?;
        Ok(())
    }

    fn plan(&mut self, _request: &PlanRequest) -> Result<PlanResponse, PluginError> {
        match self.answers.pop_front() {
            Some(Some(text)) => Ok(PlanResponse::text(text)),
            Some(None) => Err(PluginError::Internal(format!(
                "replay: the recorded planner failed here ({})",
                self.journal.display()
            ))),
            None => Err(PluginError::Exhausted(format!(
                "replay: no more recorded answers in {}",
                self.journal.display()
            ))),
        }
    }
}
