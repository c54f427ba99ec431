//! The experiment configuration (`config.toml`): which tasks, how many trials, which planner
//! and skills, and the loop's limits. The file as written (`raw.rs`, private here) is validated
//! once into a [`Config`] of plain typed values; relative paths are resolved against the file's
//! directory. Callers change a loaded configuration only through its `with_*` methods, which keep
//! the resolved copy written into the run directory true.

pub mod bounds;
mod llm;
mod raw;
mod world;

use crate::plugins::PluginSpec;
use crate::plugins::entry;
use crate::source::{Source, SourceError};
use crate::trial::{ImageSettings, TrialSettings};
use homie_llm::LlmSettings;
use homie_plugin_api::{Action, CONTROL_HZ};
use raw::ConfigFile;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// A validated configuration.
#[derive(Debug, Clone)]
pub struct Config {
    /// Where it was read from.
    path: PathBuf,
    /// The file as read, with the overrides applied (for the resolved copy).
    file: ConfigFile,
    /// Task paths, resolved.
    task_paths: Vec<PathBuf>,
    /// Output directory, resolved.
    output: PathBuf,
    /// Loop settings derived from `[limits]` and `[images]`.
    settings: TrialSettings,
    /// The `[plugins.*]` entries, resolved (manifests read, paths resolved).
    plugins: BTreeMap<String, PluginSpec>,
    /// The `[llm]` section, validated, its template paths resolved.
    llm: Option<LlmSettings>,
    /// The text it was read from, to place errors found later (in the task files it names).
    source: Source,
}

/// A field of `[experiment]` that later checks may find at fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExperimentField {
    /// `experiment.tasks`.
    Tasks,
    /// `experiment.only`.
    Only,
}

/// Reads and validates a configuration file.
pub fn load(path: &Path) -> Result<Config, SourceError> {
    from_source(&Source::read(path)?, path)
}

/// Validates a configuration's text; `path` is where it lives (relative paths in it resolve
/// against its directory).
pub fn from_source(source: &Source, path: &Path) -> Result<Config, SourceError> {
    let mut file: ConfigFile = source.parse()?;
    let base = path.parent().unwrap_or_else(|| Path::new("."));
    let base_dir = if base.as_os_str().is_empty() {
        Path::new(".")
    } else {
        base
    };
    check_experiment(source, &file)?;
    let mut settings = trial_settings(source, &file)?;
    settings.world = world::resolve(source, &mut file.world)?;
    file.skills.follow_observation(settings.world.observation);
    let mut plugins = BTreeMap::new();
    for (name, entry) in &file.plugins {
        let field = format!("plugins.{name}");
        let spec = entry::resolve(source, name, entry, &field, base_dir, true)?;
        plugins.insert(name.clone(), spec);
    }
    check_names(source, &file)?;
    let llm = llm::resolve(source, &file, base_dir)?;
    Ok(Config {
        llm,
        plugins,
        task_paths: file
            .experiment
            .tasks
            .get_ref()
            .iter()
            .map(|t| base.join(t))
            .collect(),
        source: source.clone(),
        output: base.join(&file.experiment.output),
        path: path.to_path_buf(),
        settings,
        file,
    })
}

/// `[experiment]`'s name (used in a path) and counts.
fn check_experiment(source: &Source, file: &ConfigFile) -> Result<(), SourceError> {
    let experiment = &file.experiment;
    if !crate::safe_name::is_safe(experiment.name.get_ref()) {
        return Err(source.error(
            &experiment.name,
            "experiment.name",
            format!("the name {}", crate::safe_name::RULE),
        ));
    }
    bounds::checked(
        source,
        &experiment.trials,
        "experiment.trials",
        bounds::TRIALS,
    )?;
    bounds::checked(
        source,
        &experiment.workers,
        "experiment.workers",
        bounds::WORKERS,
    )?;
    Ok(())
}

/// The loop's settings from `[limits]` and `[images]`, every number checked against its range
/// ([`bounds`]).
fn trial_settings(source: &Source, file: &ConfigFile) -> Result<TrialSettings, SourceError> {
    let limits = &file.limits;
    let ticks = |seconds: &Spanned<f64>, field: &str| -> Result<u32, SourceError> {
        let value = bounds::checked(source, seconds, field, bounds::ATTEMPT_SECONDS)?;
        Ok((value * f64::from(CONTROL_HZ)).round() as u32)
    };
    let far = bounds::checked(source, &limits.far, "limits.far", bounds::FAR)?;
    let start_jitter = bounds::checked(
        source,
        &limits.start_jitter,
        "limits.start_jitter",
        bounds::START_JITTER,
    )?;
    let mut settings = TrialSettings {
        max_rounds: bounds::checked(
            source,
            &limits.max_rounds,
            "limits.max_rounds",
            bounds::ROUNDS,
        )?,
        max_format_failures: bounds::checked(
            source,
            &limits.max_format_failures,
            "limits.max_format_failures",
            bounds::FORMAT_FAILURES,
        )?,
        start_jitter,
        images: ImageSettings {
            views: file.images.views,
            size: bounds::checked(source, &file.images.size, "images.size", bounds::IMAGE_SIZE)?,
            top_down: file.images.top_down,
        },
        ..TrialSettings::default()
    };
    if start_jitter == 0.0 {
        settings.start_yaw_jitter = 0.0;
    }
    settings.distance.far = far;
    settings.distance.near = bounds::checked(source, &limits.near, "limits.near", 0.0..=far)?;
    let execution = &mut settings.execution;
    execution.attempts = bounds::checked(
        source,
        &limits.attempts,
        "limits.attempts",
        bounds::ATTEMPTS,
    )?;
    execution.put_attempts = bounds::checked(
        source,
        &limits.put_attempts,
        "limits.put_attempts",
        bounds::ATTEMPTS,
    )?;
    execution.navigation_ticks = ticks(&limits.navigation_seconds, "limits.navigation_seconds")?;
    execution.manipulation_ticks =
        ticks(&limits.manipulation_seconds, "limits.manipulation_seconds")?;
    Ok(settings)
}

/// Every planner and skill name must be built in or a `[plugins.*]` entry.
fn check_names(source: &Source, file: &ConfigFile) -> Result<(), SourceError> {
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
    Ok(())
}

impl Config {
    /// The file it was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The experiment's name (the run directory's name).
    pub fn name(&self) -> &str {
        self.file.experiment.name.get_ref()
    }

    /// The task files and directories, resolved.
    pub fn task_paths(&self) -> &[PathBuf] {
        &self.task_paths
    }

    /// Trials per task.
    pub fn trials(&self) -> u32 {
        *self.file.experiment.trials.get_ref()
    }

    /// The experiment seed every trial's seed derives from.
    pub fn seed(&self) -> u64 {
        self.file.experiment.seed
    }

    /// The directory run directories go under, resolved.
    pub fn output(&self) -> &Path {
        &self.output
    }

    /// The task ids to run (empty: all).
    pub fn only(&self) -> &[String] {
        self.file.experiment.only.get_ref()
    }

    /// An error about `field` of `[experiment]`, at its place in the file.
    pub fn error(&self, field: ExperimentField, message: impl Into<String>) -> SourceError {
        let experiment = &self.file.experiment;
        let (span, name) = match field {
            ExperimentField::Tasks => (experiment.tasks.span(), "experiment.tasks"),
            ExperimentField::Only => (experiment.only.span(), "experiment.only"),
        };
        self.source.error_at(span, name, message)
    }

    /// Trials at once as written (0: decided by the experiment, see
    /// [`super::Experiment::workers`]).
    pub fn workers(&self) -> u32 {
        *self.file.experiment.workers.get_ref()
    }

    /// Whether `workers` may exceed the cores (`experiment.oversubscribe`).
    pub fn oversubscribe(&self) -> bool {
        self.file.experiment.oversubscribe
    }

    /// The planner's name as written: a built-in planner or a `[plugins.*]` entry.
    pub fn planner_name(&self) -> &str {
        self.file.planner.name.get_ref()
    }

    /// The skill name bound to each action.
    pub fn skill_bindings(&self) -> BTreeMap<Action, String> {
        self.file.skills.bindings()
    }

    /// The loop's settings.
    pub fn settings(&self) -> &TrialSettings {
        &self.settings
    }

    /// The `[plugins.*]` entries, resolved, by name.
    pub fn plugins(&self) -> &BTreeMap<String, PluginSpec> {
        &self.plugins
    }

    /// The `[plugins.NAME]` entry `name`, when there is one.
    pub fn plugin(&self, name: &str) -> Option<&PluginSpec> {
        self.plugins.get(name)
    }

    /// The `llm` planner's settings, when the planner is the built-in `llm` planner.
    pub fn llm(&self) -> Option<&LlmSettings> {
        self.llm
            .as_ref()
            .filter(|_| llm::is_llm(self.planner_name(), &self.file))
    }

    /// Planner options with path-like values (`script`, `run`) resolved against the config file.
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

    /// The configuration as resolved (every default filled in, the overrides applied), as TOML.
    pub fn resolved_toml(&self) -> Result<String, toml::ser::Error> {
        toml::to_string_pretty(&self.file)
    }

    /// This configuration with another planner (a built-in one or a `[plugins.*]` entry) and its
    /// options.
    pub fn with_planner(mut self, name: &str, options: BTreeMap<String, String>) -> Config {
        self.file.planner.name = Spanned::new(0..0, name.to_string());
        self.file.planner.options = options;
        self
    }

    /// This configuration with `trials` trials per task (at least 1).
    pub fn with_trials(mut self, trials: u32) -> Config {
        self.file.experiment.trials = Spanned::new(0..0, trials.max(1));
        self
    }

    /// This configuration in execution setting `profile`, every `[world]` field the profile's.
    pub fn with_profile(mut self, profile: crate::world::Profile) -> Config {
        self.settings.world = profile.settings();
        world::write_back(&mut self.file.world, profile, &self.settings.world);
        self.file
            .skills
            .follow_observation(self.settings.world.observation);
        self
    }

    /// This configuration with `action` bound to the skill `name` (a built-in skill or a
    /// `[plugins.*]` entry); `None` when there is no such skill or the action takes none.
    pub fn with_skill(mut self, action: Action, name: &str) -> Option<Config> {
        let known = homie_skills::SKILL_NAMES.contains(&name) || self.plugins.contains_key(name);
        let slot = self.file.skills.slot_mut(action).filter(|_| known)?;
        // A non-empty span marks the binding as chosen (here by an option), so a later profile
        // does not rebind it ([`raw::SkillsSection::follow_observation`]).
        *slot = Spanned::new(1..1, name.to_string());
        Some(self)
    }

    /// This configuration with `experiment.oversubscribe` set: `workers` may exceed the cores.
    pub fn with_oversubscribe(mut self, oversubscribe: bool) -> Config {
        self.file.experiment.oversubscribe = oversubscribe;
        self
    }

    /// This configuration running `workers` trials at once (0: decided by the experiment).
    pub fn with_workers(mut self, workers: u32) -> Config {
        self.file.experiment.workers = Spanned::new(0..0, workers);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plugins::Transport;
    use homie_plugin_api::ObservationMode;
    use std::time::Duration;

    fn write(dir: &Path, text: &str) -> PathBuf {
        let path = dir.join("config.toml");
        std::fs::write(&path, text).expect("write config");
        path
    }

    const MINIMAL: &str =
        "[experiment]\nname = \"x\"\ntasks = [\"tasks\"]\n\n[planner]\nname = \"oracle\"\n";

    /// The configuration block of the README, which documents every field with its default.
    fn readme_block() -> String {
        let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md"))
            .expect("README.md");
        let section = readme
            .split_once("### Configuration")
            .map(|(_, rest)| rest)
            .expect("a configuration section");
        let (_, block) = section.split_once("```toml\n").expect("a toml block");
        let (block, _) = block.split_once("```").expect("a closed block");
        block.to_string()
    }

    #[test]
    fn the_readme_documents_exactly_the_defaults() {
        let base = Path::new("config.toml");
        let documented =
            from_source(&Source::inline("README.md", &readme_block()), base).expect("valid");
        let required = "[experiment]\nname = \"default\"\ntasks = [\"scenes/tasks\"]\n\n\
                        [planner]\nname = \"oracle\"\n\n\
                        [llm]\nbase_url = \"http://127.0.0.1:8080/v1\"\nmodel = \"smollm2\"\n";
        let defaults = from_source(&Source::inline("required", required), base).expect("valid");
        assert_eq!(
            documented.resolved_toml().expect("encodes"),
            defaults.resolved_toml().expect("encodes")
        );
        assert_eq!(documented.settings(), defaults.settings());
        assert_eq!(documented.settings(), &TrialSettings::default());
        assert_eq!(
            documented.llm.as_ref(),
            Some(&LlmSettings::new("http://127.0.0.1:8080/v1", "smollm2"))
        );
    }

    #[test]
    fn defaults_fill_an_emmoe_setup() {
        let dir = tempfile::tempdir().expect("tempdir");
        let config = load(&write(dir.path(), MINIMAL)).expect("valid");
        assert_eq!(config.trials(), 3);
        assert_eq!(config.settings().max_rounds, 20);
        assert_eq!(config.settings().max_format_failures, 5);
        assert_eq!(config.settings().execution.attempts, 3);
        assert_eq!(config.settings().execution.put_attempts, 1);
        assert_eq!(config.settings().execution.navigation_ticks, 1800);
        assert_eq!(config.task_paths(), vec![dir.path().join("tasks")]);
        assert_eq!(config.skill_bindings()[&Action::GoTo], "navigate");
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
        let settings = config.llm().expect("settings");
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
    fn the_world_takes_its_profile_then_each_field_written() {
        use crate::world::{NoiseSettings, Profile};
        use homie_plugin_api::GraspModel;
        let dir = tempfile::tempdir().expect("tempdir");
        let config = load(&write(dir.path(), MINIMAL)).expect("minimal config");
        assert_eq!(config.settings().world, Profile::Emmoe.settings());
        assert!(
            config
                .resolved_toml()
                .expect("encodes")
                .contains("profile = \"emmoe\"")
        );

        let text = format!("{MINIMAL}\n[world]\nprofile = \"realistic\"\n");
        let config = load(&write(dir.path(), &text)).expect("realistic");
        assert_eq!(config.settings().world, Profile::Realistic.settings());

        let text = format!(
            "{MINIMAL}\n[world]\nprofile = \"realistic\"\ngrasp = \"magic\"\n\n\
             [world.noise]\nlidar_dropout = 0.5\n"
        );
        let config = load(&write(dir.path(), &text)).expect("overridden");
        let world = config.settings().world;
        assert_eq!(world.grasp, GraspModel::Magic);
        assert_eq!(world.noise.lidar_dropout, 0.5);
        assert_eq!(
            world.noise.lidar_range,
            NoiseSettings::REALISTIC.lidar_range
        );
        // The resolved copy reads back as the same setting.
        let copy = write(dir.path(), &config.resolved_toml().expect("encodes"));
        assert_eq!(load(&copy).expect("resolved copy").settings().world, world);
    }

    #[test]
    fn bad_world_settings_name_their_line_and_field() {
        let dir = tempfile::tempdir().expect("tempdir");
        for (section, line, field) in [
            ("[world]\nprofile = \"hard\"\n", 9, "world.profile"),
            ("[world]\ngrasp = \"sticky\"\n", 9, "world.grasp"),
            (
                "[world.noise]\nlidar_range = -0.1\n",
                9,
                "world.noise.lidar_range",
            ),
            (
                "[world.noise]\ntarget_yaw = 0.0\nlidar_dropout = 1.0\n",
                10,
                "world.noise.lidar_dropout",
            ),
            (
                "[world.noise]\narm_tracking = nan\n",
                9,
                "world.noise.arm_tracking",
            ),
            ("[world]\nobservation = \"x-ray\"\n", 9, "world.observation"),
            (
                "[world.noise]\ndetector_miss = 1.0\n",
                9,
                "world.noise.detector_miss",
            ),
            (
                "[world.noise]\ndetector_false_positive = -0.5\n",
                9,
                "world.noise.detector_false_positive",
            ),
        ] {
            let text = format!("{MINIMAL}\n{section}");
            let err = load(&write(dir.path(), &text)).expect_err(section);
            assert_eq!((err.line, err.field.as_str()), (line, field), "{err}");
        }
        let text = format!("{MINIMAL}\n[world.noise]\nlidar_rnage = 0.1\n");
        let err = load(&write(dir.path(), &text)).expect_err("typo");
        assert_eq!(err.line, 9, "{err}");
        assert!(err.message.contains("lidar_rnage"), "{err}");
    }

    #[test]
    fn perception_binds_go_to_and_pick_to_their_camera_skills_unless_the_file_names_one() {
        let dir = tempfile::tempdir().expect("tempdir");
        let text = format!("{MINIMAL}\n[world]\nprofile = \"perception\"\n");
        let config = load(&write(dir.path(), &text)).expect("perception config");
        let world = config.settings().world;
        assert_eq!(world.observation, ObservationMode::Perception);
        assert!(world.noise.detector_miss > 0.0 && world.noise.detector_false_positive > 0.0);
        assert_eq!(config.skill_bindings()[&Action::GoTo], "explore");
        assert_eq!(config.skill_bindings()[&Action::Pick], "look_pick");
        assert_eq!(config.skill_bindings()[&Action::Put], "put");
        // Back to privileged: back to navigate and pick.
        let config = config.with_profile(crate::world::Profile::Emmoe);
        assert_eq!(config.skill_bindings()[&Action::GoTo], "navigate");
        assert_eq!(config.skill_bindings()[&Action::Pick], "pick");
        // A skill the file names stays, whatever the profile.
        let text = format!(
            "{MINIMAL}\n[skills]\ngo_to = \"navigate\"\n[world]\nobservation = \"perception\"\n"
        );
        let config = load(&write(dir.path(), &text)).expect("config");
        assert_eq!(config.skill_bindings()[&Action::GoTo], "navigate");
        let config = config
            .with_skill(Action::GoTo, "explore")
            .expect("built-in");
        assert_eq!(config.skill_bindings()[&Action::GoTo], "explore");
        assert!(
            config
                .clone()
                .with_skill(Action::GoTo, "teleport")
                .is_none()
        );
        assert!(config.with_skill(Action::End, "explore").is_none());
    }

    #[test]
    fn images_default_to_a_top_down_picture_only() {
        let dir = tempfile::tempdir().expect("tempdir");
        let config = load(&write(dir.path(), MINIMAL)).expect("minimal config");
        let images = config.settings().images;
        assert_eq!(
            (images.views, images.size, images.top_down),
            (false, 224, true)
        );
        let text = format!("{MINIMAL}\n[images]\nviews = true\nsize = 96\ntop_down = false\n");
        let config = load(&write(dir.path(), &text)).expect("images config");
        let images = config.settings().images;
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
        assert_eq!(
            (err.line, err.field.as_str()),
            (10, "plugins.mine.command"),
            "{err}"
        );
        let text = format!("{MINIMAL}\n[plugins.mine]\nmanifest = \"nowhere/plugin.toml\"\n");
        let err = load(&write(dir.path(), &text)).expect_err("missing manifest");
        assert!(err.to_string().contains("nowhere/plugin.toml"), "{err}");
        let text = format!("{MINIMAL}\n[plugins.mine]\ntimeout_seconds = 5\n");
        let err = load(&write(dir.path(), &text)).expect_err("neither");
        assert_eq!(err.field, "plugins.mine.kind", "{err}");
    }
}
