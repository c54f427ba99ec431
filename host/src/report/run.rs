//! One run directory read for the report: its configuration and manifest, and each committed
//! journal once, in journal-name order, for its record, its setup and its rendering.

use super::archive::JournalArchive;
use super::journal_view::{self, TrialImages};
use super::{ReportError, run_letter};
use crate::experiment::manifest::Manifest;
use crate::experiment::records::{journal_lines, journal_paths, run_setup};
use crate::experiment::run_dir::{RunDirectory, trial_name};
use crate::journal;
use crate::safe_name;
use homie_metrics::TrialRecord;
use minijinja::Environment;
use std::path::{Path, PathBuf};

/// What the report shows of one trial beside its record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct TrialFacts {
    /// The instruction.
    pub(crate) instruction: String,
    /// The scene's name.
    pub(crate) scene: String,
    /// The key of its journal rendering (`<run index>/<task>-<n>`).
    pub(crate) key: String,
    /// The link to its top-down picture, when the run rendered one.
    pub(crate) top_down: Option<String>,
}

/// A run directory as the report reads it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RunData {
    /// The directory, canonical.
    pub(crate) path: PathBuf,
    /// `config.toml` as written.
    pub(crate) config: String,
    /// `manifest.json`.
    pub(crate) manifest: Manifest,
    /// Every committed trial's record, in journal-name order.
    pub(crate) records: Vec<TrialRecord>,
    /// The same trials' facts, in the same order.
    pub(crate) trials: Vec<TrialFacts>,
}

/// A file of the run that cannot be read, named.
fn unreadable(path: &Path) -> impl Fn(String) -> ReportError + '_ {
    move |message| ReportError::Unreadable {
        path: path.to_path_buf(),
        message,
    }
}

impl RunData {
    /// Reads the run directory `path`, the `index`-th of the report written into the folder
    /// `report_dir` (canonical), adding each journal's rendering to `archive`.
    pub(crate) fn read(
        path: &Path,
        index: usize,
        report_dir: &Path,
        env: &Environment<'_>,
        archive: &mut JournalArchive,
    ) -> Result<RunData, ReportError> {
        let path = path
            .canonicalize()
            .map_err(|e| unreadable(path)(e.to_string()))?;
        let directory = RunDirectory::at(&path);
        let (manifest, config) = run_setup(&path)?;
        let label = run_letter(index);
        let mut run = RunData {
            path: path.clone(),
            config,
            manifest,
            records: Vec::new(),
            trials: Vec::new(),
        };
        for journal in journal_paths(&path)? {
            let lines = journal_lines(&journal)?;
            let ends = journal::ends(&lines).map_err(|e| unreadable(&journal)(e.to_string()))?;
            let record = ends.record.clone();
            let name = trial_name(&record.task_id, record.trial);
            let images = if safe_name::is_safe(&record.task_id) {
                let folder = directory.images_path(&record.task_id, record.trial);
                TrialImages::in_folder(&folder, report_dir)
            } else {
                // A journal from elsewhere may name any path: its pictures are not looked for.
                TrialImages::default()
            };
            let html = journal_view::render(env, &lines, &record, &label, &images)?;
            let key = format!("{index}/{name}");
            archive.add(&key, &html);
            run.trials.push(TrialFacts {
                instruction: ends.instruction.to_string(),
                scene: ends.scene.to_string(),
                key,
                top_down: images.top_down,
            });
            run.records.push(record);
        }
        Ok(run)
    }
}
