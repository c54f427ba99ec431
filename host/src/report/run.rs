//! One run directory read for the report: its configuration and manifest, and each committed
//! journal once, in journal-name order, for its record, its setup and its rendering.

use super::archive::JournalArchive;
use super::journal_view::{self, TrialImages};
use super::{ReportError, run_letter};
use crate::experiment::manifest::Manifest;
use crate::experiment::records::{journal_lines, journal_paths};
use crate::experiment::run_dir::{RunDirectory, trial_name};
use crate::journal::JournalLine;
use crate::safe_name;
use crate::source::Source;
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
        let source = |name: &str| {
            Source::read(&path.join(name)).map_err(|e| unreadable(&path.join(name))(e.message))
        };
        let config = source("config.toml")?.text;
        let manifest_path = path.join("manifest.json");
        let manifest: Manifest = serde_json::from_str(&source("manifest.json")?.text)
            .map_err(|e| unreadable(&manifest_path)(e.to_string()))?;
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
            let (facts, record) = trial_of(&lines).map_err(unreadable(&journal))?;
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
                instruction: facts.0,
                scene: facts.1,
                key,
                top_down: images.top_down,
            });
            run.records.push(record);
        }
        Ok(run)
    }
}

/// The instruction and scene of a committed journal, and its record.
fn trial_of(lines: &[JournalLine]) -> Result<((String, String), TrialRecord), String> {
    let Some(JournalLine::Start {
        instruction, scene, ..
    }) = lines.first()
    else {
        return Err("the journal does not begin with a start line".to_string());
    };
    let Some(JournalLine::End { record, .. }) = lines.last() else {
        return Err("the journal does not end with an end line".to_string());
    };
    Ok(((instruction.clone(), scene.clone()), (**record).clone()))
}
