//! Merging shards: the run directories of one experiment's shards ([`super::shard`]) made into
//! the run directory of the whole experiment, byte for byte what an unsharded run would have
//! written (its journals, pictures, `config.toml`, `manifest.json`, `trials.json` and
//! `metrics.json`; `timings.json` lists the shards' figures).
//!
//! No shard may be running (each one's lock is taken); every shard must carry the same
//! fingerprint; a (task, trial) pair found twice must have the same journal bytes; a pair found in no shard is missing, and missing pairs are refused unless
//! allowed, in which case `metrics.json` lists them. Scores come from the records the committed
//! journals carry.

use super::manifest::Manifest;
use super::run_dir::{RunDirError, RunDirectory, journal_name};
use crate::journal::{self, JournalLine};
use homie_metrics::{MetricsReport, TrialRecord, score};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Why shards could not be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// The run directory could not be read or written.
    #[error(transparent)]
    RunDir(#[from] RunDirError),
    /// No shard was given or found.
    #[error("no shards in {} (a shard is a run directory with a manifest.json under shards/)", .0.display())]
    NoShards(PathBuf),
    /// A shard's file is missing or not what homie writes.
    #[error("{}: {message}", path.display())]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Two shards were run with different setups.
    #[error("{} was run with another setup than {}: {}", shard.display(), first.display(), differences.join("; "))]
    Fingerprint {
        /// The first shard.
        first: PathBuf,
        /// The shard that differs.
        shard: PathBuf,
        /// What differs.
        differences: Vec<String>,
    },
    /// A journal of no (task, trial) pair of the experiment.
    #[error("{}: not the journal of any trial of the experiment", .0.display())]
    Foreign(PathBuf),
    /// One pair committed twice with different bytes.
    #[error("trial {trial} of {task} differs between {} and {}", first.display(), second.display())]
    Conflict {
        /// The task.
        task: String,
        /// The trial, from 1.
        trial: u32,
        /// One shard.
        first: PathBuf,
        /// The other.
        second: PathBuf,
    },
    /// Pairs no shard holds (refused unless missing pairs are allowed).
    #[error("{} of {total} trials are missing: {}; rerun their shards, or merge with --allow-missing", missing.len(), missing.join(", "))]
    Missing {
        /// `<task> trial <n>` for each.
        missing: Vec<String>,
        /// Trials the experiment has.
        total: usize,
    },
    /// The output directory holds the results of another setup.
    #[error("{} holds committed trials of another setup; merge into another directory with --out", .0.display())]
    Occupied(PathBuf),
}

/// A finished merge.
#[derive(Debug, Clone)]
pub struct MergeReport {
    /// The merged run directory.
    pub directory: PathBuf,
    /// The shards merged, in the order given.
    pub shards: Vec<PathBuf>,
    /// The record of every trial merged, in task and trial order.
    pub records: Vec<TrialRecord>,
    /// `<task> trial <n>` of each pair no shard held (only with missing pairs allowed).
    pub missing: Vec<String>,
    /// The metrics of the merged trials.
    pub metrics: MetricsReport,
}

/// The shards of the run directory `run`: every folder of `<run>/shards/` with a manifest, by
/// shard number.
pub fn find_shards(run: &Path) -> Result<Vec<PathBuf>, MergeError> {
    let folder = run.join("shards");
    let listing = std::fs::read_dir(&folder).map_err(|_| MergeError::NoShards(run.into()))?;
    let mut shards: Vec<(u64, u64, PathBuf)> = listing
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|path| path.join("manifest.json").is_file())
        .map(|path| {
            let name = path.file_name().unwrap_or_default().to_string_lossy();
            let number = |part: Option<&str>| part.and_then(|p| p.parse().ok()).unwrap_or(0);
            let mut parts = name.split("-of-");
            let (k, n) = (number(parts.next()), number(parts.next()));
            (n, k, path)
        })
        .collect();
    shards.sort();
    if shards.is_empty() {
        return Err(MergeError::NoShards(run.into()));
    }
    Ok(shards.into_iter().map(|(_, _, path)| path).collect())
}

/// One shard as read: its manifest and configuration.
struct ShardDir {
    path: PathBuf,
    manifest: Manifest,
    config: String,
}

/// Merges `shards` into the run directory `out` (see the [module documentation](self)).
pub fn merge(
    shards: &[PathBuf],
    out: &Path,
    allow_missing: bool,
) -> Result<MergeReport, MergeError> {
    let dirs: Vec<ShardDir> = shards
        .iter()
        .map(|p| read_shard(p))
        .collect::<Result<_, _>>()?;
    // No shard may run while it is merged: each one's lock is held to the end.
    let _locks: Vec<_> = shards
        .iter()
        .map(|p| RunDirectory::at(p).lock())
        .collect::<Result<_, _>>()?;
    let first = dirs
        .first()
        .ok_or_else(|| MergeError::NoShards(out.into()))?;
    for shard in &dirs[1..] {
        let differences = shard.manifest.fingerprint.differences(
            &shard.config,
            &first.manifest.fingerprint,
            Some(&first.config),
        );
        if !differences.is_empty() {
            return Err(MergeError::Fingerprint {
                first: first.path.clone(),
                shard: shard.path.clone(),
                differences,
            });
        }
    }
    let pairs = pairs_of(&first.manifest);
    let found = collect_journals(&dirs, &pairs)?;
    let missing: Vec<String> = pairs
        .iter()
        .filter(|(name, _)| !found.contains_key(name))
        .map(|(_, (task, trial))| format!("{task} trial {}", trial + 1))
        .collect();
    if !missing.is_empty() && !allow_missing {
        return Err(MergeError::Missing {
            missing,
            total: pairs.len(),
        });
    }
    let run = RunDirectory::create(out)?;
    let _lock = run.lock()?;
    clear_earlier_merge(&run, &first.manifest)?;
    let present: Vec<(&String, &(String, u32), &PathBuf)> = pairs
        .iter()
        .filter_map(|(name, pair)| found.get(name).map(|shard| (name, pair, shard)))
        .collect();
    let records = in_parallel(&present, |(_, (task, trial), shard)| {
        let shard = RunDirectory::at(shard);
        let journal = shard.journal_path(task, *trial);
        let record = record_of(&journal)?;
        run.link_trial(task, *trial, &journal, &shard.images_path(task, *trial))?;
        Ok(record)
    })?;
    run.sync_tree()?;
    write_results(&run, &dirs, &records, &missing)?;
    Ok(MergeReport {
        directory: out.to_path_buf(),
        shards: shards.to_vec(),
        metrics: score(&records),
        records,
        missing,
    })
}

/// `work` on every item, spread over the machine's cores (the merge is file-system bound);
/// the results in item order, or the first error.
fn in_parallel<I: Sync, T: Send>(
    items: &[I],
    work: impl Fn(&I) -> Result<T, MergeError> + Sync,
) -> Result<Vec<T>, MergeError> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 8);
    let chunk = items.len().div_ceil(threads).max(1);
    std::thread::scope(|scope| {
        let handles: Vec<_> = items
            .chunks(chunk)
            .map(|part| scope.spawn(|| part.iter().map(&work).collect::<Result<Vec<T>, _>>()))
            .collect();
        let mut all = Vec::with_capacity(items.len());
        for handle in handles {
            let part = handle.join().unwrap_or_else(|_| {
                Err(MergeError::Unreadable {
                    path: PathBuf::new(),
                    message: "a merge thread panicked".to_string(),
                })
            })?;
            all.extend(part);
        }
        Ok(all)
    })
}

/// Reads a shard's manifest and configuration.
fn read_shard(path: &Path) -> Result<ShardDir, MergeError> {
    let config = path.join("config.toml");
    Ok(ShardDir {
        path: path.to_path_buf(),
        manifest: read_manifest(&path.join("manifest.json"))?,
        config: String::from_utf8(read(&config)?).map_err(|e| MergeError::Unreadable {
            path: config,
            message: e.to_string(),
        })?,
    })
}

/// A run directory's `manifest.json`.
pub(super) fn read_manifest(path: &Path) -> Result<Manifest, MergeError> {
    let unreadable = |message: String| MergeError::Unreadable {
        path: path.to_path_buf(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| unreadable(e.to_string()))?;
    serde_json::from_str(&text).map_err(|e| unreadable(format!("not a manifest homie wrote: {e}")))
}

/// Every (task, trial) pair of the experiment, by journal name, in task and trial order.
fn pairs_of(manifest: &Manifest) -> Vec<(String, (String, u32))> {
    manifest
        .tasks
        .iter()
        .flat_map(|task| {
            (0..manifest.trials_per_task)
                .map(move |trial| (journal_name(&task.id, trial), (task.id.clone(), trial)))
        })
        .collect()
}

/// The committed journals of every shard by name, with the shard holding each; refuses a
/// journal of no pair, and a pair whose journals differ (read only for pairs found twice).
fn collect_journals(
    shards: &[ShardDir],
    pairs: &[(String, (String, u32))],
) -> Result<BTreeMap<String, PathBuf>, MergeError> {
    let known: BTreeMap<&str, &(String, u32)> =
        pairs.iter().map(|(n, p)| (n.as_str(), p)).collect();
    let mut found: BTreeMap<String, PathBuf> = BTreeMap::new();
    for shard in shards {
        let directory = RunDirectory::at(&shard.path);
        for name in directory.journal_names()? {
            let path = directory.journals().join(&name);
            let Some((task, trial)) = known.get(name.as_str()) else {
                return Err(MergeError::Foreign(path));
            };
            match found.get(&name) {
                Some(other) if read(&other.join("journals").join(&name))? != read(&path)? => {
                    return Err(MergeError::Conflict {
                        task: task.clone(),
                        trial: trial + 1,
                        first: other.clone(),
                        second: shard.path.clone(),
                    });
                }
                Some(_) => {}
                None => {
                    found.insert(name, shard.path.clone());
                }
            }
        }
    }
    Ok(found)
}

/// A file's bytes.
fn read(path: &Path) -> Result<Vec<u8>, MergeError> {
    std::fs::read(path).map_err(|e| MergeError::Unreadable {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// The record a committed journal carries on its end line (its last line: only that one is
/// parsed).
pub(super) fn record_of(path: &Path) -> Result<TrialRecord, MergeError> {
    let unreadable = |message: String| MergeError::Unreadable {
        path: path.to_path_buf(),
        message,
    };
    let bytes = read(path)?;
    let text = std::str::from_utf8(&bytes).map_err(|e| unreadable(e.to_string()))?;
    let last = text.lines().rev().find(|line| !line.trim().is_empty());
    let lines =
        journal::from_text(last.unwrap_or_default()).map_err(|e| unreadable(e.to_string()))?;
    lines
        .into_iter()
        .find_map(|line| match line {
            JournalLine::End { record, .. } => Some(*record),
            _ => None,
        })
        .ok_or_else(|| unreadable("the journal does not end with an end line".to_string()))
}

/// Clears what an earlier merge (or run) of the same setup left in `run`; refuses results of
/// another setup.
fn clear_earlier_merge(run: &RunDirectory, manifest: &Manifest) -> Result<(), MergeError> {
    if run.journal_names()?.is_empty() {
        return Ok(run.remove_results()?);
    }
    let earlier: Option<Manifest> = run
        .read_text("manifest.json")?
        .and_then(|text| serde_json::from_str(&text).ok());
    match earlier {
        Some(earlier) if earlier.fingerprint.sha256 == manifest.fingerprint.sha256 => {
            Ok(run.remove_results()?)
        }
        _ => Err(MergeError::Occupied(run.root().to_path_buf())),
    }
}

/// `metrics.json` of a merge with missing pairs: the metrics, then the pairs missing.
#[derive(Serialize)]
struct Incomplete<'a> {
    #[serde(flatten)]
    metrics: &'a MetricsReport,
    missing: &'a [String],
}

/// Writes the merged `config.toml`, `manifest.json`, `trials.json`, `metrics.json` and
/// `timings.json`.
fn write_results(
    run: &RunDirectory,
    shards: &[ShardDir],
    records: &[TrialRecord],
    missing: &[String],
) -> Result<(), MergeError> {
    let Some(first) = shards.first() else {
        return Ok(());
    };
    run.write_config(&first.config)?;
    let mut manifest = first.manifest.clone();
    manifest.shard = None;
    run.write_json("manifest.json", &manifest)?;
    run.write_json("trials.json", &records)?;
    let metrics = score(records);
    if missing.is_empty() {
        run.write_json("metrics.json", &metrics)?;
    } else {
        let incomplete = Incomplete {
            metrics: &metrics,
            missing,
        };
        run.write_json("metrics.json", &incomplete)?;
    }
    let timings: Vec<serde_json::Value> = shards
        .iter()
        .map(|shard| {
            let text = std::fs::read_to_string(shard.path.join("timings.json")).ok();
            serde_json::json!({
                "shard": shard.path.display().to_string(),
                "timings": text.and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok()),
            })
        })
        .collect();
    run.write_json("timings.json", &serde_json::json!({ "shards": timings }))?;
    Ok(())
}
