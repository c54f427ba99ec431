//! Loading the plugins a configuration names: its planner and the skills bound to the actions,
//! built in or from `[plugins.*]` entries.

use super::Config;
use crate::plugins::{PluginError, SkillSet, builtin_planner, guarded};
use homie_llm::{LlmPlanner, ResponseCache};
use homie_plugin_api::{Planner, Skill};
use std::collections::BTreeMap;
use std::sync::Arc;

/// The planner a configuration names: built-in, or a `[plugins.*]` entry. The `llm` planner
/// records its answers in `llm_cache` when one is given.
pub fn load_planner(
    config: &Config,
    llm_cache: Option<&Arc<ResponseCache>>,
) -> Result<Box<dyn Planner>, PluginError> {
    let name = config.planner_name();
    if let Some(spec) = config.plugin(name) {
        return spec.open_planner();
    }
    if let Some(settings) = config.llm() {
        let planner = LlmPlanner::new(settings.clone(), llm_cache.cloned())
            .map_err(|e| PluginError::Planner(format!("llm: {e}")))?;
        return Ok(Box::new(planner));
    }
    builtin_planner(&name.to_lowercase(), &config.planner_options())
}

/// The skills a configuration binds to the actions: built-in, or `[plugins.*]` entries.
pub fn load_skills(config: &Config) -> Result<SkillSet, PluginError> {
    let bindings = config.skill_bindings();
    let mut skills: Vec<Box<dyn Skill>> = Vec::new();
    let mut names: BTreeMap<String, String> = BTreeMap::new();
    for name in bindings.values() {
        if names.contains_key(name) {
            continue;
        }
        let skill: Box<dyn Skill> = match config.plugin(name) {
            Some(spec) => spec.open_skill()?,
            None => homie_skills::builtin_skill(name).ok_or_else(|| PluginError::UnknownSkill {
                name: name.clone(),
                known: homie_skills::SKILL_NAMES.join(", "),
            })?,
        };
        let info_name = guarded(|| skill.info().name).map_err(PluginError::Skill)?;
        names.insert(name.clone(), info_name);
        skills.push(skill);
    }
    let resolved = bindings
        .into_iter()
        .map(|(action, name)| {
            let skill = names.get(&name).cloned().unwrap_or(name);
            (action, skill)
        })
        .collect();
    SkillSet::new(skills, &resolved)
}
