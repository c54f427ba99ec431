//! The `interactive` planner: a person is the planner. Each round it shows the round
//! instruction (task, inventory, history, feedback, what the robot observes) and reads one
//! subtask typed at the prompt, as `[Pick, apple]` or `Pick, apple`. `homie play` runs one trial
//! with it; the original system's interactive mode, in a terminal.
//!
//! What is typed goes to the host's parser like any planner's answer, so a typo is a format
//! failure with its feedback, as it would be for a language model. At the end of input the
//! planner answers `[End]`.

use homie_plugin_api::{
    API_VERSION, Action, PlanRequest, PlanResponse, Planner, PlannerInfo, PluginError, Subtask,
    TrialStart,
};
use std::io::{BufRead, Write};

/// Name of the planner in configurations.
pub const NAME: &str = "interactive";

/// A planner that asks a person.
pub struct InteractivePlanner {
    input: Box<dyn BufRead + Send>,
    output: Box<dyn Write + Send>,
}

impl std::fmt::Debug for InteractivePlanner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("InteractivePlanner").finish_non_exhaustive()
    }
}

impl InteractivePlanner {
    /// Asks on `output` and reads answers from `input`.
    pub fn new(input: Box<dyn BufRead + Send>, output: Box<dyn Write + Send>) -> Self {
        InteractivePlanner { input, output }
    }

    /// Asks on the terminal: standard input and standard error (standard output stays free for
    /// the run's report).
    pub fn stdio() -> Self {
        InteractivePlanner::new(
            Box::new(std::io::BufReader::new(std::io::stdin())),
            Box::new(std::io::stderr()),
        )
    }

    fn say(&mut self, text: &str) -> Result<(), PluginError> {
        self.output
            .write_all(text.as_bytes())
            .and_then(|()| self.output.flush())
            .map_err(|e| PluginError::Internal(format!("interactive: cannot write: {e}")))
    }
}

/// The model offered for `action`, else the first one.
fn model_for(request: &PlanRequest, action: Option<Action>) -> String {
    request
        .models
        .iter()
        .find(|m| action.is_some_and(|a| m.actions.contains(&a)))
        .or_else(|| request.models.first())
        .map(|m| m.name.clone())
        .unwrap_or_default()
}

impl Planner for InteractivePlanner {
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
        let models: Vec<String> = start.models.iter().map(|m| m.name.clone()).collect();
        self.say(&format!(
            "\n== task {} (trial {}): {}\nrooms: {}\nmodels: {}\n\
             Type one subtask per round, e.g. [Go to, fridge], [Pick, apple], \
             [Put, apple, table], [Open, fridge], [End].\n",
            start.task_id,
            start.trial + 1,
            start.instruction,
            start.rooms.join(", "),
            models.join(", ")
        ))
    }

    fn plan(&mut self, request: &PlanRequest) -> Result<PlanResponse, PluginError> {
        let again = if request.reask > 0 {
            " (the last answer could not be read; try again)"
        } else {
            ""
        };
        self.say(&format!(
            "\n-- round {}{again}\n{}\n> ",
            request.round, request.prompt.user
        ))?;
        let mut line = String::new();
        loop {
            line.clear();
            let read = self
                .input
                .read_line(&mut line)
                .map_err(|e| PluginError::Internal(format!("interactive: cannot read: {e}")))?;
            if read == 0 {
                self.say("(end of input: End)\n")?;
                let end = Subtask::end();
                return Ok(PlanResponse::format(
                    "end of input",
                    &end,
                    &model_for(request, None),
                ));
            }
            if !line.trim().is_empty() {
                break;
            }
            self.say("> ")?;
        }
        let typed = line.trim();
        let bracketed = if typed.starts_with('[') {
            typed.to_string()
        } else {
            format!("[{typed}]")
        };
        let action = Subtask::parse_bracket(&bracketed).ok().map(|s| s.action);
        Ok(PlanResponse::text(format!(
            "Analysis: typed at the prompt\nSubtask: {bracketed}\nModel: {}",
            model_for(request, action)
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use homie_plugin_api::{ModelInfo, Observation, Prompt};

    fn request(reask: u32) -> PlanRequest {
        PlanRequest {
            round: 1,
            reask,
            task: "t".into(),
            inventory: vec![],
            history: vec![],
            feedback: None,
            observation: Observation {
                room: None,
                views: vec![],
                inventory: vec![],
            },
            models: vec![
                ModelInfo {
                    name: "navigate".into(),
                    actions: vec![Action::GoTo],
                },
                ModelInfo {
                    name: "pick".into(),
                    actions: vec![Action::Pick],
                },
            ],
            prompt: Prompt {
                system: String::new(),
                user: "Task: t\nInventory: None".into(),
            },
            images: Vec::new(),
        }
    }

    /// A writer the test can read back.
    #[derive(Clone, Default)]
    struct Shared(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);

    impl Write for Shared {
        fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
            self.0
                .lock()
                .map_err(|_| std::io::Error::other("poisoned"))?
                .extend_from_slice(bytes);
            Ok(bytes.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn typed_subtasks_become_answers_with_the_right_model() {
        let shown = Shared::default();
        let mut planner = InteractivePlanner::new(
            Box::new(&b"\n  Pick, apple  \n[Go to, fridge]\nbanana\n"[..]),
            Box::new(shown.clone()),
        );
        let text = |p: &mut InteractivePlanner| p.plan(&request(0)).expect("answer").text;
        assert_eq!(
            text(&mut planner),
            "Analysis: typed at the prompt\nSubtask: [Pick, apple]\nModel: pick"
        );
        assert!(text(&mut planner).ends_with("Subtask: [Go to, fridge]\nModel: navigate"));
        // Not a subtask: passed on for the host's parser to reject.
        assert!(text(&mut planner).contains("Subtask: [banana]"));
        // End of input ends the trial.
        assert!(text(&mut planner).contains("Subtask: [End]"));
        let shown = String::from_utf8(shown.0.lock().expect("lock").clone()).expect("utf8");
        assert!(
            shown.contains("-- round 1\nTask: t\nInventory: None\n> "),
            "{shown}"
        );
    }
}
