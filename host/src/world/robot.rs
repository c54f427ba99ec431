//! The robot's state and how commands drive it: clamping to limits, arm integration, forward
//! kinematics of the grasp point.

use super::EntityId;
use super::build::base_collider;
use super::geometry::{vec3, yaw_pose, yaw_rotation};
use homie_plugin_api::kinematics::{ARM_DOF, base_to_world};
use homie_plugin_api::{ArmCommand, GraspRefusal, RobotSpec, SkillCommand};
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

/// Spacing of the points of [`RobotState::trail`], m.
pub(crate) const TRAIL_STEP: f64 = 0.02;

/// A held object: the fixed joint of the magic grasp and the object's pose in the gripper frame.
#[derive(Debug, Clone)]
pub(crate) struct Hold {
    pub entity: EntityId,
    pub joint: ImpulseJointHandle,
    pub offset: Pose,
}

/// What the host had to correct in one command (recorded, never fatal).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CommandReport {
    /// A base velocity exceeded its limit and was clamped.
    pub base_clamped: bool,
    /// An arm velocity or target exceeded its limits and was clamped.
    pub arm_clamped: bool,
    /// A value was not finite and was replaced by zero / the current position.
    pub non_finite: bool,
}

impl CommandReport {
    /// Whether anything was corrected.
    pub fn any(&self) -> bool {
        self.base_clamped || self.arm_clamped || self.non_finite
    }
}

/// The robot: base pose, arm joints, gripper.
#[derive(Debug, Clone)]
pub struct RobotState {
    /// Its description.
    pub spec: RobotSpec,
    /// Base pose `[x, y, yaw]`.
    pub pose: [f64; 3],
    /// Base velocity `[v, ω]` achieved over the last control tick.
    pub velocity: [f64; 2],
    /// Arm joint positions.
    pub arm: [f64; ARM_DOF],
    /// Whether the gripper is closed.
    pub gripper_closed: bool,
    /// Distance the base has travelled, m.
    pub path_length: f64,
    /// The base's path on the floor: its start `[x, y]`, then a point each time the base has
    /// moved at least 0.02 m from the last one recorded.
    pub trail: Vec<[f64; 2]>,
    /// Physics steps in which the moving base touched an obstacle (the sliding controller
    /// stopped or deflected it).
    pub collision_steps: u64,
    /// What the base and finger pads have exchanged with the world through contacts.
    pub contacts: super::ContactLoad,
    pub(crate) base_body: RigidBodyHandle,
    pub(crate) gripper_body: RigidBodyHandle,
    pub(crate) base_command: [f64; 2],
    pub(crate) arm_command: ArmCommand,
    pub(crate) hold: Option<Hold>,
    pub(crate) handle: Option<EntityId>,
    /// Why the last close took hold of nothing within reach (cleared when the gripper opens),
    /// with the name of what was in the way.
    pub(crate) refusal: Option<(GraspRefusal, String)>,
    /// The last refusal since the attempt began (kept when the gripper opens again).
    pub(crate) attempt_refusal: Option<(GraspRefusal, String)>,
}

fn finite_or(value: f64, fallback: f64, report: &mut CommandReport) -> f64 {
    if value.is_finite() {
        value
    } else {
        report.non_finite = true;
        fallback
    }
}

fn clamp_reported(value: f64, lo: f64, hi: f64, flag: &mut bool) -> f64 {
    let clamped = value.clamp(lo, hi);
    if clamped != value {
        *flag = true;
    }
    clamped
}

impl RobotState {
    /// Creates the base and gripper bodies at `start`, arm at rest, gripper open.
    pub(crate) fn spawn(
        physics: &mut PhysicsWorld,
        spec: RobotSpec,
        start: [f64; 3],
    ) -> RobotState {
        let base_body = physics.insert_body(
            RigidBodyBuilder::kinematic_position_based()
                .pose(yaw_pose([start[0], start[1], 0.0], start[2])),
        );
        physics.insert_collider(base_collider(&spec), Some(base_body));
        let arm = spec.arm.rest;
        let grasp = base_to_world(start, spec.arm.forward(&arm));
        let gripper_body = physics.insert_body(
            RigidBodyBuilder::kinematic_position_based().pose(yaw_pose(grasp, start[2] + arm[1])),
        );
        RobotState {
            spec,
            pose: start,
            velocity: [0.0, 0.0],
            arm,
            gripper_closed: false,
            path_length: 0.0,
            trail: vec![[start[0], start[1]]],
            collision_steps: 0,
            contacts: super::ContactLoad::default(),
            base_body,
            gripper_body,
            base_command: [0.0, 0.0],
            arm_command: ArmCommand::Hold,
            hold: None,
            handle: None,
            refusal: None,
            attempt_refusal: None,
        }
    }

    /// Takes a command for the coming control tick, clamped to the robot's limits.
    pub(crate) fn accept(&mut self, command: &SkillCommand) -> CommandReport {
        let mut report = CommandReport::default();
        let v_max = self.spec.max_linear_velocity;
        let w_max = self.spec.max_angular_velocity;
        let v = finite_or(command.base[0], 0.0, &mut report);
        let w = finite_or(command.base[1], 0.0, &mut report);
        self.base_command = [
            clamp_reported(v, -v_max, v_max, &mut report.base_clamped),
            clamp_reported(w, -w_max, w_max, &mut report.base_clamped),
        ];
        let limits = self.spec.arm.limits;
        self.arm_command = match command.arm {
            ArmCommand::Hold => ArmCommand::Hold,
            ArmCommand::Velocity(v) => ArmCommand::Velocity(std::array::from_fn(|k| {
                let value = finite_or(v[k], 0.0, &mut report);
                let m = limits[k].max_velocity;
                clamp_reported(value, -m, m, &mut report.arm_clamped)
            })),
            ArmCommand::Position(q) => ArmCommand::Position(std::array::from_fn(|k| {
                let value = finite_or(q[k], self.arm[k], &mut report);
                clamp_reported(
                    value,
                    limits[k].lower,
                    limits[k].upper,
                    &mut report.arm_clamped,
                )
            })),
        };
        report
    }

    /// Moves the arm joints over `dt` according to the current arm command; a position target
    /// is missed by each joint's tracking error `offsets`. A joint moves towards its position
    /// target by the remaining distance over `spread` (the physics steps left in the control
    /// tick, so that the move is even over the tick; 1: all at once), at most at its speed limit.
    pub(crate) fn integrate_arm(&mut self, dt: f64, offsets: &[f64; ARM_DOF], spread: u32) {
        let limits = self.spec.arm.limits;
        for k in 0..ARM_DOF {
            let step = limits[k].max_velocity * dt;
            let next = match self.arm_command {
                ArmCommand::Hold => self.arm[k],
                ArmCommand::Velocity(v) => self.arm[k] + v[k] * dt,
                ArmCommand::Position(q) => {
                    let target = (q[k] + offsets[k]).clamp(limits[k].lower, limits[k].upper);
                    self.arm[k] + ((target - self.arm[k]) / f64::from(spread)).clamp(-step, step)
                }
            };
            self.arm[k] = next.clamp(limits[k].lower, limits[k].upper);
        }
    }

    /// Appends the base position to the trail when it is at least [`TRAIL_STEP`] from the last
    /// recorded point.
    pub(crate) fn record_trail(&mut self) {
        let here = [self.pose[0], self.pose[1]];
        let far_enough = self
            .trail
            .last()
            .is_none_or(|last| (here[0] - last[0]).hypot(here[1] - last[1]) >= TRAIL_STEP);
        if far_enough {
            self.trail.push(here);
        }
    }

    /// The grasp point in the world.
    pub fn grasp_point(&self) -> [f64; 3] {
        base_to_world(self.pose, self.spec.arm.forward(&self.arm))
    }

    /// Pose of the gripper body: at the grasp point, turned with the base and shoulder yaw.
    pub(crate) fn gripper_pose(&self) -> Pose {
        Pose::from_parts(
            vec3(self.grasp_point()),
            yaw_rotation(self.pose[2] + self.arm[1]),
        )
    }

    /// Pose of the physical grasp's hand: at the grasp point, turned with the base and the
    /// shoulder yaw, pitched with the arm's total pitch.
    pub(crate) fn hand_pose(&self) -> Pose {
        let pitch = self.arm[2] + self.arm[3] + self.arm[4];
        Pose::from_parts(
            vec3(self.grasp_point()),
            super::fingers::hand_rotation(self.pose[2] + self.arm[1], pitch),
        )
    }

    /// Whether the arm is at its rest pose (within `tolerance` on every joint).
    pub fn arm_at_rest(&self, tolerance: f64) -> bool {
        self.arm
            .iter()
            .zip(&self.spec.arm.rest)
            .all(|(q, r)| (q - r).abs() <= tolerance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spread_position_move_is_even_over_the_steps_left_and_a_single_one_is_at_once() {
        let mut physics = PhysicsWorld::new();
        let mut robot = RobotState::spawn(&mut physics, RobotSpec::default(), [0.0; 3]);
        let start = robot.arm;
        let mut goal = start;
        // Well inside one step's speed limit.
        goal[2] += 0.004;
        robot.arm_command = ArmCommand::Position(goal);
        let dt = 1.0 / 120.0;
        let mut moved = Vec::new();
        for left in (1..=4).rev() {
            let before = robot.arm[2];
            robot.integrate_arm(dt, &[0.0; ARM_DOF], left);
            moved.push(robot.arm[2] - before);
        }
        for step in &moved {
            assert!((step - 0.001).abs() < 1e-12, "{moved:?}");
        }
        assert!((robot.arm[2] - goal[2]).abs() < 1e-12);
        goal[2] -= 0.004;
        robot.arm_command = ArmCommand::Position(goal);
        robot.integrate_arm(dt, &[0.0; ARM_DOF], 1);
        assert_eq!(robot.arm[2], goal[2]);
    }
}
