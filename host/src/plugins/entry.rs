//! A plugin entry as written: a configuration's `[plugins.NAME]` table or a manifest's `[load]`
//! table. It is one of four shapes, each with exactly its own fields: a transport (`kind =
//! "process"`, `"native"` or `"wasm"`, a tagged enum) or a reference to the plugin's own
//! `plugin.toml` (`manifest = …`, which only the limits may accompany). [`resolve`] checks the
//! values and resolves the paths into a [`PluginSpec`]; every error names the file, the line and
//! the field (`plugins.NAME.path`).

use super::manifest;
use super::process::Framing;
use super::spec::{PluginSpec, Transport};
use crate::source::{Source, SourceError};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;
use toml::Spanned;

/// A plugin entry's table as written, each value with its position.
pub type PluginTable = Spanned<BTreeMap<String, Spanned<toml::Value>>>;

/// An entry naming its transport.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
enum KindEntry {
    /// A child process speaking the `homie-plugin` protocol.
    Process {
        /// Program to run: a name looked up on PATH, or a path relative to the entry's file.
        command: String,
        /// Its arguments; the process runs in the entry's file's directory.
        #[serde(default)]
        args: Vec<String>,
        /// Message framing: `lines` (default) or `length`.
        #[serde(default)]
        framing: Framing,
        /// Deadline of each call, s.
        timeout_seconds: Option<f64>,
        /// Deadline of the start-up handshake, s (default 10).
        startup_seconds: Option<f64>,
    },
    /// A dynamic library behind the C ABI.
    Native {
        /// The library, relative to the entry's file.
        path: String,
        /// The sha256 (64 hex digits) the file must have.
        sha256: Option<String>,
        /// Deadline of each call, s.
        timeout_seconds: Option<f64>,
    },
    /// A WebAssembly component.
    Wasm {
        /// The component, relative to the entry's file.
        path: String,
        /// The sha256 (64 hex digits) the file must have.
        sha256: Option<String>,
        /// Deadline of each call, s (default 1).
        timeout_seconds: Option<f64>,
        /// Fuel (roughly, WebAssembly instructions) one call may use.
        fuel: Option<u64>,
        /// Largest linear memory, MiB (default 256, at most 1024).
        memory_mib: Option<u64>,
    },
}

/// An entry pointing at the plugin's own manifest, with limits overriding the manifest's.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ManifestEntry {
    /// The plugin's `plugin.toml`, relative to the entry's file.
    manifest: String,
    /// Deadline of each call, s.
    timeout_seconds: Option<f64>,
    /// Deadline of the start-up handshake, s (process).
    startup_seconds: Option<f64>,
    /// Fuel per call (wasm).
    fuel: Option<u64>,
    /// Largest linear memory, MiB (wasm).
    memory_mib: Option<u64>,
}

/// The checked limits every shape may carry.
#[derive(Debug, Clone, Copy, Default)]
struct Limits {
    timeout: Option<Duration>,
    startup: Option<Duration>,
    fuel: Option<u64>,
    memory_bytes: Option<usize>,
}

/// One entry being resolved: where it is written, for its errors.
struct Located<'a> {
    source: &'a Source,
    table: &'a PluginTable,
    field: &'a str,
}

impl Located<'_> {
    /// An error about `key` of the entry: at the key's line when it is written, else at the
    /// entry's.
    fn error(&self, key: &str, message: impl Into<String>) -> SourceError {
        let span = self
            .table
            .get_ref()
            .get(key)
            .map_or_else(|| self.table.span(), Spanned::span);
        self.source
            .error_at(span, &format!("{}.{key}", self.field), message)
    }

    /// The entry as one of its shapes.
    fn decode<T: for<'de> Deserialize<'de>>(&self) -> Result<T, SourceError> {
        let table: toml::Table = self
            .table
            .get_ref()
            .iter()
            .map(|(key, value)| (key.clone(), value.get_ref().clone()))
            .collect();
        T::deserialize(toml::Value::Table(table)).map_err(|error| {
            let message = error.message().trim().to_string();
            let key = if message.starts_with("unknown variant") {
                "kind".to_string()
            } else {
                crate::source::backticked(&message).unwrap_or_default()
            };
            self.error(&key, message)
        })
    }

    /// A number of seconds in (0, 3600].
    fn seconds(&self, key: &str, value: Option<f64>) -> Result<Option<Duration>, SourceError> {
        match value {
            None => Ok(None),
            Some(v) if v.is_finite() && v > 0.0 && v <= 3600.0 => {
                Ok(Some(Duration::from_secs_f64(v)))
            }
            Some(_) => Err(self.error(key, "must be a number of seconds in (0, 3600]")),
        }
    }

    /// The limits, checked.
    fn limits(
        &self,
        timeout_seconds: Option<f64>,
        startup_seconds: Option<f64>,
        fuel: Option<u64>,
        memory_mib: Option<u64>,
    ) -> Result<Limits, SourceError> {
        if fuel == Some(0) {
            return Err(self.error("fuel", "must be positive"));
        }
        if memory_mib.is_some_and(|mib| !(1..=1024).contains(&mib)) {
            return Err(self.error("memory_mib", "must be between 1 and 1024"));
        }
        Ok(Limits {
            timeout: self.seconds("timeout_seconds", timeout_seconds)?,
            startup: self.seconds("startup_seconds", startup_seconds)?,
            fuel,
            memory_bytes: memory_mib.map(|mib| (mib as usize) << 20),
        })
    }

    /// A file path, relative to `base`.
    fn path(&self, path: &str, base: &Path) -> Result<PathBuf, SourceError> {
        if path.trim().is_empty() {
            return Err(self.error("path", "must name a file, relative to this file"));
        }
        Ok(base.join(path))
    }

    /// A pinned sha256, in lower case.
    fn sha256(&self, sha256: Option<&str>) -> Result<Option<String>, SourceError> {
        match sha256.map(str::trim) {
            Some(hash) if !(hash.len() == 64 && hash.chars().all(|c| c.is_ascii_hexdigit())) => {
                Err(self.error("sha256", "must be 64 hexadecimal digits"))
            }
            hash => Ok(hash.map(str::to_ascii_lowercase)),
        }
    }
}

/// Resolves plugin `name`'s entry `table` of `source` into a [`PluginSpec`]: checks that the
/// fields fit the transport and resolves paths against `base`. `field` is the entry's dotted
/// name in `source` (`plugins.NAME`, or `load` in a manifest); `allow_manifest` is false inside
/// a manifest (manifests do not chain).
pub fn resolve(
    source: &Source,
    name: &str,
    table: &PluginTable,
    field: &str,
    base: &Path,
    allow_manifest: bool,
) -> Result<PluginSpec, SourceError> {
    let at = Located {
        source,
        table,
        field,
    };
    let keys = table.get_ref();
    if keys.contains_key("manifest") {
        if !allow_manifest {
            return Err(at.error(
                "manifest",
                "a manifest's [load] table cannot name another manifest",
            ));
        }
        return from_manifest(&at, name, at.decode()?, base);
    }
    if !keys.contains_key("kind") {
        return Err(at.error(
            "kind",
            "a plugin needs `kind` (process, native or wasm) or `manifest`",
        ));
    }
    let (transport, limits) = transport(&at, at.decode()?, base)?;
    Ok(PluginSpec {
        name: name.to_string(),
        transport,
        timeout: limits.timeout,
        manifest: None,
    })
}

/// The transport an entry names, and its limits.
fn transport(
    at: &Located<'_>,
    entry: KindEntry,
    base: &Path,
) -> Result<(Transport, Limits), SourceError> {
    Ok(match entry {
        KindEntry::Process {
            command,
            args,
            framing,
            timeout_seconds,
            startup_seconds,
        } => {
            if command.trim().is_empty() {
                return Err(at.error("command", "must name a program"));
            }
            let limits = at.limits(timeout_seconds, startup_seconds, None, None)?;
            let command = if command.contains('/') {
                base.join(&command)
            } else {
                PathBuf::from(command)
            };
            let transport = Transport::Process {
                command,
                args,
                directory: base.to_path_buf(),
                framing,
                startup_timeout: limits.startup.unwrap_or(Duration::from_secs(10)),
            };
            (transport, limits)
        }
        KindEntry::Native {
            path,
            sha256,
            timeout_seconds,
        } => {
            let transport = Transport::Native {
                path: at.path(&path, base)?,
                sha256: at.sha256(sha256.as_deref())?,
            };
            (transport, at.limits(timeout_seconds, None, None, None)?)
        }
        KindEntry::Wasm {
            path,
            sha256,
            timeout_seconds,
            fuel,
            memory_mib,
        } => {
            let limits = at.limits(timeout_seconds, None, fuel, memory_mib)?;
            let transport = Transport::Wasm {
                path: at.path(&path, base)?,
                sha256: at.sha256(sha256.as_deref())?,
                fuel: limits.fuel,
                memory_bytes: limits.memory_bytes,
            };
            (transport, limits)
        }
    })
}

/// The spec a plugin's own manifest gives, with the entry's limits overriding its own.
fn from_manifest(
    at: &Located<'_>,
    name: &str,
    entry: ManifestEntry,
    base: &Path,
) -> Result<PluginSpec, SourceError> {
    let limits = at.limits(
        entry.timeout_seconds,
        entry.startup_seconds,
        entry.fuel,
        entry.memory_mib,
    )?;
    let mut spec = manifest::load(&base.join(&entry.manifest), Some(name))?;
    spec.timeout = limits.timeout.or(spec.timeout);
    match &mut spec.transport {
        Transport::Process {
            startup_timeout, ..
        } => *startup_timeout = limits.startup.unwrap_or(*startup_timeout),
        Transport::Wasm {
            fuel, memory_bytes, ..
        } => {
            *fuel = limits.fuel.or(*fuel);
            *memory_bytes = limits.memory_bytes.or(*memory_bytes);
        }
        Transport::Native { .. } => {}
    }
    Ok(spec)
}
