//! The execution setting of a world: how objects are grasped and how much the robot's actuators
//! and sensors err. `[world]` in the configuration chooses a [`Profile`] and may override each
//! field; docs/plugins.md documents every model with its distribution.

use homie_plugin_api::{GraspModel, ObservationMode};
use serde::{Deserialize, Serialize};

/// A named execution setting: the defaults of every `[world]` field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Profile {
    /// EMMOE's setting (the default): no noise, the magic grasp.
    #[default]
    Emmoe,
    /// Noisy actuation and sensing, and a grasp held by two fingers' friction.
    Realistic,
    /// `realistic` without privileged state: skills that can see find their targets with the
    /// camera, the lidar and a detector that misses and errs.
    Perception,
}

impl Profile {
    /// Every profile, in the order the documentation lists them.
    pub const ALL: [Profile; 3] = [Profile::Emmoe, Profile::Realistic, Profile::Perception];

    /// Its name in the configuration.
    pub fn name(self) -> &'static str {
        match self {
            Profile::Emmoe => "emmoe",
            Profile::Realistic => "realistic",
            Profile::Perception => "perception",
        }
    }

    /// The profile called `name` in the configuration.
    pub fn named(name: &str) -> Option<Profile> {
        Profile::ALL.into_iter().find(|p| p.name() == name)
    }

    /// Every profile's name, comma-separated, for messages.
    pub fn names() -> String {
        let names: Vec<&str> = Profile::ALL.iter().map(|p| p.name()).collect();
        names.join(", ")
    }

    /// The setting it stands for.
    pub fn settings(self) -> WorldSettings {
        match self {
            Profile::Emmoe => WorldSettings::default(),
            Profile::Realistic => WorldSettings {
                observation: ObservationMode::Privileged,
                grasp: GraspModel::Physical,
                noise: NoiseSettings::REALISTIC,
            },
            Profile::Perception => WorldSettings {
                observation: ObservationMode::Perception,
                grasp: GraspModel::Physical,
                noise: NoiseSettings::PERCEPTION,
            },
        }
    }
}

/// What skills observe, how a world grasps and how it errs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WorldSettings {
    /// Privileged (target poses and the map) or perception (sensors only) for the skills that
    /// can take it ([`SkillInfo::perception`](homie_plugin_api::SkillInfo::perception)).
    #[serde(default, skip_serializing_if = "ObservationMode::is_privileged")]
    pub observation: ObservationMode,
    /// Magic (a snap within the grasp radius) or physical (two fingers, held by friction).
    pub grasp: GraspModel,
    /// Actuation and sensing noise.
    pub noise: NoiseSettings,
}

/// The standard deviations (and three probabilities) of the noise models. Every draw comes from one
/// generator seeded by the trial's seed, so a run stays byte-identical; a zero field draws
/// nothing. All noise is Gaussian with mean zero unless stated.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct NoiseSettings {
    /// Relative error of the achieved base velocity: each control tick `v` and `ω` are each
    /// multiplied by `1 + ε`, `ε ~ N(0, σ²)`.
    pub base_velocity_scale: f64,
    /// A turning-rate bias, rad/s, drawn once per attempt, added to `ω` while the base is
    /// commanded to move.
    pub base_heading_drift: f64,
    /// Odometry translation error: each tick's measured displacement gets, along each of the
    /// base's axes, an error of variance `σ² · d` for a true displacement of `d` m (σ in m/√m).
    /// Odometry is anchored at the true pose when each attempt begins.
    pub odometry_translation: f64,
    /// Odometry heading error: each tick's measured turn gets an error of variance
    /// `σ² · (d + |Δθ|)` (σ in rad/√(m + rad)).
    pub odometry_rotation: f64,
    /// Steady-state error of each arm joint's position control, rad (revolute joints; the lift
    /// is exact), drawn once per attempt and joint: the joint settles at its target plus it.
    pub arm_tracking: f64,
    /// Range error of each lidar beam that hits something, m (clamped to `[0, max_range]`).
    pub lidar_range: f64,
    /// Probability that a beam returns nothing (reports `max_range`), in `[0, 1)`.
    pub lidar_dropout: f64,
    /// Error of the target's (and the place's) position as the skill is told it, m per axis,
    /// drawn once per attempt: every point of the target's description moves by it.
    pub target_position: f64,
    /// Error of the target's (and the place's) yaw as the skill is told it, rad, per attempt.
    pub target_yaw: f64,
    /// Probability that the detector reports nothing in a camera frame that shows the target,
    /// in `[0, 1)`.
    #[serde(default)]
    pub detector_miss: f64,
    /// Probability that the detector, in a frame where it does not see the target, reports the
    /// box of another entity in view instead, in `[0, 1)`.
    #[serde(default)]
    pub detector_false_positive: f64,
}

/// Largest standard deviation a noise field accepts (a larger one makes every skill fail and
/// is almost certainly a typo).
pub const MAX_SIGMA: f64 = 1.0;

impl NoiseSettings {
    /// The `realistic` profile's noise: a mobile base with uncalibrated wheels and a consumer
    /// lidar, an arm that settles within a few milliradians, a target pose estimated to 1 cm.
    pub const REALISTIC: NoiseSettings = NoiseSettings {
        base_velocity_scale: 0.05,
        base_heading_drift: 0.02,
        odometry_translation: 0.01,
        odometry_rotation: 0.005,
        arm_tracking: 0.004,
        lidar_range: 0.01,
        lidar_dropout: 0.01,
        target_position: 0.01,
        target_yaw: 0.02,
        detector_miss: 0.0,
        detector_false_positive: 0.0,
    };

    /// The `perception` profile's noise: `realistic`'s, and a detector that misses the target
    /// in one frame of ten and, in one of twenty without it, boxes something else.
    pub const PERCEPTION: NoiseSettings = NoiseSettings {
        detector_miss: 0.1,
        detector_false_positive: 0.05,
        ..NoiseSettings::REALISTIC
    };

    /// The fields that are probabilities in `[0, 1)` rather than standard deviations.
    const PROBABILITIES: [&'static str; 3] =
        ["lidar_dropout", "detector_miss", "detector_false_positive"];

    /// Every field with its configuration name.
    pub fn fields(&self) -> [(&'static str, f64); 11] {
        [
            ("base_velocity_scale", self.base_velocity_scale),
            ("base_heading_drift", self.base_heading_drift),
            ("odometry_translation", self.odometry_translation),
            ("odometry_rotation", self.odometry_rotation),
            ("arm_tracking", self.arm_tracking),
            ("lidar_range", self.lidar_range),
            ("lidar_dropout", self.lidar_dropout),
            ("target_position", self.target_position),
            ("target_yaw", self.target_yaw),
            ("detector_miss", self.detector_miss),
            ("detector_false_positive", self.detector_false_positive),
        ]
    }

    /// Every field with its configuration name, to set.
    pub fn fields_mut(&mut self) -> [(&'static str, &mut f64); 11] {
        [
            ("base_velocity_scale", &mut self.base_velocity_scale),
            ("base_heading_drift", &mut self.base_heading_drift),
            ("odometry_translation", &mut self.odometry_translation),
            ("odometry_rotation", &mut self.odometry_rotation),
            ("arm_tracking", &mut self.arm_tracking),
            ("lidar_range", &mut self.lidar_range),
            ("lidar_dropout", &mut self.lidar_dropout),
            ("target_position", &mut self.target_position),
            ("target_yaw", &mut self.target_yaw),
            ("detector_miss", &mut self.detector_miss),
            ("detector_false_positive", &mut self.detector_false_positive),
        ]
    }

    /// What field `name` must be when `value` is out of its range.
    pub fn problem(name: &str, value: f64) -> Option<&'static str> {
        if NoiseSettings::PROBABILITIES.contains(&name) {
            (!(value.is_finite() && (0.0..1.0).contains(&value)))
                .then_some("must be a probability in [0, 1)")
        } else {
            (!(value.is_finite() && (0.0..=MAX_SIGMA).contains(&value)))
                .then_some("must be a standard deviation in [0, 1]")
        }
    }

    /// The first field out of range, with what it must be.
    pub fn invalid_field(&self) -> Option<(&'static str, &'static str)> {
        self.fields()
            .into_iter()
            .find_map(|(name, value)| Some((name, NoiseSettings::problem(name, value)?)))
    }

    /// Whether every field is zero (the world draws no noise at all).
    pub fn is_none(&self) -> bool {
        self.fields().iter().all(|(_, value)| *value == 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn emmoe_is_the_noise_free_magic_default() {
        assert_eq!(Profile::default(), Profile::Emmoe);
        let emmoe = Profile::Emmoe.settings();
        assert_eq!(emmoe.grasp, GraspModel::Magic);
        assert!(emmoe.noise.is_none());
        let realistic = Profile::Realistic.settings();
        assert_eq!(realistic.grasp, GraspModel::Physical);
        assert!(!realistic.noise.is_none());
        assert_eq!(realistic.noise.invalid_field(), None);
    }

    #[test]
    fn out_of_range_noise_names_its_field() {
        let mut noise = NoiseSettings {
            lidar_range: -0.1,
            ..NoiseSettings::default()
        };
        assert_eq!(noise.invalid_field().map(|f| f.0), Some("lidar_range"));
        noise.lidar_range = f64::NAN;
        assert_eq!(noise.invalid_field().map(|f| f.0), Some("lidar_range"));
        noise.lidar_range = 0.0;
        noise.lidar_dropout = 1.0;
        assert_eq!(noise.invalid_field().map(|f| f.0), Some("lidar_dropout"));
        noise.lidar_dropout = 0.5;
        noise.target_yaw = 2.0;
        assert_eq!(noise.invalid_field().map(|f| f.0), Some("target_yaw"));
    }
}
