//! An export's output file, written whole: JSON lines go to a temporary file beside it, which
//! is flushed and renamed into place only when every line is written.

use super::ExportError;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The output being written.
pub(crate) struct Whole {
    path: PathBuf,
    temporary: PathBuf,
    file: BufWriter<File>,
}

fn failed(path: &Path) -> impl Fn(std::io::Error) -> ExportError + '_ {
    move |e| ExportError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

impl Whole {
    /// Starts writing `path` (its folder is created when missing).
    pub(crate) fn create(path: &Path) -> Result<Whole, ExportError> {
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
    pub(crate) fn line(&mut self, value: &serde_json::Value) -> Result<(), ExportError> {
        serde_json::to_writer(&mut self.file, value).map_err(|e| ExportError::Write {
            path: self.temporary.clone(),
            message: e.to_string(),
        })?;
        self.file.write_all(b"\n").map_err(failed(&self.temporary))
    }

    /// Flushes the lines and renames the file into place.
    pub(crate) fn finish(self) -> Result<(), ExportError> {
        let file = self
            .file
            .into_inner()
            .map_err(|e| failed(&self.temporary)(e.into_error()))?;
        file.sync_all().map_err(failed(&self.temporary))?;
        std::fs::rename(&self.temporary, &self.path).map_err(failed(&self.path))
    }
}
