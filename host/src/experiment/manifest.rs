//! The run's `manifest.json`: what ran (host and API versions, planner, skills, the plugins
//! from outside the host with the sha256 of their files) on which tasks with which seeds.

use super::{Experiment, RunFingerprint, Shard, trial_seed};
use crate::plugins::spec::Fingerprint;
use serde::{Deserialize, Serialize};

/// The manifest of a run: read back by resumes and merges, written again field for field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The host's version.
    pub host_version: String,
    /// The plugin API's version.
    pub api_version: String,
    /// The experiment's name.
    pub experiment: String,
    /// The planner's name.
    pub planner: String,
    /// The skills' names.
    pub skills: Vec<String>,
    /// The experiment seed.
    pub seed: u64,
    /// Trials per task.
    pub trials_per_task: u32,
    /// The shard of the (task, trial) pairs this directory holds, when it holds one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    /// The plugins from outside the host this run used, with the sha256 of their files.
    pub plugins: Vec<Fingerprint>,
    /// The tasks, in run order.
    pub tasks: Vec<ManifestTask>,
    /// What decides the journals: a run may resume this directory only with an equal one.
    pub fingerprint: RunFingerprint,
}

/// One task of the manifest.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ManifestTask {
    /// Its id.
    pub id: String,
    /// Its scene's name.
    pub scene: String,
    /// The task file.
    pub file: String,
    /// The seed of each trial.
    pub seeds: Vec<u64>,
}

impl Manifest {
    /// The manifest of `experiment` whose skills are named `skills`, with its `fingerprint`.
    pub fn of(experiment: &Experiment, skills: Vec<String>, fingerprint: RunFingerprint) -> Self {
        let config = &experiment.config;
        let (seed, trials) = (config.seed(), config.trials());
        Manifest {
            host_version: env!("CARGO_PKG_VERSION").to_string(),
            api_version: homie_plugin_api::API_VERSION.to_string(),
            experiment: config.name().to_string(),
            planner: config.planner_name().to_string(),
            skills,
            seed,
            trials_per_task: trials,
            shard: experiment.shard,
            plugins: experiment.used_plugins(),
            tasks: experiment
                .tasks
                .iter()
                .map(|t| ManifestTask {
                    id: t.id.clone(),
                    scene: t.scene.name.clone(),
                    file: t.file.display().to_string(),
                    seeds: (0..trials).map(|k| trial_seed(seed, &t.id, k)).collect(),
                })
                .collect(),
            fingerprint,
        }
    }
}
