//! A run directory's status: which (task, trial) pairs are committed, in the directory itself or
//! in its shards, which are missing, and which were aborted (the planner or a skill failed
//! before the trial could be played out); read from the manifests and the committed journals.

use super::manifest::Manifest;
use super::merge::{MergeError, find_shards, read_manifest, record_of};
use super::run_dir::{RunDirectory, journal_name};
use super::shard::Shard;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The status of a run directory.
#[derive(Debug, Clone, Serialize)]
pub struct RunStatus {
    /// The run directory.
    pub directory: PathBuf,
    /// The sha256 of the run's fingerprint.
    pub fingerprint: String,
    /// Trials the experiment has (the shard has, for a shard's own directory).
    pub trials: usize,
    /// Trials committed, in the directory or in a shard.
    pub done: usize,
    /// Per task, in run order.
    pub tasks: Vec<TaskStatus>,
    /// The shards found under `shards/`, by shard number.
    pub shards: Vec<ShardStatus>,
}

/// The trials of one task.
#[derive(Debug, Clone, Serialize)]
pub struct TaskStatus {
    /// The task's id.
    pub id: String,
    /// Trials committed.
    pub done: u32,
    /// Its trials (those of the shard, for a shard's own directory).
    pub trials: u32,
    /// The trials (from 1) not committed anywhere.
    pub missing: Vec<u32>,
    /// The committed trials (from 1) that were aborted, with why.
    pub aborted: Vec<(u32, String)>,
}

/// One shard's progress.
#[derive(Debug, Clone, Serialize)]
pub struct ShardStatus {
    /// Its directory.
    pub directory: PathBuf,
    /// Which shard it is, when its manifest says.
    pub shard: Option<Shard>,
    /// Its trials committed.
    pub done: usize,
    /// Its trials.
    pub trials: usize,
}

/// The status of the run directory `run`: its own manifest's experiment (or its first
/// shard's), with the trials committed there and in every shard.
pub fn status(run: &Path) -> Result<RunStatus, MergeError> {
    let shard_dirs = find_shards(run).unwrap_or_default();
    let own = run.join("manifest.json");
    let is_own = own.is_file();
    let manifest_path = if is_own {
        own
    } else {
        let first = shard_dirs.first().ok_or_else(|| MergeError::Unreadable {
            path: run.to_path_buf(),
            message: "no run here: neither a manifest.json nor shards under shards/".into(),
        })?;
        first.join("manifest.json")
    };
    let manifest = read_manifest(&manifest_path)?;
    let mut committed: BTreeMap<String, Option<String>> = committed_in(run)?;
    let mut shards = Vec::new();
    for directory in shard_dirs {
        let found = committed_in(&directory)?;
        let shard = read_manifest(&directory.join("manifest.json"))?.shard;
        let trials = shard.map_or(total(&manifest), |s| {
            (0..total(&manifest)).filter(|&p| s.holds(p)).count()
        });
        shards.push(ShardStatus {
            directory,
            shard,
            done: found.len(),
            trials,
        });
        committed.extend(found);
    }
    // A shard's own directory counts the shard's trials only.
    let scope = manifest.shard.filter(|_| is_own);
    let per_task = manifest.trials_per_task;
    let tasks: Vec<TaskStatus> = manifest
        .tasks
        .iter()
        .enumerate()
        .map(|(index, task)| {
            let first = index * per_task as usize;
            let held = |trial: u32| scope.is_none_or(|s| s.holds(first + trial as usize - 1));
            task_status(&task.id, per_task, held, &committed)
        })
        .collect();
    Ok(RunStatus {
        directory: run.to_path_buf(),
        fingerprint: manifest.fingerprint.sha256.clone(),
        trials: tasks.iter().map(|t| t.trials as usize).sum(),
        done: tasks.iter().map(|t| t.done as usize).sum(),
        tasks,
        shards,
    })
}

/// Trials the manifest's experiment has.
fn total(manifest: &Manifest) -> usize {
    manifest.tasks.len() * manifest.trials_per_task as usize
}

/// The status of task `id` over those of its `trials` trials (from 1) that are `held`, given
/// the committed journals by name.
fn task_status(
    id: &str,
    trials: u32,
    held: impl Fn(u32) -> bool,
    committed: &BTreeMap<String, Option<String>>,
) -> TaskStatus {
    let mut status = TaskStatus {
        id: id.to_string(),
        done: 0,
        trials: 0,
        missing: Vec::new(),
        aborted: Vec::new(),
    };
    for trial in (1..=trials).filter(|&t| held(t)) {
        status.trials += 1;
        match committed.get(&journal_name(id, trial - 1)) {
            Some(aborted) => {
                status.done += 1;
                if let Some(reason) = aborted {
                    status.aborted.push((trial, reason.clone()));
                }
            }
            None => status.missing.push(trial),
        }
    }
    status
}

/// The committed journals of a run directory by name, each with why it was aborted, if it was
/// (read from its end line).
fn committed_in(directory: &Path) -> Result<BTreeMap<String, Option<String>>, MergeError> {
    let run = RunDirectory::at(directory);
    let mut found = BTreeMap::new();
    for name in run.journal_names()? {
        let aborted = record_of(&run.journals().join(&name))
            .ok()
            .and_then(|record| record.aborted);
        found.insert(name, aborted);
    }
    Ok(found)
}
