//! The records of a run directory's committed trials, read from its journals (the one source of
//! truth): what `homie compare` and `homie report` score.

use super::merge::{MergeError, record_of};
use super::run_dir::RunDirectory;
use homie_metrics::TrialRecord;
use std::path::Path;

/// The record of every journal committed in the run directory `run`, in journal-name order
/// (task, then trial); an error names the journal that cannot be read, and a directory without
/// journals.
pub fn committed_records(run: &Path) -> Result<Vec<TrialRecord>, MergeError> {
    let directory = RunDirectory::at(run);
    let names = directory.journal_names()?;
    if names.is_empty() {
        return Err(MergeError::Unreadable {
            path: directory.journals(),
            message: "no committed journals (is this a run directory?)".to_string(),
        });
    }
    names
        .iter()
        .map(|name| record_of(&directory.journals().join(name)))
        .collect()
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
