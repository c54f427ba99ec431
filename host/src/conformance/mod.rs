//! The conformance suite: the same battery of checks on any planner or skill, whatever its
//! transport. `homie conformance NAME` runs it from the command line; a plugin author calls
//! [`check_skill`] or [`check_planner`] from `cargo test`.
//!
//! Skills are run on the canonical micro-scene (`scenes/conformance/micro.toml`) through the
//! host's own executor, so success is judged physically, exactly as in a trial.

mod hand_over;
mod measure;
mod planner;
mod skill;

pub use planner::check_planner;
pub use skill::check_skill;

use serde::{Deserialize, Serialize};

/// Budgets a plugin is checked against.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Budgets {
    /// Largest 99th-percentile latency of one call (a skill's `step`, a planner's `plan`), ms.
    pub p99_ms: f64,
    /// Episodes run to measure memory growth.
    pub episodes: u32,
    /// Largest growth of the host process's resident memory over those episodes, KiB.
    pub memory_growth_kib: u64,
    /// Control ticks one skill case may take.
    pub ticks: u32,
}

impl Default for Budgets {
    fn default() -> Self {
        Budgets {
            p99_ms: 20.0,
            episodes: 100,
            memory_growth_kib: 16 * 1024,
            ticks: 900,
        }
    }
}

/// The verdict of one check.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// It passed.
    Pass,
    /// It failed.
    Fail,
    /// It does not apply (e.g. an action the plugin does not declare).
    Skip,
}

/// One check and its outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// What was checked.
    pub name: String,
    /// The verdict.
    pub verdict: Verdict,
    /// What was observed.
    pub detail: String,
}

impl Check {
    fn new(name: impl Into<String>, passed: bool, detail: impl Into<String>) -> Check {
        Check {
            name: name.into(),
            verdict: if passed { Verdict::Pass } else { Verdict::Fail },
            detail: detail.into(),
        }
    }

    fn skip(name: impl Into<String>, detail: impl Into<String>) -> Check {
        Check {
            name: name.into(),
            verdict: Verdict::Skip,
            detail: detail.into(),
        }
    }
}

/// Call latency figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Latency {
    /// Calls measured.
    pub samples: usize,
    /// Median, µs.
    pub p50_us: f64,
    /// 99th percentile, µs.
    pub p99_us: f64,
}

/// The whole report on one plugin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// The plugin's name.
    pub plugin: String,
    /// `planner` or `skill`.
    pub kind: String,
    /// Every check, in order.
    pub checks: Vec<Check>,
    /// Call latency.
    pub latency: Option<Latency>,
    /// Growth of resident memory over the episodes, KiB (None where it cannot be read).
    pub memory_growth_kib: Option<i64>,
    /// Whether no check failed.
    pub passed: bool,
}

impl Report {
    fn new(
        plugin: String,
        kind: &str,
        checks: Vec<Check>,
        latency: Option<Latency>,
        memory: Option<i64>,
    ) -> Report {
        let passed = checks.iter().all(|c| c.verdict != Verdict::Fail);
        Report {
            plugin,
            kind: kind.to_string(),
            checks,
            latency,
            memory_growth_kib: memory,
            passed,
        }
    }

    /// A readable table.
    pub fn table(&self) -> String {
        let mut out = format!("conformance of {} `{}`\n", self.kind, self.plugin);
        for check in &self.checks {
            let verdict = match check.verdict {
                Verdict::Pass => "pass",
                Verdict::Fail => "FAIL",
                Verdict::Skip => "skip",
            };
            out.push_str(&format!(
                "  {verdict:<4}  {:<34} {}\n",
                check.name, check.detail
            ));
        }
        if let Some(l) = self.latency {
            out.push_str(&format!(
                "  latency: p50 {:.1} µs, p99 {:.1} µs over {} calls\n",
                l.p50_us, l.p99_us, l.samples
            ));
        }
        if let Some(kib) = self.memory_growth_kib {
            out.push_str(&format!("  memory growth: {kib} KiB\n"));
        }
        out.push_str(if self.passed {
            "result: PASS\n"
        } else {
            "result: FAIL\n"
        });
        out
    }
}

/// The canonical micro-scene, compiled in so the suite runs wherever the binary does.
const MICRO_SCENE: &str = include_str!("../../../scenes/conformance/micro.toml");

/// The canonical micro-scene.
pub fn micro_scene() -> Result<crate::scene::Scene, crate::source::SourceError> {
    crate::scene::parse(&crate::source::Source::inline(
        "scenes/conformance/micro.toml",
        MICRO_SCENE,
    ))
}

/// A plugin under test.
pub type Subject = crate::plugins::Plugin;

/// Loads the plugin called `name`: a `plugin.toml` manifest (a path), a `[plugins.*]` entry of
/// `config`, or a built-in skill or planner.
pub fn load_subject(
    name: &str,
    config: Option<&crate::experiment::Config>,
) -> Result<Subject, String> {
    let path = std::path::Path::new(name);
    if path.extension().is_some_and(|e| e == "toml") && path.is_file() {
        let spec = crate::plugins::manifest::load(path, None).map_err(|e| e.to_string())?;
        return spec.open(None).map_err(|e| e.to_string());
    }
    if let Some(spec) = config.and_then(|c| c.plugin(name)) {
        return spec.open(None).map_err(|e| e.to_string());
    }
    if let Some(skill) = homie_skills::builtin_skill(name) {
        return Ok(Subject::Skill(skill));
    }
    if let Ok(planner) = homie_planners::builtin_planner(
        &name.to_lowercase(),
        &homie_planners::PlannerOptions::new(),
    ) {
        return Ok(Subject::Planner(planner));
    }
    Err(format!(
        "no plugin named `{name}` (built-in: {}, {}{})",
        homie_skills::SKILL_NAMES.join(", "),
        homie_planners::builtin_planner_names().join(", "),
        if config.is_some() {
            "; or a [plugins.*] entry of the configuration, or a plugin.toml"
        } else {
            "; or a plugin.toml; pass --config for configured plugins"
        }
    ))
}

/// Runs the battery that fits the plugin.
pub fn check(subject: &mut Subject, budgets: &Budgets) -> Report {
    match subject {
        Subject::Planner(planner) => check_planner(planner.as_mut(), budgets),
        Subject::Skill(skill) => check_skill(skill.as_mut(), budgets),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Budgets for tests that share their process (and its resident memory and cores) with
    /// other tests running in parallel: latency and memory figures are not meaningful there.
    fn shared_process_budgets() -> Budgets {
        Budgets {
            episodes: 10,
            p99_ms: 1e6,
            memory_growth_kib: u64::MAX / 4,
            ..Budgets::default()
        }
    }

    #[test]
    fn every_builtin_skill_conforms() {
        let budgets = shared_process_budgets();
        for name in homie_skills::SKILL_NAMES {
            let mut subject = load_subject(name, None).expect("built-in");
            let report = check(&mut subject, &budgets);
            assert!(report.passed, "{}", report.table());
            assert!(
                report.checks.iter().any(|c| c.verdict == Verdict::Skip),
                "undeclared actions are skipped"
            );
        }
    }

    #[test]
    fn the_oracle_conforms() {
        let mut subject = load_subject("oracle", None).expect("built-in");
        let report = check(&mut subject, &shared_process_budgets());
        assert!(report.passed, "{}", report.table());
    }

    /// Declares Pick but refuses every step.
    struct Refuser;

    impl homie_plugin_api::Skill for Refuser {
        fn info(&self) -> homie_plugin_api::SkillInfo {
            homie_plugin_api::SkillInfo {
                name: "refuser".into(),
                version: "0.1.0".into(),
                api_version: homie_plugin_api::API_VERSION,
                actions: vec![homie_plugin_api::Action::Pick],
                perception: false,
                camera: None,
                profiles: Vec::new(),
            }
        }
        fn begin(
            &mut self,
            _request: &homie_plugin_api::SkillRequest,
        ) -> Result<(), homie_plugin_api::PluginError> {
            Ok(())
        }
        fn step(
            &mut self,
            _observation: &homie_plugin_api::SkillObservation,
        ) -> Result<homie_plugin_api::SkillCommand, homie_plugin_api::PluginError> {
            Err(homie_plugin_api::PluginError::Internal("no".into()))
        }
        fn end(&mut self) {}
    }

    #[test]
    fn a_skill_that_errors_on_valid_input_fails_the_episodes_check() {
        let mut subject = Subject::Skill(Box::new(Refuser));
        let report = check(&mut subject, &shared_process_budgets());
        assert!(!report.passed);
        let episodes = report
            .checks
            .iter()
            .find(|c| c.name.contains("episodes"))
            .expect("an episodes check");
        assert_eq!(episodes.verdict, Verdict::Fail, "{}", report.table());
    }

    /// The built-in pick, declaring the profiles it is given.
    struct Declaring(Vec<&'static str>, homie_skills::Pick);

    impl homie_plugin_api::Skill for Declaring {
        fn info(&self) -> homie_plugin_api::SkillInfo {
            homie_plugin_api::SkillInfo {
                profiles: self.0.iter().map(|p| p.to_string()).collect(),
                ..self.1.info()
            }
        }
        fn begin(
            &mut self,
            request: &homie_plugin_api::SkillRequest,
        ) -> Result<(), homie_plugin_api::PluginError> {
            self.1.begin(request)
        }
        fn step(
            &mut self,
            observation: &homie_plugin_api::SkillObservation,
        ) -> Result<homie_plugin_api::SkillCommand, homie_plugin_api::PluginError> {
            self.1.step(observation)
        }
        fn end(&mut self) {
            self.1.end()
        }
    }

    fn declaring(profiles: Vec<&'static str>) -> Report {
        let skill = Declaring(profiles, homie_skills::Pick::new());
        check(
            &mut Subject::Skill(Box::new(skill)),
            &shared_process_budgets(),
        )
    }

    #[test]
    fn the_cases_run_under_every_declared_profile() {
        let report = declaring(vec!["realistic"]);
        assert!(report.passed, "{}", report.table());
        let names: Vec<&str> = report.checks.iter().map(|c| c.name.as_str()).collect();
        assert!(
            names.contains(&"pick [realistic]: pick the block from the table"),
            "{names:?}"
        );
        assert!(
            !names.contains(&"pick: pick the block from the table"),
            "emmoe not declared"
        );
        // Nothing declared: emmoe alone.
        let plain = declaring(vec![]);
        assert!(
            plain.checks.iter().all(|c| !c.name.contains('[')),
            "{}",
            plain.table()
        );
    }

    #[test]
    fn an_unknown_profile_fails_the_battery_naming_it() {
        let report = declaring(vec!["emmoe", "underwater"]);
        assert!(!report.passed);
        let profiles = report.checks.iter().find(|c| c.name == "profiles");
        let profiles = profiles.expect("a profiles check");
        assert_eq!(profiles.verdict, Verdict::Fail);
        assert!(
            profiles.detail.contains("`underwater`"),
            "{}",
            profiles.detail
        );
    }

    #[test]
    fn unknown_names_are_explained() {
        let error = load_subject("teleporter", None).err().unwrap_or_default();
        assert!(error.contains("no plugin named `teleporter`"), "{error}");
    }
}
