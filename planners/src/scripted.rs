//! The scripted planner: replays fixed answers, one per [`Planner::plan`] call.
//!
//! ## Script file format
//! Plain UTF-8 text. Answers are separated by lines consisting of `---` alone (surrounding
//! spaces and a trailing `\r` allowed). Each answer is trimmed of leading and trailing blank
//! space; empty answers (e.g. before a leading `---` or after a trailing one) are skipped.
//! Everything else is kept verbatim, markdown included, so malformed answers can be scripted to
//! test the host's parser and re-asks.
//!
//! ```text
//! Analysis: The fridge is ahead.
//! Subtask: [Go to, fridge]
//! Model: NoMaD
//! ---
//! **Subtask:** [Open, fridge]
//! ---
//! Subtask: [End]
//! ```
//!
//! Each `plan` call (re-asks included) consumes the next answer; [`Planner::begin_trial`]
//! restarts from the first. When the answers run out, `plan` returns
//! [`PluginError::Exhausted`].

use homie_plugin_api::{
    API_VERSION, PlanRequest, PlanResponse, Planner, PlannerInfo, PluginError, TrialStart,
};
use std::path::{Path, PathBuf};

/// Why a script file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScriptError {
    /// The file could not be read.
    #[error("cannot read planner script `{}`: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file holds no answer.
    #[error("planner script `{}` contains no response", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
}

/// Replays fixed answers (see the [module documentation](self)).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScriptedPlanner {
    responses: Vec<String>,
    next: usize,
    source: String,
}

/// Splits script text into answers (see the [module documentation](self)).
pub fn parse_script(text: &str) -> Vec<String> {
    let mut responses = Vec::new();
    let mut current: Vec<&str> = Vec::new();
    let mut flush = |current: &mut Vec<&str>| {
        let response = current.join("\n").trim().to_string();
        if !response.is_empty() {
            responses.push(response);
        }
        current.clear();
    };
    for line in text.lines() {
        if line.trim() == "---" {
            flush(&mut current);
        } else {
            current.push(line);
        }
    }
    flush(&mut current);
    responses
}

impl ScriptedPlanner {
    /// Replays `responses` in order.
    pub fn new(responses: Vec<String>) -> Self {
        ScriptedPlanner {
            responses,
            next: 0,
            source: "the script".to_string(),
        }
    }

    /// Loads the answers from a script file; the error names the file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ScriptError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ScriptError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let responses = parse_script(&text);
        if responses.is_empty() {
            return Err(ScriptError::Empty {
                path: path.to_path_buf(),
            });
        }
        Ok(ScriptedPlanner {
            responses,
            next: 0,
            source: format!("`{}`", path.display()),
        })
    }

    /// All answers, in replay order.
    pub fn responses(&self) -> &[String] {
        &self.responses
    }

    /// How many answers are left in this trial.
    pub fn remaining(&self) -> usize {
        self.responses.len().saturating_sub(self.next)
    }
}

impl Planner for ScriptedPlanner {
    fn info(&self) -> PlannerInfo {
        PlannerInfo {
            name: "scripted".to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            api_version: API_VERSION,
            privileged: false,
            goal_informed: false,
        }
    }

    fn begin_trial(&mut self, _start: &TrialStart) -> Result<(), PluginError> {
        self.next = 0;
        Ok(())
    }

    fn plan(&mut self, _request: &PlanRequest) -> Result<PlanResponse, PluginError> {
        let response = self.responses.get(self.next).ok_or_else(|| {
            PluginError::Exhausted(format!(
                "{} has no response left after {} response(s)",
                self.source,
                self.responses.len()
            ))
        })?;
        self.next += 1;
        Ok(PlanResponse::text(response.clone()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use homie_plugin_api::{Observation, Prompt};

    fn start() -> TrialStart {
        TrialStart {
            task_id: "1".into(),
            instruction: "t".into(),
            trial: 0,
            seed: 0,
            models: vec![],
            keypaths: vec![],
            rooms: Vec::new(),
            goals: vec![],
        }
    }

    fn request() -> PlanRequest {
        PlanRequest {
            round: 1,
            reask: 0,
            task: "t".into(),
            inventory: vec![],
            history: vec![],
            feedback: None,
            observation: Observation {
                room: None,
                views: vec![],
                inventory: vec![],
            },
            models: vec![],
            prompt: Prompt {
                system: String::new(),
                user: String::new(),
            },
            images: Vec::new(),
        }
    }

    fn plan(planner: &mut ScriptedPlanner) -> Result<String, PluginError> {
        planner.plan(&request()).map(|r| r.text)
    }

    fn temp_file(name: &str, contents: &str) -> PathBuf {
        let path =
            std::env::temp_dir().join(format!("homie-scripted-{}-{name}", std::process::id()));
        std::fs::write(&path, contents).expect("write temp file");
        path
    }

    #[test]
    fn replays_restarts_and_runs_out() {
        let mut planner = ScriptedPlanner::new(vec!["a".into(), "b".into()]);
        assert!(!planner.info().privileged);
        assert_eq!(planner.info().name, "scripted");
        planner.begin_trial(&start()).expect("begin");
        assert_eq!(plan(&mut planner).as_deref(), Ok("a"));
        assert_eq!(planner.remaining(), 1);
        assert_eq!(plan(&mut planner).as_deref(), Ok("b"));
        let err = plan(&mut planner);
        assert!(matches!(err, Err(PluginError::Exhausted(_))), "{err:?}");
        // Still exhausted until the next trial starts.
        assert!(plan(&mut planner).is_err());
        planner.begin_trial(&start()).expect("begin");
        assert_eq!(plan(&mut planner).as_deref(), Ok("a"));
    }

    #[test]
    fn script_text_is_split_at_separator_lines() {
        let text = "---\nAnalysis: x\r\nSubtask: [Go to, fridge]\r\nModel: NoMaD\r\n---\r\n\
                    **Subtask:** [End]\n  ---  \n\n---\n";
        assert_eq!(
            parse_script(text),
            vec![
                "Analysis: x\nSubtask: [Go to, fridge]\nModel: NoMaD".to_string(),
                "**Subtask:** [End]".to_string(),
            ]
        );
        // A `---` inside a line, or a longer rule, does not separate.
        assert_eq!(parse_script("a --- b\n----\nc"), vec!["a --- b\n----\nc"]);
        assert!(parse_script("\n---\n  \n").is_empty());
    }

    #[test]
    fn loads_a_file_and_names_it_when_exhausted() {
        let path = temp_file("ok.txt", "Subtask: [Go to, sofa]\n---\nSubtask: [End]\n");
        let planner = ScriptedPlanner::from_file(&path);
        std::fs::remove_file(&path).expect("remove temp file");
        let mut planner = planner.expect("load");
        assert_eq!(planner.responses().len(), 2);
        planner.begin_trial(&start()).expect("begin");
        assert_eq!(plan(&mut planner).as_deref(), Ok("Subtask: [Go to, sofa]"));
        assert_eq!(plan(&mut planner).as_deref(), Ok("Subtask: [End]"));
        match plan(&mut planner) {
            Err(PluginError::Exhausted(message)) => {
                assert!(message.contains(&path.display().to_string()), "{message}")
            }
            other => panic!("expected exhaustion, got {other:?}"),
        }
    }

    #[test]
    fn file_errors_name_the_file() {
        let missing = std::env::temp_dir().join("homie-scripted-does-not-exist.txt");
        let err = ScriptedPlanner::from_file(&missing).expect_err("missing file");
        assert!(matches!(err, ScriptError::Io { .. }));
        let message = err.to_string();
        assert!(
            message.contains("homie-scripted-does-not-exist.txt"),
            "{message}"
        );
        assert!(
            message.starts_with("cannot read planner script"),
            "{message}"
        );

        let path = temp_file("empty.txt", "\n---\n\n");
        let err = ScriptedPlanner::from_file(&path).expect_err("empty script");
        std::fs::remove_file(&path).expect("remove temp file");
        assert!(matches!(err, ScriptError::Empty { .. }));
        assert!(err.to_string().contains(&path.display().to_string()));
    }
}
