//! Building guests: compiling a guest crate for `wasm32-unknown-unknown` and turning its core
//! module into a component (`homie plugins build-wasm` and the tests use this).

use std::path::{Path, PathBuf};
use std::process::Command;

/// Why a guest could not be built.
#[derive(Debug, thiserror::Error)]
pub enum GuestError {
    /// Cargo could not be run or failed.
    #[error("building the guest {crate_dir}: {message}")]
    Build {
        /// The guest crate.
        crate_dir: PathBuf,
        /// Cargo's complaint (or why it could not start).
        message: String,
    },
    /// The build produced no `.wasm` library.
    #[error(
        "building the guest {0} produced no .wasm library (is it a `cdylib` crate built for \
         wasm32-unknown-unknown?)"
    )]
    NoArtifact(PathBuf),
    /// The core module is not one with a component-type section (no `wit-bindgen` bindings).
    #[error("cannot componentize {path}: {message}")]
    Componentize {
        /// The core module.
        path: PathBuf,
        /// The encoder's message.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// Turns a core module built with `wit-bindgen` guest bindings (it carries a component-type
/// section) into a component; `path` only names it in errors.
pub fn componentize(module: &[u8], path: &Path) -> Result<Vec<u8>, GuestError> {
    fn error(path: &Path, e: impl std::fmt::Display) -> GuestError {
        GuestError::Componentize {
            path: path.to_path_buf(),
            message: format!("{e:#}"),
        }
    }
    let error = |e| error(path, e);
    wit_component::ComponentEncoder::default()
        .module(module)
        .map_err(error)?
        .validate(true)
        .encode()
        .map_err(error)
}

/// Builds the guest crate in `crate_dir` (`cargo build --release --target
/// wasm32-unknown-unknown`, with `extra` arguments, into `target_dir` when given) and returns
/// its core module's path. Cargo variables of an enclosing build are not passed on.
pub fn build(
    crate_dir: &Path,
    extra: &[&str],
    target_dir: Option<&Path>,
) -> Result<PathBuf, GuestError> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut command = Command::new(cargo);
    command
        .arg("build")
        .arg("--quiet")
        .arg("--message-format=json")
        .arg("--manifest-path")
        .arg(crate_dir.join("Cargo.toml"))
        .args(["--target", "wasm32-unknown-unknown", "--release"])
        .args(extra);
    if let Some(dir) = target_dir {
        command.arg("--target-dir").arg(dir);
    }
    for (key, _) in std::env::vars_os() {
        let key = key.to_string_lossy().into_owned();
        if (key.starts_with("CARGO_") && key != "CARGO_HOME")
            || key.starts_with("RUSTFLAGS")
            || key == "RUSTC_WORKSPACE_WRAPPER"
        {
            command.env_remove(&key);
        }
    }
    let failed = |message: String| GuestError::Build {
        crate_dir: crate_dir.to_path_buf(),
        message,
    };
    let output = command
        .output()
        .map_err(|e| failed(format!("cannot run cargo: {e}")))?;
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        let hint = if stderr.contains("wasm32-unknown-unknown") && stderr.contains("target") {
            " (install the target: `rustup target add wasm32-unknown-unknown`)"
        } else {
            ""
        };
        return Err(failed(format!(
            "cargo failed ({}){hint}:\n{stderr}{}",
            output.status,
            compiler_messages(&output.stdout)
        )));
    }
    wasm_artifact(&output.stdout).ok_or_else(|| GuestError::NoArtifact(crate_dir.to_path_buf()))
}

/// Builds and componentizes the guest in `crate_dir`, writing the component to `out` (default:
/// `<library name>.wasm` in the current directory); returns where it was written.
pub fn build_component(
    crate_dir: &Path,
    extra: &[&str],
    target_dir: Option<&Path>,
    out: Option<&Path>,
) -> Result<PathBuf, GuestError> {
    let module_path = build(crate_dir, extra, target_dir)?;
    let out = out.map_or_else(
        || {
            let stem = module_path
                .file_stem()
                .map_or_else(|| "plugin".into(), |s| s.to_string_lossy());
            PathBuf::from(format!("{stem}.wasm"))
        },
        Path::to_path_buf,
    );
    let module = std::fs::read(&module_path).map_err(|source| GuestError::Io {
        path: module_path.clone(),
        source,
    })?;
    let component = componentize(&module, &module_path)?;
    std::fs::write(&out, component).map_err(|source| GuestError::Io {
        path: out.clone(),
        source,
    })?;
    Ok(out)
}

/// The `.wasm` file of the last `compiler-artifact` message in cargo's JSON output.
fn wasm_artifact(stdout: &[u8]) -> Option<PathBuf> {
    String::from_utf8_lossy(stdout)
        .lines()
        .filter_map(|line| serde_json::from_str::<serde_json::Value>(line).ok())
        .filter(|message| message["reason"] == "compiler-artifact")
        .flat_map(|message| {
            message["filenames"]
                .as_array()
                .cloned()
                .unwrap_or_default()
                .into_iter()
                .filter_map(|f| f.as_str().map(PathBuf::from))
                .filter(|f| f.extension().is_some_and(|e| e == "wasm"))
                .collect::<Vec<_>>()
        })
        .last()
}

/// The rendered compiler diagnostics in cargo's JSON output.
fn compiler_messages(stdout: &[u8]) -> String {
    String::from_utf8_lossy(stdout)
        .lines()
        .filter_map(|line| serde_json::from_str::<serde_json::Value>(line).ok())
        .filter(|message| message["reason"] == "compiler-message")
        .filter_map(|message| message["message"]["rendered"].as_str().map(str::to_string))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_artifact_is_found_in_cargo_output() {
        let stdout = concat!(
            "{\"reason\":\"compiler-artifact\",\"filenames\":[\"/t/libdep.rlib\"]}\n",
            "not json\n",
            "{\"reason\":\"compiler-artifact\",\"filenames\":[\"/t/wasm32/release/guest.wasm\"]}\n",
            "{\"reason\":\"build-finished\",\"success\":true}\n",
        );
        assert_eq!(
            wasm_artifact(stdout.as_bytes()),
            Some(PathBuf::from("/t/wasm32/release/guest.wasm"))
        );
        assert_eq!(wasm_artifact(b"{\"reason\":\"build-finished\"}"), None);
    }

    #[test]
    fn bytes_that_are_no_module_are_refused_with_their_name() {
        let error = componentize(b"not a module", Path::new("junk.wasm")).expect_err("junk");
        assert!(error.to_string().contains("junk.wasm"), "{error}");
    }
}
