//! The `pick` skill: grasp an object and lift it.
//!
//! With the magic grasp the gripper closes just outside the object's surface; with the physical
//! grasp ([`GraspModel::Physical`]) the open fingers straddle the object (its width across the
//! fingers must fit the gripper's opening, with a margin) and close on it, the grasp point at
//! its centre (horizontal) or the pads covering its top (top-down).
//!
//! The grasp is planned from the object's box and its support: top-down (pitch −π/2, grasp
//! point just above the object's top) when the support's clearance leaves room for the hand
//! above the object, otherwise horizontal from the robot's side (grasp point just before the
//! object's side facing the shoulder). The host judges the lift after it has returned the arm
//! to rest, so the grasp also keeps the object's bottom high enough below the rest pose's grasp
//! point: a tall object on a high surface is taken low on its side rather than from above.
//! A pre-grasp point 0.12 m back along the approach comes first. When no grasp is reachable
//! from the current base pose the base turns to face the object and drives along the line to
//! it (at most 0.6 m in all, watching the lidar) before a less preferred approach is tried. The
//! arm moves in straight Cartesian segments: to the pre-grasp height next to the body, to the
//! pre-grasp, slowly onto the grasp point; then the gripper closes, the hold is checked
//! (`gripper.holding == target`), one closer re-grasp is tried if it did not take, and the
//! object is lifted 0.15 m — from inside a container first a little up, then back out
//! horizontally, then up.
//!
//! With the fingers two things change. An elongated object fits between them only from near
//! its long axis, so when no grasp is reachable from the base's pose nor along the line to the
//! object, the skill looks for a stance all around it ([`crate::stance`]) and drives there
//! around the furniture. And the object is held by friction alone, so the attempt ends with the
//! arm tucked by the skill itself, gently and clear of the furniture ([`crate::carry`]): the
//! host's own return to rest starts the joints at their speed limits, which throws a pinched
//! object out.
//!
//! Under the perception observation the skill is told only the target's name: `look_pick`
//! ([`Pick::by_sight`]) first finds it with the head camera ([`look`]), then plans on the box
//! the camera showed as on a privileged target's, on the map the look built from the lidar and
//! the depth images.

pub mod look;

use crate::carry::{TUCK_SPEED_SHARE, back_off};
use crate::common::{Attempt, accept, info, step_attempt};
use crate::geom::{box_support, dist2, normalize2, xy};
use crate::grid::InflatedGrid;
use crate::ik;
use crate::motion::{ArmMotion, JointMove, MotionStep, Waypoint};
use crate::phase::{
    Arm, BASE_MARGIN, MAX_MOVES, Turn, arm, base_move, close_at, drive, fail_letting_go,
    move_clearance, open_gripper, open_if_closed, reach_motion, run_phases, step_arm, step_motion,
};
use crate::reposition::{BaseMove, choose_pose};
use crate::stance::{MAX_ROUTE, STANCE_RING, route_to_stance};
use homie_plugin_api::kinematics::{base_to_world, world_to_base};
use homie_plugin_api::{
    Action, GraspModel, GraspRefusal, GripperSpec, ObservationMode, PluginError, RobotSpec, Skill,
    SkillCommand, SkillInfo, SkillObservation, SkillRequest, SkillStatus, TargetInfo,
};
use std::f64::consts::FRAC_PI_2;

/// Distance of the pre-grasp point from the grasp point along the approach, m.
pub const PRE_GRASP: f64 = 0.12;
/// Gap between the grasp point and the object's surface, m.
pub const GRASP_GAP: f64 = 0.02;
/// Height of the lift, m.
pub const LIFT: f64 = 0.15;
/// Free height above the object needed for a top-down approach (hand, pre-grasp, margin), m.
pub const TOP_DOWN_CLEARANCE: f64 = 0.32;
/// Largest base shift for reaching, m.
pub const MAX_SHIFT: f64 = 0.6;
/// Largest base shift for reaching with fingers, m.
pub const FINGERS_MAX_SHIFT: f64 = 1.0;

/// Margin between the object's width across the fingers and the gripper's opening, m.
const OPENING_MARGIN: f64 = 0.02;

/// The hand a grasp is planned for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hand {
    /// The magic grasp: closes within reach of the object's surface.
    Magic,
    /// Two fingers that must straddle the object.
    Fingers(GripperSpec),
}

impl Hand {
    /// The hand of a request.
    pub fn of(request: &SkillRequest) -> Hand {
        match request.grasp {
            GraspModel::Magic => Hand::Magic,
            GraspModel::Physical => Hand::Fingers(request.robot.gripper),
        }
    }

    /// Height of a top-down grasp point above the object's centre. Fingers take a low object
    /// at its middle (a round one below its equator would squeeze out upwards) and a tall one a
    /// pad's length below its top.
    fn top_down_height(&self, half_z: f64) -> f64 {
        match self {
            Hand::Magic => half_z + GRASP_GAP,
            Hand::Fingers(g) => (half_z - g.pad_length).max(0.0),
        }
    }

    /// Distance of a horizontal grasp point before the object's centre, for an object whose
    /// near face is `face` from its centre along the approach.
    fn horizontal_reach(&self, face: f64) -> f64 {
        match self {
            Hand::Magic => face + GRASP_GAP,
            Hand::Fingers(_) => 0.0,
        }
    }

    /// How far the pre-grasp point lies before the grasp point, for an object whose near face
    /// is `face` from the grasp point: open fingers must arrive from outside the object.
    fn pre_grasp(&self, face: f64) -> f64 {
        match self {
            Hand::Magic => PRE_GRASP,
            Hand::Fingers(g) => PRE_GRASP + face.max(0.0) + g.pad_length / 2.0,
        }
    }

    /// Why `target` fits between the fingers from no side (its narrowest horizontal width, that
    /// of its box, beyond the opening less the margin), or `None` when some side fits.
    fn too_wide(&self, target: &TargetInfo) -> Option<String> {
        let Hand::Fingers(g) = self else {
            return None;
        };
        let narrowest = 2.0 * target.half_extents[0].min(target.half_extents[1]);
        (!self.fits(narrowest)).then(|| {
            format!(
                "{} is too wide for the fingers: {narrowest:.2} m across at its narrowest, \
                 the gripper opens {:.2} m",
                target.name, g.max_opening
            )
        })
    }

    /// Whether an object `width` wide across the fingers fits between them.
    fn fits(&self, width: f64) -> bool {
        match self {
            Hand::Magic => true,
            Hand::Fingers(g) => width <= g.max_opening - OPENING_MARGIN,
        }
    }

    /// The base poses to drive through when no grasp is reachable from here: the magic grasp
    /// closes on any side, so moving along the line to the object suffices; fingers need the
    /// object's narrow side across them, so after the line the stance search
    /// ([`route_to_stance`]) looks all around the object, routing the base around its support.
    /// `feasible` tells a base pose the grasp can be made from; `open` and `close` use this
    /// for a handle (`poi`), whose fingers must point into the front.
    pub(crate) fn reposition(
        &self,
        grid: Option<&InflatedGrid>,
        base: [f64; 3],
        origin: [f64; 2],
        poi: [f64; 2],
        clearance: f64,
        mut feasible: impl FnMut([f64; 3]) -> bool,
    ) -> Option<Vec<[f64; 3]>> {
        let shift = self.max_shift();
        if let Some(pose) = choose_pose(grid, base, origin, poi, shift, clearance, &mut feasible) {
            return Some(vec![pose]);
        }
        match (self, grid) {
            (Hand::Fingers(_), Some(grid)) => {
                route_to_stance(&grid.with_radius(clearance), base, poi, feasible)
            }
            _ => None,
        }
    }

    /// How far around the object a new base pose is looked for (all round it only with a
    /// map), in words.
    pub(crate) fn search_extent(&self, mapped: bool) -> String {
        match self {
            Hand::Magic => format!("from any base pose within {MAX_SHIFT} m"),
            Hand::Fingers(_) if mapped => format!(
                "from any place within {} m of it reachable in {MAX_ROUTE} m",
                STANCE_RING.1
            ),
            Hand::Fingers(_) => format!(
                "from any base pose within {FINGERS_MAX_SHIFT} m along the line to it (no map to \
                 walk round it on)"
            ),
        }
    }

    /// The largest base shift for reaching, m.
    fn max_shift(&self) -> f64 {
        match self {
            Hand::Magic => MAX_SHIFT,
            Hand::Fingers(_) => FINGERS_MAX_SHIFT,
        }
    }

    /// Whether the skill tucks the arm itself before it reports done (see [`crate::carry`]).
    fn tucks(&self) -> bool {
        matches!(self, Hand::Fingers(_))
    }

    /// Control ticks to wait for a closing gripper to take hold.
    pub(crate) fn close_ticks(&self) -> u32 {
        match self {
            Hand::Magic => 8,
            Hand::Fingers(g) => (g.max_opening / 2.0 / g.speed * 30.0).ceil() as u32 + 6,
        }
    }
}

/// How the gripper approaches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Approach {
    /// From above, gripper pointing down.
    TopDown,
    /// Horizontally from the robot's side.
    Horizontal,
}

/// A planned grasp, in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspPlan {
    /// Approach direction.
    pub approach: Approach,
    /// Gripper pitch for every point.
    pub pitch: f64,
    /// Pre-grasp point.
    pub pre: [f64; 3],
    /// Grasp point.
    pub grasp: [f64; 3],
    /// Points to move through after the grasp (lift, retract).
    pub lift: Vec<[f64; 3]>,
}

/// Plans a grasp of `target` (currently at `position`) from base pose `base`; `None` when no
/// approach is reachable from there.
pub fn plan_grasp(
    robot: &RobotSpec,
    target: &TargetInfo,
    position: [f64; 3],
    base: [f64; 3],
    hand: Hand,
) -> Option<GraspPlan> {
    approach_tiers(robot, target, hand)
        .iter()
        .find_map(|tier| plan_grasp_with(robot, target, position, base, tier, hand))
}

/// The approaches to try, in tiers of preference: top-down alone first when the support's
/// clearance allows it (the base moves before the gripper falls back to another approach),
/// then horizontal.
///
/// Top-down also needs the object to stay lifted when the host returns the arm to rest after
/// the attempt (the host judges the lift then): held from above, the object hangs its whole
/// height below the grasp point, which at rest may be lower than where it rested.
pub fn approach_tiers(robot: &RobotSpec, target: &TargetInfo, hand: Hand) -> Vec<Vec<Approach>> {
    let half = target.half_extents;
    let top_down_fits = target
        .support
        .as_ref()
        .is_none_or(|s| s.clearance >= 2.0 * half[2] + TOP_DOWN_CLEARANCE)
        && half[2] + hand.top_down_height(half[2]) <= hang_limit(robot, target, target.position);
    if top_down_fits {
        vec![vec![Approach::TopDown], vec![Approach::Horizontal]]
    } else {
        vec![vec![Approach::Horizontal]]
    }
}

/// Margin of the lift at rest above the host's threshold, m.
const REST_MARGIN: f64 = 0.015;

/// How far below the grasp point the object's bottom may hang for the object to stay lifted by
/// [`LIFTED`] above its support with the arm at rest.
pub fn hang_limit(robot: &RobotSpec, target: &TargetInfo, position: [f64; 3]) -> f64 {
    let rest_z = robot.arm.forward(&robot.arm.rest)[2];
    let support_z = target
        .support
        .as_ref()
        .map_or(position[2] - target.half_extents[2], |s| s.center[2]);
    rest_z - support_z - LIFTED - REST_MARGIN
}

/// The rise of the object's bottom the host counts as lifted, m.
pub const LIFTED: f64 = 0.05;

/// Plans a grasp using only the given approaches.
pub fn plan_grasp_with(
    robot: &RobotSpec,
    target: &TargetInfo,
    position: [f64; 3],
    base: [f64; 3],
    allowed: &[Approach],
    hand: Hand,
) -> Option<GraspPlan> {
    let half = target.half_extents;
    let support_z = target
        .support
        .as_ref()
        .map_or(position[2] - half[2], |s| s.center[2]);
    let inside = target.support.as_ref().is_some_and(|s| s.inside);
    let shoulder = base_to_world(base, robot.arm.shoulder);
    let mut candidates = Vec::new();
    // Across the fingers: horizontal and perpendicular to the shoulder's direction.
    let toward = normalize2([position[0] - shoulder[0], position[1] - shoulder[1]]);
    let fits = toward.is_some_and(|u| {
        hand.fits(2.0 * box_support(target.yaw, [half[0], half[1]], [-u[1], u[0]]))
    });
    if allowed.contains(&Approach::TopDown) && fits {
        let grasp = [
            position[0],
            position[1],
            position[2] + hand.top_down_height(half[2]),
        ];
        let above = half[2] - hand.top_down_height(half[2]);
        let pre = [grasp[0], grasp[1], grasp[2] + hand.pre_grasp(above)];
        let lift = vec![[grasp[0], grasp[1], grasp[2] + LIFT]];
        for pitch in [-FRAC_PI_2, -1.35, -1.2] {
            candidates.push(GraspPlan {
                approach: Approach::TopDown,
                pitch,
                pre,
                grasp,
                lift: lift.clone(),
            });
        }
    }
    let horizontal = allowed.contains(&Approach::Horizontal) && fits;
    if let Some(u) = toward.filter(|_| horizontal) {
        let face = box_support(target.yaw, [half[0], half[1]], u);
        let reach = hand.horizontal_reach(face);
        let pre_grasp = hand.pre_grasp(face - reach);
        // Low on the object's side, so it still hangs high enough with the arm at rest.
        let bottom = position[2] - half[2];
        let z = (bottom + half[2].min(hang_limit(robot, target, position)).max(0.02))
            .max(support_z + 0.02);
        let grasp = [position[0] - u[0] * reach, position[1] - u[1] * reach, z];
        let pre = [grasp[0] - u[0] * pre_grasp, grasp[1] - u[1] * pre_grasp, z];
        let lift = if inside {
            let room = target
                .support
                .as_ref()
                .map_or(0.03, |s| s.clearance - 2.0 * half[2] - 0.03);
            let up = room.clamp(0.0, 0.03);
            let out = retract_distance(target, position, u);
            let a = [grasp[0], grasp[1], z + up];
            let b = [a[0] - u[0] * out, a[1] - u[1] * out, a[2]];
            vec![a, b, [b[0], b[1], z + LIFT]]
        } else {
            vec![[grasp[0], grasp[1], z + LIFT]]
        };
        for pitch in [0.0, -0.25, 0.25] {
            candidates.push(GraspPlan {
                approach: Approach::Horizontal,
                pitch,
                pre,
                grasp,
                lift: lift.clone(),
            });
        }
    }
    candidates.into_iter().find(|c| reachable(robot, base, c))
}

/// How far to pull an object back horizontally (along `-u`) to get it out over the edge of its
/// support, plus a margin.
fn retract_distance(target: &TargetInfo, position: [f64; 3], u: [f64; 2]) -> f64 {
    let r = target.half_extents[0].hypot(target.half_extents[1]);
    let Some(s) = &target.support else { return 0.2 };
    let l = crate::geom::to_box_frame(xy(s.center), s.yaw, xy(position));
    let (sn, cs) = s.yaw.sin_cos();
    let d = [-(cs * u[0] + sn * u[1]), -(-sn * u[0] + cs * u[1])];
    let exit = |p: f64, d: f64, h: f64| {
        if d > 1e-9 {
            (h - p) / d
        } else if d < -1e-9 {
            (-h - p) / d
        } else {
            f64::INFINITY
        }
    };
    let t = exit(l[0], d[0], s.half_size[0]).min(exit(l[1], d[1], s.half_size[1]));
    (t.max(0.0) + r + 0.15).min(0.7)
}

fn reachable(robot: &RobotSpec, base: [f64; 3], plan: &GraspPlan) -> bool {
    std::iter::once(&plan.pre)
        .chain(std::iter::once(&plan.grasp))
        .chain(plan.lift.iter())
        .all(|p| ik::solve(&robot.arm, world_to_base(base, *p), plan.pitch, None).is_some())
}

/// The `pick` skill, or with [`Pick::by_sight`] the `look_pick` skill.
#[derive(Debug, Default)]
pub struct Pick {
    state: Option<Attempt<(State, Phase)>>,
    /// Whether the skill takes the perception observation (`look_pick`).
    sighted: bool,
}

impl Pick {
    /// A fresh `pick` skill, for the privileged observation.
    pub fn new() -> Self {
        Pick::default()
    }

    /// A fresh `look_pick` skill: `pick` that also takes the perception observation, finding
    /// its target with the head camera first.
    pub fn by_sight() -> Self {
        Pick {
            sighted: true,
            ..Pick::default()
        }
    }
}

#[derive(Debug)]
struct State {
    robot: RobotSpec,
    hand: Hand,
    target: TargetInfo,
    /// Whether `target` is what the camera showed (its per-tick state is withheld then).
    perceived: bool,
    grid: Option<InflatedGrid>,
    origin: Option<[f64; 2]>,
    plan: Option<GraspPlan>,
    moves: u32,
    regrasped: bool,
}

#[derive(Debug)]
enum Phase {
    /// Under perception: finding the target with the camera (boxed: it holds the map).
    Look(Box<look::Look>),
    Plan,
    Base(BaseMove),
    Reach(ArmMotion),
    Close {
        ticks: u32,
    },
    Lift(ArmMotion),
    /// Lifted: backing off (once) if the tucked object would hit the furniture, then tucking.
    Carry {
        backed: bool,
    },
    BackOff(BaseMove),
    Tuck(JointMove),
}

impl Skill for Pick {
    fn info(&self) -> SkillInfo {
        if self.sighted {
            look::info()
        } else {
            info("pick", vec![Action::Pick])
        }
    }

    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
        self.state = None;
        accept(request, Action::Pick, &self.info().name)?;
        let phase = match request.observation {
            ObservationMode::Privileged => Phase::Plan,
            ObservationMode::Perception if self.sighted => {
                Phase::Look(Box::new(look::Look::new(request)))
            }
            ObservationMode::Perception => {
                return Err(PluginError::InvalidRequest(
                    "pick needs the privileged observation".into(),
                ));
            }
        };
        let state = State {
            robot: request.robot.clone(),
            hand: Hand::of(request),
            target: request.target.clone(),
            perceived: false,
            grid: InflatedGrid::new(&request.map, request.robot.base_radius).ok(),
            origin: None,
            plan: None,
            moves: 0,
            regrasped: false,
        };
        self.state = Some(Attempt::new((state, phase)));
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

impl State {
    fn tick(&mut self, phase: &mut Phase, obs: &SkillObservation) -> SkillCommand {
        let origin = *self.origin.get_or_insert([obs.base[0], obs.base[1]]);
        run_phases(phase, |phase| match phase {
            Phase::Look(look) => self.look(look, obs),
            Phase::Plan => self.plan(obs, origin),
            Phase::Base(mv) => drive(mv, obs, Phase::Plan),
            Phase::Reach(motion) => self.reach(motion, obs),
            Phase::Close { ticks } => self.close(ticks, obs),
            Phase::Lift(motion) => self.lift(motion, obs),
            Phase::Carry { backed } => self.carry(*backed, obs),
            Phase::BackOff(mv) => self.holding_on(obs, "backing off", |obs| {
                drive(mv, obs, Phase::Carry { backed: true })
            }),
            Phase::Tuck(motion) => {
                self.holding_on(obs, "tucking the arm", |_| match motion.step() {
                    Some(q) => Turn::Reply(arm(q)),
                    None => Turn::Reply(SkillCommand::done()),
                })
            }
        })
    }

    /// Plans a grasp from here and reaches for it, or moves the base first when no grasp is
    /// reachable.
    fn plan(&mut self, obs: &SkillObservation, origin: [f64; 2]) -> Turn<Phase> {
        if obs.gripper.holding.is_some() {
            return Turn::fail("the gripper already holds something");
        }
        let name = &self.target.name;
        if let Some(reason) = self.hand.too_wide(&self.target) {
            return Turn::fail(reason);
        }
        match self.choose(obs, origin) {
            Some(Ok(plan)) => {
                let motion = reach_motion(obs, plan.pre, plan.grasp, plan.pitch);
                self.plan = Some(plan);
                Turn::Enter(Phase::Reach(motion))
            }
            Some(Err(route)) => {
                self.moves += 1;
                match BaseMove::through(&route, self.robot.base_radius, BASE_MARGIN) {
                    Some(mv) => Turn::Enter(Phase::Base(mv)),
                    None => Turn::fail("internal: an empty route"),
                }
            }
            None if self.moves >= MAX_MOVES => {
                Turn::fail(format!("{name} is out of reach from here"))
            }
            None => Turn::fail(format!(
                "{name} is out of reach: no grasp {}",
                self.hand.search_extent(self.grid.is_some())
            )),
        }
    }

    /// The grasp to make from the current base pose, or (`Err`) the base pose to move to
    /// first, trying the approaches tier by tier; `None` when neither is found.
    fn choose(
        &self,
        obs: &SkillObservation,
        origin: [f64; 2],
    ) -> Option<Result<GraspPlan, Vec<[f64; 3]>>> {
        let pos = self.target_position(obs);
        let hand = self.hand;
        let tiers = approach_tiers(&self.robot, &self.target, hand);
        for tier in &tiers {
            if let Some(plan) =
                plan_grasp_with(&self.robot, &self.target, pos, obs.base, tier, hand)
            {
                return Some(Ok(plan));
            }
            if self.moves >= MAX_MOVES {
                continue;
            }
            let (robot, target) = (&self.robot, &self.target);
            let pose = hand.reposition(
                self.grid.as_ref(),
                obs.base,
                origin,
                xy(pos),
                move_clearance(&self.robot),
                |b| plan_grasp_with(robot, target, pos, b, tier, hand).is_some(),
            );
            if let Some(pose) = pose {
                return Some(Err(pose));
            }
        }
        None
    }

    /// Where the target is now: the observation's, or under perception where the camera saw it.
    fn target_position(&self, obs: &SkillObservation) -> [f64; 3] {
        if self.perceived {
            self.target.position
        } else {
            obs.target.position
        }
    }

    /// Reaching for the grasp point (following the object should it move, when its state is
    /// told); on arrival the gripper closes.
    fn reach(&self, motion: &mut ArmMotion, obs: &SkillObservation) -> Turn<Phase> {
        let name = &self.target.name;
        // Track the object (it should not move, but if it does, follow it).
        let follow = self.plan.as_ref().is_some_and(|plan| {
            !self.perceived
                && plan.approach == Approach::TopDown
                && dist2(xy(obs.target.position), xy(plan.grasp)) < 0.05
        });
        if motion.remaining() == 1 && follow {
            let p = obs.target.position;
            let z = p[2] + self.hand.top_down_height(self.target.half_extents[2]);
            motion.retarget_last([p[0], p[1], z]);
        }
        match step_arm(
            motion,
            &self.robot,
            obs,
            || format!("the arm cannot reach {name}"),
            || format!("the arm stalled reaching for {name}"),
        ) {
            // A gripper left closed must open before it can close on the object.
            Arm::Moving(q) => Turn::Reply(SkillCommand {
                gripper: open_if_closed(obs),
                ..arm(q)
            }),
            Arm::Arrived(q) => Turn::Switch(Phase::Close { ticks: 0 }, close_at(q)),
            Arm::Failed(command) => Turn::Reply(command),
        }
    }

    /// Waiting for the grasp to take: lifts what it holds, or grasps again once.
    fn close(&mut self, ticks: &mut u32, obs: &SkillObservation) -> Turn<Phase> {
        *ticks += 1;
        let name = &self.target.name;
        match obs.gripper.holding {
            Some(id) if id == self.target.id => {
                let Some(plan) = &self.plan else {
                    return Turn::fail("internal: no grasp plan");
                };
                let points = plan
                    .lift
                    .iter()
                    .map(|p| Waypoint::new(*p, plan.pitch, 0.12))
                    .collect();
                Turn::Enter(Phase::Lift(ArmMotion::new(
                    obs.grasp_point,
                    &obs.arm,
                    points,
                )))
            }
            Some(_) => Turn::Reply(fail_letting_go(format!(
                "grasped something other than {name}"
            ))),
            None if *ticks < self.hand.close_ticks() => Turn::Reply(SkillCommand::idle()),
            // No grasp from here can take: the arm reaches through a closed front.
            None if obs.gripper.refused == Some(GraspRefusal::ArmThroughLink) => {
                Turn::Reply(fail_letting_go(format!(
                    "the grasp of {name} was refused: {}",
                    GraspRefusal::ArmThroughLink.describe()
                )))
            }
            None => self.regrasp(obs),
        }
    }

    /// After a grasp that did not take: once, the grasp point moves closer to the object and
    /// the gripper opens to close again.
    fn regrasp(&mut self, obs: &SkillObservation) -> Turn<Phase> {
        if self.regrasped {
            return Turn::Reply(fail_letting_go(format!(
                "the grasp did not take on {}",
                self.target.name
            )));
        }
        self.regrasped = true;
        // Re-grasp right at the surface.
        let Some(plan) = &mut self.plan else {
            return Turn::fail("internal: no grasp plan");
        };
        let toward = [
            plan.grasp[0] - plan.pre[0],
            plan.grasp[1] - plan.pre[1],
            plan.grasp[2] - plan.pre[2],
        ];
        let n = (toward[0].powi(2) + toward[1].powi(2) + toward[2].powi(2))
            .sqrt()
            .max(1e-9);
        let closer = [
            plan.grasp[0] + toward[0] / n * GRASP_GAP,
            plan.grasp[1] + toward[1] / n * GRASP_GAP,
            plan.grasp[2] + toward[2] / n * GRASP_GAP,
        ];
        plan.grasp = closer;
        let motion = ArmMotion::new(
            obs.grasp_point,
            &obs.arm,
            vec![Waypoint::new(closer, plan.pitch, 0.05)],
        );
        Turn::Switch(Phase::Reach(motion), open_gripper())
    }

    /// The lifted object on its way to the rest pose: the base backs off first when the tucked
    /// object would hit the furniture above its support ([`back_off`]), then the arm tucks.
    fn carry(&self, backed: bool, obs: &SkillObservation) -> Turn<Phase> {
        let distance = back_off(&self.robot, obs.base, &obs.arm, &self.target);
        if !backed && distance > 0.01 {
            let (c, s) = (obs.base[2].cos(), obs.base[2].sin());
            let goal = [
                obs.base[0] - c * distance,
                obs.base[1] - s * distance,
                obs.base[2],
            ];
            return Turn::Enter(Phase::BackOff(base_move(goal, &self.robot)));
        }
        let rest = self.robot.arm.rest;
        Turn::Enter(Phase::Tuck(JointMove::new(
            &self.robot.arm,
            obs.arm,
            rest,
            TUCK_SPEED_SHARE,
        )))
    }

    /// Runs `phase` while the target is still in the hand; fails naming `doing` otherwise.
    fn holding_on(
        &self,
        obs: &SkillObservation,
        doing: &str,
        phase: impl FnOnce(&SkillObservation) -> Turn<Phase>,
    ) -> Turn<Phase> {
        if obs.gripper.holding != Some(self.target.id) {
            return Turn::fail(format!("lost {} while {doing}", self.target.name));
        }
        phase(obs)
    }

    /// Lifting the held object; done on arrival, or when the arm goes no further with the
    /// object off its support.
    fn lift(&self, motion: &mut ArmMotion, obs: &SkillObservation) -> Turn<Phase> {
        let name = &self.target.name;
        if obs.gripper.holding != Some(self.target.id) {
            return Turn::fail(format!("lost {name} while lifting"));
        }
        match step_motion(motion, &self.robot.arm, obs) {
            MotionStep::Moving(q) => Turn::Reply(arm(q)),
            MotionStep::Arrived(_) if self.hand.tucks() => {
                Turn::Enter(Phase::Carry { backed: false })
            }
            MotionStep::Arrived(q) => Turn::Reply(SkillCommand {
                status: SkillStatus::Done,
                ..arm(q)
            }),
            MotionStep::Unreachable | MotionStep::Stalled => {
                // Lifted as far as the arm goes: done if it is off its support (the held
                // object rises with the grasp point).
                let risen = if self.perceived {
                    self.plan
                        .as_ref()
                        .map_or(0.0, |p| obs.grasp_point[2] - p.grasp[2])
                } else {
                    obs.target.position[2] - self.target.position[2]
                };
                if risen >= 0.06 {
                    if self.hand.tucks() {
                        return Turn::Enter(Phase::Carry { backed: false });
                    }
                    return Turn::Reply(SkillCommand::done());
                }
                Turn::fail(format!("cannot lift {name}"))
            }
        }
    }
}
