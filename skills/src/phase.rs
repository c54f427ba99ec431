//! Phase plumbing shared by the manipulation skills (`pick`, `put`, `open`, `close`).
//!
//! Each skill's attempt is a state machine of phases; within one tick the phases run until one
//! gives a command ([`run_phases`]). The phases the skills have in common are written here once:
//! a small base move that hands back to planning ([`drive`]), the arm's reach onto a grasp
//! ([`reach_motion`]), a tick of an arm motion with its failures worded by the skill
//! ([`step_arm`]), and the commands the phases send.

use crate::ik::Joints;
use crate::motion::{ArmMotion, MotionStep, Waypoint};
use crate::reposition::{BaseMove, BaseStep};
use homie_plugin_api::kinematics::ArmSpec;
use homie_plugin_api::{ArmCommand, GripperCommand, RobotSpec, SkillCommand, SkillObservation};

/// Base moves a manipulation skill makes to bring its target into reach before giving up.
pub(crate) const MAX_MOVES: u32 = 2;

/// What a phase asks for in one tick.
#[derive(Debug)]
pub(crate) enum Turn<P> {
    /// Send this command; the phase goes on next tick.
    Reply(SkillCommand),
    /// Switch to this phase (it runs from the next tick) and send this command.
    Switch(P, SkillCommand),
    /// Switch to this phase and run it in this same tick.
    Enter(P),
}

impl<P> Turn<P> {
    /// Fails the attempt with `reason`.
    pub(crate) fn fail(reason: impl Into<String>) -> Self {
        Turn::Reply(SkillCommand::failed(reason))
    }
}

/// Runs one tick of a phase machine: `step` runs the current phase, and again after every
/// [`Turn::Enter`], until a phase gives a command.
pub(crate) fn run_phases<P>(
    phase: &mut P,
    mut step: impl FnMut(&mut P) -> Turn<P>,
) -> SkillCommand {
    loop {
        match step(phase) {
            Turn::Reply(command) => return command,
            Turn::Switch(next, command) => {
                *phase = next;
                return command;
            }
            Turn::Enter(next) => *phase = next,
        }
    }
}

/// One tick of a base move: the velocity command while it moves; once it has arrived or is
/// blocked, the skill enters `then` (planning again from where the base stands).
pub(crate) fn drive<P>(mv: &mut BaseMove, obs: &SkillObservation, then: P) -> Turn<P> {
    match mv.step(obs.base, &obs.lidar) {
        BaseStep::Moving(v) => Turn::Reply(SkillCommand {
            base: v,
            ..SkillCommand::idle()
        }),
        BaseStep::Arrived | BaseStep::Blocked => Turn::Enter(then),
    }
}

/// Clearance from obstacles (m, to the base centre) that a manipulation skill's base keeps on
/// its small moves.
pub(crate) fn move_clearance(robot: &RobotSpec) -> f64 {
    robot.base_radius + 0.03
}

/// How close (m, to the base's edge) an obstacle may come in the direction of travel before a
/// manipulation skill's base move stops.
pub(crate) const BASE_MARGIN: f64 = 0.02;

/// A manipulation skill's small base move to `pose`, stopping [`BASE_MARGIN`] before an
/// obstacle.
pub(crate) fn base_move(pose: [f64; 3], robot: &RobotSpec) -> BaseMove {
    BaseMove::new(pose, robot.base_radius, BASE_MARGIN)
}

/// A waypoint straight up or down from the grasp point, next to the body, at height `z`.
pub(crate) fn beside_body(obs: &SkillObservation, z: f64, pitch: f64) -> Waypoint {
    Waypoint::new([obs.grasp_point[0], obs.grasp_point[1], z], pitch, 0.3)
}

/// The reach onto a grasp: to the pre-grasp height next to the body, to the pre-grasp point,
/// slowly onto the grasp point, all at gripper pitch `pitch`.
pub(crate) fn reach_motion(
    obs: &SkillObservation,
    pre: [f64; 3],
    grasp: [f64; 3],
    pitch: f64,
) -> ArmMotion {
    ArmMotion::new(
        obs.grasp_point,
        &obs.arm,
        vec![
            beside_body(obs, pre[2], pitch),
            Waypoint::new(pre, pitch, 0.3),
            Waypoint::new(grasp, pitch, 0.08),
        ],
    )
}

/// One tick of `motion` from the observed base, arm and grasp point.
pub(crate) fn step_motion(
    motion: &mut ArmMotion,
    arm: &ArmSpec,
    obs: &SkillObservation,
) -> MotionStep {
    motion.step(arm, obs.base, &obs.arm, obs.grasp_point)
}

/// What a tick of an arm motion gives the phase running it.
#[derive(Debug)]
pub(crate) enum Arm {
    /// Still moving: command these joints.
    Moving(Joints),
    /// Arrived: hold these joints.
    Arrived(Joints),
    /// The arm cannot go on: end the attempt with this command.
    Failed(SkillCommand),
}

/// One tick of `motion` ([`step_motion`]); an unreachable target fails with the reason
/// `cannot` words, an arm that did not keep up with the one `stalled` words.
pub(crate) fn step_arm(
    motion: &mut ArmMotion,
    robot: &RobotSpec,
    obs: &SkillObservation,
    cannot: impl FnOnce() -> String,
    stalled: impl FnOnce() -> String,
) -> Arm {
    match step_motion(motion, &robot.arm, obs) {
        MotionStep::Moving(q) => Arm::Moving(q),
        MotionStep::Arrived(q) => Arm::Arrived(q),
        MotionStep::Unreachable => Arm::Failed(SkillCommand::failed(cannot())),
        MotionStep::Stalled => Arm::Failed(SkillCommand::failed(stalled())),
    }
}

/// Commands the arm to joint positions `q`.
pub(crate) fn arm(q: Joints) -> SkillCommand {
    SkillCommand {
        arm: ArmCommand::Position(q),
        ..SkillCommand::idle()
    }
}

/// Holds the arm at `q` and closes the gripper.
pub(crate) fn close_at(q: Joints) -> SkillCommand {
    SkillCommand {
        gripper: GripperCommand::Close,
        ..arm(q)
    }
}

/// Opens the gripper, nothing else.
pub(crate) fn open_gripper() -> SkillCommand {
    SkillCommand {
        gripper: GripperCommand::Open,
        ..SkillCommand::idle()
    }
}

/// Fails the attempt with `reason`, opening the gripper.
pub(crate) fn fail_letting_go(reason: impl Into<String>) -> SkillCommand {
    SkillCommand {
        gripper: GripperCommand::Open,
        ..SkillCommand::failed(reason)
    }
}

/// Opens a gripper left closed (it must open before it can close on something), else keeps it.
pub(crate) fn open_if_closed(obs: &SkillObservation) -> GripperCommand {
    if obs.gripper.closed {
        GripperCommand::Open
    } else {
        GripperCommand::Keep
    }
}
