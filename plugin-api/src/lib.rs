//! # homie plugin API
//!
//! The contract between the homie host and its plugins: high-level **planners** (an LLM, a symbolic
//! planner, a human at a prompt) and low-level **skills** (navigation, pick, put, open, close
//! policies). Built-in plugins use only this crate, exactly as a third party would.
//!
//! Everything here is plain data (serde types over `f64` arrays and strings) plus two traits,
//! [`Planner`] and [`Skill`]. No physics-engine or linear-algebra types cross this boundary.
//!
//! ## Conventions
//! - Units are metres, seconds and radians; the world frame is right-handed with **z up**.
//! - A planar pose is `[x, y, yaw]`; yaw is measured counter-clockwise from the world x axis.
//! - The robot base frame has x forward, y left, z up, origin on the floor below the base centre.
//! - Skills run at the control rate ([`CONTROL_HZ`]); the host steps physics at [`PHYSICS_HZ`].

pub mod action;
pub mod digest;
pub mod error;
pub mod ffi;
pub mod kinematics;
pub mod perception;
pub mod planner;
pub mod protocol;
pub mod remote;
pub mod serve;
pub mod skill;
pub mod stream;
pub mod text;
#[cfg(feature = "wasm-guest")]
pub mod wasm_guest;

pub use action::{Action, Subtask, SubtaskParseError};
pub use error::{ErrorKind, PluginError};
pub use kinematics::{ArmSpec, GripperSpec, RobotSpec};
pub use perception::{
    CameraFrame, CameraModel, CameraRequest, Detection, ObservationMode, RawBytes,
};
pub use planner::{
    Goal, GoalKind, HistoryEntry, ModelInfo, Observation, OpenState, PlanRequest, PlanResponse,
    Planner, PlannerInfo, Prompt, Relation, SeenObject, Support, TrialStart, Usage, View,
    ViewDirection, ViewImage,
};
pub use skill::{
    ArmCommand, GraspModel, GraspRefusal, GripperCommand, GripperState, JointInfo, JointKind,
    Lidar, MAX_VIEWPOINTS, OccupancyGrid, Skill, SkillCommand, SkillInfo, SkillObservation,
    SkillRequest, SkillStatus, Surface, TargetInfo, TargetKind, TargetState,
};

use serde::{Deserialize, Serialize};

/// Version of this contract. A host accepts a plugin whose `major` equals its own and whose `minor`
/// is not greater than its own (checked in one place for every transport:
/// [`protocol::accept_api`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct ApiVersion {
    /// Incremented on every incompatible change.
    pub major: u32,
    /// Incremented on every backwards-compatible addition.
    pub minor: u32,
}

impl ApiVersion {
    /// Whether a plugin built against `plugin` can be driven by a host speaking `self`.
    pub fn accepts(self, plugin: ApiVersion) -> bool {
        self.major == plugin.major && plugin.minor <= self.minor
    }
}

impl std::fmt::Display for ApiVersion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}", self.major, self.minor)
    }
}

/// The version of the contract defined by this crate. 0.2 added goal-informed planners
/// ([`PlannerInfo::goal_informed`], [`TrialStart::goals`]), the floor plan
/// ([`TrialStart::rooms`]) and whether a container surface is closed ([`Surface::closed`]); 0.3
/// added first-person images ([`PlanRequest::images`]) and answers that report their usage or
/// their truncation ([`PlanResponse::usage`], [`PlanResponse::truncated`]); 0.4 added the
/// perception observation ([`SkillInfo::perception`], [`SkillRequest::observation`]), the head
/// camera ([`SkillInfo::camera`], [`SkillObservation::camera`]) and the detector
/// ([`SkillObservation::detection`]): the [`perception`] module; 0.5 added the execution
/// profiles a skill declares ([`SkillInfo::profiles`]), which conformance runs it under; 0.6
/// added the conventions between skills to the contract: a door's or drawer's opening direction
/// ([`JointInfo::front`]) and Go to's admissible end poses ([`TargetInfo::viewpoints`]).
pub const API_VERSION: ApiVersion = ApiVersion { major: 0, minor: 6 };

/// Rate at which skills are stepped, in Hz.
pub const CONTROL_HZ: u32 = 30;

/// Rate at which the host steps physics, in Hz (an integer multiple of [`CONTROL_HZ`]).
pub const PHYSICS_HZ: u32 = 120;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn version_compatibility_is_same_major_and_not_newer_minor() {
        let host = ApiVersion { major: 1, minor: 3 };
        assert!(host.accepts(ApiVersion { major: 1, minor: 0 }));
        assert!(host.accepts(ApiVersion { major: 1, minor: 3 }));
        assert!(!host.accepts(ApiVersion { major: 1, minor: 4 }));
        assert!(!host.accepts(ApiVersion { major: 2, minor: 0 }));
        assert_eq!(host.to_string(), "1.3");
    }
}
