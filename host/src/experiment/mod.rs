//! Experiments: a configuration ([`config`]) run over its tasks and trials. The trials are
//! scheduled over workers (`schedule.rs`), each committed into the run directory as it finishes
//! ([`run_dir`], which also describes the layout), and the run is scored from the committed
//! trials' records, which their journals carry. Progress goes to a [`RunObserver`].

pub mod config;
mod load;
mod manifest;
pub mod observer;
pub mod run_dir;
pub(crate) mod schedule;

pub use config::Config;
pub use load::{load_planner, load_skills};
pub use observer::{RunObserver, Silent};
pub use run_dir::{RunDirError, RunDirectory};

use crate::plugins::PluginError;
use crate::plugins::spec::Fingerprint;
use crate::source::SourceError;
use crate::task::{self, Task};
use crate::trial::{TrialOutput, TrialSpec};
use homie_llm::ResponseCache;
use homie_metrics::{MetricsReport, TrialRecord, score};
use homie_plugin_api::RobotSpec;
use manifest::Manifest;
use schedule::{Finished, Worker};
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// Why an experiment could not run.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// A configuration, scene or task file is invalid.
    #[error(transparent)]
    Source(#[from] SourceError),
    /// Plugins could not be set up.
    #[error("{0}")]
    Plugin(#[from] PluginError),
    /// The run directory could not be written.
    #[error(transparent)]
    RunDir(#[from] RunDirError),
    /// The `llm` planner's response cache could not be opened.
    #[error("cannot open the response cache {}: {message}", path.display())]
    Cache {
        /// Its directory.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A trial worker failed outside the trial loop's own containment.
    #[error("{0}")]
    Worker(String),
    /// A run option is out of its range.
    #[error("{0}")]
    Options(String),
    /// No task matched.
    #[error("no tasks to run (check experiment.tasks and experiment.only in {0})")]
    NoTasks(PathBuf),
}

/// A loaded experiment, ready to run.
#[derive(Debug, Clone)]
pub struct Experiment {
    /// The configuration.
    pub config: Config,
    /// The tasks to run, in order.
    pub tasks: Vec<Arc<Task>>,
    /// Whether the `llm` planner answers from and records into the response cache (default on;
    /// `homie run --no-cache` turns it off).
    pub response_cache: bool,
}

/// The seed of one trial, derived from the experiment seed, the task id and the trial index.
pub fn trial_seed(seed: u64, task: &str, trial: u32) -> u64 {
    let mut hasher = Sha256::new();
    hasher.update(seed.to_le_bytes());
    hasher.update(task.as_bytes());
    hasher.update(trial.to_le_bytes());
    let digest = hasher.finalize();
    let mut bytes = [0u8; 8];
    bytes.copy_from_slice(&digest[..8]);
    u64::from_le_bytes(bytes)
}

/// A finished trial as reported to the caller.
#[derive(Debug, Clone)]
pub struct TrialReport {
    /// The scored record.
    pub record: TrialRecord,
    /// Wall-clock seconds the trial took.
    pub seconds: f64,
    /// Physics steps.
    pub physics_steps: u64,
    /// Seconds inside physics stepping.
    pub physics_seconds: f64,
}

/// A finished experiment.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// The run directory.
    pub directory: PathBuf,
    /// Every trial, in task and trial order.
    pub trials: Vec<TrialReport>,
    /// The metrics.
    pub metrics: MetricsReport,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// How the `llm` planner's response cache served this run, when it was used.
    pub llm_cache: Option<CacheCounts>,
}

/// Asks answered from the response cache (hits) and sent to the endpoint (misses).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct CacheCounts {
    /// Answered from the cache.
    pub hits: u64,
    /// Sent to the endpoint.
    pub misses: u64,
}

/// `timings.json`: wall-clock and physics figures, kept out of the journals (which are
/// byte-identical across runs of the same configuration).
#[derive(Debug, Serialize)]
struct Timings {
    seconds: f64,
    trials: Vec<TrialTiming>,
    physics_steps: u64,
    physics_seconds: f64,
    /// How the response cache served the run (`llm` planner only).
    #[serde(skip_serializing_if = "Option::is_none")]
    llm_cache: Option<CacheCounts>,
}

/// One trial's figures in `timings.json`.
#[derive(Debug, Serialize)]
struct TrialTiming {
    task: String,
    trial: u32,
    seconds: f64,
    physics_steps: u64,
    physics_seconds: f64,
}

impl Timings {
    fn of(summary: &RunSummary) -> Timings {
        let reports = &summary.trials;
        Timings {
            seconds: summary.seconds,
            trials: reports
                .iter()
                .map(|r| TrialTiming {
                    task: r.record.task_id.clone(),
                    trial: r.record.trial + 1,
                    seconds: r.seconds,
                    physics_steps: r.physics_steps,
                    physics_seconds: r.physics_seconds,
                })
                .collect(),
            physics_steps: reports.iter().map(|r| r.physics_steps).sum(),
            physics_seconds: reports.iter().map(|r| r.physics_seconds).sum(),
            llm_cache: summary.llm_cache,
        }
    }
}

impl Experiment {
    /// Loads a configuration and its tasks.
    pub fn load(path: &Path) -> Result<Experiment, ExperimentError> {
        let config = config::load(path)?;
        let mut tasks = task::load_all(config.task_paths())?;
        let only = config.only();
        if !only.is_empty() {
            tasks.retain(|t| only.contains(&t.id));
        }
        if tasks.is_empty() {
            return Err(ExperimentError::NoTasks(path.to_path_buf()));
        }
        Ok(Experiment {
            config,
            tasks: tasks.into_iter().map(Arc::new).collect(),
            response_cache: true,
        })
    }

    /// How many trials run at once: `experiment.workers`, or when 0 every available core (for
    /// the `llm` planner, whose trials mostly wait on the endpoint: `llm.concurrency`).
    pub fn workers(&self) -> usize {
        match (self.config.workers(), self.config.llm()) {
            (0, Some(llm)) => llm.concurrency.max(1) as usize,
            (0, _) => std::thread::available_parallelism().map_or(1, |n| n.get()),
            (n, _) => n as usize,
        }
    }

    /// Where the `llm` planner's response cache lives: `<experiment.output>/.llm-cache`.
    pub fn llm_cache_dir(&self) -> PathBuf {
        self.config.output().join(".llm-cache")
    }

    /// The run directory: `<output>/<experiment name>`.
    pub fn default_directory(&self) -> PathBuf {
        self.config.output().join(self.config.name())
    }

    /// The specs of every trial of every task, in task and trial order.
    pub fn trial_specs(&self) -> Vec<TrialSpec> {
        let (trials, seed) = (self.config.trials(), self.config.seed());
        self.tasks
            .iter()
            .flat_map(|task| {
                (0..trials).map(move |trial| TrialSpec {
                    task: Arc::clone(task),
                    trial,
                    seed: trial_seed(seed, &task.id, trial),
                    robot: RobotSpec::default(),
                    settings: self.config.settings().clone(),
                })
            })
            .collect()
    }

    /// Runs every trial of every task into the run directory `directory`, telling `observer`
    /// how it goes, then scores the run and writes the scores.
    pub fn run(
        &self,
        directory: &Path,
        observer: &mut dyn RunObserver,
    ) -> Result<RunSummary, ExperimentError> {
        let started = Instant::now();
        let specs = self.trial_specs();
        let llm_cache = self.llm_cache()?;
        let workers = self.load_workers(specs.len(), llm_cache.as_ref())?;
        let run = RunDirectory::create(directory)?;
        self.write_setup(&run, &workers)?;
        observer.started(specs.len());
        let mut slots: Vec<Option<TrialReport>> = vec![None; specs.len()];
        let outcome = schedule::run_all(
            &specs,
            workers,
            |spec, output| Ok(run.commit_trial(&spec.task.id, spec.trial, output)?),
            |finished: Finished<TrialOutput>| {
                let report = report_of(&finished);
                observer.trial_finished(&report);
                if let Some(slot) = slots.get_mut(finished.index) {
                    *slot = Some(report);
                }
            },
        );
        observer.finished();
        outcome?;
        let trials: Vec<TrialReport> = slots.into_iter().flatten().collect();
        let records: Vec<TrialRecord> = trials.iter().map(|r| r.record.clone()).collect();
        let summary = RunSummary {
            directory: directory.to_path_buf(),
            metrics: score(&records),
            trials,
            seconds: started.elapsed().as_secs_f64(),
            llm_cache: llm_cache.map(|cache| CacheCounts {
                hits: cache.hits(),
                misses: cache.misses(),
            }),
        };
        run.write_json("trials.json", &records)?;
        run.write_json("metrics.json", &summary.metrics)?;
        run.write_json("timings.json", &Timings::of(&summary))?;
        Ok(summary)
    }

    /// One planner and skill set per worker, as many workers as [`Experiment::workers`] says
    /// (at least one, at most one per trial).
    fn load_workers(
        &self,
        trials: usize,
        llm_cache: Option<&Arc<ResponseCache>>,
    ) -> Result<Vec<Worker>, ExperimentError> {
        let count = self.workers().clamp(1, trials.max(1));
        (0..count)
            .map(|_| {
                Ok(Worker {
                    planner: load_planner(&self.config, llm_cache)?,
                    skills: load_skills(&self.config)?,
                })
            })
            .collect()
    }

    /// Writes the resolved configuration and the manifest.
    fn write_setup(&self, run: &RunDirectory, workers: &[Worker]) -> Result<(), ExperimentError> {
        let config = self
            .config
            .resolved_toml()
            .map_err(|e| RunDirError::Encode {
                path: run.root().join("config.toml"),
                message: e.to_string(),
            })?;
        run.write_config(&config)?;
        let skills = workers
            .first()
            .map(|w| w.skills.models().into_iter().map(|m| m.name).collect())
            .unwrap_or_default();
        run.write_json("manifest.json", &Manifest::of(self, skills, workers.len()))?;
        Ok(())
    }

    /// The `llm` planner's response cache, unless the experiment does not use the `llm` planner
    /// or [`Experiment::response_cache`] is off.
    fn llm_cache(&self) -> Result<Option<Arc<ResponseCache>>, ExperimentError> {
        if !self.response_cache || self.config.llm().is_none() {
            return Ok(None);
        }
        let dir = self.llm_cache_dir();
        let cache = ResponseCache::open(&dir).map_err(|e| ExperimentError::Cache {
            path: dir.clone(),
            message: e.to_string(),
        })?;
        Ok(Some(Arc::new(cache)))
    }

    /// Fingerprints of the `[plugins.*]` entries the planner and skill bindings use.
    fn used_plugins(&self) -> Vec<Fingerprint> {
        let used: BTreeSet<String> = std::iter::once(self.config.planner_name().to_string())
            .chain(self.config.skill_bindings().into_values())
            .collect();
        used.iter()
            .filter_map(|name| self.config.plugin(name))
            .map(|spec| spec.fingerprint())
            .collect()
    }
}

/// The report of a finished trial.
fn report_of(finished: &Finished<TrialOutput>) -> TrialReport {
    let output = &finished.output;
    TrialReport {
        record: output.record.clone(),
        seconds: finished.seconds,
        physics_steps: output.physics_steps,
        physics_seconds: output.physics_nanos as f64 * 1e-9,
    }
}
