//! The built-in planners of this crate, by name: what each is and how to build it from string
//! options. Each planner checks its own options, so a typo in a configuration is an error that
//! names the option.

use crate::interactive::InteractivePlanner;
use crate::replay::ReplayPlanner;
use crate::{OraclePlanner, PlannerOptions, RegistryError, ScriptedPlanner, SymbolicPlanner};
use homie_plugin_api::Planner;
use std::path::PathBuf;

/// A built-in planner: its name in configurations, a line about it, its version, the options
/// it accepts and how to build it.
#[derive(Debug, Clone, Copy)]
pub struct PlannerEntry {
    /// Its name in configurations (matched case-insensitively).
    pub name: &'static str,
    /// What it is, in a line.
    pub description: &'static str,
    /// Its version.
    pub version: &'static str,
    /// The options it accepts.
    pub options: &'static [&'static str],
    /// Builds it from options (only those of [`PlannerEntry::options`] reach it).
    pub build: fn(&PlannerOptions) -> Result<Box<dyn Planner>, RegistryError>,
}

/// Every planner of this crate, in the order they are documented.
pub const PLANNERS: &[PlannerEntry] = &[
    PlannerEntry {
        name: "oracle",
        description: "follows the task's first annotated keypath (privileged; an upper bound)",
        version: env!("CARGO_PKG_VERSION"),
        options: &[],
        build: |_| Ok(Box::new(OraclePlanner::new())),
    },
    PlannerEntry {
        name: "scripted",
        description: "answers with a script file's answers, in order (option `script`)",
        version: env!("CARGO_PKG_VERSION"),
        options: &["script"],
        build: |options| {
            let path = required(options, "scripted", "script")?;
            Ok(Box::new(ScriptedPlanner::from_file(PathBuf::from(path))?))
        },
    },
    PlannerEntry {
        name: "symbolic",
        description: "explores, then plans from the goal conditions (goal-informed baseline)",
        version: env!("CARGO_PKG_VERSION"),
        options: &[],
        build: |_| Ok(Box::new(SymbolicPlanner::new())),
    },
    PlannerEntry {
        name: crate::replay::NAME,
        description: "answers with an earlier run's recorded responses (option `run`)",
        version: env!("CARGO_PKG_VERSION"),
        options: &["run"],
        build: |options| {
            let run = required(options, crate::replay::NAME, "run")?;
            Ok(Box::new(ReplayPlanner::new(run)))
        },
    },
    PlannerEntry {
        name: crate::interactive::NAME,
        description: "a person at the terminal types each subtask",
        version: env!("CARGO_PKG_VERSION"),
        options: &[],
        build: |_| Ok(Box::new(InteractivePlanner::stdio())),
    },
];

/// A required option's value.
fn required<'a>(
    options: &'a PlannerOptions,
    planner: &'static str,
    option: &'static str,
) -> Result<&'a str, RegistryError> {
    options
        .get(option)
        .ok_or(RegistryError::MissingOption { planner, option })
}

/// The entry named `name` (case-insensitive, surrounding spaces ignored).
pub fn find(name: &str) -> Option<&'static PlannerEntry> {
    let name = name.trim();
    PLANNERS
        .iter()
        .find(|entry| entry.name.eq_ignore_ascii_case(name))
}

impl PlannerEntry {
    /// Builds the planner from `options`, refusing an option it does not accept.
    pub fn planner(&self, options: &PlannerOptions) -> Result<Box<dyn Planner>, RegistryError> {
        if let Some((option, _)) = options.iter().find(|(key, _)| !self.options.contains(key)) {
            return Err(RegistryError::UnknownOption {
                planner: self.name,
                option: option.to_string(),
                accepted: self.options,
            });
        }
        (self.build)(options)
    }
}
