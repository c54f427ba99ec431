//! `homie plugins`: the plugins list and building WebAssembly guests.

use crate::error::CliError;
use std::path::{Path, PathBuf};

/// `homie plugins build-wasm`.
#[cfg(feature = "wasm")]
pub(crate) fn build_wasm(
    crate_dir: &Path,
    out: Option<PathBuf>,
    target_dir: Option<PathBuf>,
) -> Result<String, CliError> {
    let out =
        homie_wasm::guest::build_component(crate_dir, &[], target_dir.as_deref(), out.as_deref())
            .map_err(|e| CliError::Run(e.to_string()))?;
    Ok(format!(
        "component {} ({} bytes, sha256 {})\n",
        out.display(),
        std::fs::metadata(&out).map_or(0, |m| m.len()),
        homie::plugins::file_sha256(&out).unwrap_or_default()
    ))
}

/// `homie plugins build-wasm` without WebAssembly support.
#[cfg(not(feature = "wasm"))]
pub(crate) fn build_wasm(
    _crate_dir: &Path,
    _out: Option<PathBuf>,
    _target_dir: Option<PathBuf>,
) -> Result<String, CliError> {
    Err(CliError::Input(
        "this homie was built without WebAssembly support (cargo feature `wasm`)".to_string(),
    ))
}

/// One row of `homie plugins list`.
fn plugin_row(
    name: &str,
    transport: &str,
    kind: &str,
    version: &str,
    api: &str,
    actions: &str,
) -> String {
    format!("{name:<16} {transport:<9} {kind:<8} {version:<9} {api:<5} {actions}")
}

fn actions_text(actions: &[homie_plugin_api::Action]) -> String {
    actions
        .iter()
        .map(|a| a.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The table of `homie plugins list`; a failure (exit status 1) when a configured plugin is
/// unavailable, the table still printed.
pub(crate) fn plugins_table(config: Option<&Path>) -> Result<String, CliError> {
    let mut unavailable = 0;
    let mut rows = vec![plugin_row(
        "name",
        "transport",
        "kind",
        "version",
        "api",
        "actions",
    )];
    for planner in homie::plugins::builtin_planners() {
        rows.push(plugin_row(
            planner.name,
            "builtin",
            "planner",
            planner.version,
            &homie_plugin_api::API_VERSION.to_string(),
            "plans",
        ));
    }
    for skill in homie_skills::builtin_skills() {
        let info = skill.info();
        rows.push(plugin_row(
            &info.name,
            "builtin",
            "skill",
            &info.version,
            &info.api_version.to_string(),
            &actions_text(&info.actions),
        ));
    }
    if let Some(path) = config {
        let config =
            homie::experiment::config::load(path).map_err(|e| CliError::Input(e.to_string()))?;
        for (name, spec) in config.plugins() {
            let transport = spec.transport.kind();
            let described = spec
                .open(None)
                .map_err(|e| e.to_string())
                .and_then(|plugin| plugin.describe());
            rows.push(match described {
                Ok(found) => plugin_row(
                    name,
                    transport,
                    found.role.as_str(),
                    &found.version,
                    &found.api_version.to_string(),
                    &found.actions_text(),
                ),
                Err(error) => {
                    unavailable += 1;
                    plugin_row(
                        name,
                        transport,
                        "?",
                        "?",
                        "?",
                        &format!("unavailable: {error}"),
                    )
                }
            });
        }
    }
    let table = rows.join("\n") + "\n";
    match unavailable {
        0 => Ok(table),
        n => Err(CliError::Failed(format!(
            "{table}{n} configured plugin(s) unavailable\n"
        ))),
    }
}
