//! The settings of one trial's loop: rounds, re-asks, the robot's start, the pipeline's limits
//! and the pictures it draws. Their defaults are EMMOE's and are written here once; the
//! configuration's defaults are these.

use crate::pipeline::checks::DistanceLimits;
use crate::pipeline::execute::ExecutionLimits;
use crate::pipeline::verify::SuccessCriteria;
use crate::world::WorldSettings;
use serde::{Deserialize, Serialize};

/// Settings of the loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialSettings {
    /// Most rounds per trial.
    pub max_rounds: u32,
    /// Most unparseable answers in one round before the trial is ended.
    pub max_format_failures: u32,
    /// Largest random offset of the robot's start position from the scene's, m.
    pub start_jitter: f64,
    /// Largest random offset of the robot's start heading, rad.
    pub start_yaw_jitter: f64,
    /// Distance check limits.
    pub distance: DistanceLimits,
    /// Execution limits.
    pub execution: ExecutionLimits,
    /// Physical success criteria.
    pub criteria: SuccessCriteria,
    /// Which pictures the trial renders.
    #[serde(default)]
    pub images: ImageSettings,
    /// The execution setting: grasp model and noise.
    #[serde(default)]
    pub world: WorldSettings,
}

/// Which pictures a trial renders.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ImageSettings {
    /// Render the four first-person views every round, send them to the planner
    /// ([`homie_plugin_api::PlanRequest::images`]) and keep them with the trial.
    pub views: bool,
    /// Side of each (square) view, pixels.
    pub size: u32,
    /// Draw a top-down picture of the trial: rooms, furniture, the base's path and the subtasks.
    pub top_down: bool,
}

impl Default for ImageSettings {
    /// No first-person views (224 pixels a side when turned on); a top-down picture.
    fn default() -> Self {
        ImageSettings {
            views: false,
            size: 224,
            top_down: true,
        }
    }
}

impl Default for TrialSettings {
    /// EMMOE's loop: 20 rounds, 5 unparseable answers a round; the start jittered by up to
    /// 0.2 m and 0.3 rad; the pipeline's own defaults.
    fn default() -> Self {
        TrialSettings {
            max_rounds: 20,
            max_format_failures: 5,
            start_jitter: 0.2,
            start_yaw_jitter: 0.3,
            distance: DistanceLimits::default(),
            execution: ExecutionLimits::default(),
            criteria: SuccessCriteria::default(),
            images: ImageSettings::default(),
            world: WorldSettings::default(),
        }
    }
}
