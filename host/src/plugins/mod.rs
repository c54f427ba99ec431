//! Plugins the host drives: skills bound to actions and the planner. This module holds the
//! built-in transport (trait objects from compile-time registries: [`builtin_planners`] and
//! `homie_skills`), the skill set, and the guard that contains a
//! plugin's panics; [`process`] (child processes), [`native`] (dynamic libraries loaded
//! in-process) and WebAssembly components (the `homie-wasm` crate, cargo feature `wasm`) are the
//! transports for plugins from outside, which [`spec::PluginSpec`] opens uniformly and
//! [`manifest`] describes.

pub mod entry;
pub mod manifest;
pub mod native;
pub mod process;
pub mod spec;
pub mod stderr;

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
            if let Some(problem) = homie_plugin_api::text::names::problem(&info.name) {
                let shown = crate::journal::bounded::noted(info.name, 80);
                return Err(PluginError::Skill(format!(
                    "a skill reports the model name {shown:?}, which {problem}"
                )));
            }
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

/// A built-in planner, as listed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BuiltinPlanner {
    /// Its name in configurations.
    pub name: &'static str,
    /// What it is, in a line.
    pub description: &'static str,
    /// Its version.
    pub version: &'static str,
}

/// Every built-in planner: those of `homie-planners` ([`homie_planners::registry`]), built from
/// `[planner.options]`, and `llm` (a language model behind an OpenAI-compatible endpoint), built
/// from the `[llm]` section.
pub fn builtin_planners() -> Vec<BuiltinPlanner> {
    homie_planners::registry::PLANNERS
        .iter()
        .map(|entry| BuiltinPlanner {
            name: entry.name,
            description: entry.description,
            version: entry.version,
        })
        .chain([BuiltinPlanner {
            name: homie_llm::NAME,
            description: homie_llm::DESCRIPTION,
            version: homie_llm::VERSION,
        }])
        .collect()
}

/// The names of the built-in planners ([`builtin_planners`]).
pub fn builtin_planner_names() -> Vec<&'static str> {
    builtin_planners().iter().map(|p| p.name).collect()
}

/// Builds a built-in planner other than `llm` by name from its options.
pub fn builtin_planner(
    name: &str,
    options: &homie_planners::PlannerOptions,
) -> Result<Box<dyn Planner>, PluginError> {
    if name.trim().eq_ignore_ascii_case(homie_llm::NAME) {
        return Err(PluginError::Planner(
            "planner `llm` is configured by the [llm] section of an experiment, not by options"
                .to_string(),
        ));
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
