//! A small kinematic test simulator standing in for the host's world, so the skills can be
//! tested without rapier.
//!
//! It integrates the base as a unicycle at the control rate (four sub-steps per tick; a
//! sub-step that would bring the base circle into an occupied cell or a door panel is rejected,
//! rotation alone still allowed), moves the arm towards position targets at the joints' speed
//! limits, computes the grasp point by
//! [`ArmSpec::points`](homie_plugin_api::kinematics::ArmSpec::points), implements the magic grasp (on
//! Close, an object whose box is within the grasp radius of the grasp point is held rigidly in a
//! frame that turns with the gripper's yaw, or also with its pitch when [`Sim::held_pitches`]
//! is set; else a handle within the radius is grasped and the joint follows the projection of
//! the grasp point onto its path with a first-order lag, like a stiff spring with damping, and
//! the hold is lost beyond the radius), drops released objects onto the highest surface below
//! them, ray-casts a planar lidar against the grid and the door panels, and produces
//! [`SkillObservation`](homie_plugin_api::SkillObservation)s. [`run`] drives one attempt;
//! [`Sim::reset_arm`] is the host's return to rest between attempts. The simulator keeps statistics the tests assert on: arm points
//! inside solid boxes, rejected base motions, lost holds, released objects' drop heights, and
//! the grasp point's and base's paths. Its `*_success` methods judge like the host.
//!
//! Simplifications: the world map given to skills may differ from the one the base collides
//! with (hidden obstacles); articulated parts below the base's height (drawers) are not
//! obstacles to the base; released objects settle instantly.
//!
//! The simulator's parts: `scene` builds the world (walls, furniture, fridges, counters with
//! drawers, objects), `base` integrates and collides the base, `arm` moves the arm and accounts
//! its collisions, `grasp` implements the magic grasp and handles, `joint` moves doors and
//! drawers, `lidar` ray-casts the scan, `observe` says what the host would tell a skill, and
//! `judge` checks subtasks like the host.

mod arm;
mod base;
mod grasp;
mod joint;
mod judge;
mod lidar;
mod observe;
mod scene;

use homie_plugin_api::kinematics::ARM_DOF;
use homie_plugin_api::{
    GripperState, JointKind, OccupancyGrid, RobotSpec, Skill, SkillCommand, SkillRequest,
    SkillStatus, TargetKind,
};
use nalgebra::Vector3;

const DT: f64 = 1.0 / homie_plugin_api::CONTROL_HZ as f64;
const SUBSTEPS: usize = 4;

/// A small dynamic object.
#[derive(Debug, Clone, PartialEq)]
pub struct SimObject {
    /// Id.
    pub id: u32,
    /// Name.
    pub name: String,
    /// Centre of its box.
    pub center: [f64; 3],
    /// Half extents.
    pub half_extents: [f64; 3],
    /// Yaw.
    pub yaw: f64,
    /// Index of the surface it rests on.
    pub on: Option<usize>,
    /// Bottom height where it last rested.
    pub rest_bottom: f64,
    /// Height its bottom fell when last released, m.
    pub last_drop: Option<f64>,
    held: Option<(Vector3<f64>, f64)>,
}

/// A surface objects can rest on.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSurface {
    /// Id of the furniture (or articulated part) it belongs to.
    pub owner: u32,
    /// Centre with the owning joint at position 0.
    pub center: [f64; 3],
    /// Yaw.
    pub yaw: f64,
    /// Half sizes.
    pub half_size: [f64; 2],
    /// Inside a container.
    pub inside: bool,
    /// Free height above.
    pub clearance: f64,
    /// A prismatic joint (id) it slides with.
    pub moves_with: Option<u32>,
}

/// An articulated part: a door or a drawer.
#[derive(Debug, Clone, PartialEq)]
pub struct SimJoint {
    /// Id of the articulated target.
    pub id: u32,
    /// Name.
    pub name: String,
    /// Hinge or slide.
    pub kind: JointKind,
    /// Point on the axis / slide origin.
    pub anchor: [f64; 3],
    /// Unit axis.
    pub axis: [f64; 3],
    /// Current position.
    pub position: f64,
    /// Lower limit.
    pub lower: f64,
    /// Upper limit.
    pub upper: f64,
    /// Open threshold.
    pub open_threshold: f64,
    /// Closed threshold.
    pub closed_threshold: f64,
    /// Handle at joint position 0.
    pub handle_zero: [f64; 3],
    /// Bounding box centre of the whole furniture.
    pub box_center: [f64; 3],
    /// Its yaw.
    pub box_yaw: f64,
    /// Its half extents.
    pub half_extents: [f64; 3],
    /// Free edge of a door panel (xy) at position 0: the panel from the hinge to it is an obstacle.
    pub panel_edge_zero: Option<[f64; 2]>,
    /// Largest joint speed the grasped handle can impose.
    pub max_rate: f64,
}

/// A solid box the arm must not enter (table bodies, fridge walls and shelves).
#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    /// Centre.
    pub center: [f64; 3],
    /// Yaw.
    pub yaw: f64,
    /// Half extents.
    pub half: [f64; 3],
}

/// A static target: a piece of furniture or a room.
#[derive(Debug, Clone, PartialEq)]
pub struct SimStatic {
    /// Id.
    pub id: u32,
    /// Name.
    pub name: String,
    /// Furniture or room.
    pub kind: TargetKind,
    /// Centre.
    pub center: [f64; 3],
    /// Yaw.
    pub yaw: f64,
    /// Half extents.
    pub half_extents: [f64; 3],
}

/// The simulated world.
#[derive(Debug, Clone)]
pub struct Sim {
    /// The robot.
    pub robot: RobotSpec,
    /// The static map given to skills.
    pub map: OccupancyGrid,
    /// The grid the base collides with and the lidar sees (the map plus hidden obstacles).
    pub world: OccupancyGrid,
    /// Base pose.
    pub base: [f64; 3],
    /// Achieved base velocity.
    pub base_velocity: [f64; 2],
    /// Arm joints.
    pub arm: [f64; ARM_DOF],
    /// Gripper.
    pub gripper: GripperState,
    /// Small objects.
    pub objects: Vec<SimObject>,
    /// Surfaces.
    pub surfaces: Vec<SimSurface>,
    /// Doors and drawers.
    pub joints: Vec<SimJoint>,
    /// Furniture and rooms.
    pub statics: Vec<SimStatic>,
    /// Solid boxes for arm-collision accounting.
    pub solids: Vec<Solid>,
    /// Control ticks since the last observation reset.
    pub tick: u32,
    /// Lidar beams over 360°.
    pub lidar_beams: usize,
    /// Lidar range.
    pub lidar_range: f64,
    /// Ticks in which a point of the arm (or a held object's centre) was inside a solid.
    pub arm_collisions: u32,
    /// The first such point.
    pub first_arm_collision: Option<[f64; 3]>,
    /// Base sub-steps rejected for collision.
    pub base_collisions: u32,
    /// Holds lost because the grasp point went too far from the handle.
    pub lost_holds: u32,
    /// Grasp point per tick.
    pub trace: Vec<[f64; 3]>,
    /// Base pose per tick.
    pub base_trace: Vec<[f64; 3]>,
    /// Whether a held object also pitches with the gripper (default: it only turns with the
    /// gripper's yaw, keeping its orientation otherwise, like the host's magic grasp).
    pub held_pitches: bool,
}

impl Sim {
    /// An empty rectangular room `size_x` × `size_y` m (origin at its corner) with walls one
    /// cell thick, the robot at `base` with its arm at rest.
    pub fn new(robot: RobotSpec, size: [f64; 2], resolution: f64, base: [f64; 3]) -> Self {
        let width = (size[0] / resolution).round() as usize;
        let height = (size[1] / resolution).round() as usize;
        let mut cells = vec![0u8; width * height];
        for y in 0..height {
            for x in 0..width {
                if x == 0 || y == 0 || x == width - 1 || y == height - 1 {
                    cells[y * width + x] = 1;
                }
            }
        }
        let map = OccupancyGrid {
            origin: [0.0, 0.0],
            resolution,
            width,
            height,
            cells,
        };
        let rest = robot.arm.rest;
        Sim {
            robot,
            world: map.clone(),
            map,
            base,
            base_velocity: [0.0, 0.0],
            arm: rest,
            gripper: GripperState {
                closed: false,
                holding: None,
                handle: None,
                refused: None,
            },
            objects: vec![],
            surfaces: vec![],
            joints: vec![],
            statics: vec![],
            solids: vec![],
            tick: 0,
            lidar_beams: 180,
            lidar_range: 6.0,
            arm_collisions: 0,
            first_arm_collision: None,
            base_collisions: 0,
            lost_holds: 0,
            trace: vec![],
            base_trace: vec![],
            held_pitches: false,
        }
    }

    /// Applies one control tick's command.
    pub fn apply(&mut self, cmd: &SkillCommand) {
        self.tick += 1;
        self.step_base(cmd);
        self.step_arm(cmd);
        let g = self.grasp_point();
        self.step_gripper(cmd, g);
        self.follow_handle(g);
        self.account_collisions();
        self.trace.push(g);
        self.base_trace.push(self.base);
    }
}

/// Runs a skill on the simulator until it reports Done or Failed or the request's budget runs
/// out; returns the final status (Running when the budget ran out) and the ticks used.
pub fn run(skill: &mut dyn Skill, request: &SkillRequest, sim: &mut Sim) -> (SkillStatus, u32) {
    if let Err(e) = skill.begin(request) {
        return (SkillStatus::Failed(format!("begin: {e}")), 0);
    }
    sim.tick = 0;
    let target = request.target.id;
    let place = request.place.as_ref().map(|p| p.id);
    for t in 0..request.budget_ticks {
        let obs = sim.observe(target, place);
        let cmd = match skill.step(&obs) {
            Ok(c) => c,
            Err(e) => {
                skill.end();
                return (SkillStatus::Failed(format!("step: {e}")), t);
            }
        };
        sim.apply(&cmd);
        if cmd.status != SkillStatus::Running {
            skill.end();
            return (cmd.status, t + 1);
        }
    }
    skill.end();
    (SkillStatus::Running, request.budget_ticks)
}
