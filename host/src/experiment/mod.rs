//! Experiments: a configuration ([`config`]) run over its tasks and trials. A run locks its
//! directory, resumes the trials an earlier run of the same [`fingerprint`] committed there
//! ([`resume`]), schedules the rest over workers (`schedule.rs`), commits each into the run
//! directory as it finishes ([`run_dir`], which also describes the layout), and scores the run
//! from the committed journals, read back. Progress goes to a [`RunObserver`].

pub mod config;
pub mod fingerprint;
mod load;
pub mod manifest;
pub mod merge;
pub mod observer;
pub mod records;
pub mod resume;
pub mod run_dir;
pub(crate) mod schedule;
pub mod shard;
pub mod status;

pub use config::{Config, ExperimentField};
pub use fingerprint::RunFingerprint;
pub use load::{load_planner, load_skills};
pub use observer::{RunObserver, Silent};
pub use resume::StartMode;
pub use run_dir::{RunDirError, RunDirectory};
pub use shard::Shard;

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
    /// The run directory holds trials this run must not resume or replace.
    #[error("{0}")]
    Refused(String),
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
    /// What to do with the trials an earlier run committed into the run directory (default:
    /// resume them).
    pub start: StartMode,
    /// The one shard of the (task, trial) pairs to run, or all of them (`None`, the default).
    pub shard: Option<Shard>,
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
    /// The trials this run ran, in task and trial order.
    pub trials: Vec<TrialReport>,
    /// Trials an earlier run had committed, resumed without running them again.
    pub resumed: usize,
    /// Trials this run ran at once (0 when it ran none).
    pub workers: usize,
    /// The record of every trial, in task and trial order, read back from its journal.
    pub records: Vec<TrialRecord>,
    /// The metrics of every trial.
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
    /// Trials run at once (each worker with its own planner and skills).
    workers: usize,
    /// Trials committed by an earlier run (not timed here).
    #[serde(skip_serializing_if = "crate::journal::is_zero")]
    resumed: usize,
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
            workers: summary.workers,
            resumed: summary.resumed,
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

/// The tasks of `config`: every task its task files define, less those `experiment.only` leaves
/// out. A task path that cannot be read, an `only` id that names no task and an empty selection
/// are errors at their place in the configuration.
fn select_tasks(config: &Config) -> Result<Vec<Task>, SourceError> {
    if config.task_paths().is_empty() {
        return Err(config.error(
            ExperimentField::Tasks,
            "must name at least one task file or directory",
        ));
    }
    for path in config.task_paths() {
        if let Err(error) = std::fs::metadata(path) {
            return Err(config.error(
                ExperimentField::Tasks,
                format!("cannot read {}: {error}", path.display()),
            ));
        }
    }
    let mut tasks = task::load_all(config.task_paths())?;
    let only = config.only();
    if let Some(unknown) = only.iter().find(|id| !tasks.iter().any(|t| &t.id == *id)) {
        return Err(config.error(
            ExperimentField::Only,
            format!("`{unknown}` names no task of experiment.tasks"),
        ));
    }
    if !only.is_empty() {
        tasks.retain(|t| only.contains(&t.id));
    }
    if tasks.is_empty() {
        return Err(config.error(ExperimentField::Tasks, "the task files define no task"));
    }
    Ok(tasks)
}

impl Experiment {
    /// Loads a configuration and its tasks.
    pub fn load(path: &Path) -> Result<Experiment, ExperimentError> {
        let config = config::load(path)?;
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        if config.workers() as usize > cores && !config.oversubscribe() {
            tracing::warn!(
                "experiment.workers = {} exceeds the {cores} cores: running {cores} \
                 (experiment.oversubscribe = true runs more)",
                config.workers()
            );
        }
        let tasks = select_tasks(&config)?;
        let total = tasks.len() as u64 * u64::from(config.trials());
        if total > config::bounds::MAX_RUN_TRIALS {
            return Err(ExperimentError::Source(config.error(
                ExperimentField::Tasks,
                format!(
                    "{} tasks × {} trials make {total} trials, more than the {} a run may hold",
                    tasks.len(),
                    config.trials(),
                    config::bounds::MAX_RUN_TRIALS
                ),
            )));
        }
        Ok(Experiment {
            config,
            tasks: tasks.into_iter().map(Arc::new).collect(),
            response_cache: true,
            start: StartMode::default(),
            shard: None,
        })
    }

    /// How many trials run at once: `experiment.workers`, at most one per available core unless
    /// `experiment.oversubscribe` (for planners whose trials mostly wait on a server); when 0,
    /// every available core (for the `llm` planner, whose trials wait on the endpoint:
    /// `llm.concurrency`).
    pub fn workers(&self) -> usize {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        match (self.config.workers() as usize, self.config.llm()) {
            (0, Some(llm)) => llm.concurrency.max(1) as usize,
            (0, _) => cores,
            (n, _) if n > cores && !self.config.oversubscribe() => cores,
            (n, _) => n,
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

    /// The specs of every trial of every task, in task and trial order; of the experiment's
    /// [`shard`](Experiment::shard) only, when it has one.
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
            .enumerate()
            .filter(|(position, _)| self.shard.is_none_or(|s| s.holds(*position)))
            .map(|(_, spec)| spec)
            .collect()
    }

    /// The run directory of the experiment's shard within the run directory `run`:
    /// `<run>/shards/K-of-N/`, or `run` itself when the experiment is not sharded.
    pub fn shard_directory(&self, run: &Path) -> PathBuf {
        match self.shard {
            Some(shard) => run.join("shards").join(shard.folder()),
            None => run.to_path_buf(),
        }
    }

    /// Runs every trial of every task into the run directory `directory`, telling `observer`
    /// how it goes, then scores the run from the committed journals and writes the scores.
    /// Trials an earlier run of the same fingerprint committed there are kept, not run again
    /// ([`Experiment::start`] says otherwise).
    pub fn run(
        &self,
        directory: &Path,
        observer: &mut dyn RunObserver,
    ) -> Result<RunSummary, ExperimentError> {
        let started = Instant::now();
        let specs = self.trial_specs();
        let run = RunDirectory::create(directory)?;
        let _lock = run.lock()?;
        let config = self.resolved_config(&run)?;
        let fingerprint = RunFingerprint::of(self, &config);
        let setup = resume::Setup {
            fingerprint: &fingerprint,
            config: &config,
            shard: self.shard,
        };
        let committed = resume::prepare(&run, &specs, &setup, self.start)?;
        let pending_positions: Vec<usize> = (0..specs.len())
            .filter(|&i| committed[i].is_none())
            .collect();
        let pending: Vec<TrialSpec> = pending_positions
            .iter()
            .map(|&i| specs[i].clone())
            .collect();
        let resumed = specs.len() - pending.len();
        let llm_cache = self.llm_cache()?;
        observer.started(specs.len(), resumed);
        let mut worker_count = 0;
        let trials = if pending.is_empty() && resumed > 0 {
            Ok(Vec::new())
        } else {
            let workers = self.load_workers(pending.len(), llm_cache.as_ref())?;
            worker_count = workers.len();
            self.write_setup(&run, &config, fingerprint, &workers)?;
            run_pending(&run, &pending, workers, observer)
        };
        observer.finished();
        // A failed commit is the error to report, not the journals it left missing.
        let ran = trials?;
        let records = committed_records(&run, &specs, committed)?;
        let trials = pending_positions
            .iter()
            .zip(ran)
            .filter_map(|(&position, ran)| Some(ran?.report(records.get(position)?.clone())))
            .collect();
        let summary = RunSummary {
            directory: directory.to_path_buf(),
            metrics: score(&records),
            trials,
            resumed,
            workers: worker_count,
            records,
            seconds: started.elapsed().as_secs_f64(),
            llm_cache: llm_cache.map(|cache| CacheCounts {
                hits: cache.hits(),
                misses: cache.misses(),
            }),
        };
        run.write_json("trials.json", &summary.records)?;
        run.write_json("metrics.json", &summary.metrics)?;
        run.write_json("timings.json", &Timings::of(&summary))?;
        Ok(summary)
    }

    /// The resolved configuration as `config.toml` holds it.
    fn resolved_config(&self, run: &RunDirectory) -> Result<String, ExperimentError> {
        Ok(self
            .config
            .resolved_toml()
            .map_err(|e| RunDirError::Encode {
                path: run.root().join("config.toml"),
                message: e.to_string(),
            })?)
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

    /// Writes the resolved configuration and the manifest with the run's fingerprint.
    fn write_setup(
        &self,
        run: &RunDirectory,
        config: &str,
        fingerprint: RunFingerprint,
        workers: &[Worker],
    ) -> Result<(), ExperimentError> {
        run.write_config(config)?;
        let skills = workers
            .first()
            .map(|w| w.skills.models().into_iter().map(|m| m.name).collect())
            .unwrap_or_default();
        let manifest = Manifest::of(self, skills, fingerprint);
        run.write_json("manifest.json", &manifest)?;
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

/// Runs the trials `pending` on `workers`, committing each into `run`; returns their reports
/// in spec order.
/// Runs `pending` over `workers`, committing each trial as it finishes, and returns each one's
/// figures by index. Nothing else of a trial is kept (its journal is on disk, and its record is
/// read back from there), so memory does not grow with the trials run.
fn run_pending(
    run: &RunDirectory,
    pending: &[TrialSpec],
    workers: Vec<Worker>,
    observer: &mut dyn RunObserver,
) -> Result<Vec<Option<Ran>>, ExperimentError> {
    let mut slots: Vec<Option<Ran>> = vec![None; pending.len()];
    schedule::run_all(
        pending,
        workers,
        |spec, output| Ok(run.commit_trial(&spec.task.id, spec.trial, output)?),
        |finished: Finished<TrialOutput>| {
            let report = report_of(&finished);
            observer.trial_finished(&report);
            if let Some(slot) = slots.get_mut(finished.index) {
                *slot = Some(Ran {
                    seconds: report.seconds,
                    physics_steps: report.physics_steps,
                    physics_seconds: report.physics_seconds,
                });
            }
        },
    )?;
    Ok(slots)
}

/// The figures of a trial run here, kept until its record is read back.
#[derive(Debug, Clone, Copy)]
struct Ran {
    seconds: f64,
    physics_steps: u64,
    physics_seconds: f64,
}

impl Ran {
    /// The report of the trial whose committed record is `record`.
    fn report(self, record: TrialRecord) -> TrialReport {
        TrialReport {
            record,
            seconds: self.seconds,
            physics_steps: self.physics_steps,
            physics_seconds: self.physics_seconds,
        }
    }
}

/// The record of every trial of `specs`: those an earlier run committed as `resumed` read them
/// from their journals, the rest read back from the journals this run committed.
fn committed_records(
    run: &RunDirectory,
    specs: &[TrialSpec],
    resumed: resume::Committed,
) -> Result<Vec<TrialRecord>, ExperimentError> {
    specs
        .iter()
        .zip(resumed)
        .map(|(spec, resumed)| {
            if let Some(record) = resumed {
                return Ok(record);
            }
            resume::read_record(run, spec)?.ok_or_else(|| {
                ExperimentError::Worker(format!(
                    "the journal {} is missing or unreadable after its commit",
                    run.journal_path(&spec.task.id, spec.trial).display()
                ))
            })
        })
        .collect()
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
