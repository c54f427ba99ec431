//! The skill contract: a closed-loop policy stepped at the control rate.
//!
//! Life cycle of one execution attempt: [`Skill::begin`] with a [`SkillRequest`], then
//! [`Skill::step`] once per control tick with a fresh [`SkillObservation`] until the skill reports
//! [`SkillStatus::Done`] or [`SkillStatus::Failed`] (or the host's time budget runs out), then
//! [`Skill::end`]. The host clamps every command to the robot's limits and judges success itself
//! from the physical world, never from the skill's word.

use crate::kinematics::{ARM_DOF, RobotSpec};
use crate::perception::{CameraFrame, CameraModel, CameraRequest, Detection, ObservationMode};
use crate::{Action, ApiVersion, PluginError};
use serde::{Deserialize, Serialize};

/// What a skill says about itself.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SkillInfo {
    /// Name offered to planners on the `Model:` line and shown in reports.
    pub name: String,
    /// The skill's own version.
    pub version: String,
    /// The plugin API version it was built against.
    pub api_version: ApiVersion,
    /// The actions it implements.
    pub actions: Vec<Action>,
    /// Whether it can work under [`ObservationMode::Perception`] (no target pose, no map).
    /// Absent (false) in plugins before API 0.4: the host gives such a skill the privileged
    /// observation whatever the setting, and records that it did.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub perception: bool,
    /// The head camera it wants, if any (API 0.4): frames arrive in
    /// [`SkillObservation::camera`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<CameraRequest>,
    /// The execution profiles (`[world] profile` names: `emmoe`, `realistic`, `perception`) the
    /// skill is meant to work under (API 0.5); `homie conformance` runs its cases under each.
    /// Empty (or absent, before 0.5): [`SkillInfo::declared_profiles`]' default.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub profiles: Vec<String>,
}

impl SkillInfo {
    /// The profiles the skill works under: [`SkillInfo::profiles`] when it names any, else
    /// `emmoe`, and `perception` too for a skill that takes the perception observation.
    pub fn declared_profiles(&self) -> Vec<String> {
        if !self.profiles.is_empty() {
            return self.profiles.clone();
        }
        let mut profiles = vec!["emmoe".to_string()];
        if self.perception {
            profiles.push("perception".to_string());
        }
        profiles
    }

    /// A skill of this API version for `actions` that takes the privileged observation and no
    /// camera.
    pub fn new(name: impl Into<String>, version: impl Into<String>, actions: Vec<Action>) -> Self {
        SkillInfo {
            name: name.into(),
            version: version.into(),
            api_version: crate::API_VERSION,
            actions,
            perception: false,
            camera: None,
            profiles: Vec::new(),
        }
    }
}

/// What kind of thing a target is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TargetKind {
    /// A small dynamic object (can be graspable).
    Object,
    /// Furniture, possibly articulated.
    Furniture,
    /// A room (only as a navigation target).
    Room,
}

/// The kind of an articulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// A door on a hinge; position in rad.
    Revolute,
    /// A drawer on a slide; position in m.
    Prismatic,
}

/// An articulation (door hinge or drawer slide). Its position grows as it opens.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointInfo {
    /// Hinge or slide.
    pub kind: JointKind,
    /// A point on the hinge axis (revolute) or the slide's origin (prismatic), world frame.
    pub anchor: [f64; 3],
    /// Unit axis in the world frame: the hinge axis (opening is a right-handed rotation about
    /// it) or the direction a drawer slides out when it opens.
    pub axis: [f64; 3],
    /// Current position.
    pub position: f64,
    /// Lower limit (closed).
    pub lower: f64,
    /// Upper limit (fully open).
    pub upper: f64,
    /// The host counts the joint as open at or above this position.
    pub open_threshold: f64,
    /// The host counts the joint as closed at or below this position.
    pub closed_threshold: f64,
    /// Current handle position, world frame.
    pub handle: [f64; 3],
    /// The opening direction (API 0.6): the horizontal unit vector along which the handle starts
    /// to move when the closed joint opens, pointing out of the furniture towards where the
    /// robot operates it. A drawer slides out along it; for a door it is the tangent of the
    /// handle's circle at the closed position (within a few degrees of the panel's normal).
    /// Derived from the joint's geometry, not from how a scene was authored. Absent from hosts
    /// before 0.6 (compute it from `axis`, `anchor` and the handle at `lower` then).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub front: Option<[f64; 2]>,
}

/// A horizontal surface something can be put on: a receptacle top or a container's floor/shelf.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Surface {
    /// Centre of the surface plane, world frame (`z` is the plane's height).
    pub center: [f64; 3],
    /// Orientation of the surface rectangle about z.
    pub yaw: f64,
    /// Half sizes of the rectangle along its own x and y.
    pub half_size: [f64; 2],
    /// Whether the surface is inside a container (the robot must reach in).
    pub inside: bool,
    /// Whether that container is closed now (not open past its open threshold), so it must be
    /// opened before anything on this surface can be reached. Added in API 0.2.
    #[serde(default)]
    pub closed: bool,
    /// Whether the surface moves with the container's door or drawer (API 0.6): a drawer's
    /// floor. It is `inside` like a fridge shelf, but once the drawer is open it is reached from
    /// above (its `clearance` is the free height above it then), where a shelf is reached from
    /// the front, under the shelf or top above it. Absent (false) from hosts before 0.6.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub on_link: bool,
    /// Free height above the plane, m.
    pub clearance: f64,
    /// Footprints of objects already on it: `[x, y, radius]` in the world frame.
    pub occupied: Vec<[f64; 3]>,
}

/// Everything a skill is told about its target at the start of an attempt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TargetInfo {
    /// Numeric id used on the per-tick path ([`GripperState::holding`]).
    pub id: u32,
    /// Scene name.
    pub name: String,
    /// Object, furniture or room.
    pub kind: TargetKind,
    /// Centre of the target's bounding box, world frame.
    pub position: [f64; 3],
    /// Orientation of the bounding box about z.
    pub yaw: f64,
    /// Half extents of the bounding box in its own frame.
    pub half_extents: [f64; 3],
    /// The articulation that opens it, if openable.
    pub joint: Option<JointInfo>,
    /// Surfaces objects can be put on or in.
    pub surfaces: Vec<Surface>,
    /// For objects: the surface it rests on, if any (its clearance tells whether a top-down
    /// approach fits).
    pub support: Option<Surface>,
    /// Go to only, privileged observation only (API 0.6): admissible end poses `[x, y, yaw]`,
    /// best first, at most [`MAX_VIEWPOINTS`], as Habitat gives navigation viewpoints. Each is a
    /// base pose the robot can reach from where it stands at the attempt's start (on the
    /// request's map, with the base's radius and a small margin), where the host's Go to check
    /// passes, and from which the built-in skills perform every interaction the target affords:
    /// in front of a door or drawer and outside a door's swing; beside furniture within
    /// 0.40–0.75 m of its footprint (0.95 m when nothing nearer is free); inside a room, away
    /// from its walls. The yaw faces the target's centre (rooms: any yaw passes; it faces the
    /// room's centre). Empty when no such pose is reachable, for other actions, under perception,
    /// and from hosts before 0.6.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub viewpoints: Vec<[f64; 3]>,
}

/// The most viewpoints a Go to request carries ([`TargetInfo::viewpoints`]).
pub const MAX_VIEWPOINTS: usize = 8;

/// A 2-D occupancy grid of the static scene at the base's height (articulated parts in their
/// current state included, small objects excluded), not inflated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OccupancyGrid {
    /// World `[x, y]` of the outer corner of cell (0, 0).
    pub origin: [f64; 2],
    /// Cell size, m.
    pub resolution: f64,
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// Row-major cells (`index = y * width + x`): 0 free, 1 occupied.
    pub cells: Vec<u8>,
}

impl OccupancyGrid {
    /// Whether cell `(x, y)` is inside the grid and occupied; cells outside count as occupied.
    pub fn is_occupied(&self, x: i64, y: i64) -> bool {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return true;
        }
        self.cells
            .get(y as usize * self.width + x as usize)
            .is_none_or(|&c| c != 0)
    }

    /// The cell containing world point `[x, y]` (possibly outside the grid).
    pub fn cell_of(&self, p: [f64; 2]) -> (i64, i64) {
        (
            ((p[0] - self.origin[0]) / self.resolution).floor() as i64,
            ((p[1] - self.origin[1]) / self.resolution).floor() as i64,
        )
    }

    /// World `[x, y]` of the centre of cell `(x, y)`.
    pub fn center_of(&self, x: i64, y: i64) -> [f64; 2] {
        [
            self.origin[0] + (x as f64 + 0.5) * self.resolution,
            self.origin[1] + (y as f64 + 0.5) * self.resolution,
        ]
    }
}

/// How the world grasps objects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GraspModel {
    /// Habitat's magic grasp (EMMOE's): closing the gripper within
    /// [`RobotSpec::grasp_radius`](crate::RobotSpec::grasp_radius) of an object's surface fixes it
    /// to the gripper ([`GripperCommand::Close`]).
    #[default]
    Magic,
    /// Two fingers ([`GripperSpec`](crate::kinematics::GripperSpec)) on prismatic joints close
    /// with a bounded force: an object is held only while both touch it, by friction, and slips
    /// or drops when the grasp is poor or the motion too fast. Handles the same way: each is a
    /// bar the pads must close round, held by their friction.
    Physical,
}

/// The request starting one execution attempt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkillRequest {
    /// The action to perform.
    pub action: Action,
    /// The target (for Put: the object being placed).
    pub target: TargetInfo,
    /// For Put: where to place the object.
    pub place: Option<TargetInfo>,
    /// The robot.
    pub robot: RobotSpec,
    /// Occupancy grid of the scene.
    pub map: OccupancyGrid,
    /// Control ticks allowed for this attempt.
    pub budget_ticks: u32,
    /// Attempt number within the subtask, from 1.
    pub attempt: u32,
    /// Seed for any randomness the skill uses.
    pub seed: u64,
    /// How the world grasps (absent: magic, as before this field existed).
    #[serde(default)]
    pub grasp: GraspModel,
    /// What this attempt observes (API 0.4; absent: privileged). Under
    /// [`ObservationMode::Perception`], `target` and `place` carry only `id`, `name` and `kind`
    /// (every pose zero, no joint, no surfaces, no support) and `map` is empty (0 × 0).
    #[serde(default, skip_serializing_if = "ObservationMode::is_privileged")]
    pub observation: ObservationMode,
    /// The camera granted for the skill's [`SkillInfo::camera`] request (API 0.4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<CameraModel>,
}

/// State of the gripper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct GripperState {
    /// Whether the gripper is closed.
    pub closed: bool,
    /// Id of the object held: by the magic grasp, or (physical grasp) touched by both fingers.
    pub holding: Option<u32>,
    /// Id of the articulated target whose handle is grasped.
    pub handle: Option<u32>,
    /// Why the host refused the last close of the gripper when it took hold of nothing that was
    /// within reach (absent otherwise, and from hosts before this field existed). Cleared when
    /// the gripper opens.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refused: Option<GraspRefusal>,
}

/// Why the host refused a grasp of something within the grasp radius.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GraspRefusal {
    /// The arm (shoulder, elbow, wrist, grasp point) passes through a door or drawer on the way:
    /// nothing behind a closed front can be grasped.
    ArmThroughLink,
    /// Something lies between the grasp point and the object's surface.
    Occluded,
}

impl GraspRefusal {
    /// The refusal in words, for feedback and journals.
    pub fn describe(self) -> &'static str {
        match self {
            GraspRefusal::ArmThroughLink => "the arm passes through a door or drawer",
            GraspRefusal::Occluded => "something lies between the grasp point and the object",
        }
    }
}

/// Per-tick state of the target (all zero, every option absent, under
/// [`ObservationMode::Perception`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TargetState {
    /// Centre of its bounding box, world frame.
    pub position: [f64; 3],
    /// Orientation about z.
    pub yaw: f64,
    /// Joint position, for articulated targets.
    pub joint_position: Option<f64>,
    /// Handle position, world frame, for articulated targets.
    pub handle: Option<[f64; 3]>,
}

/// A planar laser scan at the base's height, taken from the base centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Lidar {
    /// Angle of the first beam relative to the base heading, rad.
    pub angle_min: f64,
    /// Angle between beams, rad (counter-clockwise).
    pub angle_increment: f64,
    /// Longest measurable range, m; beams that hit nothing report this value.
    pub max_range: f64,
    /// Measured ranges from the base centre, m.
    pub ranges: Vec<f64>,
}

/// What a skill observes each control tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkillObservation {
    /// Control tick since [`Skill::begin`], from 0.
    pub tick: u32,
    /// Base pose `[x, y, yaw]`, world frame.
    pub base: [f64; 3],
    /// Base velocity `[v, ω]` actually achieved over the last tick.
    pub base_velocity: [f64; 2],
    /// Arm joint positions.
    pub arm: [f64; ARM_DOF],
    /// Grasp point, world frame.
    pub grasp_point: [f64; 3],
    /// Gripper state.
    pub gripper: GripperState,
    /// Target state.
    pub target: TargetState,
    /// Place state (Put only).
    pub place: Option<TargetState>,
    /// Laser scan.
    pub lidar: Lidar,
    /// The head camera's frame, on the ticks the granted [`CameraModel`] delivers one (API 0.4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<CameraFrame>,
    /// Under perception, with each frame: the detector's box around the target in it, if it
    /// reports one (it misses, and sometimes reports a box around something else).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detection: Option<Detection>,
}

impl TargetState {
    /// The first of its numbers that is not finite: the name in `names` of its position, yaw,
    /// joint position or handle.
    fn first_non_finite(&self, names: [&'static str; 4]) -> Option<&'static str> {
        let handle = self.handle.unwrap_or_default();
        let finite = [
            all_finite(&self.position),
            self.yaw.is_finite(),
            self.joint_position.is_none_or(f64::is_finite),
            all_finite(&handle),
        ];
        names
            .into_iter()
            .zip(finite)
            .find_map(|(field, finite)| (!finite).then_some(field))
    }
}

fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

impl SkillObservation {
    /// The first of its numbers that is not finite, by field name (`base`, `target.position`,
    /// `lidar.ranges`), if any. The host never sends such an observation (JSON has no
    /// non-finite numbers, and a skill could not act on one): the attempt fails instead.
    pub fn first_non_finite(&self) -> Option<&'static str> {
        let own = [
            ("base", all_finite(&self.base)),
            ("base_velocity", all_finite(&self.base_velocity)),
            ("arm", all_finite(&self.arm)),
            ("grasp_point", all_finite(&self.grasp_point)),
            ("lidar.angle_min", self.lidar.angle_min.is_finite()),
            (
                "lidar.angle_increment",
                self.lidar.angle_increment.is_finite(),
            ),
            ("lidar.max_range", self.lidar.max_range.is_finite()),
            ("lidar.ranges", all_finite(&self.lidar.ranges)),
            (
                "detection.score",
                self.detection.as_ref().is_none_or(|d| d.score.is_finite()),
            ),
        ];
        own.into_iter()
            .find_map(|(field, finite)| (!finite).then_some(field))
            .or_else(|| {
                self.target.first_non_finite([
                    "target.position",
                    "target.yaw",
                    "target.joint_position",
                    "target.handle",
                ])
            })
            .or_else(|| {
                self.place.as_ref()?.first_non_finite([
                    "place.position",
                    "place.yaw",
                    "place.joint_position",
                    "place.handle",
                ])
            })
    }
}

/// An arm command.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArmCommand {
    /// Keep the joints where they are.
    Hold,
    /// Joint velocities (m/s, rad/s).
    Velocity([f64; ARM_DOF]),
    /// Joint position targets; the host moves each joint towards its target at up to its
    /// maximum velocity.
    Position([f64; ARM_DOF]),
}

/// A gripper command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GripperCommand {
    /// Leave the gripper as it is.
    Keep,
    /// Open: releases a held object or handle.
    Open,
    /// Close: when the gripper was open, grasps the nearest graspable object whose surface is
    /// within the grasp radius of the grasp point; if there is none, the nearest handle within
    /// it. A held object keeps its pose relative to the gripper frame: origin at the grasp
    /// point, rotated about z by the base yaw plus the shoulder yaw (`arm[1]`), no pitch. Closing
    /// an already closed gripper does nothing (open it first to grasp again).
    Close,
}

/// A skill's own view of its progress.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", tag = "status", content = "reason")]
pub enum SkillStatus {
    /// Still working.
    Running,
    /// The skill believes it succeeded (the host verifies).
    Done,
    /// The skill gave up, with a reason.
    Failed(String),
}

/// One control tick's command.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkillCommand {
    /// Base velocity `[v, ω]`: forward speed (m/s) and turning rate (rad/s).
    pub base: [f64; 2],
    /// Arm command.
    pub arm: ArmCommand,
    /// Gripper command.
    pub gripper: GripperCommand,
    /// Progress.
    pub status: SkillStatus,
}

impl SkillCommand {
    /// Stand still and keep going.
    pub fn idle() -> Self {
        SkillCommand {
            base: [0.0, 0.0],
            arm: ArmCommand::Hold,
            gripper: GripperCommand::Keep,
            status: SkillStatus::Running,
        }
    }

    /// Stand still and report success.
    pub fn done() -> Self {
        SkillCommand {
            status: SkillStatus::Done,
            ..SkillCommand::idle()
        }
    }

    /// Stand still and report failure.
    pub fn failed(reason: impl Into<String>) -> Self {
        SkillCommand {
            status: SkillStatus::Failed(reason.into()),
            ..SkillCommand::idle()
        }
    }
}

/// A low-level skill: a closed-loop policy.
pub trait Skill: Send {
    /// Name, version, API version and implemented actions.
    fn info(&self) -> SkillInfo;

    /// Starts an attempt.
    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError>;

    /// Computes the command for one control tick.
    fn step(&mut self, observation: &SkillObservation) -> Result<SkillCommand, PluginError>;

    /// Ends the attempt (whatever its outcome); releases per-attempt state.
    fn end(&mut self) {}

    /// The longest one call may take before the transport gives up on it (a process or
    /// WebAssembly plugin's per-call deadline); `None` (the default) for a skill without one.
    /// The host counts a failed call that took this long as a time-out.
    fn deadline(&self) -> Option<std::time::Duration> {
        None
    }
}

/// A boxed skill (a `Box<dyn Skill>`, say) is a skill.
impl<T: Skill + ?Sized> Skill for Box<T> {
    fn info(&self) -> SkillInfo {
        (**self).info()
    }

    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
        (**self).begin(request)
    }

    fn step(&mut self, observation: &SkillObservation) -> Result<SkillCommand, PluginError> {
        (**self).step(observation)
    }

    fn end(&mut self) {
        (**self).end()
    }

    fn deadline(&self) -> Option<std::time::Duration> {
        (**self).deadline()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_non_finite_number_of_an_observation_is_named() {
        let text = r#"{"tick":0,"base":[1,2,0],"base_velocity":[0,0],"arm":[0,0,0,0,0],
            "grasp_point":[0,0,1],"gripper":{"closed":false,"holding":null,"handle":null},
            "target":{"position":[3,0,0.5],"yaw":0,"joint_position":null,"handle":null},
            "place":null,"lidar":{"angle_min":0,"angle_increment":0.1,"max_range":5,
            "ranges":[1,2]}}"#;
        let clean: SkillObservation = serde_json::from_str(text).expect("an observation");
        assert_eq!(clean.first_non_finite(), None);
        let mut lidar = clean.clone();
        lidar.lidar.ranges[1] = f64::INFINITY;
        assert_eq!(lidar.first_non_finite(), Some("lidar.ranges"));
        let mut joint = clean.clone();
        joint.target.joint_position = Some(f64::NAN);
        assert_eq!(joint.first_non_finite(), Some("target.joint_position"));
        let mut place = clean;
        place.place = Some(TargetState {
            handle: Some([0.0, f64::NAN, 0.0]),
            ..place.target
        });
        assert_eq!(place.first_non_finite(), Some("place.handle"));
    }

    #[test]
    fn grid_lookup_treats_outside_as_occupied() {
        let grid = OccupancyGrid {
            origin: [-1.0, -1.0],
            resolution: 0.5,
            width: 4,
            height: 2,
            cells: vec![0, 0, 1, 0, 0, 0, 0, 0],
        };
        assert!(!grid.is_occupied(0, 0));
        assert!(grid.is_occupied(2, 0));
        assert!(grid.is_occupied(-1, 0));
        assert!(grid.is_occupied(0, 2));
        assert_eq!(grid.cell_of([0.1, -0.6]), (2, 0));
        assert_eq!(grid.center_of(2, 0), [0.25, -0.75]);
    }

    #[test]
    fn status_serializes_with_reason() {
        let json = serde_json::to_string(&SkillStatus::Failed("blocked".into())).expect("json");
        assert_eq!(json, r#"{"status":"failed","reason":"blocked"}"#);
    }
}
