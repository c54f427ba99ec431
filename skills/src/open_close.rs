//! The `open` and `close` skills (one struct): grasp a door's or drawer's handle and move it
//! along the joint's path.
//!
//! The gripper first reaches a pre-grasp point 0.1 m out from the handle (outward: away from
//! the furniture, perpendicular to the front), moves onto the handle and closes; the hold is
//! checked (`gripper.handle == target`). Then, every tick, the next handle target is computed
//! from the *current* handle position: rotated about the hinge axis by a small angle for a door,
//! moved along the slide axis for a drawer. The arm tracks it by IK in the base frame predicted
//! for the end of the tick, while the base backs up (or closes in, or turns) when the handle
//! gets too close or too far, or the door panel comes near — the arm alone cannot span a whole
//! door swing. The skill stops when the joint is past the open threshold plus a margin (Open)
//! or below the closed threshold minus a margin (Close), opens the gripper and pulls the hand
//! back. A lost handle is re-grasped once; no progress for 3 s fails.
//!
//! With the physical grasp the handle is a bar the open fingers must straddle and close round;
//! they hold it by friction alone. So the hand comes in along its own heading (sideways, a pad
//! would push the bar ahead of it), pointing into the front within [`MAX_FINGERS_SKEW`], from a
//! stance found as `pick` finds one for fingers (`Hand::reposition`: along the line to the
//! handle, then all round it on the map, walking round a door in the way); the skill waits for
//! the fingers to close, and then drives the grasp point itself, [`FINGERS_LEAD`] along the
//! joint's path a tick, wherever the bar sits between the pads, taking the arm's tracking error
//! off each goal (`FingerDrive`). A pull the pads' friction does not give slips the bar out of
//! them. Before a second try, and when done, the open hand draws straight back along its own
//! heading, so that neither pad sweeps the bar on the way out.

use crate::approach::{front_normal, swing_radius};
use crate::common::{Attempt, accept, info, step_attempt, turn_rate};
use crate::follow::min_range_in_sector;
use crate::geom::{self, bearing, dist2, dist3, integrate_unicycle, normalize3, rotate_about, xy};
use crate::grid::InflatedGrid;
use crate::ik::{self, Joints};
use crate::motion::{ArmMotion, MotionStep, Waypoint};
use crate::phase::{
    Arm, BASE_MARGIN, MAX_MOVES, Turn, arm, close_at, drive, fail_letting_go, move_clearance,
    open_gripper, open_if_closed, reach_motion, run_phases, step_arm, step_motion,
};
use crate::pick::Hand;
use crate::reposition::BaseMove;
use homie_plugin_api::kinematics::{base_to_world, world_to_base};
use homie_plugin_api::{
    Action, ArmCommand, CONTROL_HZ, JointInfo, JointKind, PluginError, RobotSpec, Skill,
    SkillCommand, SkillInfo, SkillObservation, SkillRequest, TargetInfo,
};

/// Distance of the pre-grasp point out from the handle, m.
pub const PRE_GRASP: f64 = 0.10;
/// How far ahead of the handle, along the joint's path, the grasp point leads while operating
/// a door or drawer, m: the host's spring pulls the handle towards the grasp point, so the lead
/// sets the speed, and it stays well inside the grasp radius.
pub const LEAD: f64 = 0.035;
/// How far the fingers' goal moves along the joint's path each tick, m: the handle follows the
/// hand within millimetres, so this sets the speed (about 0.1 m/s), and with it the pull a
/// drawer's slide asks (about 17 N on the host, under half what the pads' friction gives).
pub const FINGERS_LEAD: f64 = 0.0035;
/// Largest angle between the hand's heading and the way into the front at which open fingers
/// come onto a handle, rad (from further round the hand would reach out of the front).
pub const MAX_FINGERS_SKEW: f64 = 1.4;
/// Ticks without joint progress before failing (3 s).
const NO_PROGRESS_TICKS: u32 = 90;
/// Pitches tried for the handle, horizontal first.
const PITCHES: [f64; 5] = [0.0, -0.3, 0.3, -0.6, 0.6];

/// The `open` / `close` skill.
#[derive(Debug)]
pub struct OpenClose {
    action: Action,
    state: Option<Attempt<(State, Phase)>>,
}

impl OpenClose {
    /// The skill for [`Action::Open`] or [`Action::Close`] (any other action is treated as
    /// Open).
    pub fn new(action: Action) -> Self {
        let action = if action == Action::Close {
            Action::Close
        } else {
            Action::Open
        };
        OpenClose {
            action,
            state: None,
        }
    }

    /// The opening skill.
    pub fn open() -> Self {
        OpenClose::new(Action::Open)
    }

    /// The closing skill.
    pub fn close() -> Self {
        OpenClose::new(Action::Close)
    }
}

#[derive(Debug)]
struct State {
    robot: RobotSpec,
    target: TargetInfo,
    joint: JointInfo,
    /// The gripper: the magic grasp's spring, or fingers that hold the handle by friction.
    hand: Hand,
    /// Where fingers holding the handle are driven (from the first tick they move it).
    drive: Option<FingerDrive>,
    opening: bool,
    /// Joint position to reach.
    goal: f64,
    grid: Option<InflatedGrid>,
    origin: Option<[f64; 2]>,
    pitch: f64,
    regrasps: u32,
    moves: u32,
    best: f64,
    best_tick: u32,
    stuck_ticks: u32,
}

#[derive(Debug)]
enum Phase {
    Plan,
    Base(BaseMove),
    Reach(ArmMotion),
    Grasp {
        ticks: u32,
    },
    Operate,
    /// Holding the handle still at the goal until the door or drawer stops moving.
    Settle(Settling),
    Release {
        ticks: u32,
    },
    /// Backing the hand out from the handle before planning a new grasp of it.
    Withdraw(ArmMotion),
    Retract(ArmMotion),
}

/// The settle phase's count: ticks in it, ticks the joint stood still, the joint's last
/// position, and where the handle is held.
#[derive(Debug)]
struct Settling {
    ticks: u32,
    still: u32,
    last: f64,
    hold: [f64; 3],
}

impl Skill for OpenClose {
    fn info(&self) -> SkillInfo {
        match self.action {
            Action::Close => info("close", vec![Action::Close]),
            _ => info("open", vec![Action::Open]),
        }
    }

    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
        self.state = None;
        accept(request, self.action, self.action.lower())?;
        let joint = request.target.joint.clone().ok_or_else(|| {
            PluginError::InvalidRequest(format!("{} has no door or drawer", request.target.name))
        })?;
        let axis = normalize3(joint.axis).ok_or_else(|| {
            PluginError::InvalidRequest(format!(
                "{} has a degenerate joint axis",
                request.target.name
            ))
        })?;
        let joint = JointInfo { axis, ..joint };
        let opening = self.action == Action::Open;
        let goal = goal_position(&joint, opening);
        let state = State {
            robot: request.robot.clone(),
            target: request.target.clone(),
            hand: Hand::of(request),
            drive: None,
            opening,
            goal,
            grid: InflatedGrid::new(&request.map, request.robot.base_radius).ok(),
            origin: None,
            pitch: 0.0,
            regrasps: 0,
            moves: 0,
            best: joint.position,
            best_tick: 0,
            stuck_ticks: 0,
            joint,
        };
        self.state = Some(Attempt::new((state, Phase::Plan)));
        Ok(())
    }

    fn step(&mut self, obs: &SkillObservation) -> Result<SkillCommand, PluginError> {
        step_attempt(&mut self.state, obs, |(state, phase), obs| {
            state.tick(phase, obs)
        })
    }

    fn end(&mut self) {
        self.state = None;
    }
}

/// The joint position the skill drives to: past the open threshold by a margin (at most half
/// way to the upper limit), or below the closed threshold by a margin (at most half way to the
/// lower limit).
pub fn goal_position(joint: &JointInfo, opening: bool) -> f64 {
    let margin = match joint.kind {
        JointKind::Revolute => 0.1,
        JointKind::Prismatic => 0.04,
    };
    if opening {
        (joint.open_threshold + margin)
            .min(0.5 * (joint.open_threshold + joint.upper))
            .max(joint.open_threshold)
    } else {
        (joint.closed_threshold - margin)
            .max(0.5 * (joint.closed_threshold + joint.lower))
            .min(joint.closed_threshold)
    }
}

/// The handle target `lead` m along the joint's path from the current handle position `handle`
/// at joint position `position`, towards `goal` (and a little past it, never past a limit).
pub fn next_handle_target(
    joint: &JointInfo,
    handle: [f64; 3],
    position: f64,
    goal: f64,
    lead: f64,
) -> [f64; 3] {
    let step = match joint.kind {
        JointKind::Revolute => lead / crate::approach::swing_radius(joint, handle).max(0.2),
        JointKind::Prismatic => lead,
    };
    let want = goal - position;
    // Aim a little past the goal so the spring-pulled handle gets there.
    let wanted = want + (0.3 * step).copysign(want);
    let delta = (position + wanted.clamp(-step, step)).clamp(joint.lower, joint.upper) - position;
    match joint.kind {
        JointKind::Revolute => rotate_about(handle, joint.anchor, joint.axis, delta),
        JointKind::Prismatic => [
            handle[0] + joint.axis[0] * delta,
            handle[1] + joint.axis[1] * delta,
            handle[2] + joint.axis[2] * delta,
        ],
    }
}

/// Where fingers holding a handle are driven. The goal is where the grasp point is to be,
/// moved each tick as the handle is to move (a handle that lags behind, held back by more than
/// the pads' friction gives, slips out of them); the arm's tracking error, the grasp point
/// observed against the one the joints last commanded would give, is taken off each goal, so
/// it does not add up tick by tick.
#[derive(Debug, Clone, Copy)]
struct FingerDrive {
    /// The grasp point's goal, world frame.
    point: [f64; 3],
    /// The joints last commanded.
    commanded: Option<Joints>,
}

impl FingerDrive {
    /// The drive from where the grasp point is now.
    fn new(obs: &SkillObservation) -> FingerDrive {
        FingerDrive {
            point: obs.grasp_point,
            commanded: None,
        }
    }

    /// The goal moved on as the handle is to move from `handle` to `target`.
    fn advanced(&mut self, handle: [f64; 3], target: [f64; 3]) -> [f64; 3] {
        self.point = std::array::from_fn(|k| self.point[k] + target[k] - handle[k]);
        self.point
    }

    /// The arm's tracking error now, base frame.
    fn tracking_error(&self, arm: &homie_plugin_api::ArmSpec, obs: &SkillObservation) -> [f64; 3] {
        let Some(q) = self.commanded else {
            return [0.0; 3];
        };
        let seen = world_to_base(obs.base, obs.grasp_point);
        let meant = arm.forward(&q);
        std::array::from_fn(|k| seen[k] - meant[k])
    }
}

impl State {
    /// Notes the joints commanded to the fingers' drive.
    fn commanded(&mut self, q: Joints) {
        if let Some(drive) = &mut self.drive {
            drive.commanded = Some(q);
        }
    }

    fn done(&self, position: f64) -> bool {
        if self.opening {
            position >= self.goal - 1e-6
        } else {
            position <= self.goal + 1e-6
        }
    }

    fn handle_plan(
        &self,
        base: [f64; 3],
        handle: [f64; 3],
        exact: bool,
    ) -> Option<(f64, [f64; 3], [f64; 3])> {
        let n = front_normal(&self.joint, handle)?;
        let off = if exact { 0.0 } else { 0.01 };
        let grasp = [handle[0] + n[0] * off, handle[1] + n[1] * off, handle[2]];
        let arm = &self.robot.arm;
        // The magic grasp comes in along the front's normal. Open fingers come in along the
        // hand's heading, so that they straddle the bar (coming in sideways, a pad would push
        // it ahead), with the hand pointing into the front, not out of it.
        let way = match self.hand {
            Hand::Magic => n,
            Hand::Fingers(_) => {
                let shoulder = base_to_world(base, arm.shoulder);
                let heading = [grasp[0] - shoulder[0], grasp[1] - shoulder[1]];
                let length = heading[0].hypot(heading[1]);
                let skew = -(heading[0] * n[0] + heading[1] * n[1]) / length;
                if !skew.is_finite() || skew < MAX_FINGERS_SKEW.cos() {
                    return None;
                }
                [-heading[0] / length, -heading[1] / length]
            }
        };
        let pre = [
            handle[0] + way[0] * PRE_GRASP,
            handle[1] + way[1] * PRE_GRASP,
            handle[2],
        ];
        PITCHES.iter().find_map(|&pitch| {
            let ok = ik::solve(arm, world_to_base(base, pre), pitch, None).is_some()
                && ik::solve(arm, world_to_base(base, grasp), pitch, None).is_some();
            ok.then_some((pitch, pre, grasp))
        })
    }

    /// The grasp point's goal in the frame of the base at `base`, to move the handle from
    /// `handle` to `target` (`None`: to hold it where it is). For the magic grasp that is the
    /// target (or the handle): its spring pulls the handle onto the grasp point. Fingers hold the
    /// handle wherever it sits between them, so their goal moves on as the handle is to move
    /// (`FingerDrive`).
    fn arm_goal(
        &mut self,
        obs: &SkillObservation,
        handle: [f64; 3],
        target: Option<[f64; 3]>,
        base: [f64; 3],
    ) -> [f64; 3] {
        match self.hand {
            Hand::Magic => world_to_base(base, target.unwrap_or(handle)),
            Hand::Fingers(_) => {
                let drive = self.drive.get_or_insert_with(|| FingerDrive::new(obs));
                let point = target.map_or(drive.point, |t| drive.advanced(handle, t));
                let error = drive.tracking_error(&self.robot.arm, obs);
                let local = world_to_base(base, point);
                std::array::from_fn(|k| local[k] - error[k])
            }
        }
    }

    /// The joint's position now.
    fn position(&self, obs: &SkillObservation) -> f64 {
        obs.target.joint_position.unwrap_or(self.joint.position)
    }

    /// The handle's position now.
    fn handle(&self, obs: &SkillObservation) -> [f64; 3] {
        obs.target.handle.unwrap_or(self.joint.handle)
    }

    fn tick(&mut self, phase: &mut Phase, obs: &SkillObservation) -> SkillCommand {
        let origin = *self.origin.get_or_insert([obs.base[0], obs.base[1]]);
        run_phases(phase, |phase| match phase {
            Phase::Plan => self.plan(obs, origin),
            Phase::Base(mv) => drive(mv, obs, Phase::Plan),
            Phase::Reach(motion) => self.reach(motion, obs),
            Phase::Grasp { ticks } => self.grasp(ticks, obs),
            Phase::Operate => self.operate(obs),
            Phase::Settle(settling) => self.settle(settling, obs),
            Phase::Release { ticks } => self.release(ticks, obs),
            Phase::Withdraw(motion) => match step_motion(motion, &self.robot.arm, obs) {
                MotionStep::Moving(q) => Turn::Reply(arm(q)),
                _ => Turn::Enter(Phase::Plan),
            },
            Phase::Retract(motion) => match step_motion(motion, &self.robot.arm, obs) {
                MotionStep::Moving(q) => Turn::Reply(arm(q)),
                _ => Turn::Reply(SkillCommand::done()),
            },
        })
    }

    /// Plans the reach onto the handle from here (opening a closed gripper first), or moves
    /// the base first when the handle is out of reach; done at once when there is nothing to do.
    fn plan(&mut self, obs: &SkillObservation, origin: [f64; 2]) -> Turn<Phase> {
        let handle = self.handle(obs);
        if self.regrasps == 0 && self.done(self.position(obs)) && obs.gripper.handle.is_none() {
            return Turn::Reply(SkillCommand::done());
        }
        if obs.gripper.holding.is_some() {
            return Turn::fail("the gripper holds an object");
        }
        let exact = self.regrasps > 0;
        if let Some((pitch, pre, grasp)) = self.handle_plan(obs.base, handle, exact) {
            self.pitch = pitch;
            let motion = reach_motion(obs, pre, grasp, pitch);
            let open = SkillCommand {
                gripper: open_if_closed(obs),
                ..SkillCommand::idle()
            };
            return Turn::Switch(Phase::Reach(motion), open);
        }
        let name = &self.target.name;
        if self.moves >= MAX_MOVES {
            return Turn::fail(format!("the handle of {name} is out of reach"));
        }
        let feasible = |b: [f64; 3]| self.handle_plan(b, handle, exact).is_some();
        let (grid, clearance) = (self.grid.as_ref(), move_clearance(&self.robot));
        let route = self
            .hand
            .reposition(grid, obs.base, origin, xy(handle), clearance, feasible);
        let Some(mv) =
            route.and_then(|r| BaseMove::through(&r, self.robot.base_radius, BASE_MARGIN))
        else {
            return Turn::fail(format!(
                "the handle of {name} is out of reach {}",
                self.hand.search_extent(grid.is_some())
            ));
        };
        self.moves += 1;
        Turn::Enter(Phase::Base(mv))
    }

    /// Reaching onto the handle; on arrival the gripper closes.
    fn reach(&self, motion: &mut ArmMotion, obs: &SkillObservation) -> Turn<Phase> {
        let name = &self.target.name;
        match step_arm(
            motion,
            &self.robot,
            obs,
            || format!("the arm cannot reach the handle of {name}"),
            || format!("the arm stalled reaching the handle of {name}"),
        ) {
            Arm::Moving(q) => Turn::Reply(arm(q)),
            Arm::Arrived(q) => Turn::Switch(Phase::Grasp { ticks: 0 }, close_at(q)),
            Arm::Failed(command) => Turn::Reply(command),
        }
    }

    /// Waiting for the handle to be grasped: then operating, or planning again once.
    fn grasp(&mut self, ticks: &mut u32, obs: &SkillObservation) -> Turn<Phase> {
        let name = &self.target.name;
        *ticks += 1;
        let closed = matches!(self.hand, Hand::Magic) || *ticks >= self.hand.close_ticks();
        if obs.gripper.handle == Some(self.target.id) && closed {
            self.drive = None;
            self.best = self.position(obs);
            self.best_tick = obs.tick;
            self.stuck_ticks = 0;
            return Turn::Enter(Phase::Operate);
        }
        if obs.gripper.holding.is_some() {
            return Turn::Reply(fail_letting_go(format!(
                "the gripper closed on an object next to the handle of {name}"
            )));
        }
        if *ticks < self.hand.close_ticks() {
            return Turn::Reply(SkillCommand::idle());
        }
        if self.regrasps >= 1 {
            return Turn::Reply(fail_letting_go(format!(
                "could not grasp the handle of {name}"
            )));
        }
        self.regrasps += 1;
        self.grasp_again(obs)
    }

    /// A second try at the handle: fingers first back out of it (reaching for the new
    /// pre-grasp point straight from where they are, a pad would sweep the bar); the magic
    /// grasp plans from where it is.
    fn grasp_again(&self, obs: &SkillObservation) -> Turn<Phase> {
        match self.hand {
            Hand::Fingers(_) => Turn::Enter(Phase::Withdraw(self.back_out(obs))),
            Hand::Magic => Turn::Enter(Phase::Plan),
        }
    }

    /// The hand's move out from the handle: fingers straight back along the hand's heading, so
    /// that the bar leaves the pads without either pushing it (out along the front, at a skew,
    /// one pad would sweep the bar and swing the door back); the magic grasp out from the
    /// door's or drawer's front as it is now (towards the base it could push a door that swung
    /// past it).
    fn back_out(&self, obs: &SkillObservation) -> ArmMotion {
        let g = obs.grasp_point;
        let shoulder = base_to_world(obs.base, self.robot.arm.shoulder);
        let away = match self.hand {
            Hand::Fingers(_) => geom::normalize2([shoulder[0] - g[0], shoulder[1] - g[1]]),
            Hand::Magic => front_normal(&self.joint, self.handle(obs)),
        };
        let d = away
            .or_else(|| geom::normalize2([obs.base[0] - g[0], obs.base[1] - g[1]]))
            .unwrap_or([0.0, 0.0]);
        let back = [g[0] + d[0] * 0.12, g[1] + d[1] * 0.12, g[2]];
        let pitch = ik::gripper_pitch(&obs.arm);
        ArmMotion::new(g, &obs.arm, vec![Waypoint::new(back, pitch, 0.2)])
    }

    /// Moving the grasped handle towards the goal, watching for progress; at the goal, the
    /// settle phase.
    fn operate(&mut self, obs: &SkillObservation) -> Turn<Phase> {
        let name = &self.target.name;
        let position = self.position(obs);
        let handle = self.handle(obs);
        if obs.gripper.handle != Some(self.target.id) {
            if self.regrasps >= 1 {
                return Turn::Reply(fail_letting_go(format!("lost the handle of {name}")));
            }
            self.regrasps += 1;
            return self.grasp_again(obs);
        }
        if self.done(position) {
            return Turn::Enter(Phase::Settle(Settling {
                ticks: 0,
                still: 0,
                last: position,
                hold: handle,
            }));
        }
        let progress = if self.opening {
            position - self.best
        } else {
            self.best - position
        };
        if progress > 0.005 {
            self.best = position;
            self.best_tick = obs.tick;
        } else if obs.tick.saturating_sub(self.best_tick) > NO_PROGRESS_TICKS {
            return Turn::Reply(fail_letting_go(format!(
                "no progress: {name} does not move"
            )));
        }
        Turn::Reply(self.move_handle(obs, handle, position))
    }

    /// Holding the handle still at the goal until the joint stops moving (or for 2 s); back to
    /// operating if it slipped back.
    fn settle(&mut self, s: &mut Settling, obs: &SkillObservation) -> Turn<Phase> {
        let position = self.position(obs);
        let handle = self.handle(obs);
        if obs.gripper.handle != Some(self.target.id) {
            // Let go early (or lost): judge by where the joint is.
            return Turn::Enter(Phase::Release { ticks: 0 });
        }
        s.ticks += 1;
        s.still = if (position - s.last).abs() < 1e-3 {
            s.still + 1
        } else {
            0
        };
        s.last = position;
        let hold = s.hold;
        // Fingers hold the handle where it sits between them; the spring pulls it home.
        let home = matches!(self.hand, Hand::Fingers(_)) || dist3(handle, obs.grasp_point) < 0.015;
        let settled = s.still >= 6 && home;
        let slipped = if self.opening {
            position < self.goal - 0.05
        } else {
            position > self.goal + 0.05
        };
        if slipped {
            return Turn::Enter(Phase::Operate);
        }
        if settled || s.ticks > 60 {
            return Turn::Switch(Phase::Release { ticks: 0 }, open_gripper());
        }
        let local = self.arm_goal(obs, hold, None, obs.base);
        let dt = 1.0 / CONTROL_HZ as f64;
        match ik::solve_tracking(&self.robot.arm, local, self.pitch, &obs.arm, dt, 3.0) {
            Some((q, p)) => {
                self.pitch = p;
                self.commanded(q);
                Turn::Reply(arm(q))
            }
            None => Turn::Reply(SkillCommand::idle()),
        }
    }

    /// Opening the gripper; once the handle is let go (or after 5 ticks), the hand retracts.
    fn release(&self, ticks: &mut u32, obs: &SkillObservation) -> Turn<Phase> {
        *ticks += 1;
        if obs.gripper.handle.is_none() || *ticks > 5 {
            return Turn::Enter(Phase::Retract(self.back_out(obs)));
        }
        Turn::Reply(open_gripper())
    }

    /// One tick of moving the grasped handle along the joint's path.
    fn move_handle(
        &mut self,
        obs: &SkillObservation,
        handle: [f64; 3],
        position: f64,
    ) -> SkillCommand {
        let lead = match self.hand {
            Hand::Magic => LEAD,
            Hand::Fingers(_) => FINGERS_LEAD,
        };
        let target = next_handle_target(&self.joint, handle, position, self.goal, lead);
        let base_cmd = self.base_command(obs, handle, target);
        let predicted = integrate_unicycle(obs.base, base_cmd, 1.0 / CONTROL_HZ as f64);
        let dt = 1.0 / CONTROL_HZ as f64;
        let hold = self.arm_goal(obs, handle, None, predicted);
        let before = self.drive;
        let ahead = self.arm_goal(obs, handle, Some(target), predicted);
        let (arm_spec, pitch) = (&self.robot.arm, self.pitch);
        let solve = |local| ik::solve_tracking(arm_spec, local, pitch, &obs.arm, dt, 3.0);
        // Follow the path; if the next point is not trackable, at least hold the handle.
        let q = solve(ahead).or_else(|| {
            self.drive = before;
            solve(hold)
        });
        if let Some((q, _)) = q {
            self.commanded(q);
        }
        match q {
            Some((q, p)) => {
                self.stuck_ticks = 0;
                self.pitch = p;
                SkillCommand {
                    base: base_cmd,
                    arm: ArmCommand::Position(q),
                    ..SkillCommand::idle()
                }
            }
            None => {
                self.stuck_ticks += 1;
                if self.stuck_ticks > 60 {
                    return fail_letting_go(format!(
                        "the handle of {} went out of reach",
                        self.target.name
                    ));
                }
                // Let the base bring the handle back into reach.
                let d = dist2(xy(obs.base), xy(target));
                let b = bearing(obs.base, xy(target));
                let v = if d < 0.6 { -0.12 } else { 0.08 };
                SkillCommand {
                    base: [v, turn_rate(b, 0.5)],
                    ..SkillCommand::idle()
                }
            }
        }
    }

    /// The base's velocity while the arm moves the handle to `target`: it keeps the handle at a
    /// comfortable distance and bearing, away from the door.
    fn base_command(&self, obs: &SkillObservation, handle: [f64; 3], target: [f64; 3]) -> [f64; 2] {
        let r = self.robot.base_radius;
        let door = self.joint.kind == JointKind::Revolute;
        let d = dist2(xy(obs.base), xy(target));
        let b = bearing(obs.base, xy(target));
        let (near, far) = if self.opening {
            (0.55, 0.9)
        } else {
            (0.55, 0.8)
        };
        let mut v: f64 = if d < near {
            -0.15
        } else if d > far {
            0.08
        } else {
            0.0
        };
        if door && self.opening && min_range_in_sector(&obs.lidar, 0.0, 1.2) < r + 0.08 {
            // The door swings towards the base.
            v = -0.12;
        }
        if v > 0.0 && door && self.opening {
            let next = integrate_unicycle(obs.base, [v, 0.0], 0.5);
            if dist2(xy(next), xy(self.joint.anchor)) < swing_radius(&self.joint, handle) + r + 0.03
            {
                v = 0.0;
            }
        }
        if v > 0.0 && min_range_in_sector(&obs.lidar, 0.0, 0.6) < r + 0.05 {
            v = 0.0;
        }
        if v < 0.0 && min_range_in_sector(&obs.lidar, std::f64::consts::PI, 0.8) < r + 0.05 {
            v = 0.0;
        }
        let w = if b.abs() > 0.7 {
            turn_rate(b - 0.5f64.copysign(b), 0.5)
        } else {
            0.0
        };
        [v, w]
    }
}
