//! The configuration file as written: serde sections with the spans of the fields later checks
//! must point at. Private to the config module; [`super::Config`] is what the rest of the host
//! sees. A field left out takes its default, and every default of the loop comes from
//! [`TrialSettings::default`], so it is written once.

use crate::plugins::entry::PluginTable;
use crate::trial::TrialSettings;
use homie_llm::LlmSettings;
use homie_plugin_api::{Action, CONTROL_HZ, ObservationMode};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use toml::Spanned;

/// A value that was not written (so has no position in the file).
fn unwritten<T>(value: T) -> Spanned<T> {
    Spanned::new(0..0, value)
}

/// The whole file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ConfigFile {
    /// `[experiment]`.
    pub(crate) experiment: ExperimentSection,
    /// `[planner]`.
    pub(crate) planner: PlannerSection,
    /// `[skills]`: action → skill name.
    #[serde(default)]
    pub(crate) skills: SkillsSection,
    /// `[limits]`.
    #[serde(default)]
    pub(crate) limits: LimitsSection,
    /// `[images]`: the pictures each trial renders.
    #[serde(default)]
    pub(crate) images: ImagesSection,
    /// `[world]`: the execution setting (grasp model, noise).
    #[serde(default)]
    pub(crate) world: WorldSection,
    /// `[llm]`: the endpoint and sampling settings of the `llm` planner.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) llm: Option<LlmSettings>,
    /// `[plugins.NAME]`: plugins from outside the host, by name.
    #[serde(default)]
    pub(crate) plugins: BTreeMap<String, PluginTable>,
}

/// `[experiment]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ExperimentSection {
    /// Name of the experiment (the run directory's name).
    pub(crate) name: Spanned<String>,
    /// Task files or directories of task files.
    pub(crate) tasks: Spanned<Vec<String>>,
    /// Trials per task (EMMOE: 3).
    #[serde(default = "default_trials")]
    pub(crate) trials: Spanned<u32>,
    /// Seed of every random choice.
    #[serde(default)]
    pub(crate) seed: u64,
    /// Directory run directories are written under.
    #[serde(default = "default_output")]
    pub(crate) output: String,
    /// Only run tasks whose id is listed (default: all).
    #[serde(default = "default_only")]
    pub(crate) only: Spanned<Vec<String>>,
    /// Trials run at once, each worker with its own planner and skills (0: one per core).
    #[serde(default = "default_workers")]
    pub(crate) workers: Spanned<u32>,
    /// Whether `workers` may exceed the cores (for planners that mostly wait on a server).
    #[serde(default)]
    pub(crate) oversubscribe: bool,
}

fn default_trials() -> Spanned<u32> {
    unwritten(3)
}

fn default_only() -> Spanned<Vec<String>> {
    unwritten(Vec::new())
}

fn default_workers() -> Spanned<u32> {
    unwritten(0)
}

fn default_output() -> String {
    "runs".to_string()
}

/// `[planner]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PlannerSection {
    /// A built-in planner or a `[plugins.*]` entry.
    pub(crate) name: Spanned<String>,
    /// Options passed to the planner (paths are resolved against the config file).
    #[serde(default)]
    pub(crate) options: BTreeMap<String, String>,
}

/// The built-in skill for `action` under an observation mode: the privileged skills
/// (`navigate`, `pick`, …) on privileged state; `explore` and `look_pick` under perception, where
/// Go to and Pick must find their target with the camera.
fn builtin_skill(action: Action, observation: ObservationMode) -> &'static str {
    let perceives = observation == ObservationMode::Perception;
    match action {
        Action::GoTo if perceives => "explore",
        Action::GoTo => "navigate",
        Action::Pick if perceives => "look_pick",
        Action::Pick => "pick",
        Action::Put => "put",
        Action::Open => "open",
        Action::Close => "close",
        Action::End => "",
    }
}

/// `[skills]`: the skill bound to each action.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct SkillsSection {
    /// Skill for Go to.
    pub(crate) go_to: Spanned<String>,
    /// Skill for Pick.
    pub(crate) pick: Spanned<String>,
    /// Skill for Put.
    pub(crate) put: Spanned<String>,
    /// Skill for Open.
    pub(crate) open: Spanned<String>,
    /// Skill for Close.
    pub(crate) close: Spanned<String>,
}

impl Default for SkillsSection {
    /// Each action bound to the built-in skill of its name.
    fn default() -> Self {
        let skill =
            |action| unwritten(builtin_skill(action, ObservationMode::Privileged).to_string());
        SkillsSection {
            go_to: skill(Action::GoTo),
            pick: skill(Action::Pick),
            put: skill(Action::Put),
            open: skill(Action::Open),
            close: skill(Action::Close),
        }
    }
}

impl SkillsSection {
    /// Each action whose skill the file (or an option: any binding with a position) does not
    /// name bound to the built-in skill for `observation`: `navigate` and `pick` on privileged
    /// state, `explore` and `look_pick` under perception.
    pub(crate) fn follow_observation(&mut self, observation: ObservationMode) {
        for action in Action::ALL {
            if let Some(slot) = self.slot_mut(action).filter(|s| s.span() == (0..0)) {
                *slot = unwritten(builtin_skill(action, observation).to_string());
            }
        }
    }

    /// Each action with the name bound to it, as written.
    pub(crate) fn spanned(&self) -> [(Action, &Spanned<String>); 5] {
        [
            (Action::GoTo, &self.go_to),
            (Action::Pick, &self.pick),
            (Action::Put, &self.put),
            (Action::Open, &self.open),
            (Action::Close, &self.close),
        ]
    }

    /// The binding of `action`, to set.
    pub(crate) fn slot_mut(&mut self, action: Action) -> Option<&mut Spanned<String>> {
        match action {
            Action::GoTo => Some(&mut self.go_to),
            Action::Pick => Some(&mut self.pick),
            Action::Put => Some(&mut self.put),
            Action::Open => Some(&mut self.open),
            Action::Close => Some(&mut self.close),
            Action::End => None,
        }
    }

    /// The bindings as a map.
    pub(crate) fn bindings(&self) -> BTreeMap<Action, String> {
        self.spanned()
            .into_iter()
            .map(|(action, name)| (action, name.get_ref().clone()))
            .collect()
    }
}

/// `[limits]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct LimitsSection {
    /// Most rounds per trial.
    pub(crate) max_rounds: Spanned<u32>,
    /// Unparseable answers allowed in one round before a forced End.
    pub(crate) max_format_failures: Spanned<u32>,
    /// Attempts for go to, pick, open, close.
    pub(crate) attempts: Spanned<u32>,
    /// Attempts for put.
    pub(crate) put_attempts: Spanned<u32>,
    /// Time budget of one navigation attempt, simulated seconds.
    pub(crate) navigation_seconds: Spanned<f64>,
    /// Time budget of one manipulation attempt, simulated seconds.
    pub(crate) manipulation_seconds: Spanned<f64>,
    /// D1 distance, m.
    pub(crate) far: Spanned<f64>,
    /// D2 distance, m.
    pub(crate) near: Spanned<f64>,
    /// Random offset of the robot's start position, m (0 for none).
    pub(crate) start_jitter: Spanned<f64>,
}

/// Control ticks as simulated seconds.
fn seconds(ticks: u32) -> f64 {
    f64::from(ticks) / f64::from(CONTROL_HZ)
}

impl Default for LimitsSection {
    /// The limits of [`TrialSettings::default`].
    fn default() -> Self {
        let settings = TrialSettings::default();
        let execution = settings.execution;
        LimitsSection {
            max_rounds: unwritten(settings.max_rounds),
            max_format_failures: unwritten(settings.max_format_failures),
            attempts: unwritten(execution.attempts),
            put_attempts: unwritten(execution.put_attempts),
            navigation_seconds: unwritten(seconds(execution.navigation_ticks)),
            manipulation_seconds: unwritten(seconds(execution.manipulation_ticks)),
            far: unwritten(settings.distance.far),
            near: unwritten(settings.distance.near),
            start_jitter: unwritten(settings.start_jitter),
        }
    }
}

/// `[images]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct ImagesSection {
    /// Render the four first-person views each round, send them to the planner and save them.
    pub(crate) views: bool,
    /// Side of each square view, pixels (16 to 1024).
    pub(crate) size: Spanned<u32>,
    /// Save a top-down picture of every trial.
    pub(crate) top_down: bool,
}

impl Default for ImagesSection {
    /// The pictures of [`TrialSettings::default`].
    fn default() -> Self {
        let images = TrialSettings::default().images;
        ImagesSection {
            views: images.views,
            size: unwritten(images.size),
            top_down: images.top_down,
        }
    }
}

/// `[world]`: the execution setting. Every field left out takes the profile's value; after
/// validation the section is rewritten with every value filled in (the resolved copy shows
/// them all).
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct WorldSection {
    /// `emmoe` (default), `realistic` or `perception`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) profile: Option<Spanned<String>>,
    /// `privileged` or `perception`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) observation: Option<Spanned<String>>,
    /// `magic` or `physical`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) grasp: Option<Spanned<String>>,
    /// `[world.noise]`.
    pub(crate) noise: NoiseSection,
}

/// `[world.noise]`: the noise models' standard deviations (see
/// [`NoiseSettings`](crate::world::NoiseSettings)).
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct NoiseSection {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) base_velocity_scale: Option<Spanned<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) base_heading_drift: Option<Spanned<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) odometry_translation: Option<Spanned<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) odometry_rotation: Option<Spanned<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) arm_tracking: Option<Spanned<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) lidar_range: Option<Spanned<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) lidar_dropout: Option<Spanned<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) target_position: Option<Spanned<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) target_yaw: Option<Spanned<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) detector_miss: Option<Spanned<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) detector_false_positive: Option<Spanned<f64>>,
}

impl NoiseSection {
    /// Every field, by its name in [`NoiseSettings::fields`](crate::world::NoiseSettings::fields)
    /// order.
    pub(crate) fn fields_mut(&mut self) -> [&mut Option<Spanned<f64>>; 11] {
        [
            &mut self.base_velocity_scale,
            &mut self.base_heading_drift,
            &mut self.odometry_translation,
            &mut self.odometry_rotation,
            &mut self.arm_tracking,
            &mut self.lidar_range,
            &mut self.lidar_dropout,
            &mut self.target_position,
            &mut self.target_yaw,
            &mut self.detector_miss,
            &mut self.detector_false_positive,
        ]
    }
}
