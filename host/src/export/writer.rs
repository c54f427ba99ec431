//! An output file (an export, a report) written whole: its bytes go to a temporary file beside
//! it, which is flushed and renamed into place only when everything is written.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Why an output file could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct WriteError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

/// The output being written.
pub(crate) struct Whole {
    path: PathBuf,
    temporary: PathBuf,
    file: BufWriter<File>,
}

/// An I/O error on `path` as a write error naming it.
pub(crate) fn failed(path: &Path) -> impl Fn(std::io::Error) -> WriteError + '_ {
    move |e| WriteError {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

impl Whole {
    /// Starts writing `path` (its folder is created when missing).
    pub(crate) fn create(path: &Path) -> Result<Whole, WriteError> {
        if let Some(folder) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(folder).map_err(failed(folder))?;
        }
        let mut name = path.file_name().unwrap_or_default().to_os_string();
        name.push(".partial");
        let temporary = path.with_file_name(name);
        let file = File::create(&temporary).map_err(failed(&temporary))?;
        Ok(Whole {
            path: path.to_path_buf(),
            temporary,
            file: BufWriter::new(file),
        })
    }

    /// Writes one value as a JSON line.
    pub(crate) fn line(&mut self, value: &impl serde::Serialize) -> Result<(), WriteError> {
        serde_json::to_writer(&mut self.file, value).map_err(|e| WriteError {
            path: self.temporary.clone(),
            message: e.to_string(),
        })?;
        self.file.write_all(b"\n").map_err(failed(&self.temporary))
    }

    /// Writes `bytes` as they are.
    pub(crate) fn bytes(&mut self, bytes: &[u8]) -> Result<(), WriteError> {
        self.file.write_all(bytes).map_err(failed(&self.temporary))
    }

    /// Flushes what was written and renames the file into place.
    pub(crate) fn finish(self) -> Result<(), WriteError> {
        let file = self
            .file
            .into_inner()
            .map_err(|e| failed(&self.temporary)(e.into_error()))?;
        file.sync_all().map_err(failed(&self.temporary))?;
        std::fs::rename(&self.temporary, &self.path).map_err(failed(&self.path))
    }
}
