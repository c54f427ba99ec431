//! The experiment configuration file (`config.toml`): which tasks, how many trials, which planner
//! and skills, and the loop's limits. Relative paths are resolved against the file's directory.

use crate::plugins::native::NativeConfig;
use crate::plugins::process::{Framing, ProcessConfig};
use crate::source::{Source, SourceError};
use crate::trial::TrialSettings;
use homie_plugin_api::{Action, CONTROL_HZ};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;
use toml::Spanned;

/// The whole file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ConfigFile {
    /// `[experiment]`.
    pub experiment: ExperimentSection,
    /// `[planner]`.
    pub planner: PlannerSection,
    /// `[skills]`: action → skill name.
    #[serde(default)]
    pub skills: SkillsSection,
    /// `[limits]`.
    #[serde(default)]
    pub limits: LimitsSection,
    /// `[plugins.NAME]`: plugins from outside the host, by name.
    #[serde(default)]
    pub plugins: BTreeMap<String, PluginEntry>,
}

/// `[plugins.NAME]`: a planner or skill loaded from outside the host.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PluginEntry {
    /// Transport: `process` or `native`.
    pub kind: Spanned<String>,
    /// Program to run (process): a name looked up on PATH, or a path relative to the config file.
    pub command: Option<String>,
    /// Its arguments; the process runs in the config file's directory.
    #[serde(default)]
    pub args: Vec<String>,
    /// Message framing (process): `lines` (default) or `length`.
    #[serde(default)]
    pub framing: Framing,
    /// Deadline of each call, s (default 30 for planners, 2 for skills).
    pub timeout_seconds: Option<f64>,
    /// Deadline of the start-up handshake, s (default 10).
    pub startup_seconds: Option<f64>,
    /// The dynamic library (native), relative to the config file.
    pub path: Option<String>,
    /// The sha256 (64 hex digits) the library must have (native); checked before loading.
    pub sha256: Option<String>,
}

/// `[experiment]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentSection {
    /// Name of the experiment (the run directory's name).
    pub name: String,
    /// Task files or directories of task files.
    pub tasks: Vec<String>,
    /// Trials per task (EMMOE: 3).
    #[serde(default = "default_trials")]
    pub trials: Spanned<u32>,
    /// Seed of every random choice.
    #[serde(default)]
    pub seed: u64,
    /// Directory run directories are written under.
    #[serde(default = "default_output")]
    pub output: String,
    /// Only run tasks whose id is listed (default: all).
    #[serde(default)]
    pub only: Vec<String>,
}

fn default_trials() -> Spanned<u32> {
    Spanned::new(0..0, 3)
}

fn default_output() -> String {
    "runs".to_string()
}

/// `[planner]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerSection {
    /// Built-in planner name (`oracle`, `scripted`).
    pub name: Spanned<String>,
    /// Options passed to the planner (paths are resolved against the config file).
    #[serde(default)]
    pub options: BTreeMap<String, String>,
}

/// `[skills]`: the skill bound to each action.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SkillsSection {
    /// Skill for Go to.
    #[serde(default = "navigate")]
    pub go_to: Spanned<String>,
    /// Skill for Pick.
    #[serde(default = "pick")]
    pub pick: Spanned<String>,
    /// Skill for Put.
    #[serde(default = "put")]
    pub put: Spanned<String>,
    /// Skill for Open.
    #[serde(default = "open")]
    pub open: Spanned<String>,
    /// Skill for Close.
    #[serde(default = "close")]
    pub close: Spanned<String>,
}

fn navigate() -> Spanned<String> {
    Spanned::new(0..0, "navigate".into())
}
fn pick() -> Spanned<String> {
    Spanned::new(0..0, "pick".into())
}
fn put() -> Spanned<String> {
    Spanned::new(0..0, "put".into())
}
fn open() -> Spanned<String> {
    Spanned::new(0..0, "open".into())
}
fn close() -> Spanned<String> {
    Spanned::new(0..0, "close".into())
}

impl Default for SkillsSection {
    fn default() -> Self {
        SkillsSection {
            go_to: navigate(),
            pick: pick(),
            put: put(),
            open: open(),
            close: close(),
        }
    }
}

impl SkillsSection {
    /// Each action with the name bound to it, as written.
    pub fn spanned(&self) -> [(Action, &Spanned<String>); 5] {
        [
            (Action::GoTo, &self.go_to),
            (Action::Pick, &self.pick),
            (Action::Put, &self.put),
            (Action::Open, &self.open),
            (Action::Close, &self.close),
        ]
    }

    /// The bindings as a map.
    pub fn bindings(&self) -> BTreeMap<Action, String> {
        self.spanned()
            .into_iter()
            .map(|(action, name)| (action, name.get_ref().clone()))
            .collect()
    }
}

/// `[limits]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSection {
    /// Most rounds per trial.
    #[serde(default = "default_rounds")]
    pub max_rounds: Spanned<u32>,
    /// Unparseable answers allowed in one round before a forced End.
    #[serde(default = "default_format_failures")]
    pub max_format_failures: u32,
    /// Attempts for go to, pick, open, close.
    #[serde(default = "default_attempts")]
    pub attempts: u32,
    /// Attempts for put.
    #[serde(default = "default_put_attempts")]
    pub put_attempts: u32,
    /// Time budget of one navigation attempt, simulated seconds.
    #[serde(default = "default_navigation_seconds")]
    pub navigation_seconds: Spanned<f64>,
    /// Time budget of one manipulation attempt, simulated seconds.
    #[serde(default = "default_manipulation_seconds")]
    pub manipulation_seconds: Spanned<f64>,
    /// D1 distance, m.
    #[serde(default = "default_far")]
    pub far: f64,
    /// D2 distance, m.
    #[serde(default = "default_near")]
    pub near: f64,
    /// Random offset of the robot's start position, m (0 for none).
    #[serde(default = "default_jitter")]
    pub start_jitter: f64,
}

fn default_rounds() -> Spanned<u32> {
    Spanned::new(0..0, 20)
}
fn default_format_failures() -> u32 {
    5
}
fn default_attempts() -> u32 {
    3
}
fn default_put_attempts() -> u32 {
    1
}
fn default_navigation_seconds() -> Spanned<f64> {
    Spanned::new(0..0, 60.0)
}
fn default_manipulation_seconds() -> Spanned<f64> {
    Spanned::new(0..0, 30.0)
}
fn default_far() -> f64 {
    2.0
}
fn default_near() -> f64 {
    0.1
}
fn default_jitter() -> f64 {
    0.2
}

impl Default for LimitsSection {
    fn default() -> Self {
        LimitsSection {
            max_rounds: default_rounds(),
            max_format_failures: default_format_failures(),
            attempts: default_attempts(),
            put_attempts: default_put_attempts(),
            navigation_seconds: default_navigation_seconds(),
            manipulation_seconds: default_manipulation_seconds(),
            far: default_far(),
            near: default_near(),
            start_jitter: default_jitter(),
        }
    }
}

/// A validated configuration.
#[derive(Debug, Clone)]
pub struct Config {
    /// The file as read (for the resolved copy written into the run directory).
    pub file: ConfigFile,
    /// Where it was read from.
    pub path: PathBuf,
    /// Task paths, resolved.
    pub task_paths: Vec<PathBuf>,
    /// Output directory, resolved.
    pub output: PathBuf,
    /// Loop settings derived from `[limits]`.
    pub settings: TrialSettings,
}

/// Reads and validates a configuration file.
pub fn load(path: &Path) -> Result<Config, SourceError> {
    let source = Source::read(path)?;
    let file: ConfigFile = source.parse()?;
    let base = path.parent().unwrap_or_else(|| Path::new("."));
    let trials = *file.experiment.trials.get_ref();
    if trials == 0 {
        return Err(source.error(
            &file.experiment.trials,
            "experiment.trials",
            "must be at least 1",
        ));
    }
    let limits = &file.limits;
    if *limits.max_rounds.get_ref() == 0 {
        return Err(source.error(
            &limits.max_rounds,
            "limits.max_rounds",
            "must be at least 1",
        ));
    }
    let ticks = |seconds: &Spanned<f64>, field: &str| -> Result<u32, SourceError> {
        let value = *seconds.get_ref();
        if value.is_finite() && value > 0.0 && value <= 3600.0 {
            Ok((value * f64::from(CONTROL_HZ)).round() as u32)
        } else {
            Err(source.error(seconds, field, "must be a number of seconds in (0, 3600]"))
        }
    };
    let mut settings = TrialSettings {
        max_rounds: *limits.max_rounds.get_ref(),
        max_format_failures: limits.max_format_failures.max(1),
        start_jitter: limits.start_jitter.max(0.0),
        ..TrialSettings::default()
    };
    if limits.start_jitter == 0.0 {
        settings.start_yaw_jitter = 0.0;
    }
    settings.distance.far = limits.far;
    settings.distance.near = limits.near;
    settings.execution.attempts = limits.attempts.max(1);
    settings.execution.put_attempts = limits.put_attempts.max(1);
    settings.execution.navigation_ticks =
        ticks(&limits.navigation_seconds, "limits.navigation_seconds")?;
    settings.execution.manipulation_ticks =
        ticks(&limits.manipulation_seconds, "limits.manipulation_seconds")?;
    for (name, entry) in &file.plugins {
        let field = format!("plugins.{name}");
        match entry.kind.get_ref().as_str() {
            "process" => {
                if entry.command.as_deref().is_none_or(|c| c.trim().is_empty()) {
                    return Err(source.error(
                        &entry.kind,
                        &format!("{field}.command"),
                        "a process plugin needs a command",
                    ));
                }
                if entry.path.is_some() || entry.sha256.is_some() {
                    return Err(source.error(
                        &entry.kind,
                        &format!("{field}.path"),
                        "`path` and `sha256` are for native plugins; a process plugin takes `command` and `args`",
                    ));
                }
            }
            "native" => {
                if entry.path.as_deref().is_none_or(|p| p.trim().is_empty()) {
                    return Err(source.error(
                        &entry.kind,
                        &format!("{field}.path"),
                        "a native plugin needs a path to its dynamic library",
                    ));
                }
                if entry.command.is_some() || !entry.args.is_empty() {
                    return Err(source.error(
                        &entry.kind,
                        &format!("{field}.command"),
                        "`command` and `args` are for process plugins; a native plugin takes `path`",
                    ));
                }
                if let Some(hash) = &entry.sha256
                    && !(hash.len() == 64 && hash.chars().all(|c| c.is_ascii_hexdigit()))
                {
                    return Err(source.error(
                        &entry.kind,
                        &format!("{field}.sha256"),
                        "must be 64 hexadecimal digits",
                    ));
                }
            }
            "wasm" => {
                return Err(source.error(
                    &entry.kind,
                    &format!("{field}.kind"),
                    "`wasm` plugins are not supported by this host yet (use `process` or `native`)",
                ));
            }
            other => {
                return Err(source.error(
                    &entry.kind,
                    &format!("{field}.kind"),
                    format!("unknown plugin kind `{other}` (expected process or native)"),
                ));
            }
        }
        for (value, what) in [
            (entry.timeout_seconds, "timeout_seconds"),
            (entry.startup_seconds, "startup_seconds"),
        ] {
            if value.is_some_and(|v| !(v.is_finite() && v > 0.0)) {
                return Err(source.error(
                    &entry.kind,
                    &format!("{field}.{what}"),
                    "must be a positive number of seconds",
                ));
            }
        }
    }
    let builtin = homie_planners::builtin_planner_names();
    let name = file.planner.name.get_ref();
    if !builtin.iter().any(|b| b.eq_ignore_ascii_case(name)) && !file.plugins.contains_key(name) {
        return Err(source.error(
            &file.planner.name,
            "planner.name",
            format!(
                "unknown planner `{name}` (built-in planners: {}; or name a [plugins.*] entry)",
                builtin.join(", ")
            ),
        ));
    }
    for (action, spanned) in file.skills.spanned() {
        let skill = spanned.get_ref();
        if !homie_skills::SKILL_NAMES.contains(&skill.as_str()) && !file.plugins.contains_key(skill)
        {
            return Err(source.error(
                spanned,
                &format!("skills.{}", action.lower().replace(' ', "_")),
                format!(
                    "unknown skill `{skill}` (built-in skills: {}; or name a [plugins.*] entry)",
                    homie_skills::SKILL_NAMES.join(", ")
                ),
            ));
        }
    }
    Ok(Config {
        task_paths: file.experiment.tasks.iter().map(|t| base.join(t)).collect(),
        output: base.join(&file.experiment.output),
        path: path.to_path_buf(),
        settings,
        file,
    })
}

impl Config {
    /// How to start the `[plugins.NAME]` entry `name` as a process, when it is one.
    pub fn process_plugin(&self, name: &str, default_timeout: f64) -> Option<ProcessConfig> {
        let entry = self.file.plugins.get(name)?;
        if entry.kind.get_ref() != "process" {
            return None;
        }
        let base = self.path.parent().unwrap_or_else(|| Path::new("."));
        let directory = if base.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            base.to_path_buf()
        };
        let command = entry.command.as_deref()?;
        let command = if command.contains('/') {
            directory.join(command)
        } else {
            PathBuf::from(command)
        };
        Some(ProcessConfig {
            name: name.to_string(),
            command,
            args: entry.args.clone(),
            directory,
            framing: entry.framing,
            call_timeout: Duration::from_secs_f64(entry.timeout_seconds.unwrap_or(default_timeout)),
            startup_timeout: Duration::from_secs_f64(entry.startup_seconds.unwrap_or(10.0)),
        })
    }

    /// How to load the `[plugins.NAME]` entry `name` as a native library, when it is one.
    pub fn native_plugin(&self, name: &str) -> Option<NativeConfig> {
        self.native_config(name, self.file.plugins.get(name)?)
    }

    /// How to load `entry` (the `[plugins.NAME]` entry `name`) as a native library, when it is
    /// one: its path resolved against the config file's directory.
    pub fn native_config(&self, name: &str, entry: &PluginEntry) -> Option<NativeConfig> {
        if entry.kind.get_ref() != "native" {
            return None;
        }
        let base = self.path.parent().unwrap_or_else(|| Path::new("."));
        Some(NativeConfig {
            name: name.to_string(),
            path: base.join(entry.path.as_deref()?),
            sha256: entry.sha256.as_ref().map(|h| h.trim().to_ascii_lowercase()),
        })
    }

    /// Planner options with path-like values (`script`) resolved against the config file.
    pub fn planner_options(&self) -> homie_planners::PlannerOptions {
        let base = self.path.parent().unwrap_or_else(|| Path::new("."));
        let mut options = homie_planners::PlannerOptions::new();
        for (key, value) in &self.file.planner.options {
            let value = if key == "script" {
                base.join(value).display().to_string()
            } else {
                value.clone()
            };
            options.set(key.clone(), value);
        }
        options
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, text: &str) -> PathBuf {
        let path = dir.join("config.toml");
        std::fs::write(&path, text).expect("write config");
        path
    }

    const MINIMAL: &str =
        "[experiment]\nname = \"x\"\ntasks = [\"tasks\"]\n\n[planner]\nname = \"oracle\"\n";

    #[test]
    fn defaults_fill_an_emmoe_setup() {
        let dir = tempfile::tempdir().expect("tempdir");
        let config = load(&write(dir.path(), MINIMAL)).expect("valid");
        assert_eq!(*config.file.experiment.trials.get_ref(), 3);
        assert_eq!(config.settings.max_rounds, 20);
        assert_eq!(config.settings.max_format_failures, 5);
        assert_eq!(config.settings.execution.attempts, 3);
        assert_eq!(config.settings.execution.put_attempts, 1);
        assert_eq!(config.settings.execution.navigation_ticks, 1800);
        assert_eq!(config.task_paths, vec![dir.path().join("tasks")]);
        assert_eq!(config.file.skills.bindings()[&Action::GoTo], "navigate");
    }

    #[test]
    fn errors_name_file_line_and_field() {
        let dir = tempfile::tempdir().expect("tempdir");
        let text = MINIMAL.replace("name = \"oracle\"", "name = \"gpt-7\"");
        let err = load(&write(dir.path(), &text)).expect_err("unknown planner");
        assert_eq!((err.line, err.field.as_str()), (6, "planner.name"), "{err}");
        assert!(err.to_string().contains("config.toml:6:"), "{err}");

        let text = format!("{MINIMAL}\n[limits]\nnavigation_seconds = -1.0\n");
        let err = load(&write(dir.path(), &text)).expect_err("negative budget");
        assert_eq!(
            (err.line, err.field.as_str()),
            (9, "limits.navigation_seconds"),
            "{err}"
        );

        let text = format!("{MINIMAL}\n[limits]\nmax_roundz = 3\n");
        let err = load(&write(dir.path(), &text)).expect_err("typo");
        assert_eq!(err.line, 9, "{err}");
        assert!(err.message.contains("max_roundz"), "{err}");

        let text = MINIMAL.replace("name = \"x\"\n", "name = \"x\"\ntrials = 0\n");
        let err = load(&write(dir.path(), &text)).expect_err("zero trials");
        assert_eq!(err.field, "experiment.trials", "{err}");
    }

    #[test]
    fn native_entries_need_a_path_and_a_well_formed_hash() {
        let dir = tempfile::tempdir().expect("tempdir");
        let with = |entry: &str| format!("{MINIMAL}\n[plugins.n]\nkind = \"native\"\n{entry}\n");
        let config = load(&write(
            dir.path(),
            &with(&format!(
                "path = \"lib/libn.so\"\nsha256 = \"{}\"",
                "AB".repeat(32)
            )),
        ))
        .expect("valid");
        let native = config.native_plugin("n").expect("a native entry");
        assert_eq!(native.path, dir.path().join("lib/libn.so"));
        assert_eq!(native.sha256, Some("ab".repeat(32)));
        assert!(config.process_plugin("n", 1.0).is_none());

        let err = load(&write(dir.path(), &with(""))).expect_err("no path");
        assert_eq!(err.field, "plugins.n.path", "{err}");
        let err = load(&write(
            dir.path(),
            &with("path = \"x.so\"\nsha256 = \"abc\""),
        ))
        .expect_err("short hash");
        assert_eq!(err.field, "plugins.n.sha256", "{err}");
        let err = load(&write(
            dir.path(),
            &with("path = \"x.so\"\ncommand = \"x\""),
        ))
        .expect_err("process field");
        assert_eq!(err.field, "plugins.n.command", "{err}");
    }
}
