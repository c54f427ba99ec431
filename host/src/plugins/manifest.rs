//! `plugin.toml`: a plugin's own manifest, shipped beside its code. It says what the plugin is
//! (name, version, API version, planner or skill, the actions it implements) and how to load it
//! (a `[load]` table with the same fields as a `[plugins.NAME]` entry of an experiment
//! configuration, paths relative to the manifest):
//!
//! ```toml
//! name = "my-pick"
//! version = "0.3.1"
//! api_version = "0.2"
//! role = "skill"
//! actions = ["Pick"]
//! description = "A grasp-pose sampling pick policy."
//!
//! [load]
//! kind = "native"
//! path = "target/release/libmy_pick.so"
//! ```
//!
//! A configuration uses it with `[plugins.my-pick] manifest = "plugins/my-pick/plugin.toml"`, and
//! `homie conformance plugins/my-pick/plugin.toml` checks it without any configuration. When the
//! plugin is loaded, what it reports about itself must agree with its manifest.

use super::entry::{self, PluginTable};
use super::spec::{Description, PluginSpec, Role};
use crate::source::{Source, SourceError};
use homie_plugin_api::protocol::accept_api;
use homie_plugin_api::{Action, ApiVersion};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ManifestFile {
    name: Spanned<String>,
    version: Spanned<String>,
    api_version: Spanned<String>,
    role: Role,
    #[serde(default)]
    actions: Vec<Spanned<String>>,
    description: Option<String>,
    load: PluginTable,
}

/// A validated `plugin.toml`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Manifest {
    /// Where it was read from.
    pub file: PathBuf,
    /// The plugin's name (what its info reports).
    pub name: String,
    /// The plugin's version.
    pub version: String,
    /// The plugin API version it is built against.
    pub api_version: ApiVersion,
    /// Planner or skill.
    pub role: Role,
    /// The actions it implements (skills; empty for planners).
    pub actions: Vec<Action>,
    /// A line about what it is.
    pub description: Option<String>,
}

/// Reads a manifest and resolves its `[load]` table; the spec's name is `name` (the
/// configuration entry's), or the manifest's own name when `None`.
pub fn load(path: &Path, name: Option<&str>) -> Result<PluginSpec, SourceError> {
    let source = Source::read(path)?;
    let file: ManifestFile = source.parse()?;
    let api_version = parse_api_version(file.api_version.get_ref()).ok_or_else(|| {
        source.error(
            &file.api_version,
            "api_version",
            "must be MAJOR.MINOR, e.g. \"0.2\"",
        )
    })?;
    if let Err(mismatch) = accept_api(api_version) {
        return Err(source.error(
            &file.api_version,
            "api_version",
            format!(
                "API {} is not accepted by this host, which speaks {}",
                mismatch.found, mismatch.host
            ),
        ));
    }
    if file.version.get_ref().trim().is_empty() {
        return Err(source.error(&file.version, "version", "must not be empty"));
    }
    if file.name.get_ref().trim().is_empty() {
        return Err(source.error(&file.name, "name", "must not be empty"));
    }
    let mut actions = Vec::new();
    for (index, action) in file.actions.iter().enumerate() {
        let parsed = Action::parse(action.get_ref())
            .filter(|a| *a != Action::End)
            .ok_or_else(|| {
                source.error(
                    action,
                    &format!("actions[{index}]"),
                    format!(
                        "unknown action `{}` (expected Go to, Pick, Put, Open or Close)",
                        action.get_ref()
                    ),
                )
            })?;
        actions.push(parsed);
    }
    match (file.role, actions.is_empty()) {
        (Role::Skill, true) => {
            return Err(source.error(
                &file.load,
                "actions",
                "a skill must list the actions it implements",
            ));
        }
        (Role::Planner, false) => {
            return Err(source.error(
                &file.load,
                "actions",
                "a planner implements no actions; remove `actions`",
            ));
        }
        _ => {}
    }
    // A bare file name has an empty parent: the current directory.
    let base = path
        .parent()
        .filter(|dir| !dir.as_os_str().is_empty())
        .unwrap_or_else(|| Path::new("."));
    let entry_name = name.unwrap_or(file.name.get_ref());
    let mut spec = entry::resolve(&source, entry_name, &file.load, "load", base, false)?;
    spec.manifest = Some(Manifest {
        file: path.to_path_buf(),
        name: file.name.into_inner(),
        version: file.version.into_inner(),
        api_version,
        role: file.role,
        actions,
        description: file.description,
    });
    Ok(spec)
}

fn parse_api_version(text: &str) -> Option<ApiVersion> {
    let (major, minor) = text.trim().split_once('.')?;
    Some(ApiVersion {
        major: major.parse().ok()?,
        minor: minor.parse().ok()?,
    })
}

impl Manifest {
    /// Checks what a loaded plugin reports against the manifest; the message lists every
    /// disagreement.
    pub fn check(&self, found: &Description) -> Result<(), String> {
        let mut problems = Vec::new();
        if found.role != self.role {
            problems.push(format!(
                "role: declared {}, the plugin is a {}",
                self.role.as_str(),
                found.role.as_str()
            ));
        }
        if found.name != self.name {
            problems.push(format!(
                "name: declared `{}`, the plugin reports `{}`",
                self.name, found.name
            ));
        }
        if found.version != self.version {
            problems.push(format!(
                "version: declared {}, the plugin reports {}",
                self.version, found.version
            ));
        }
        if found.api_version != self.api_version {
            problems.push(format!(
                "api_version: declared {}, the plugin reports {}",
                self.api_version, found.api_version
            ));
        }
        let mut declared = self.actions.clone();
        let mut reported = found.actions.clone();
        declared.sort();
        reported.sort();
        if declared != reported {
            problems.push(format!(
                "actions: declared [{}], the plugin reports [{}]",
                names(&self.actions),
                names(&found.actions)
            ));
        }
        if problems.is_empty() {
            Ok(())
        } else {
            Err(problems.join("; "))
        }
    }
}

fn names(actions: &[Action]) -> String {
    actions
        .iter()
        .map(|a| a.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plugins::Transport;
    use homie_plugin_api::API_VERSION;

    fn write(dir: &Path, text: &str) -> PathBuf {
        let path = dir.join("plugin.toml");
        std::fs::write(&path, text).expect("write manifest");
        path
    }

    const GOOD: &str = r#"
name = "my-pick"
version = "0.3.1"
api_version = "0.2"
role = "skill"
actions = ["Pick", "Put"]

[load]
kind = "wasm"
path = "my_pick.wasm"
fuel = 1000
"#;

    #[test]
    fn a_manifest_resolves_its_load_table_against_its_directory() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = write(dir.path(), GOOD);
        let spec = load(&path, Some("entry")).expect("valid manifest");
        assert_eq!(spec.name, "entry");
        assert_eq!(
            spec.transport,
            Transport::Wasm {
                path: dir.path().join("my_pick.wasm"),
                sha256: None,
                fuel: Some(1000),
                memory_bytes: None,
            }
        );
        let manifest = spec.manifest.expect("kept");
        assert_eq!(manifest.actions, vec![Action::Pick, Action::Put]);
        assert_eq!(manifest.api_version, ApiVersion { major: 0, minor: 2 });
        assert_eq!(load(&path, None).expect("valid").name, "my-pick");
    }

    #[test]
    fn bad_manifests_name_line_and_field() {
        let dir = tempfile::tempdir().expect("tempdir");
        let cases = [
            (GOOD.replace("\"0.2\"", "\"two\""), "api_version", 4),
            (GOOD.replace("\"0.2\"", "\"7.0\""), "api_version", 4),
            (GOOD.replace("\"Put\"", "\"Jump\""), "actions[1]", 6),
            (
                GOOD.replace("kind = \"wasm\"", "kind = \"telepathy\""),
                "load.kind",
                9,
            ),
            (
                GOOD.replace("path = \"my_pick.wasm\"\n", ""),
                "load.path",
                8,
            ),
            (
                GOOD.replace("role = \"skill\"", "role = \"planner\""),
                "actions",
                8,
            ),
            (GOOD.replace("version = \"0.3.1\"\n", ""), "version", 0),
        ];
        for (text, field, line) in cases {
            let path = write(dir.path(), &text);
            let error = load(&path, None).expect_err(field);
            assert_eq!(error.field, field, "{error}");
            if line > 0 {
                assert_eq!(error.line, line, "{error}");
            }
            assert!(error.to_string().contains("plugin.toml"), "{error}");
        }
    }

    #[test]
    fn check_lists_every_disagreement() {
        let manifest = Manifest {
            file: PathBuf::from("plugin.toml"),
            name: "my-pick".into(),
            version: "0.3.1".into(),
            api_version: API_VERSION,
            role: Role::Skill,
            actions: vec![Action::Pick],
            description: None,
        };
        let mut found = Description {
            role: Role::Skill,
            name: "my-pick".into(),
            version: "0.3.1".into(),
            api_version: API_VERSION,
            actions: vec![Action::Pick],
        };
        assert_eq!(manifest.check(&found), Ok(()));
        found.version = "0.4.0".into();
        found.actions = vec![Action::Pick, Action::Open];
        let message = manifest.check(&found).expect_err("two mismatches");
        assert!(
            message.contains("version: declared 0.3.1, the plugin reports 0.4.0")
                && message.contains("actions: declared [Pick], the plugin reports [Pick, Open]"),
            "{message}"
        );
    }
}
