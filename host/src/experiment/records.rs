//! The records of a run directory's committed trials, read from its journals (the one source of
//! truth): what `homie compare` scores and `homie export` turns into training data.

use super::manifest::Manifest;
use super::merge::{MergeError, record_of};
use super::run_dir::RunDirectory;
use crate::journal::{self, JournalLine};
use crate::source::Source;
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

/// The run directory `run`'s `manifest.json` and `config.toml` (as written), each read as a
/// data file (a regular file of at most 16 MiB); an error names the file.
pub fn run_setup(run: &Path) -> Result<(Manifest, String), MergeError> {
    let read = |name: &str| {
        let path = run.join(name);
        Source::read(&path)
            .map(|source| source.text)
            .map_err(|e| MergeError::Unreadable {
                path,
                message: e.message,
            })
    };
    let manifest =
        serde_json::from_str(&read("manifest.json")?).map_err(|e| MergeError::Unreadable {
            path: run.join("manifest.json"),
            message: e.to_string(),
        })?;
    Ok((manifest, read("config.toml")?))
}

/// Whether the output `path` would lie in the `journals/` folder of the run directory `run`
/// (which holds journals only: an export or a report there would be read as one). Judged by
/// the nearest folder of `path` that exists, canonical.
pub fn inside_journals(run: &Path, path: &Path) -> bool {
    let Ok(journals) = run.join("journals").canonicalize() else {
        return false;
    };
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    absolute
        .ancestors()
        .find_map(|folder| folder.canonicalize().ok())
        .is_some_and(|folder| folder.starts_with(&journals))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outputs_in_the_journals_folder_are_recognised_however_deep() {
        let dir = tempfile::tempdir().expect("tempdir");
        std::fs::create_dir_all(dir.path().join("journals")).expect("journals");
        assert!(inside_journals(
            dir.path(),
            &dir.path().join("journals/x.jsonl")
        ));
        assert!(inside_journals(
            dir.path(),
            &dir.path().join("journals/new/deeper/x")
        ));
        assert!(!inside_journals(
            dir.path(),
            &dir.path().join("report.html")
        ));
        assert!(!inside_journals(
            dir.path(),
            &dir.path().join("journalsx/a")
        ));
    }

    #[test]
    fn a_directory_without_journals_is_named() {
        let dir = tempfile::tempdir().expect("tempdir");
        let error = committed_records(dir.path()).expect_err("no journals");
        let text = error.to_string();
        assert!(text.contains("no committed journals"), "{text}");
        assert!(text.contains("journals"), "{text}");
    }
}
