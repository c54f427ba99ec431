//! # homie built-in planners
//!
//! High-level planners shipped with homie, written against `homie-plugin-api` only, exactly as a
//! third party would write them:
//!
//! - [`oracle::OraclePlanner`] (`oracle`): a privileged planner that follows the task's first
//!   annotated keypath; an upper bound for what the skills allow.
//! - [`scripted::ScriptedPlanner`] (`scripted`): replays fixed answers from a file; for tests
//!   and for reproducing a recorded run.
//! - [`symbolic::SymbolicPlanner`] (`symbolic`): a goal-informed classical planner that finds
//!   things by exploring and plans from the goal conditions; the strong non-LLM baseline.
//! - [`replay::ReplayPlanner`] (`replay`): answers with an earlier run's recorded responses, to
//!   re-execute one plan with other skills or another seed.
//! - [`interactive::InteractivePlanner`] (`interactive`): a person at the terminal is the
//!   planner.
//!
//! [`registry`] lists them; [`builtin_planner`] builds any of them by name from string options.

pub mod interactive;
pub mod oracle;
pub mod registry;
pub mod replay;
pub mod scripted;
pub mod symbolic;

use homie_plugin_api::Planner;
use std::collections::BTreeMap;

pub use oracle::OraclePlanner;
pub use scripted::{ScriptError, ScriptedPlanner};
pub use symbolic::SymbolicPlanner;

/// The names of the built-in planners, in the order they are documented.
pub fn builtin_planner_names() -> Vec<&'static str> {
    registry::PLANNERS.iter().map(|entry| entry.name).collect()
}

/// String options for a built-in planner (`key = value`), e.g. `script = runs/answers.txt` for
/// `scripted`. Relative paths are used as given (resolve them before, if needed).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PlannerOptions {
    values: BTreeMap<String, String>,
}

impl PlannerOptions {
    /// No options.
    pub fn new() -> Self {
        Self::default()
    }

    /// These options with `key` set to `value`.
    pub fn with(mut self, key: impl Into<String>, value: impl Into<String>) -> Self {
        self.set(key, value);
        self
    }

    /// Sets `key` to `value`, replacing an earlier value.
    pub fn set(&mut self, key: impl Into<String>, value: impl Into<String>) {
        self.values.insert(key.into(), value.into());
    }

    /// The value of `key`, if set.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.values.get(key).map(String::as_str)
    }

    /// All options, sorted by key.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &str)> {
        self.values.iter().map(|(k, v)| (k.as_str(), v.as_str()))
    }

    /// Whether no option is set.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}

impl<K: Into<String>, V: Into<String>> FromIterator<(K, V)> for PlannerOptions {
    fn from_iter<I: IntoIterator<Item = (K, V)>>(iter: I) -> Self {
        let mut options = PlannerOptions::new();
        for (key, value) in iter {
            options.set(key, value);
        }
        options
    }
}

/// Why [`builtin_planner`] could not build a planner.
#[derive(Debug, thiserror::Error)]
pub enum RegistryError {
    /// No built-in planner has this name.
    #[error("unknown planner `{name}` (built-in planners: {})", builtin_planner_names().join(", "))]
    UnknownPlanner {
        /// The name asked for.
        name: String,
    },
    /// A required option is missing.
    #[error("planner `{planner}` needs the option `{option}`")]
    MissingOption {
        /// The planner.
        planner: &'static str,
        /// The missing option.
        option: &'static str,
    },
    /// An option the planner does not know (most likely a typo).
    #[error("planner `{planner}` has no option `{option}` (it accepts: {})", accepted_list(.accepted))]
    UnknownOption {
        /// The planner.
        planner: &'static str,
        /// The unknown option.
        option: String,
        /// The options the planner accepts.
        accepted: &'static [&'static str],
    },
    /// The scripted planner's file could not be used.
    #[error(transparent)]
    Script(#[from] ScriptError),
}

fn accepted_list(accepted: &[&str]) -> String {
    if accepted.is_empty() {
        "none".to_string()
    } else {
        accepted.join(", ")
    }
}

/// Builds the built-in planner `name` (case-insensitive; see [`registry::PLANNERS`] for each
/// planner's options). Unknown options are rejected so that typos do not go unnoticed.
pub fn builtin_planner(
    name: &str,
    options: &PlannerOptions,
) -> Result<Box<dyn Planner>, RegistryError> {
    registry::find(name)
        .ok_or_else(|| RegistryError::UnknownPlanner {
            name: name.to_string(),
        })?
        .planner(options)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registry_builds_the_oracle() {
        let planner = builtin_planner("oracle", &PlannerOptions::new()).expect("oracle");
        assert_eq!(planner.info().name, "oracle");
        assert!(planner.info().privileged);
        assert!(builtin_planner(" Oracle ", &PlannerOptions::new()).is_ok());
    }

    #[test]
    fn registry_builds_the_symbolic_planner() {
        let planner = builtin_planner("Symbolic", &PlannerOptions::new()).expect("symbolic");
        let info = planner.info();
        assert_eq!(info.name, "symbolic");
        assert!(!info.privileged);
        assert!(info.goal_informed);
    }

    #[test]
    fn registry_lists_its_names() {
        assert_eq!(
            builtin_planner_names(),
            ["oracle", "scripted", "symbolic", "replay", "interactive"]
        );
        for name in builtin_planner_names() {
            let err = builtin_planner(name, &PlannerOptions::new().with("bogus", "1"));
            assert!(
                matches!(err, Err(RegistryError::UnknownOption { .. })),
                "{name}"
            );
        }
    }

    #[test]
    fn registry_errors_are_specific() {
        let err = builtin_planner("gpt", &PlannerOptions::new()).err();
        assert!(matches!(err, Some(RegistryError::UnknownPlanner { .. })));
        assert_eq!(
            err.map(|e| e.to_string()).as_deref(),
            Some(
                "unknown planner `gpt` (built-in planners: oracle, scripted, symbolic, replay, \
                 interactive)"
            )
        );
        let err = builtin_planner("scripted", &PlannerOptions::new()).err();
        assert!(matches!(
            err,
            Some(RegistryError::MissingOption {
                option: "script",
                ..
            })
        ));
        let err = builtin_planner("oracle", &[("script", "x")].into_iter().collect()).err();
        assert_eq!(
            err.map(|e| e.to_string()).as_deref(),
            Some("planner `oracle` has no option `script` (it accepts: none)")
        );
    }

    #[test]
    fn registry_builds_the_scripted_planner_and_names_a_missing_file() {
        let path = std::env::temp_dir().join(format!(
            "homie-planners-registry-{}.txt",
            std::process::id()
        ));
        std::fs::write(&path, "Subtask: [End]\n").expect("write script");
        let options = PlannerOptions::new().with("script", path.to_string_lossy());
        let planner = builtin_planner("scripted", &options);
        std::fs::remove_file(&path).expect("remove script");
        assert_eq!(planner.expect("scripted").info().name, "scripted");

        let missing = PlannerOptions::new().with("script", "/nonexistent/homie/script.txt");
        let err = builtin_planner("scripted", &missing).err();
        let message = err.map(|e| e.to_string()).unwrap_or_default();
        assert!(
            message.contains("/nonexistent/homie/script.txt"),
            "{message}"
        );
    }
}
