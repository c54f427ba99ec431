//! Experiments: a configuration ([`config`]) run over its tasks and trials, written into a run
//! directory with one journal per trial and the metrics.
//!
//! Run directory layout:
//! - `config.toml`: the configuration as resolved (defaults filled in);
//! - `manifest.json`: host version, planner, skills, the plugins from outside the host with the
//!   sha256 of their files, tasks, seeds;
//! - `journals/<task>-<trial>.jsonl`: one journal per trial (written whole, then renamed into
//!   place, so a journal is either complete or absent);
//! - `images/<task>-<trial>/`: the trial's pictures (`[images]`): `top-down.png`, and with
//!   `views = true` the head camera's views of each round, `round-NN-<direction>.png`;
//! - `trials.json`: the scored record of every trial;
//! - `metrics.json`: the metrics report;
//! - `timings.json`: wall-clock and physics figures (kept out of the journals, which are
//!   byte-identical across runs of the same config).

pub mod config;

use crate::plugins::spec::Fingerprint;
use crate::plugins::{PluginError, SkillSet, builtin_planner};
use crate::source::SourceError;
use crate::task::{self, Task};
use crate::trial::{JournalLine, TrialOutput, TrialSpec, run_trial};
use homie_llm::{LlmPlanner, ResponseCache};
use homie_metrics::{MetricsReport, TrialRecord, score};
use homie_plugin_api::{Planner, RobotSpec, Skill};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

pub use config::Config;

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
    #[error("cannot write {path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A trial worker failed outside the trial loop's own containment.
    #[error("{0}")]
    Worker(String),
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
    /// Every trial.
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

#[derive(Serialize)]
struct Manifest<'a> {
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

#[derive(Serialize)]
struct ManifestTask<'a> {
    id: &'a str,
    scene: &'a str,
    file: String,
    seeds: Vec<u64>,
}

#[derive(Serialize)]
struct Timings {
    seconds: f64,
    trials: Vec<TrialTiming>,
    physics_steps: u64,
    physics_seconds: f64,
    /// How the response cache served the run (`llm` planner only).
    #[serde(skip_serializing_if = "Option::is_none")]
    llm_cache: Option<CacheCounts>,
}

#[derive(Serialize)]
struct TrialTiming {
    task: String,
    trial: u32,
    seconds: f64,
    physics_steps: u64,
    physics_seconds: f64,
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> ExperimentError + '_ {
    move |source| ExperimentError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes a file whole: to a temporary name first, then renamed into place.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ExperimentError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).map_err(io_error(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io_error(path))
}

fn json<T: Serialize>(value: &T) -> Vec<u8> {
    let mut bytes = serde_json::to_vec_pretty(value).unwrap_or_default();
    bytes.push(b'\n');
    bytes
}

/// The journal as JSON lines.
pub fn journal_bytes(journal: &[JournalLine]) -> Vec<u8> {
    let mut bytes = Vec::new();
    for line in journal {
        if let Ok(mut text) = serde_json::to_vec(line) {
            bytes.append(&mut text);
            bytes.push(b'\n');
        }
    }
    bytes
}

/// The planner a configuration names: built-in, or a `[plugins.*]` entry. The `llm` planner
/// records its answers in `llm_cache` when one is given.
pub fn load_planner(
    config: &Config,
    llm_cache: Option<&Arc<ResponseCache>>,
) -> Result<Box<dyn Planner>, PluginError> {
    let name = config.file.planner.name.get_ref();
    if let Some(spec) = config.plugin(name) {
        return spec.open_planner();
    }
    if let Some(settings) = &config.llm {
        let planner = LlmPlanner::new(settings.clone(), llm_cache.cloned())
            .map_err(|e| PluginError::Planner(format!("llm: {e}")))?;
        return Ok(Box::new(planner));
    }
    builtin_planner(&name.to_lowercase(), &config.planner_options())
}

/// The skills a configuration binds to the actions: built-in, or `[plugins.*]` entries.
pub fn load_skills(config: &Config) -> Result<SkillSet, PluginError> {
    let bindings = config.file.skills.bindings();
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
        let info_name =
            crate::plugins::guarded(|| skill.info().name).map_err(PluginError::Skill)?;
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

impl Experiment {
    /// How many trials run at once: `experiment.workers`, or when 0 every available core (for
    /// the `llm` planner, whose trials mostly wait on the endpoint: `llm.concurrency`).
    pub fn workers(&self) -> usize {
        match (self.config.file.experiment.workers, &self.config.llm) {
            (0, Some(llm)) => llm.concurrency.max(1) as usize,
            (0, _) => std::thread::available_parallelism().map_or(1, |n| n.get()),
            (n, _) => n as usize,
        }
    }

    /// Where the `llm` planner's response cache lives: `<experiment.output>/.llm-cache`.
    pub fn llm_cache_dir(&self) -> PathBuf {
        self.config.output.join(".llm-cache")
    }

    /// The `llm` planner's response cache, unless the experiment does not use the `llm` planner
    /// or [`Experiment::response_cache`] is off.
    fn llm_cache(&self) -> Result<Option<Arc<ResponseCache>>, ExperimentError> {
        if !self.response_cache || self.config.llm.is_none() {
            return Ok(None);
        }
        let dir = self.llm_cache_dir();
        let cache = ResponseCache::open(&dir).map_err(|e| ExperimentError::Io {
            path: dir.clone(),
            source: std::io::Error::other(e.to_string()),
        })?;
        Ok(Some(Arc::new(cache)))
    }

    /// Fingerprints of the `[plugins.*]` entries the planner and skill bindings use.
    fn used_plugins(&self) -> Vec<Fingerprint> {
        let file = &self.config.file;
        let used: std::collections::BTreeSet<String> =
            std::iter::once(file.planner.name.get_ref().clone())
                .chain(file.skills.bindings().into_values())
                .collect();
        used.iter()
            .filter_map(|name| self.config.plugin(name))
            .map(|spec| spec.fingerprint())
            .collect()
    }

    /// Loads a configuration and its tasks.
    pub fn load(path: &Path) -> Result<Experiment, ExperimentError> {
        let config = config::load(path)?;
        let mut tasks = task::load_all(&config.task_paths)?;
        let only = &config.file.experiment.only;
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

    /// The run directory: `<output>/<experiment name>`.
    pub fn default_directory(&self) -> PathBuf {
        self.config.output.join(&self.config.file.experiment.name)
    }

    /// Runs every trial of every task, writing the run directory. `on_trial` is called after
    /// each trial (for printing); a progress bar is drawn when `progress` is set.
    pub fn run(
        &self,
        directory: &Path,
        progress: bool,
        mut on_trial: impl FnMut(&TrialReport, &ProgressBar),
    ) -> Result<RunSummary, ExperimentError> {
        let started = Instant::now();
        let file = &self.config.file;
        let trials = *file.experiment.trials.get_ref();
        let seed = file.experiment.seed;
        let specs: Vec<TrialSpec> = self
            .tasks
            .iter()
            .flat_map(|task| {
                (0..trials).map(move |trial| TrialSpec {
                    task: Arc::clone(task),
                    trial,
                    seed: trial_seed(seed, &task.id, trial),
                    robot: RobotSpec::default(),
                    settings: self.config.settings.clone(),
                })
            })
            .collect();
        let workers = self.workers().clamp(1, specs.len().max(1));
        // Every worker drives its own planner and skills (and builds one World per trial), so
        // a trial's outcome depends only on its spec: the same as a sequential run.
        let llm_cache = self.llm_cache()?;
        let mut sets = Vec::with_capacity(workers);
        for _ in 0..workers {
            sets.push((
                load_planner(&self.config, llm_cache.as_ref())?,
                load_skills(&self.config)?,
            ));
        }
        let planner_name = file.planner.name.get_ref().clone();
        let journals = directory.join("journals");
        std::fs::create_dir_all(&journals).map_err(io_error(&journals))?;
        let images = directory.join("images");

        let resolved = toml::to_string_pretty(file).unwrap_or_default();
        write_atomic(&directory.join("config.toml"), resolved.as_bytes())?;
        let manifest = Manifest {
            host_version: env!("CARGO_PKG_VERSION"),
            api_version: homie_plugin_api::API_VERSION.to_string(),
            experiment: &file.experiment.name,
            planner: &planner_name,
            skills: sets[0].1.models().into_iter().map(|m| m.name).collect(),
            seed,
            trials_per_task: trials,
            workers,
            plugins: self.used_plugins(),
            tasks: self
                .tasks
                .iter()
                .map(|t| ManifestTask {
                    id: &t.id,
                    scene: &t.scene.name,
                    file: t.file.display().to_string(),
                    seeds: (0..trials).map(|k| trial_seed(seed, &t.id, k)).collect(),
                })
                .collect(),
        };
        write_atomic(&directory.join("manifest.json"), &json(&manifest))?;

        let bar = if progress {
            ProgressBar::new(specs.len() as u64)
        } else {
            ProgressBar::hidden()
        };
        bar.set_style(
            ProgressStyle::with_template(
                "{bar:30} {pos}/{len} trials  {elapsed_precise} (eta {eta})  {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        let mut slots: Vec<Option<TrialReport>> = vec![None; specs.len()];
        let next = std::sync::atomic::AtomicUsize::new(0);
        let (sender, receiver) = std::sync::mpsc::channel::<(usize, TrialReport)>();
        let outcome = std::thread::scope(|scope| -> Result<(), ExperimentError> {
            let mut handles = Vec::new();
            for (mut planner, mut skills) in sets {
                let sender = sender.clone();
                let (specs, next, journals, images) = (&specs, &next, &journals, &images);
                handles.push(scope.spawn(move || -> Result<(), ExperimentError> {
                    loop {
                        let index = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(spec) = specs.get(index) else {
                            return Ok(());
                        };
                        let trial_started = Instant::now();
                        let output: TrialOutput = run_trial(spec, planner.as_mut(), &mut skills);
                        let path =
                            journals.join(format!("{}-{}.jsonl", spec.task.id, spec.trial + 1));
                        write_atomic(&path, &journal_bytes(&output.journal))?;
                        if !output.pictures.is_empty() {
                            let folder =
                                images.join(format!("{}-{}", spec.task.id, spec.trial + 1));
                            std::fs::create_dir_all(&folder).map_err(io_error(&folder))?;
                            for picture in &output.pictures {
                                write_atomic(&folder.join(&picture.name), &picture.png)?;
                            }
                        }
                        let report = TrialReport {
                            record: output.record,
                            seconds: trial_started.elapsed().as_secs_f64(),
                            physics_steps: output.physics_steps,
                            physics_seconds: output.physics_nanos as f64 * 1e-9,
                        };
                        tracing::info!(task = %spec.task.id, trial = spec.trial + 1, seconds = report.seconds, "trial finished");
                        if sender.send((index, report)).is_err() {
                            return Ok(());
                        }
                    }
                }));
            }
            drop(sender);
            for (index, report) in receiver {
                bar.set_message(format!(
                    "{} #{}",
                    report.record.task_id,
                    report.record.trial + 1
                ));
                on_trial(&report, &bar);
                bar.inc(1);
                if let Some(slot) = slots.get_mut(index) {
                    *slot = Some(report);
                }
            }
            for handle in handles {
                match handle.join() {
                    Ok(result) => result?,
                    Err(_) => {
                        return Err(ExperimentError::Worker(
                            "a trial worker panicked outside any plugin call".to_string(),
                        ));
                    }
                }
            }
            Ok(())
        });
        outcome?;
        let reports: Vec<TrialReport> = slots.into_iter().flatten().collect();
        bar.finish_and_clear();
        let records: Vec<TrialRecord> = reports.iter().map(|r| r.record.clone()).collect();
        let metrics = score(&records);
        write_atomic(&directory.join("trials.json"), &json(&records))?;
        write_atomic(&directory.join("metrics.json"), &json(&metrics))?;
        let seconds = started.elapsed().as_secs_f64();
        let llm_cache = llm_cache.map(|cache| CacheCounts {
            hits: cache.hits(),
            misses: cache.misses(),
        });
        let timings = Timings {
            seconds,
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
            llm_cache,
        };
        write_atomic(&directory.join("timings.json"), &json(&timings))?;
        Ok(RunSummary {
            directory: directory.to_path_buf(),
            trials: reports,
            metrics,
            seconds,
            llm_cache,
        })
    }
}
