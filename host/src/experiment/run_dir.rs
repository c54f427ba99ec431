//! The run directory: its layout, and every write into it.
//!
//! ```text
//! <run>/config.toml                 the configuration as resolved (defaults filled in)
//! <run>/manifest.json               host version, planner, skills, plugins with their sha256, seeds
//! <run>/journals/<task>-<n>.jsonl   one journal per trial (n counts from 1)
//! <run>/images/<task>-<n>/          the trial's pictures (top-down.png, round-NN-<view>.png)
//! <run>/trials.json                 the scored record of every trial
//! <run>/metrics.json                the metrics report
//! <run>/timings.json                wall-clock and physics figures (not in the journals)
//! ```
//!
//! A skill benchmark's run (`homie skills bench`) has the same `config.toml`, then:
//!
//! ```text
//! <run>/episodes.json               the episode set (versioned, from the seed)
//! <run>/journals/<episode>.json     one journal per episode (`go_to-0001.json`, …)
//! <run>/skills.json                 the benchmark's report
//! ```
//!
//! Every file is written whole: into a temporary file beside it (`<name>.tmp`), flushed to disk,
//! renamed into place, and the directory flushed, so after a crash a file is either complete or
//! absent. A trial is committed by [`RunDirectory::commit_trial`]: its pictures first, its
//! journal last, so a trial whose journal is there is wholly there.

use crate::journal::{self, JournalError};
use crate::trial::TrialOutput;
use serde::Serialize;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Why the run directory could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    /// A file or folder could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A file's contents could not be encoded.
    #[error("cannot encode {}: {message}", path.display())]
    Encode {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
}

/// The suffix of the temporary files a write goes through.
pub const TEMPORARY_SUFFIX: &str = ".tmp";

/// A run directory, created and ready for writing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunDirectory {
    root: PathBuf,
}

impl RunDirectory {
    /// Creates `root` and its `journals/` folder (both may exist already).
    pub fn create(root: &Path) -> Result<RunDirectory, RunDirError> {
        let directory = RunDirectory {
            root: root.to_path_buf(),
        };
        let journals = directory.journals();
        std::fs::create_dir_all(&journals).map_err(io_error(&journals))?;
        Ok(directory)
    }

    /// The directory itself.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The folder of the journals.
    pub fn journals(&self) -> PathBuf {
        self.root.join("journals")
    }

    /// The journal of trial `trial` (counted from 0) of `task`.
    pub fn journal_path(&self, task: &str, trial: u32) -> PathBuf {
        self.journals().join(format!("{task}-{}.jsonl", trial + 1))
    }

    /// The folder of the pictures of trial `trial` (counted from 0) of `task`.
    pub fn images_path(&self, task: &str, trial: u32) -> PathBuf {
        self.root
            .join("images")
            .join(format!("{task}-{}", trial + 1))
    }

    /// Writes the resolved configuration, `config.toml`.
    pub fn write_config(&self, text: &str) -> Result<(), RunDirError> {
        write_whole(&self.root.join("config.toml"), text.as_bytes())
    }

    /// Writes `name` (`manifest.json`, `trials.json`, `metrics.json`, `timings.json`) as pretty
    /// JSON.
    pub fn write_json<T: Serialize>(&self, name: &str, value: &T) -> Result<(), RunDirError> {
        let path = self.root.join(name);
        let mut bytes = serde_json::to_vec_pretty(value).map_err(|e| RunDirError::Encode {
            path: path.clone(),
            message: e.to_string(),
        })?;
        bytes.push(b'\n');
        write_whole(&path, &bytes)
    }

    /// Commits the journal of skill-benchmark episode `id` (a generated, path-safe name) as
    /// `journals/<id>.json`.
    pub fn commit_episode<T: Serialize>(&self, id: &str, journal: &T) -> Result<(), RunDirError> {
        let name = format!("journals/{id}.json");
        self.write_json(&name, journal)
    }

    /// Commits one finished trial of `task`: its pictures, then its journal.
    pub fn commit_trial(
        &self,
        task: &str,
        trial: u32,
        output: &TrialOutput,
    ) -> Result<(), RunDirError> {
        let path = self.journal_path(task, trial);
        let bytes =
            journal::to_bytes(&output.journal).map_err(|e: JournalError| RunDirError::Encode {
                path: path.clone(),
                message: e.to_string(),
            })?;
        if !output.pictures.is_empty() {
            let folder = self.images_path(task, trial);
            std::fs::create_dir_all(&folder).map_err(io_error(&folder))?;
            for picture in &output.pictures {
                write_whole(&folder.join(&picture.name), &picture.png)?;
            }
        }
        write_whole(&path, &bytes)
    }
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> RunDirError + '_ {
    move |source| RunDirError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes a file whole: a temporary file beside it, flushed, renamed into place, the folder
/// flushed.
fn write_whole(path: &Path, bytes: &[u8]) -> Result<(), RunDirError> {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(TEMPORARY_SUFFIX);
    let temporary = path.with_file_name(name);
    let mut file = File::create(&temporary).map_err(io_error(&temporary))?;
    file.write_all(bytes).map_err(io_error(&temporary))?;
    file.sync_all().map_err(io_error(&temporary))?;
    drop(file);
    std::fs::rename(&temporary, path).map_err(io_error(path))?;
    let folder = path.parent().unwrap_or_else(|| Path::new("."));
    File::open(folder)
        .and_then(|dir| dir.sync_all())
        .map_err(io_error(folder))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_are_written_whole_and_leave_no_temporary_behind() {
        let dir = tempfile::tempdir().expect("tempdir");
        let run = RunDirectory::create(&dir.path().join("run")).expect("creates");
        run.write_config("a = 1\n").expect("writes");
        run.write_json("metrics.json", &serde_json::json!({"sr": 1.0}))
            .expect("writes");
        assert_eq!(
            std::fs::read_to_string(run.root().join("metrics.json")).expect("reads"),
            "{\n  \"sr\": 1.0\n}\n"
        );
        let mut names: Vec<String> = std::fs::read_dir(run.root())
            .expect("lists")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["config.toml", "journals", "metrics.json"]);
        assert_eq!(
            run.journal_path("t001", 0),
            dir.path().join("run/journals/t001-1.jsonl")
        );
    }

    #[test]
    fn an_unwritable_place_is_named() {
        let dir = tempfile::tempdir().expect("tempdir");
        std::fs::write(dir.path().join("file"), "x").expect("writes");
        let err = RunDirectory::create(&dir.path().join("file/run")).expect_err("not a folder");
        assert!(err.to_string().contains("file/run/journals"), "{err}");
    }
}
