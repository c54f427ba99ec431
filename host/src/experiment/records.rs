//! The records of a run directory's committed trials, read from its journals (the one source of
//! truth): what `homie compare` scores and `homie export` turns into training data.

use super::merge::{MergeError, record_of};
use super::run_dir::RunDirectory;
use crate::journal::{self, JournalLine};
use homie_metrics::TrialRecord;
use std::path::{Path, PathBuf};

/// The record of every journal committed in the run directory `run`, in journal-name order
/// (task, then trial); an error names the journal that cannot be read, and a directory without
/// journals.
pub fn committed_records(run: &Path) -> Result<Vec<TrialRecord>, MergeError> {
    journal_paths(run)?
        .iter()
        .map(|path| record_of(path))
        .collect()
}

/// The paths of the journals committed in the run directory `run`, in journal-name order; an
/// error names a directory without journals.
pub fn journal_paths(run: &Path) -> Result<Vec<PathBuf>, MergeError> {
    let directory = RunDirectory::at(run);
    let names = directory.journal_names()?;
    if names.is_empty() {
        return Err(MergeError::Unreadable {
            path: directory.journals(),
            message: "no committed journals (is this a run directory?)".to_string(),
        });
    }
    Ok(names
        .iter()
        .map(|name| directory.journals().join(name))
        .collect())
}

/// Every line of the committed journal at `path`; an error names the file.
pub fn journal_lines(path: &Path) -> Result<Vec<JournalLine>, MergeError> {
    let unreadable = |message: String| MergeError::Unreadable {
        path: path.to_path_buf(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| unreadable(e.to_string()))?;
    journal::from_text(&text).map_err(|e| unreadable(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_directory_without_journals_is_named() {
        let dir = tempfile::tempdir().expect("tempdir");
        let error = committed_records(dir.path()).expect_err("no journals");
        let text = error.to_string();
        assert!(text.contains("no committed journals"), "{text}");
        assert!(text.contains("journals"), "{text}");
    }
}
