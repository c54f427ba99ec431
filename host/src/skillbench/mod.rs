//! The skill benchmark: each bound skill on a generated, versioned set of episodes per action,
//! apart from the planner loop (`homie skills bench`).
//!
//! An episode ([`Episode`]) resets the world to a start drawn from the bundled scenes
//! ([`generate`]): navigation pairs stratified by shortest-path distance and doorways, picks from
//! every kind of support, puts onto surfaces and into containers, opens and closes of every
//! articulated piece. Its skill gets one attempt, executed and judged exactly as in a trial,
//! under the configuration's execution setting (`[world]`) and limits; what it did is measured
//! tick by tick ([`run_episode`]) and journaled. The report ([`score`]) is derived from the
//! journals: success rates with Wilson intervals, SPL, time to success, collisions, limit
//! violations and drops, per action, stratum and scene.

mod episode;
mod generate;
mod geodesic;
mod run;
mod score;

pub use episode::{EPISODE_SET_VERSION, Episode, EpisodeSet};
pub use generate::{action_key, generate};
pub use run::{EpisodeJournal, Measures, Outcome, run_episode};
pub use score::{ActionReport, GroupReport, render, score};

use crate::experiment::schedule::run_jobs;
use crate::experiment::{
    Experiment, ExperimentError, RunDirError, RunDirectory, load_skills, trial_seed,
};
use crate::plugins::{PluginError, SkillSet};
use crate::scene::Scene;
use crate::world::WorldSettings;
use homie_plugin_api::{Action, RobotSpec};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// The actions a skill benchmark measures.
pub const BENCH_ACTIONS: [Action; 5] = [
    Action::GoTo,
    Action::Pick,
    Action::Put,
    Action::Open,
    Action::Close,
];

/// Episodes per action by default.
pub const DEFAULT_EPISODES: u32 = 200;

/// Most episodes per action (a bound on the run's size).
pub const MAX_EPISODES: u32 = 100_000;

/// What to benchmark.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BenchOptions {
    /// Episodes per action (1 to [`MAX_EPISODES`]).
    pub per_action: u32,
    /// The actions, each with its bound skill.
    pub actions: Vec<Action>,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            per_action: DEFAULT_EPISODES,
            actions: BENCH_ACTIONS.to_vec(),
        }
    }
}

/// The report written to `skills.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BenchReport {
    /// The episode set's version.
    pub version: u32,
    /// The seed.
    pub seed: u64,
    /// Episodes per action.
    pub per_action: u32,
    /// The execution setting.
    pub world: WorldSettings,
    /// One report per action.
    pub actions: Vec<ActionReport>,
}

/// Runs the skill benchmark of `experiment`'s skills on its tasks' scenes into `directory`;
/// `progress` hears `(done, total)` after each episode.
pub fn run_bench(
    experiment: &Experiment,
    options: &BenchOptions,
    directory: &Path,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<BenchReport, ExperimentError> {
    let config = &experiment.config;
    if options.per_action == 0 || options.per_action > MAX_EPISODES {
        return Err(ExperimentError::Options(format!(
            "episodes per action must be 1 to {MAX_EPISODES}"
        )));
    }
    let scenes = distinct_scenes(experiment);
    let settings = config.settings();
    let set = generate(
        &scenes,
        &RobotSpec::default(),
        &settings.criteria,
        config.seed(),
        options.per_action,
        &options.actions,
    );
    let workers = load_workers(experiment, set.episodes.len())?;
    for action in &options.actions {
        if !workers.first().is_some_and(|w| w.has(*action)) {
            return Err(PluginError::Skill(format!("no skill is bound to {action}")).into());
        }
    }
    let run = RunDirectory::create(directory)?;
    let resolved = config.resolved_toml().map_err(|e| RunDirError::Encode {
        path: run.root().join("config.toml"),
        message: e.to_string(),
    })?;
    run.write_config(&resolved)?;
    run.write_json("episodes.json", &set)?;
    let journals = run_episodes(experiment, &scenes, &set, workers, &run, progress)?;
    let report = BenchReport {
        version: set.version,
        seed: set.seed,
        per_action: set.per_action,
        world: settings.world,
        actions: score(&journals),
    };
    run.write_json("skills.json", &report)?;
    Ok(report)
}

/// Runs every episode of `set` on `workers`, committing each journal into `run`; returns the
/// journals in episode order.
fn run_episodes(
    experiment: &Experiment,
    scenes: &[Arc<Scene>],
    set: &EpisodeSet,
    workers: Vec<SkillSet>,
    run: &RunDirectory,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<EpisodeJournal>, ExperimentError> {
    let (seed, settings) = (experiment.config.seed(), experiment.config.settings());
    let by_name: BTreeMap<&str, &Arc<Scene>> =
        scenes.iter().map(|s| (s.name.as_str(), s)).collect();
    let total = set.episodes.len();
    let mut journals: Vec<Option<EpisodeJournal>> = vec![None; total];
    let mut done = 0;
    run_jobs(
        &set.episodes,
        workers,
        |skills: &mut SkillSet, episode: &Episode| {
            let seed = trial_seed(seed, &episode.id, 0);
            let scene = by_name.get(episode.scene.as_str());
            match (scene, skills.for_action(episode.action, None)) {
                (Some(scene), Some(loaded)) => {
                    let name = loaded.info.name.clone();
                    run_episode(scene, episode, settings, loaded.skill.as_mut(), &name, seed)
                }
                _ => unreachable_episode(episode, settings.world, seed),
            }
        },
        |episode, journal| Ok(run.commit_episode(&episode.id, journal)?),
        |finished| {
            done += 1;
            progress(done, total);
            if let Some(slot) = journals.get_mut(finished.index) {
                *slot = Some(finished.output);
            }
        },
    )?;
    Ok(journals.into_iter().flatten().collect())
}

/// The journal of an episode whose scene or skill is missing (the checks before the run rule
/// both out; kept so that no episode is ever lost silently).
fn unreachable_episode(episode: &Episode, world: WorldSettings, seed: u64) -> EpisodeJournal {
    EpisodeJournal {
        episode: episode.clone(),
        skill: String::new(),
        world,
        seed,
        outcome: Outcome::Invalid {
            reason: "its scene or skill is not loaded".to_string(),
        },
    }
}

/// The scenes of the experiment's tasks, each once, by name.
fn distinct_scenes(experiment: &Experiment) -> Vec<Arc<Scene>> {
    let mut scenes: BTreeMap<String, Arc<Scene>> = BTreeMap::new();
    for task in &experiment.tasks {
        scenes
            .entry(task.scene.name.clone())
            .or_insert_with(|| Arc::clone(&task.scene));
    }
    scenes.into_values().collect()
}

/// One skill set per worker (at least one, at most one per episode).
fn load_workers(
    experiment: &Experiment,
    episodes: usize,
) -> Result<Vec<SkillSet>, ExperimentError> {
    let count = experiment.workers().clamp(1, episodes.max(1));
    (0..count)
        .map(|_| Ok(load_skills(&experiment.config)?))
        .collect()
}
