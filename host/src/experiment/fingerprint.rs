//! A run's fingerprint: everything that decides the bytes of its journals. Two runs with the same
//! fingerprint give the same journals trial for trial, so a run directory may be resumed by any
//! run of the same fingerprint and by no other.
//!
//! It holds the host version, the sha256 of the resolved configuration (less the fields that
//! change no journal: `experiment.output`, where the run goes, and `experiment.workers` and
//! `experiment.oversubscribe`, how many trials run at once), the sha256 of every task and scene file, and the sha256 of every file of
//! every plugin from outside the host. It is kept in `manifest.json`.

use super::Experiment;
use crate::plugins::file_sha256;
use crate::plugins::spec::FileHash;
use homie_plugin_api::digest::sha256_hex;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The configuration fields left out of the fingerprint: they change no trial's bytes.
pub const UNFINGERPRINTED_FIELDS: [(&str, &str); 3] = [
    ("experiment", "output"),
    ("experiment", "workers"),
    ("experiment", "oversubscribe"),
];

/// What decides a run's journals (see the [module documentation](self)).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunFingerprint {
    /// The sha256 of everything below: equal digests, equal fingerprints.
    pub sha256: String,
    /// The host's version.
    pub host_version: String,
    /// The sha256 of the resolved configuration, less [`UNFINGERPRINTED_FIELDS`].
    pub config_sha256: String,
    /// Every task and scene file, in path order.
    pub files: Vec<FileHash>,
    /// Every plugin from outside the host the run uses, by configuration name: its files.
    pub plugins: BTreeMap<String, Vec<FileHash>>,
}

impl RunFingerprint {
    /// The fingerprint of `experiment`, whose resolved configuration is `config` (TOML). Files
    /// are named relative to the configuration file's folder where they lie under it, so the
    /// same setup run from another working directory has the same fingerprint.
    pub fn of(experiment: &Experiment, config: &str) -> RunFingerprint {
        let base = experiment
            .config
            .path()
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let base = base.canonicalize().unwrap_or_else(|_| base.to_path_buf());
        let paths: BTreeMap<String, PathBuf> = experiment
            .tasks
            .iter()
            .flat_map(|t| [t.file.clone(), t.scene.file.clone()])
            .map(|p| (relative_name(&base, &p), p))
            .collect();
        let files = paths
            .into_iter()
            .map(|(path, file)| FileHash {
                sha256: file_sha256(&file).ok(),
                path,
            })
            .collect();
        let plugins = experiment
            .used_plugins()
            .into_iter()
            .map(|p| {
                let files = p
                    .files
                    .into_iter()
                    .map(|f| FileHash {
                        path: relative_name(&base, Path::new(&f.path)),
                        sha256: f.sha256,
                    })
                    .collect();
                (p.name, files)
            })
            .collect();
        let mut fingerprint = RunFingerprint {
            sha256: String::new(),
            host_version: env!("CARGO_PKG_VERSION").to_string(),
            config_sha256: sha256_hex([fingerprinted_config(config).as_bytes()]),
            files,
            plugins,
        };
        fingerprint.sha256 = fingerprint.digest();
        fingerprint
    }

    /// The sha256 over every field but [`RunFingerprint::sha256`].
    fn digest(&self) -> String {
        let body = serde_json::json!({
            "host_version": self.host_version,
            "config_sha256": self.config_sha256,
            "files": self.files,
            "plugins": self.plugins,
        });
        sha256_hex([body.to_string().as_bytes()])
    }

    /// What differs from `earlier`, one phrase each, naming configuration fields (from the two
    /// resolved configurations `config` and `earlier_config`), files and plugins; empty when
    /// the fingerprints are equal.
    pub fn differences(
        &self,
        config: &str,
        earlier: &RunFingerprint,
        earlier_config: Option<&str>,
    ) -> Vec<String> {
        let mut found = Vec::new();
        if self.host_version != earlier.host_version {
            found.push(format!(
                "host version {} (the run directory's is {})",
                self.host_version, earlier.host_version
            ));
        }
        if self.config_sha256 != earlier.config_sha256 {
            found.extend(config_differences(config, earlier_config));
        }
        found.extend(file_differences("", &self.files, &earlier.files));
        let names: BTreeSet<&String> = self.plugins.keys().chain(earlier.plugins.keys()).collect();
        for name in names {
            match (self.plugins.get(name), earlier.plugins.get(name)) {
                (Some(now), Some(then)) => {
                    let label = format!("plugin `{name}`: ");
                    found.extend(file_differences(&label, now, then));
                }
                (Some(_), None) => found.push(format!("plugin `{name}` is new")),
                (None, _) => found.push(format!("plugin `{name}` is no longer used")),
            }
        }
        if found.is_empty() && self.sha256 != earlier.sha256 {
            found.push("the fingerprint's digest".to_string());
        }
        found
    }
}

/// `path` relative to the folder `base` (canonical) when it lies under it, else canonical.
fn relative_name(base: &Path, path: &Path) -> String {
    let path = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
    path.strip_prefix(base)
        .unwrap_or(&path)
        .display()
        .to_string()
}

/// The resolved configuration without [`UNFINGERPRINTED_FIELDS`], re-serialized.
fn fingerprinted_config(config: &str) -> String {
    match config.parse::<toml::Table>() {
        Ok(mut table) => {
            for (section, field) in UNFINGERPRINTED_FIELDS {
                if let Some(toml::Value::Table(section)) = table.get_mut(section) {
                    section.remove(field);
                }
            }
            toml::to_string(&table).unwrap_or_else(|_| config.to_string())
        }
        Err(_) => config.to_string(),
    }
}

/// The configuration fields (dotted paths) whose values differ between two resolved
/// configurations; the whole configuration when the earlier one cannot be read.
fn config_differences(config: &str, earlier: Option<&str>) -> Vec<String> {
    let parse = |text: &str| toml::from_str::<toml::Table>(&fingerprinted_config(text)).ok();
    let (Some(now), Some(then)) = (parse(config), earlier.and_then(parse)) else {
        return vec!["the configuration (the run directory's config.toml is unreadable)".into()];
    };
    let mut fields = Vec::new();
    table_differences("", &now, &then, &mut fields);
    if fields.is_empty() {
        return vec!["the configuration".to_string()];
    }
    fields
        .into_iter()
        .map(|field| format!("configuration field `{field}`"))
        .collect()
}

/// Collects the dotted paths under `prefix` whose values differ between two tables.
fn table_differences(prefix: &str, a: &toml::Table, b: &toml::Table, out: &mut Vec<String>) {
    let keys: BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    for key in keys {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match (a.get(key), b.get(key)) {
            (Some(toml::Value::Table(x)), Some(toml::Value::Table(y))) => {
                table_differences(&path, x, y, out)
            }
            (x, y) if x != y => out.push(path),
            _ => {}
        }
    }
}

/// Phrases for the files of `now` and `then` that differ, appeared or went, each after `label`.
fn file_differences(label: &str, now: &[FileHash], then: &[FileHash]) -> Vec<String> {
    let index = |files: &[FileHash]| -> BTreeMap<String, Option<String>> {
        files
            .iter()
            .map(|f| (f.path.clone(), f.sha256.clone()))
            .collect()
    };
    let (now, then) = (index(now), index(then));
    let paths: BTreeSet<&String> = now.keys().chain(then.keys()).collect();
    paths
        .into_iter()
        .filter_map(|path| match (now.get(path), then.get(path)) {
            (Some(a), Some(b)) if a == b => None,
            (Some(_), Some(_)) => Some(format!("{label}file {path} changed")),
            (Some(_), None) => Some(format!("{label}file {path} is new")),
            (None, _) => Some(format!("{label}file {path} is no longer used")),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fingerprint(config: &str, files: &[(&str, &str)]) -> RunFingerprint {
        let mut f = RunFingerprint {
            sha256: String::new(),
            host_version: "1.0.0".into(),
            config_sha256: sha256_hex([fingerprinted_config(config).as_bytes()]),
            files: files
                .iter()
                .map(|(path, sha)| FileHash {
                    path: path.to_string(),
                    sha256: Some(sha.to_string()),
                })
                .collect(),
            plugins: BTreeMap::new(),
        };
        f.sha256 = f.digest();
        f
    }

    const CONFIG: &str = "[experiment]\nname = \"a\"\nseed = 1\noutput = \"runs\"\nworkers = 2\n\
                          [limits]\nattempts = 3\n";

    #[test]
    fn where_the_run_goes_and_how_many_workers_change_no_fingerprint() {
        let moved = CONFIG
            .replace("output = \"runs\"", "output = \"/elsewhere\"")
            .replace("workers = 2", "workers = 7");
        assert_eq!(fingerprint(CONFIG, &[]), fingerprint(&moved, &[]));
    }

    #[test]
    fn a_difference_names_the_field_or_the_file() {
        let files = [("tasks/a.toml", "11"), ("scene.toml", "22")];
        let before = fingerprint(CONFIG, &files);
        let config = CONFIG
            .replace("seed = 1", "seed = 2")
            .replace("attempts = 3", "attempts = 4");
        let after = fingerprint(&config, &[("tasks/a.toml", "12"), ("scene.toml", "22")]);
        assert_eq!(
            after.differences(&config, &before, Some(CONFIG)),
            [
                "configuration field `experiment.seed`",
                "configuration field `limits.attempts`",
                "file tasks/a.toml changed",
            ]
        );
        assert!(before.differences(CONFIG, &before, Some(CONFIG)).is_empty());
        let mut plugins = before.clone();
        plugins.plugins.insert("mine".into(), Vec::new());
        plugins.sha256 = plugins.digest();
        assert_eq!(
            plugins.differences(CONFIG, &before, Some(CONFIG)),
            ["plugin `mine` is new"]
        );
    }
}
