//! The commands for runs spread over machines: `merge` and `status`.

use crate::error::CliError;
use homie::experiment::merge::{self, MergeError};
use homie::experiment::status::{RunStatus, status as run_status};
use homie_metrics::render_table;
use std::fmt::Write;
use std::path::{Path, PathBuf};

impl From<MergeError> for CliError {
    fn from(error: MergeError) -> Self {
        match error {
            MergeError::RunDir(homie::experiment::RunDirError::Busy { .. })
            | MergeError::NoShards(_)
            | MergeError::Unreadable { .. }
            | MergeError::Fingerprint { .. }
            | MergeError::Foreign(_)
            | MergeError::Conflict { .. }
            | MergeError::Missing { .. }
            | MergeError::Occupied(_) => CliError::Input(error.to_string()),
            MergeError::RunDir(_) => CliError::Run(error.to_string()),
        }
    }
}

/// `homie merge`: the shards into one run directory, then its metrics table.
pub(crate) fn merge(
    dirs: &[PathBuf],
    out: Option<PathBuf>,
    allow_missing: bool,
) -> Result<String, CliError> {
    let (shards, default_out) = match dirs {
        [run] if !run.join("manifest.json").is_file() || run.join("shards").is_dir() => {
            (merge::find_shards(run)?, Some(run.clone()))
        }
        _ => (dirs.to_vec(), common_run(dirs)),
    };
    let out = out.or(default_out).ok_or_else(|| {
        CliError::Input(
            "the shards are not all in one <run>/shards/ folder: say where to merge with --out"
                .to_string(),
        )
    })?;
    let report = merge::merge(&shards, &out, allow_missing)?;
    let mut text = format!("\n{}\n", render_table(&report.metrics));
    if !report.missing.is_empty() {
        let _ = writeln!(
            text,
            "{} trials missing (scored without them): {}",
            report.missing.len(),
            report.missing.join(", ")
        );
    }
    let _ = writeln!(
        text,
        "merged {} trials from {} shards into {}",
        report.records.len(),
        report.shards.len(),
        report.directory.display()
    );
    Ok(text)
}

/// The run directory `<run>` when every shard is `<run>/shards/<name>`.
fn common_run(dirs: &[PathBuf]) -> Option<PathBuf> {
    let runs: Vec<Option<&Path>> = dirs
        .iter()
        .map(|d| {
            let parent = d.parent()?;
            (parent.file_name()? == "shards")
                .then(|| parent.parent())
                .flatten()
        })
        .collect();
    let first = runs.first().copied().flatten()?;
    runs.iter()
        .all(|r| *r == Some(first))
        .then(|| first.to_path_buf())
}

/// `homie status`: the run directory's progress as a table, or as JSON.
pub(crate) fn status(dir: &Path, json: bool) -> Result<String, CliError> {
    let status = run_status(dir)?;
    if json {
        return serde_json::to_string_pretty(&status)
            .map(|text| text + "\n")
            .map_err(|e| CliError::Run(e.to_string()));
    }
    Ok(render_status(&status))
}

/// The status as a table: one line per task, then the shards and the totals.
fn render_status(status: &RunStatus) -> String {
    let mut text = format!(
        "run directory: {}\nfingerprint:   {}\n\n{:<12} {:>7}  {:<20} aborted\n",
        status.directory.display(),
        status.fingerprint,
        "task",
        "done",
        "missing trials"
    );
    for task in &status.tasks {
        let list = |trials: Vec<String>| match trials.is_empty() {
            true => "-".to_string(),
            false => trials.join(", "),
        };
        let missing = list(task.missing.iter().map(u32::to_string).collect());
        let aborted = list(
            task.aborted
                .iter()
                .map(|(trial, why)| format!("{trial} ({why})"))
                .collect(),
        );
        let done = format!("{}/{}", task.done, task.trials);
        let _ = writeln!(text, "{:<12} {done:>7}  {missing:<20} {aborted}", task.id);
    }
    if !status.shards.is_empty() {
        text.push('\n');
    }
    for shard in &status.shards {
        let name = shard.shard.map_or("shard".to_string(), |s| s.to_string());
        let _ = writeln!(
            text,
            "{name}: {}/{} trials in {}",
            shard.done,
            shard.trials,
            shard.directory.display()
        );
    }
    let aborted: usize = status.tasks.iter().map(|t| t.aborted.len()).sum();
    let _ = writeln!(
        text,
        "\n{} of {} trials committed, {} missing, {aborted} aborted",
        status.done,
        status.trials,
        status.trials - status.done
    );
    text
}
