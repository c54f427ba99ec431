//! Plugins the host drives: skills bound to actions and the planner. This module holds the
//! built-in transport (trait objects from a compile-time registry) and the guard that contains a
//! plugin's panics; [`process`] (child processes), [`native`] (dynamic libraries loaded
//! in-process) and WebAssembly components (the `homie-wasm` crate, cargo feature `wasm`) are the
//! transports for plugins from outside, which [`spec::PluginSpec`] opens uniformly and
//! [`manifest`] describes.

pub mod interactive;
pub mod manifest;
pub mod native;
pub mod process;
pub mod replay;
pub mod spec;

pub use spec::{Description, Plugin, PluginSpec, Role, Transport};

use homie_plugin_api::{Action, ModelInfo, Planner, Skill, SkillInfo};
use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Why plugins could not be set up.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PluginError {
    /// No built-in skill of that name.
    #[error("unknown skill `{name}` (built-in skills: {known})")]
    UnknownSkill {
        /// The name asked for.
        name: String,
        /// The names available.
        known: String,
    },
    /// The skill bound to an action does not implement it.
    #[error("skill `{skill}` does not implement `{action}` (it implements: {implements})")]
    WrongAction {
        /// The skill.
        skill: String,
        /// The action it was bound to.
        action: Action,
        /// What it implements.
        implements: String,
    },
    /// The plugin was built against an incompatible API version.
    #[error("plugin `{name}` speaks API {found}, this host speaks {expected}")]
    ApiVersion {
        /// The plugin.
        name: String,
        /// Its version.
        found: String,
        /// The host's version.
        expected: String,
    },
    /// A native plugin library could not be loaded or used.
    #[error("native plugin `{name}` ({}): {message}", path.display())]
    Native {
        /// The plugin (its configuration entry).
        name: String,
        /// The library file.
        path: std::path::PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A plugin from outside the host could not be loaded.
    #[error("plugin `{name}`: {message}")]
    Load {
        /// The plugin (its configuration entry).
        name: String,
        /// What went wrong.
        message: String,
    },
    /// A plugin does not match what its `plugin.toml` declares.
    #[error("plugin `{name}` does not match its manifest {}: {message}", path.display())]
    Manifest {
        /// The plugin (its configuration entry).
        name: String,
        /// The manifest file.
        path: std::path::PathBuf,
        /// The mismatch.
        message: String,
    },
    /// A planner could not be built.
    #[error("planner: {0}")]
    Planner(String),
    /// A skill failed while describing itself.
    #[error("skill: {0}")]
    Skill(String),
}

/// The lower-case hex sha256 of a file.
pub fn file_sha256(path: &std::path::Path) -> std::io::Result<String> {
    let bytes = std::fs::read(path)?;
    Ok(homie_plugin_api::digest::sha256_hex([bytes.as_slice()]))
}

/// Runs a plugin call, turning a panic into an error message.
pub fn guarded<T>(call: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(call)).map_err(|payload| {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic payload".to_string());
        format!("plugin panicked: {message}")
    })
}

/// One loaded skill.
pub struct LoadedSkill {
    /// What it says about itself (read once at load).
    pub info: SkillInfo,
    /// The skill.
    pub skill: Box<dyn Skill>,
}

/// The skills of an experiment: each action bound to one skill; every skill is offered to the
/// planner as a model.
pub struct SkillSet {
    skills: Vec<LoadedSkill>,
    bindings: BTreeMap<Action, usize>,
}

impl SkillSet {
    /// Builds the skill set from `action → built-in skill name` bindings.
    pub fn builtin(bindings: &BTreeMap<Action, String>) -> Result<SkillSet, PluginError> {
        let mut skills: Vec<Box<dyn Skill>> = Vec::new();
        for name in bindings.values() {
            if skills.iter().any(|s| s.info().name == *name) {
                continue;
            }
            let skill =
                homie_skills::builtin_skill(name).ok_or_else(|| PluginError::UnknownSkill {
                    name: name.clone(),
                    known: homie_skills::builtin_skills()
                        .iter()
                        .map(|s| s.info().name)
                        .collect::<Vec<_>>()
                        .join(", "),
                })?;
            skills.push(skill);
        }
        SkillSet::new(skills, bindings)
    }

    /// Builds a skill set from skills (of any origin) and `action → skill name` bindings. Every
    /// skill is offered to the planner; each bound action must be implemented by its skill.
    /// (A plugin's API version is checked by its transport's handshake when it is loaded,
    /// `homie_plugin_api::protocol::accept_api`; a built-in is built against this API.)
    pub fn new(
        skills: Vec<Box<dyn Skill>>,
        bindings: &BTreeMap<Action, String>,
    ) -> Result<SkillSet, PluginError> {
        let mut loaded: Vec<LoadedSkill> = Vec::new();
        for skill in skills {
            let info = guarded(|| skill.info()).map_err(PluginError::Skill)?;
            loaded.push(LoadedSkill { info, skill });
        }
        let mut bound = BTreeMap::new();
        for (action, name) in bindings {
            let index = loaded
                .iter()
                .position(|s| s.info.name == *name)
                .ok_or_else(|| PluginError::UnknownSkill {
                    name: name.clone(),
                    known: loaded
                        .iter()
                        .map(|s| s.info.name.clone())
                        .collect::<Vec<_>>()
                        .join(", "),
                })?;
            let info = &loaded[index].info;
            if !info.actions.contains(action) {
                return Err(PluginError::WrongAction {
                    skill: info.name.clone(),
                    action: *action,
                    implements: info
                        .actions
                        .iter()
                        .map(|a| a.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            }
            bound.insert(*action, index);
        }
        Ok(SkillSet {
            skills: loaded,
            bindings: bound,
        })
    }

    /// The models offered to the planner.
    pub fn models(&self) -> Vec<ModelInfo> {
        self.skills
            .iter()
            .map(|s| ModelInfo {
                name: s.info.name.clone(),
                actions: s.info.actions.clone(),
            })
            .collect()
    }

    /// The skill to run for `action`: the model the planner named when it implements the
    /// action, else the skill bound to the action.
    pub fn for_action(&mut self, action: Action, model: Option<&str>) -> Option<&mut LoadedSkill> {
        let named = model.and_then(|m| {
            self.skills
                .iter()
                .position(|s| s.info.name == m && s.info.actions.contains(&action))
        });
        let index = named.or_else(|| self.bindings.get(&action).copied())?;
        self.skills.get_mut(index)
    }

    /// Whether an action has a skill.
    pub fn has(&self, action: Action) -> bool {
        self.bindings.contains_key(&action)
    }
}

/// The names of the built-in planners: those of `homie-planners`, the host's `replay` (which
/// reads the host's own journals) and `interactive` (a person at the terminal), and `llm` (a
/// language model behind an OpenAI-compatible endpoint, configured by the `[llm]` section).
pub fn builtin_planner_names() -> Vec<&'static str> {
    let mut names = homie_planners::builtin_planner_names().to_vec();
    names.extend([replay::NAME, interactive::NAME, homie_llm::NAME]);
    names
}

/// Builds a built-in planner by name.
pub fn builtin_planner(
    name: &str,
    options: &homie_planners::PlannerOptions,
) -> Result<Box<dyn Planner>, PluginError> {
    if name.trim().eq_ignore_ascii_case(interactive::NAME) {
        if let Some((key, _)) = options.iter().next() {
            return Err(PluginError::Planner(format!(
                "planner `interactive` takes no options (found `{key}`)"
            )));
        }
        return Ok(Box::new(interactive::InteractivePlanner::stdio()));
    }
    if name.trim().eq_ignore_ascii_case(homie_llm::NAME) {
        return Err(PluginError::Planner(
            "planner `llm` is configured by the [llm] section of an experiment, not by options"
                .to_string(),
        ));
    }
    if name.trim().eq_ignore_ascii_case(replay::NAME) {
        let run = options.get("run").ok_or_else(|| {
            PluginError::Planner(
                "planner `replay` needs the option `run` (an earlier run directory)".to_string(),
            )
        })?;
        if let Some((key, _)) = options.iter().find(|(key, _)| *key != "run") {
            return Err(PluginError::Planner(format!(
                "planner `replay` does not take the option `{key}` (it takes: run)"
            )));
        }
        return Ok(Box::new(replay::ReplayPlanner::new(run)));
    }
    homie_planners::builtin_planner(name, options).map_err(|e| PluginError::Planner(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panics_become_errors() {
        let result: Result<(), String> = guarded(|| panic!("boom"));
        assert_eq!(result, Err("plugin panicked: boom".to_string()));
        assert_eq!(guarded(|| 3), Ok(3));
    }
}
