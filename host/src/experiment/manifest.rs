//! The run's `manifest.json`: what ran (host and API versions, planner, skills, the plugins
//! from outside the host with the sha256 of their files) on which tasks with which seeds.

use super::{Experiment, trial_seed};
use crate::plugins::spec::Fingerprint;
use serde::Serialize;

/// The manifest of a run.
#[derive(Debug, Serialize)]
pub(super) struct Manifest<'a> {
    host_version: &'a str,
    api_version: String,
    experiment: &'a str,
    planner: &'a str,
    skills: Vec<String>,
    seed: u64,
    trials_per_task: u32,
    /// Trials run at once (each worker with its own planner and skills).
    workers: usize,
    /// The plugins from outside the host this run used, with the sha256 of their files.
    plugins: Vec<Fingerprint>,
    tasks: Vec<ManifestTask<'a>>,
}

/// One task of the manifest.
#[derive(Debug, Serialize)]
struct ManifestTask<'a> {
    id: &'a str,
    scene: &'a str,
    file: String,
    seeds: Vec<u64>,
}

impl<'a> Manifest<'a> {
    /// The manifest of `experiment` run on `workers` workers whose skills are named `skills`.
    pub(super) fn of(experiment: &'a Experiment, skills: Vec<String>, workers: usize) -> Self {
        let config = &experiment.config;
        let (seed, trials) = (config.seed(), config.trials());
        Manifest {
            host_version: env!("CARGO_PKG_VERSION"),
            api_version: homie_plugin_api::API_VERSION.to_string(),
            experiment: config.name(),
            planner: config.planner_name(),
            skills,
            seed,
            trials_per_task: trials,
            workers,
            plugins: experiment.used_plugins(),
            tasks: experiment
                .tasks
                .iter()
                .map(|t| ManifestTask {
                    id: &t.id,
                    scene: &t.scene.name,
                    file: t.file.display().to_string(),
                    seeds: (0..trials).map(|k| trial_seed(seed, &t.id, k)).collect(),
                })
                .collect(),
        }
    }
}
