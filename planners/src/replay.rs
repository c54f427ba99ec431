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

use homie_plugin_api::{
    API_VERSION, PlanRequest, PlanResponse, Planner, PlannerInfo, PluginError, TrialStart,
};
use serde::Deserialize;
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

/// What the replay planner reads of a journal line: the responses of a round's asks; every other
/// line and field is passed over (the journal format is the host's, `docs/architecture.md`).
#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
enum JournalView {
    /// A round, with its asks.
    Round {
        /// The round's asks, in order.
        asks: Vec<AskView>,
    },
    /// The start or the end of the trial.
    #[serde(other)]
    Other,
}

/// One recorded ask: the planner's response (`None`: the planner failed instead).
#[derive(Debug, Deserialize)]
struct AskView {
    response: Option<String>,
}

/// Every ask's recorded response in a journal, in order.
fn recorded_answers(path: &Path) -> Result<VecDeque<Option<String>>, PluginError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        PluginError::InvalidRequest(format!("replay: cannot read {}: {e}", path.display()))
    })?;
    let mut answers = VecDeque::new();
    for (index, line) in text.lines().enumerate() {
        let entry: JournalView = serde_json::from_str(line).map_err(|e| {
            PluginError::InvalidRequest(format!(
                "replay: {}:{}: not a journal line: {e}",
                path.display(),
                index + 1
            ))
        })?;
        if let JournalView::Round { asks } = entry {
            answers.extend(asks.into_iter().map(|ask| ask.response));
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_answers_are_the_rounds_asks_in_order() {
        let path = std::env::temp_dir().join(format!("homie-replay-{}.jsonl", std::process::id()));
        let journal = [
            r#"{"kind":"start","task":"t001","trial":0}"#,
            r#"{"kind":"round","round":1,"asks":[{"prompt":"p","response":"x","parse_error":"bad"},{"prompt":"p","response":"[End]"}]}"#,
            r#"{"kind":"round","round":2,"asks":[{"prompt":"p","response":null}]}"#,
            r#"{"kind":"end","end":{"reason":"planner_end"}}"#,
        ];
        std::fs::write(&path, journal.join("\n")).expect("write journal");
        let answers = recorded_answers(&path);
        std::fs::write(&path, "{\"kind\":\"round\"}\n").expect("rewrite journal");
        let bad = recorded_answers(&path);
        std::fs::remove_file(&path).expect("remove journal");
        let answers: Vec<Option<String>> = answers.expect("reads").into_iter().collect();
        assert_eq!(
            answers,
            [Some("x".to_string()), Some("[End]".to_string()), None]
        );
        let bad = bad.expect_err("a round without asks").to_string();
        assert!(bad.contains(":1: not a journal line"), "{bad}");
    }
}
