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
//! <run>/.lock                       the running run's pid, under its advisory lock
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
//! journal last, so a trial whose journal is there is wholly there. A resumed run removes the
//! temporary files a killed one left and the pictures of trials whose journal never came.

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
    /// Another run holds the directory.
    #[error(
        "{} is in use by another homie run{}; wait for it to finish or choose another \
         directory with --out",
        path.display(),
        pid.map_or(String::new(), |pid| format!(" (pid {pid})"))
    )]
    Busy {
        /// The run directory.
        path: PathBuf,
        /// The other run's process id, when its lock file says.
        pid: Option<u32>,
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

/// The file a run locks while it writes into its directory (`<run>/.lock`, holding its pid).
/// The lock is the operating system's advisory lock on the open file, so it ends with the
/// process however that ends; the file stays (removing it would let two runs lock two files).
pub const LOCK_FILE: &str = ".lock";

/// The result files of a run beside its journals and pictures.
const RESULT_FILES: [&str; 5] = [
    "config.toml",
    "manifest.json",
    "trials.json",
    "metrics.json",
    "timings.json",
];

/// The name of trial `trial` (counted from 0) of `task` in a run directory: `<task>-<n>`, n
/// from 1 (its picture folder's name).
pub fn trial_name(task: &str, trial: u32) -> String {
    format!("{task}-{}", trial + 1)
}

/// The file name of the journal of trial `trial` (counted from 0) of `task`: `<task>-<n>.jsonl`.
pub fn journal_name(task: &str, trial: u32) -> String {
    format!("{}.jsonl", trial_name(task, trial))
}

/// A run's hold on its directory: while it lives, no other run can write there.
#[derive(Debug)]
pub struct RunLock {
    _file: File,
}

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

    /// The run directory at `root`, for reading: nothing is created.
    pub fn at(root: &Path) -> RunDirectory {
        RunDirectory {
            root: root.to_path_buf(),
        }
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
        self.journals().join(journal_name(task, trial))
    }

    /// The folder of the pictures of trial `trial` (counted from 0) of `task`.
    pub fn images_path(&self, task: &str, trial: u32) -> PathBuf {
        self.root.join("images").join(trial_name(task, trial))
    }

    /// Takes the directory's lock, or says which process holds it
    /// ([`RunDirError::Busy`]).
    pub fn lock(&self) -> Result<RunLock, RunDirError> {
        let path = self.root.join(LOCK_FILE);
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(io_error(&path))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let pid = std::fs::read_to_string(&path)
                    .ok()
                    .and_then(|text| text.trim().parse().ok());
                return Err(RunDirError::Busy {
                    path: self.root.clone(),
                    pid,
                });
            }
            Err(std::fs::TryLockError::Error(source)) => {
                return Err(RunDirError::Io { path, source });
            }
        }
        file.set_len(0)
            .and_then(|()| writeln!(file, "{}", std::process::id()))
            .and_then(|()| file.sync_all())
            .map_err(io_error(&path))?;
        Ok(RunLock { _file: file })
    }

    /// Removes the temporary files a killed run left (`*.tmp` in the directory, its journals
    /// and its picture folders); returns how many.
    pub fn remove_temporaries(&self) -> Result<usize, RunDirError> {
        let mut folders = vec![self.root.clone(), self.journals()];
        folders.extend(self.picture_folders()?);
        let mut removed = 0;
        for folder in folders {
            for path in entries(&folder)? {
                let temporary = path
                    .file_name()
                    .is_some_and(|n| n.to_string_lossy().ends_with(TEMPORARY_SUFFIX));
                if temporary && path.is_file() {
                    std::fs::remove_file(&path).map_err(io_error(&path))?;
                    removed += 1;
                }
            }
        }
        Ok(removed)
    }

    /// The names of the committed journals (`<task>-<n>.jsonl`).
    pub fn journal_names(&self) -> Result<Vec<String>, RunDirError> {
        let mut names: Vec<String> = entries(&self.journals())?
            .iter()
            .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
            .filter(|n| n.ends_with(".jsonl"))
            .collect();
        names.sort();
        Ok(names)
    }

    /// The text of `name` in the directory, `None` when it is absent.
    pub fn read_text(&self, name: &str) -> Result<Option<String>, RunDirError> {
        let path = self.root.join(name);
        match std::fs::read_to_string(&path) {
            Ok(text) => Ok(Some(text)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(source) => Err(RunDirError::Io { path, source }),
        }
    }

    /// Removes what a trial committed or half committed: its journal, then its pictures.
    pub fn remove_trial(&self, task: &str, trial: u32) -> Result<(), RunDirError> {
        remove_if_present(&self.journal_path(task, trial))?;
        remove_if_present(&self.images_path(task, trial))
    }

    /// Removes every result of an earlier run: journals, pictures and result files (the lock
    /// and anything else the directory holds stay).
    pub fn remove_results(&self) -> Result<(), RunDirError> {
        for path in entries(&self.journals())? {
            remove_if_present(&path)?;
        }
        remove_if_present(&self.root.join("images"))?;
        for name in RESULT_FILES {
            remove_if_present(&self.root.join(name))?;
        }
        Ok(())
    }

    /// The folders under `images/`.
    fn picture_folders(&self) -> Result<Vec<PathBuf>, RunDirError> {
        Ok(entries(&self.root.join("images"))?
            .into_iter()
            .filter(|p| p.is_dir())
            .collect())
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

impl RunDirectory {
    /// Brings in a trial of `task` committed in another run directory: its pictures (the files
    /// of the folder `pictures`, if it exists), then its journal `journal`. Each file is hard
    /// linked (committed files are never written again, so the two directories may share
    /// them), or copied where the two are on different file systems. Nothing is synced: call
    /// [`RunDirectory::sync_tree`] once every trial is in.
    pub fn link_trial(
        &self,
        task: &str,
        trial: u32,
        journal: &Path,
        pictures: &Path,
    ) -> Result<(), RunDirError> {
        let files = entries(pictures)?;
        if !files.is_empty() {
            let folder = self.images_path(task, trial);
            create_folder(&folder)?;
            for file in &files {
                link_or_copy(file, &folder.join(file.file_name().unwrap_or_default()))?;
            }
        }
        link_or_copy(journal, &self.journal_path(task, trial))
    }

    /// Flushes to disk everything [`RunDirectory::link_trial`] brought in: on Linux with one
    /// `syncfs` of the file system holding the directory, elsewhere folder by folder (the
    /// journals', the pictures' and the directory itself).
    pub fn sync_tree(&self) -> Result<(), RunDirError> {
        #[cfg(target_os = "linux")]
        {
            let root = File::open(&self.root).map_err(io_error(&self.root))?;
            rustix::fs::syncfs(&root).map_err(|e| RunDirError::Io {
                path: self.root.clone(),
                source: e.into(),
            })
        }
        #[cfg(not(target_os = "linux"))]
        {
            let mut folders = self.picture_folders()?;
            folders.extend([self.root.join("images"), self.journals(), self.root.clone()]);
            for folder in folders.iter().filter(|f| f.is_dir()) {
                File::open(folder)
                    .and_then(|dir| dir.sync_all())
                    .map_err(io_error(folder))?;
            }
            Ok(())
        }
    }
}

/// Creates `folder` (and its parents, when they are missing too); one that exists is fine.
fn create_folder(folder: &Path) -> Result<(), RunDirError> {
    match std::fs::create_dir(folder) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            std::fs::create_dir_all(folder).map_err(io_error(folder))
        }
        Err(e) if e.kind() != std::io::ErrorKind::AlreadyExists => Err(RunDirError::Io {
            path: folder.to_path_buf(),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// Hard links `from` as `to` (replacing a `to` already there), or copies it (synced) where a
/// link cannot be made.
fn link_or_copy(from: &Path, to: &Path) -> Result<(), RunDirError> {
    match std::fs::hard_link(from, to) {
        Ok(()) => return Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            remove_if_present(to)?;
            if std::fs::hard_link(from, to).is_ok() {
                return Ok(());
            }
        }
        Err(_) => {}
    }
    std::fs::copy(from, to).map_err(io_error(to))?;
    File::open(to)
        .and_then(|file| file.sync_all())
        .map_err(io_error(to))
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> RunDirError + '_ {
    move |source| RunDirError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The entries of a folder (none when it is absent).
fn entries(folder: &Path) -> Result<Vec<PathBuf>, RunDirError> {
    match std::fs::read_dir(folder) {
        Ok(listing) => listing
            .map(|entry| entry.map(|e| e.path()).map_err(io_error(folder)))
            .collect(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Vec::new()),
        Err(source) => Err(RunDirError::Io {
            path: folder.to_path_buf(),
            source,
        }),
    }
}

/// Removes a file or a folder with its contents, if it is there.
fn remove_if_present(path: &Path) -> Result<(), RunDirError> {
    let removed = if path.is_dir() {
        std::fs::remove_dir_all(path)
    } else {
        std::fs::remove_file(path)
    };
    match removed {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(RunDirError::Io {
            path: path.to_path_buf(),
            source: e,
        }),
        _ => Ok(()),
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
    fn a_locked_directory_names_the_process_holding_it_until_it_lets_go() {
        let dir = tempfile::tempdir().expect("tempdir");
        let run = RunDirectory::create(dir.path()).expect("creates");
        let held = run.lock().expect("locks");
        match run.lock() {
            Err(RunDirError::Busy { pid, .. }) => assert_eq!(pid, Some(std::process::id())),
            other => panic!("{other:?}"),
        }
        drop(held);
        run.lock().expect("locks again once let go");
    }

    #[test]
    fn temporaries_are_removed_and_results_cleared_but_nothing_else() {
        let dir = tempfile::tempdir().expect("tempdir");
        let run = RunDirectory::create(dir.path()).expect("creates");
        let pictures = run.images_path("t001", 0);
        std::fs::create_dir_all(&pictures).expect("mkdir");
        for path in [
            run.root().join("metrics.json.tmp"),
            run.journals().join("t001-1.jsonl.tmp"),
            pictures.join("top-down.png.tmp"),
        ] {
            std::fs::write(path, "half").expect("writes");
        }
        std::fs::write(run.journal_path("t001", 1), "{}").expect("writes");
        std::fs::write(run.root().join("notes.txt"), "mine").expect("writes");
        assert_eq!(run.remove_temporaries().expect("removes"), 3);
        assert_eq!(run.journal_names().expect("lists"), ["t001-2.jsonl"]);
        run.remove_results().expect("clears");
        assert!(run.journal_names().expect("lists").is_empty());
        assert!(!run.root().join("images").exists());
        assert!(run.root().join("notes.txt").is_file());
    }

    #[test]
    fn an_unwritable_place_is_named() {
        let dir = tempfile::tempdir().expect("tempdir");
        std::fs::write(dir.path().join("file"), "x").expect("writes");
        let err = RunDirectory::create(&dir.path().join("file/run")).expect_err("not a folder");
        assert!(err.to_string().contains("file/run/journals"), "{err}");
    }
}
