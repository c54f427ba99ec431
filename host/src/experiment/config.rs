//! The experiment configuration file (`config.toml`): which tasks, how many trials, which planner
//! and skills, and the loop's limits. Relative paths are resolved against the file's directory.

use crate::plugins::process::Framing;
use crate::plugins::{PluginSpec, Transport};
use crate::source::{Source, SourceError};
use crate::trial::TrialSettings;
use homie_llm::LlmSettings;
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
    /// `[images]`: the pictures each trial renders.
    #[serde(default)]
    pub images: ImagesSection,
    /// `[llm]`: the endpoint and sampling settings of the `llm` planner.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub llm: Option<LlmSettings>,
    /// `[plugins.NAME]`: plugins from outside the host, by name.
    #[serde(default)]
    pub plugins: BTreeMap<String, Spanned<PluginEntry>>,
}

/// `[images]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ImagesSection {
    /// Render the four first-person views each round, send them to the planner and save them.
    #[serde(default)]
    pub views: bool,
    /// Side of each square view, pixels (16 to 1024; default 224).
    #[serde(default = "default_image_size")]
    pub size: Spanned<u32>,
    /// Save a top-down picture of every trial (default true).
    #[serde(default = "default_true")]
    pub top_down: bool,
}

fn default_image_size() -> Spanned<u32> {
    Spanned::new(0..0, 224)
}

fn default_true() -> bool {
    true
}

impl Default for ImagesSection {
    fn default() -> Self {
        ImagesSection {
            views: false,
            size: default_image_size(),
            top_down: true,
        }
    }
}

/// `[plugins.NAME]`: a planner or skill loaded from outside the host. Either `kind` with the
/// fields of that transport, or `manifest` naming the plugin's own `plugin.toml` (then only the
/// limits may be set here, overriding the manifest's).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PluginEntry {
    /// Transport: `process`, `native` or `wasm`.
    pub kind: Option<Spanned<String>>,
    /// The plugin's `plugin.toml`, relative to the config file (instead of `kind`).
    pub manifest: Option<Spanned<String>>,
    /// Program to run (process): a name looked up on PATH, or a path relative to the config file.
    pub command: Option<String>,
    /// Its arguments; the process runs in the config file's directory.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub args: Vec<String>,
    /// Message framing (process): `lines` (default) or `length`.
    #[serde(default)]
    pub framing: Framing,
    /// Deadline of each call, s (default 30 for planners, 2 for skills, 1 for WebAssembly).
    pub timeout_seconds: Option<f64>,
    /// Deadline of the start-up handshake, s (process; default 10).
    pub startup_seconds: Option<f64>,
    /// The dynamic library (native) or component (wasm), relative to the config file.
    pub path: Option<String>,
    /// The sha256 (64 hex digits) the file must have (native, wasm); checked before loading.
    pub sha256: Option<String>,
    /// Fuel (roughly, WebAssembly instructions) one call may use (wasm).
    pub fuel: Option<u64>,
    /// Largest linear memory of the component, MiB (wasm; default 256, at most 1024).
    pub memory_mib: Option<u64>,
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
    /// Trials run at once, each worker with its own planner and skills (0: one per core). The
    /// results do not depend on it.
    #[serde(default)]
    pub workers: u32,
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
    /// Built-in planner (`oracle`, `symbolic`, `scripted`, `replay`) or a `[plugins.*]` entry.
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
    /// The `[plugins.*]` entries, resolved (manifests read, paths resolved).
    pub plugins: BTreeMap<String, PluginSpec>,
    /// The `[llm]` section, validated, its template paths resolved; `None` unless the planner is
    /// the built-in `llm` planner.
    pub llm: Option<LlmSettings>,
}

/// The spans of the `[llm]` section's fields, to locate the errors found by validating it.
#[derive(Deserialize)]
struct LlmSpans {
    #[serde(default)]
    llm: Option<Spanned<BTreeMap<String, Spanned<toml::Value>>>>,
}

/// Resolves the `[llm]` section's template paths against `base` and validates it (an error
/// names the line of the field concerned); returns it when the planner is `llm`.
fn resolve_llm(
    source: &Source,
    file: &ConfigFile,
    base: &Path,
) -> Result<Option<LlmSettings>, SourceError> {
    let uses_llm = file
        .planner
        .name
        .get_ref()
        .eq_ignore_ascii_case(homie_llm::NAME)
        && !file.plugins.contains_key(file.planner.name.get_ref());
    let Some(settings) = &file.llm else {
        if uses_llm {
            return Err(source.error(
                &file.planner.name,
                "planner.name",
                "the `llm` planner needs an [llm] section naming at least `base_url` and `model`",
            ));
        }
        return Ok(None);
    };
    let mut settings = settings.clone();
    for template in [&mut settings.system_template, &mut settings.user_template]
        .into_iter()
        .flatten()
    {
        *template = base.join(&*template);
    }
    if let Err(error) = settings.validate() {
        let spans: LlmSpans = source.parse()?;
        let span = spans.llm.map_or(0..0, |table| {
            let key = error.field.split('.').next().unwrap_or_default();
            table
                .get_ref()
                .get(key)
                .map_or_else(|| table.span(), Spanned::span)
        });
        return Err(source.error_at(span, &format!("llm.{}", error.field), error.message));
    }
    Ok(uses_llm.then_some(settings))
}

/// Reads and validates a configuration file.
pub fn load(path: &Path) -> Result<Config, SourceError> {
    from_source(&Source::read(path)?, path)
}

/// Validates a configuration's text; `path` is where it lives (relative paths in it resolve
/// against its directory).
pub fn from_source(source: &Source, path: &Path) -> Result<Config, SourceError> {
    let source = source.clone();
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
    let images = &file.images;
    let size = *images.size.get_ref();
    if !(16..=1024).contains(&size) {
        return Err(source.error(&images.size, "images.size", "must be 16 to 1024 pixels"));
    }
    settings.images = crate::trial::ImageSettings {
        views: images.views,
        size,
        top_down: images.top_down,
    };
    settings.distance.far = limits.far;
    settings.distance.near = limits.near;
    settings.execution.attempts = limits.attempts.max(1);
    settings.execution.put_attempts = limits.put_attempts.max(1);
    settings.execution.navigation_ticks =
        ticks(&limits.navigation_seconds, "limits.navigation_seconds")?;
    settings.execution.manipulation_ticks =
        ticks(&limits.manipulation_seconds, "limits.manipulation_seconds")?;
    let base_dir = if base.as_os_str().is_empty() {
        Path::new(".")
    } else {
        base
    };
    let mut plugins = BTreeMap::new();
    for (name, entry) in &file.plugins {
        let field = format!("plugins.{name}");
        let spec = resolve_plugin(&source, name, entry, &field, base_dir, true)?;
        plugins.insert(name.clone(), spec);
    }
    let builtin = crate::plugins::builtin_planner_names();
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
    let llm = resolve_llm(&source, &file, base_dir)?;
    Ok(Config {
        llm,
        plugins,
        task_paths: file.experiment.tasks.iter().map(|t| base.join(t)).collect(),
        output: base.join(&file.experiment.output),
        path: path.to_path_buf(),
        settings,
        file,
    })
}

/// Resolves one plugin entry (a `[plugins.NAME]` table of `source`, or a manifest's `[load]`
/// table) into a [`PluginSpec`]: checks that the fields fit the transport and resolves paths
/// against `base`. `field` is the entry's dotted name in `source`; `allow_manifest` is false
/// inside a manifest (manifests do not chain).
pub(crate) fn resolve_plugin(
    source: &Source,
    name: &str,
    entry: &Spanned<PluginEntry>,
    field: &str,
    base: &Path,
    allow_manifest: bool,
) -> Result<PluginSpec, SourceError> {
    let at = |what: &str, message: String| source.error(entry, &format!("{field}.{what}"), message);
    let value = entry.get_ref();
    let seconds = |value: Option<f64>, what: &str| -> Result<Option<Duration>, SourceError> {
        match value {
            None => Ok(None),
            Some(v) if v.is_finite() && v > 0.0 && v <= 3600.0 => {
                Ok(Some(Duration::from_secs_f64(v)))
            }
            Some(_) => Err(at(what, "must be a number of seconds in (0, 3600]".into())),
        }
    };
    let timeout = seconds(value.timeout_seconds, "timeout_seconds")?;
    let startup = seconds(value.startup_seconds, "startup_seconds")?;
    if value.fuel == Some(0) {
        return Err(at("fuel", "must be positive".into()));
    }
    if let Some(mib) = value.memory_mib
        && !(1..=1024).contains(&mib)
    {
        return Err(at("memory_mib", "must be between 1 and 1024".into()));
    }
    let memory_bytes = value.memory_mib.map(|mib| (mib as usize) << 20);
    if let Some(manifest) = &value.manifest {
        let manifest_field = format!("{field}.manifest");
        if !allow_manifest {
            return Err(source.error(
                manifest,
                &manifest_field,
                "a manifest's [load] table cannot name another manifest",
            ));
        }
        if value.kind.is_some()
            || value.command.is_some()
            || !value.args.is_empty()
            || value.path.is_some()
            || value.sha256.is_some()
        {
            return Err(source.error(
                manifest,
                &manifest_field,
                "with `manifest`, the transport comes from the manifest; only timeout_seconds, \
                 startup_seconds, fuel and memory_mib may be set beside it",
            ));
        }
        let mut spec = crate::plugins::manifest::load(&base.join(manifest.get_ref()), Some(name))?;
        spec.timeout = timeout.or(spec.timeout);
        match &mut spec.transport {
            Transport::Process {
                startup_timeout, ..
            } => *startup_timeout = startup.unwrap_or(*startup_timeout),
            Transport::Wasm {
                fuel,
                memory_bytes: memory,
                ..
            } => {
                *fuel = value.fuel.or(*fuel);
                *memory = memory_bytes.or(*memory);
            }
            Transport::Native { .. } => {}
        }
        return Ok(spec);
    }
    let Some(kind) = &value.kind else {
        return Err(at(
            "kind",
            "a plugin needs `kind` (process, native or wasm) or `manifest`".into(),
        ));
    };
    let kind_error =
        |what: &str, message: &str| source.error(kind, &format!("{field}.{what}"), message);
    let needs_path = |transport: &str| -> Result<PathBuf, SourceError> {
        match value.path.as_deref() {
            Some(p) if !p.trim().is_empty() => Ok(base.join(p)),
            _ => Err(kind_error(
                "path",
                &format!("a {transport} plugin needs `path` (its file, relative to this file)"),
            )),
        }
    };
    let sha256 = match &value.sha256 {
        Some(hash) if !(hash.len() == 64 && hash.chars().all(|c| c.is_ascii_hexdigit())) => {
            return Err(at("sha256", "must be 64 hexadecimal digits".into()));
        }
        hash => hash.as_ref().map(|h| h.trim().to_ascii_lowercase()),
    };
    let no_command = |transport: &str| -> Result<(), SourceError> {
        if value.command.is_some() || !value.args.is_empty() {
            Err(at(
                "command",
                format!(
                    "`command` and `args` are for process plugins; a {transport} plugin takes `path`"
                ),
            ))
        } else {
            Ok(())
        }
    };
    let no_wasm_limits = |transport: &str| -> Result<(), SourceError> {
        if value.fuel.is_some() || value.memory_mib.is_some() {
            Err(at(
                "fuel",
                format!("`fuel` and `memory_mib` are for wasm plugins, not {transport} ones"),
            ))
        } else {
            Ok(())
        }
    };
    let transport = match kind.get_ref().as_str() {
        "process" => {
            let Some(command) = value.command.as_deref().filter(|c| !c.trim().is_empty()) else {
                return Err(kind_error("command", "a process plugin needs a command"));
            };
            if value.path.is_some() || value.sha256.is_some() {
                return Err(at(
                    "path",
                    "`path` and `sha256` are for native and wasm plugins; a process plugin takes \
                     `command` and `args`"
                        .into(),
                ));
            }
            no_wasm_limits("process")?;
            Transport::Process {
                command: if command.contains('/') {
                    base.join(command)
                } else {
                    PathBuf::from(command)
                },
                args: value.args.clone(),
                directory: base.to_path_buf(),
                framing: value.framing,
                startup_timeout: startup.unwrap_or(Duration::from_secs(10)),
            }
        }
        "native" => {
            no_command("native")?;
            no_wasm_limits("native")?;
            Transport::Native {
                path: needs_path("native")?,
                sha256,
            }
        }
        "wasm" => {
            no_command("wasm")?;
            Transport::Wasm {
                path: needs_path("wasm")?,
                sha256,
                fuel: value.fuel,
                memory_bytes,
            }
        }
        other => {
            return Err(kind_error(
                "kind",
                &format!("unknown plugin kind `{other}` (expected process, native or wasm)"),
            ));
        }
    };
    Ok(PluginSpec {
        name: name.to_string(),
        transport,
        timeout,
        manifest: None,
    })
}

impl Config {
    /// The `[plugins.NAME]` entry `name`, when there is one.
    pub fn plugin(&self, name: &str) -> Option<&PluginSpec> {
        self.plugins.get(name)
    }

    /// Planner options with path-like values (`script`) resolved against the config file.
    pub fn planner_options(&self) -> homie_planners::PlannerOptions {
        let base = self.path.parent().unwrap_or_else(|| Path::new("."));
        let mut options = homie_planners::PlannerOptions::new();
        for (key, value) in &self.file.planner.options {
            let value = if key == "script" || key == "run" {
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

        let text = format!("{MINIMAL}\n[images]\nviews = true\nsize = 8\n");
        let err = load(&write(dir.path(), &text)).expect_err("tiny images");
        assert_eq!((err.line, err.field.as_str()), (10, "images.size"), "{err}");
    }

    #[test]
    fn the_llm_section_is_required_by_its_planner_and_checked_field_by_field() {
        let dir = tempfile::tempdir().expect("tempdir");
        let llm = MINIMAL.replace("name = \"oracle\"", "name = \"llm\"");
        let err = load(&write(dir.path(), &llm)).expect_err("no [llm]");
        assert_eq!((err.line, err.field.as_str()), (6, "planner.name"), "{err}");
        assert!(err.message.contains("[llm]"), "{err}");

        let section = "\n[llm]\nbase_url = \"http://127.0.0.1:8080/v1\"\nmodel = \"m\"\n";
        let config = load(&write(dir.path(), &format!("{llm}{section}"))).expect("valid");
        let settings = config.llm.expect("settings");
        assert_eq!((settings.model.as_str(), settings.concurrency), ("m", 4));

        let text = format!("{llm}{section}temperature = 5.0\n");
        let err = load(&write(dir.path(), &text)).expect_err("too hot");
        assert_eq!(
            (err.line, err.field.as_str()),
            (11, "llm.temperature"),
            "{err}"
        );

        let text = format!("{llm}{section}user_template = \"missing.j2\"\n");
        let err = load(&write(dir.path(), &text)).expect_err("no template");
        assert_eq!(
            (err.line, err.field.as_str()),
            (11, "llm.user_template"),
            "{err}"
        );
        assert!(err.message.contains("missing.j2"), "{err}");

        let text = format!("{llm}{section}modle = \"typo\"\n");
        let err = load(&write(dir.path(), &text)).expect_err("unknown field");
        assert_eq!(err.line, 11, "{err}");
        assert!(err.message.contains("modle"), "{err}");
    }

    #[test]
    fn images_default_to_a_top_down_picture_only() {
        let dir = tempfile::tempdir().expect("tempdir");
        let config = load(&write(dir.path(), MINIMAL)).expect("minimal config");
        let images = config.settings.images;
        assert_eq!(
            (images.views, images.size, images.top_down),
            (false, 224, true)
        );
        let text = format!("{MINIMAL}\n[images]\nviews = true\nsize = 96\ntop_down = false\n");
        let config = load(&write(dir.path(), &text)).expect("images config");
        let images = config.settings.images;
        assert_eq!(
            (images.views, images.size, images.top_down),
            (true, 96, false)
        );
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
        assert_eq!(
            config.plugin("n").map(|spec| &spec.transport),
            Some(&Transport::Native {
                path: dir.path().join("lib/libn.so"),
                sha256: Some("ab".repeat(32)),
            })
        );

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
        let err =
            load(&write(dir.path(), &with("path = \"x.so\"\nfuel = 5"))).expect_err("wasm field");
        assert_eq!(err.field, "plugins.n.fuel", "{err}");
    }

    #[test]
    fn wasm_entries_carry_their_limits() {
        let dir = tempfile::tempdir().expect("tempdir");
        let with = |entry: &str| format!("{MINIMAL}\n[plugins.w]\nkind = \"wasm\"\n{entry}\n");
        let config = load(&write(
            dir.path(),
            &with("path = \"w.wasm\"\ntimeout_seconds = 0.25\nfuel = 7\nmemory_mib = 16"),
        ))
        .expect("valid");
        let spec = config.plugin("w").expect("entry");
        assert_eq!(spec.timeout, Some(Duration::from_millis(250)));
        assert_eq!(
            spec.transport,
            Transport::Wasm {
                path: dir.path().join("w.wasm"),
                sha256: None,
                fuel: Some(7),
                memory_bytes: Some(16 << 20),
            }
        );
        for (entry, field) in [
            (
                "path = \"w.wasm\"\nmemory_mib = 4096",
                "plugins.w.memory_mib",
            ),
            ("path = \"w.wasm\"\nfuel = 0", "plugins.w.fuel"),
            (
                "path = \"w.wasm\"\ntimeout_seconds = -1.0",
                "plugins.w.timeout_seconds",
            ),
            ("command = \"w\"", "plugins.w.command"),
            ("", "plugins.w.path"),
        ] {
            let err = load(&write(dir.path(), &with(entry))).expect_err(entry);
            assert_eq!(err.field, field, "{err}");
        }
    }

    #[test]
    fn an_entry_may_point_at_the_plugins_own_manifest() {
        let dir = tempfile::tempdir().expect("tempdir");
        std::fs::create_dir_all(dir.path().join("plugins/p")).expect("mkdir");
        std::fs::write(
            dir.path().join("plugins/p/plugin.toml"),
            "name = \"p\"\nversion = \"1.0.0\"\napi_version = \"0.2\"\nrole = \"planner\"\n\n\
             [load]\nkind = \"process\"\ncommand = \"./p.py\"\n",
        )
        .expect("write manifest");
        let text = format!(
            "{MINIMAL}\n[plugins.mine]\nmanifest = \"plugins/p/plugin.toml\"\ntimeout_seconds = 5\n"
        );
        let config = load(&write(dir.path(), &text)).expect("valid");
        let spec = config.plugin("mine").expect("entry");
        assert_eq!(spec.name, "mine");
        assert_eq!(spec.timeout, Some(Duration::from_secs(5)));
        let Transport::Process {
            command, directory, ..
        } = &spec.transport
        else {
            panic!("a process plugin: {spec:?}");
        };
        assert_eq!(command, &dir.path().join("plugins/p/./p.py"));
        assert_eq!(directory, &dir.path().join("plugins/p"));
        assert_eq!(
            spec.manifest.as_ref().map(|m| m.version.as_str()),
            Some("1.0.0")
        );

        let text = format!(
            "{MINIMAL}\n[plugins.mine]\nmanifest = \"plugins/p/plugin.toml\"\ncommand = \"x\"\n"
        );
        let err = load(&write(dir.path(), &text)).expect_err("both");
        assert_eq!(err.field, "plugins.mine.manifest", "{err}");
        let text = format!("{MINIMAL}\n[plugins.mine]\nmanifest = \"nowhere/plugin.toml\"\n");
        let err = load(&write(dir.path(), &text)).expect_err("missing manifest");
        assert!(err.to_string().contains("nowhere/plugin.toml"), "{err}");
        let text = format!("{MINIMAL}\n[plugins.mine]\ntimeout_seconds = 5\n");
        let err = load(&write(dir.path(), &text)).expect_err("neither");
        assert_eq!(err.field, "plugins.mine.kind", "{err}");
    }
}
