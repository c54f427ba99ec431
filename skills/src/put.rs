//! The `put` skill: place the held object on a free spot of the place's surfaces.
//!
//! The held object's offset from the grasp point is measured at the first tick in a frame that
//! turns with the gripper's yaw (the magic grasp keeps the object's orientation apart from the
//! gripper's yaw), so the grasp point that puts the object's centre at a chosen spot can be
//! predicted for any arm pose; every motion is then corrected each tick with the offset actually
//! observed, so a host whose held objects also pitch with the gripper is served as well.
//!
//! Candidate spots are sampled on every surface of the place and kept when the object's
//! footprint (its box at the yaw it will have there) lies inside the rectangle with a margin,
//! on a drawer only on the part that is pulled out, away from the occupied footprints by their
//! radius plus a margin, and out of the grasp radius of the place's handle (so that closing on
//! the handle later cannot grasp the object instead), and when the whole placing motion is
//! reachable by IK from the current base pose. Otherwise the base turns and drives up to 0.6 m,
//! along the line to the nearest free spot or, failing that, sideways. Surfaces with room above
//! and drawers are served top-down (the object comes down from 0.12 m above its spot); shelves
//! inside a container by horizontal insertion. The object is lowered until its bottom is about
//! 0.02 m above the surface (or it touches), released, the hand retracts, and the skill waits
//! for the object to come to rest.

use crate::common::{Attempt, accept, info, step_attempt};
use crate::geom::{dist2, dist3, from_box_frame, normalize2, to_box_frame, wrap_angle, xy};
use crate::grid::InflatedGrid;
use crate::ik;
use crate::motion::{ArmMotion, MotionStep, Waypoint};
use crate::reposition::{BaseMove, BaseStep, choose_pose_around};
use homie_plugin_api::kinematics::{base_to_world, world_to_base};
use homie_plugin_api::{
    Action, ArmCommand, GripperCommand, JointKind, PluginError, RobotSpec, Skill, SkillCommand,
    SkillInfo, SkillObservation, SkillRequest, Surface, TargetInfo,
};
use std::f64::consts::FRAC_PI_2;

/// Height of the object's bottom above the surface at release, m.
pub const RELEASE_GAP: f64 = 0.02;
/// Height above the release pose where a top-down placement starts, m.
pub const PRE_PLACE: f64 = 0.12;
/// Extra distance between the object's footprint and occupied footprints or surface edges, m.
pub const SPOT_MARGIN: f64 = 0.02;
/// Spacing of candidate spots, m.
pub const SPOT_STEP: f64 = 0.03;
/// Free height above the object needed for a top-down placement, m.
pub const TOP_DOWN_CLEARANCE: f64 = 0.30;
/// Largest base shift for reaching, m.
pub const MAX_SHIFT: f64 = 0.6;

/// How the held object sits in the gripper, measured at the start of the attempt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldOffset {
    /// Offset of the object's centre from the grasp point, in the frame turned by the gripper's
    /// yaw (x along the arm's direction, z up).
    pub offset: [f64; 3],
    /// The object's yaw minus the gripper's yaw.
    pub yaw: f64,
}

impl HeldOffset {
    /// Measures the offset from an observation.
    pub fn measure(obs: &SkillObservation) -> HeldOffset {
        let yaw = obs.base[2] + obs.arm[1];
        let (s, c) = yaw.sin_cos();
        let d = [
            obs.target.position[0] - obs.grasp_point[0],
            obs.target.position[1] - obs.grasp_point[1],
            obs.target.position[2] - obs.grasp_point[2],
        ];
        HeldOffset {
            offset: [c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]],
            yaw: wrap_angle(obs.target.yaw - yaw),
        }
    }

    /// The world offset for a gripper yaw.
    pub fn world(&self, gripper_yaw: f64) -> [f64; 3] {
        let (s, c) = gripper_yaw.sin_cos();
        let o = self.offset;
        [c * o[0] - s * o[1], s * o[0] + c * o[1], o[2]]
    }
}

/// The grasp point that puts the held object's centre at `center`, and the gripper's yaw
/// there (fixed-point iteration: the arm's yaw depends on the grasp point).
pub fn grasp_for(
    robot: &RobotSpec,
    base: [f64; 3],
    center: [f64; 3],
    held: &HeldOffset,
) -> ([f64; 3], f64) {
    let shoulder = robot.arm.shoulder;
    let mut g = center;
    let mut yaw = base[2];
    for _ in 0..8 {
        let local = world_to_base(base, g);
        yaw = base[2] + (local[1] - shoulder[1]).atan2(local[0] - shoulder[0]);
        let w = held.world(yaw);
        g = [center[0] - w[0], center[1] - w[1], center[2] - w[2]];
    }
    (g, yaw)
}

/// Where a surface may not be used: the pulled-out part of a drawer and the handle's reach.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Keepouts {
    /// For a drawer: its slide axis (horizontal unit vector) and how far it is pulled out.
    pub exposed: Option<([f64; 2], f64)>,
    /// A handle: its horizontal position and the radius around it to keep the object out of.
    pub handle: Option<([f64; 2], f64)>,
}

/// Corners of a planar box.
fn corners(center: [f64; 2], yaw: f64, half: [f64; 2]) -> [[f64; 2]; 4] {
    [[1.0, 1.0], [1.0, -1.0], [-1.0, -1.0], [-1.0, 1.0]]
        .map(|k| from_box_frame(center, yaw, [k[0] * half[0], k[1] * half[1]]))
}

/// Whether the object's footprint (box `half` at `yaw`, centred at `center`) fits on `surface`.
pub fn spot_fits(
    surface: &Surface,
    center: [f64; 2],
    yaw: f64,
    half: [f64; 2],
    keep: &Keepouts,
) -> bool {
    let sc = xy(surface.center);
    let cs = corners(center, yaw, half);
    let inside = cs.iter().all(|p| {
        let l = to_box_frame(sc, surface.yaw, *p);
        l[0].abs() <= surface.half_size[0] - SPOT_MARGIN
            && l[1].abs() <= surface.half_size[1] - SPOT_MARGIN
    });
    if !inside {
        return false;
    }
    if let Some((axis, out)) = keep.exposed {
        // The drawer's front is the surface's farthest extent along the slide axis.
        let front = corners(sc, surface.yaw, surface.half_size)
            .iter()
            .map(|p| p[0] * axis[0] + p[1] * axis[1])
            .fold(f64::NEG_INFINITY, f64::max);
        if cs
            .iter()
            .any(|p| p[0] * axis[0] + p[1] * axis[1] < front - out + SPOT_MARGIN)
        {
            return false;
        }
    }
    let clear = |p: [f64; 2], r: f64| crate::geom::box_distance(p, center, yaw, half) >= r;
    surface
        .occupied
        .iter()
        .all(|o| clear([o[0], o[1]], o[2].max(0.0) + SPOT_MARGIN))
        && keep.handle.is_none_or(|(h, r)| clear(h, r))
}

/// Candidate centres on a surface, nearest to `prefer` first (a grid of `step` spacing over the
/// rectangle shrunk by `inset`).
pub fn candidate_spots(
    surface: &Surface,
    inset: f64,
    step: f64,
    prefer: [f64; 2],
) -> Vec<[f64; 2]> {
    let (hx, hy) = (surface.half_size[0] - inset, surface.half_size[1] - inset);
    if hx < 0.0 || hy < 0.0 || step.is_nan() || step <= 0.0 {
        return vec![];
    }
    let nx = (hx / step).floor() as i64;
    let ny = (hy / step).floor() as i64;
    let mut out: Vec<[f64; 2]> = (-nx..=nx)
        .flat_map(|i| (-ny..=ny).map(move |j| (i, j)))
        .map(|(i, j)| {
            from_box_frame(
                xy(surface.center),
                surface.yaw,
                [i as f64 * step, j as f64 * step],
            )
        })
        .collect();
    out.sort_by(|a, b| {
        dist2(*a, prefer)
            .total_cmp(&dist2(*b, prefer))
            .then(a[0].total_cmp(&b[0]))
            .then(a[1].total_cmp(&b[1]))
    });
    out
}

/// A planned placement, in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacePlan {
    /// Index of the surface in the place's list.
    pub surface: usize,
    /// Where the object's centre goes (xy).
    pub spot: [f64; 2],
    /// Height of the surface plane.
    pub surface_z: f64,
    /// Whether the object comes down from above (else it is inserted horizontally).
    pub top_down: bool,
    /// Gripper pitch.
    pub pitch: f64,
    /// Half height of the object.
    pub half_height: f64,
    /// Where the object's centre goes, stage by stage (the last is the release pose).
    pub stages: Vec<[f64; 3]>,
    /// Grasp points after the release.
    pub retract: Vec<[f64; 3]>,
}

/// Everything the planner needs to know about the held object and the place.
#[derive(Debug, Clone)]
pub struct PlaceContext<'a> {
    /// The robot.
    pub robot: &'a RobotSpec,
    /// The held object.
    pub object: &'a TargetInfo,
    /// Where it goes.
    pub place: &'a TargetInfo,
    /// How far the place's drawer is pulled out now, if it is one.
    pub drawer_out: Option<f64>,
    /// The place's handle now, if it has one.
    pub handle: Option<[f64; 3]>,
    /// How the object sits in the gripper.
    pub held: HeldOffset,
}

impl PlaceContext<'_> {
    fn half(&self) -> [f64; 2] {
        [self.object.half_extents[0], self.object.half_extents[1]]
    }

    fn keepouts(&self, surface: &Surface) -> Keepouts {
        let exposed = self.place.joint.as_ref().and_then(|j| {
            (j.kind == JointKind::Prismatic)
                .then(|| normalize2([j.axis[0], j.axis[1]]))
                .flatten()
                .map(|axis| (axis, self.drawer_out.unwrap_or(j.position)))
        });
        // A gripper closing within the grasp radius of the handle must not find the object:
        // keep the object's footprint out of that sphere where it reaches the object's height.
        let handle = self
            .handle
            .or_else(|| self.place.joint.as_ref().map(|j| j.handle))
            .map(|h| {
                let r = self.robot.grasp_radius + 0.02;
                let top = surface.center[2] + 2.0 * self.object.half_extents[2];
                let dz = (h[2] - top).max(surface.center[2] - h[2]).max(0.0);
                ([h[0], h[1]], (r * r - dz * dz).max(0.0).sqrt())
            });
        Keepouts { exposed, handle }
    }

    fn top_down(&self, s: &Surface) -> bool {
        let height = 2.0 * self.object.half_extents[2];
        let drawer = self
            .place
            .joint
            .as_ref()
            .is_some_and(|j| j.kind == JointKind::Prismatic);
        !s.inside || s.clearance >= height + TOP_DOWN_CLEARANCE || drawer
    }

    /// Free spots of every surface with the object's current yaw (for choosing where to drive).
    pub fn any_free_spot(&self, prefer: [f64; 2], object_yaw: f64) -> Option<[f64; 2]> {
        let half = self.half();
        self.place.surfaces.iter().find_map(|s| {
            let keep = self.keepouts(s);
            candidate_spots(s, half[0].min(half[1]), SPOT_STEP, prefer)
                .into_iter()
                .find(|c| spot_fits(s, *c, object_yaw, half, &keep))
        })
    }

    /// The best placement reachable from `base`, trying spots at `step` spacing; at most
    /// `limit` fitting spots are tried per surface.
    pub fn plan(&self, base: [f64; 3], step: f64, limit: usize) -> Option<PlacePlan> {
        let prefer = {
            let (s, c) = base[2].sin_cos();
            [base[0] + 0.75 * c, base[1] + 0.75 * s]
        };
        let half = self.half();
        let mut best: Option<(f64, PlacePlan)> = None;
        for (i, s) in self.place.surfaces.iter().enumerate() {
            let top = self.top_down(s);
            let hz = self.object.half_extents[2];
            if !top && s.clearance < 2.0 * hz + RELEASE_GAP + 0.04 {
                continue;
            }
            let keep = self.keepouts(s);
            let pitches: &[f64] = if top {
                &[-FRAC_PI_2, -1.3, -1.0]
            } else {
                &[0.0, -0.2, 0.2, -0.4]
            };
            let mut tried = 0;
            for c in candidate_spots(s, half[0].min(half[1]), step, prefer) {
                let z = s.center[2] + hz + RELEASE_GAP;
                let (_, gripper_yaw) = grasp_for(self.robot, base, [c[0], c[1], z], &self.held);
                if !spot_fits(s, c, gripper_yaw + self.held.yaw, half, &keep) {
                    continue;
                }
                tried += 1;
                if tried > limit {
                    break;
                }
                let found = pitches
                    .iter()
                    .find_map(|&pitch| self.plan_spot(base, i, s, c, top, pitch));
                if let Some(plan) = found {
                    let cost = dist2(c, prefer);
                    if best.as_ref().is_none_or(|(b, _)| cost < *b) {
                        best = Some((cost, plan));
                    }
                    break;
                }
            }
        }
        best.map(|(_, p)| p)
    }

    fn plan_spot(
        &self,
        base: [f64; 3],
        index: usize,
        s: &Surface,
        spot: [f64; 2],
        top: bool,
        pitch: f64,
    ) -> Option<PlacePlan> {
        let hz = self.object.half_extents[2];
        let z = s.center[2] + hz + RELEASE_GAP;
        let g = |c: [f64; 3]| grasp_for(self.robot, base, c, &self.held).0;
        let (stages, retract) = if top {
            let stages = vec![[spot[0], spot[1], z + PRE_PLACE], [spot[0], spot[1], z]];
            let release = g(stages[1]);
            (
                stages,
                vec![[release[0], release[1], release[2] + PRE_PLACE]],
            )
        } else {
            let shoulder = base_to_world(base, self.robot.arm.shoulder);
            let u = normalize2([spot[0] - shoulder[0], spot[1] - shoulder[1]])?;
            let r = self.half()[0].hypot(self.half()[1]);
            let out = insertion_distance(s, spot, u) + r + 0.06;
            let lifted = z + 0.015;
            let stages = vec![
                [spot[0] - u[0] * out, spot[1] - u[1] * out, lifted],
                [spot[0], spot[1], lifted],
                [spot[0], spot[1], z],
            ];
            let release = g(stages[2]);
            (
                stages,
                vec![[
                    release[0] - u[0] * out,
                    release[1] - u[1] * out,
                    release[2] + 0.01,
                ]],
            )
        };
        let arm = &self.robot.arm;
        let ok = stages
            .iter()
            .map(|c| g(*c))
            .chain(retract.iter().copied())
            .all(|p| ik::solve(arm, world_to_base(base, p), pitch, None).is_some());
        ok.then(|| PlacePlan {
            surface: index,
            spot,
            surface_z: s.center[2],
            top_down: top,
            pitch,
            half_height: hz,
            stages,
            retract,
        })
    }
}

/// Distance from `spot` to the edge of the surface rectangle going along `-u`.
fn insertion_distance(s: &Surface, spot: [f64; 2], u: [f64; 2]) -> f64 {
    let l = to_box_frame(xy(s.center), s.yaw, spot);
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
    exit(l[0], d[0], s.half_size[0])
        .min(exit(l[1], d[1], s.half_size[1]))
        .clamp(0.0, 1.0)
}

/// The `put` skill.
#[derive(Debug, Default)]
pub struct Put {
    state: Option<Attempt<State>>,
}

impl Put {
    /// A fresh skill.
    pub fn new() -> Self {
        Put::default()
    }
}

#[derive(Debug)]
struct State {
    robot: RobotSpec,
    target: TargetInfo,
    place: TargetInfo,
    grid: Option<InflatedGrid>,
    origin: Option<[f64; 2]>,
    held: Option<HeldOffset>,
    plan: Option<PlacePlan>,
    phase: Phase,
    moves: u32,
}

#[derive(Debug)]
enum Phase {
    Plan,
    Base(BaseMove),
    /// Up or down next to the body to the height of the first stage.
    Via(ArmMotion),
    /// Moving the object's centre to stage `k` (not the last).
    Stage {
        k: usize,
        motion: ArmMotion,
    },
    Lower {
        motion: ArmMotion,
        offset_z: f64,
    },
    Release {
        ticks: u32,
    },
    Retract(ArmMotion),
    Settle {
        ticks: u32,
        last: [f64; 3],
        still: u32,
    },
}

impl Skill for Put {
    fn info(&self) -> SkillInfo {
        info("put", vec![Action::Put])
    }

    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
        self.state = None;
        accept(request, Action::Put, "put")?;
        let place = request
            .place
            .clone()
            .ok_or_else(|| PluginError::InvalidRequest("put needs a place".into()))?;
        self.state = Some(Attempt::new(State {
            robot: request.robot.clone(),
            target: request.target.clone(),
            place,
            grid: InflatedGrid::new(&request.map, request.robot.base_radius).ok(),
            origin: None,
            held: None,
            plan: None,
            phase: Phase::Plan,
            moves: 0,
        }));
        Ok(())
    }

    fn step(&mut self, obs: &SkillObservation) -> Result<SkillCommand, PluginError> {
        step_attempt(&mut self.state, obs, State::tick)
    }

    fn end(&mut self) {
        self.state = None;
    }
}

/// The object's current offset from the grasp point, world frame.
fn observed_offset(obs: &SkillObservation) -> [f64; 3] {
    [
        obs.target.position[0] - obs.grasp_point[0],
        obs.target.position[1] - obs.grasp_point[1],
        obs.target.position[2] - obs.grasp_point[2],
    ]
}

/// The grasp point that would put the object's centre at `center` with the offset observed now.
fn corrected(obs: &SkillObservation, center: [f64; 3]) -> [f64; 3] {
    let o = observed_offset(obs);
    [center[0] - o[0], center[1] - o[1], center[2] - o[2]]
}

impl State {
    fn context(&self, obs: &SkillObservation, held: HeldOffset) -> PlaceContext<'_> {
        PlaceContext {
            robot: &self.robot,
            object: &self.target,
            place: &self.place,
            drawer_out: obs.place.as_ref().and_then(|p| p.joint_position),
            handle: obs.place.as_ref().and_then(|p| p.handle),
            held,
        }
    }

    fn stage_motion(
        &self,
        obs: &SkillObservation,
        plan: &PlacePlan,
        k: usize,
    ) -> Option<ArmMotion> {
        let center = *plan.stages.get(k)?;
        let speed = if k + 1 == plan.stages.len() {
            0.06
        } else {
            0.25
        };
        let motion = ArmMotion::new(
            obs.grasp_point,
            &obs.arm,
            vec![Waypoint::new(corrected(obs, center), plan.pitch, speed)],
        );
        Some(if k + 1 == plan.stages.len() {
            motion.with_tolerance(0.006)
        } else {
            motion
        })
    }

    fn tick(&mut self, obs: &SkillObservation) -> SkillCommand {
        let name = self.target.name.clone();
        let place = self.place.name.clone();
        let origin = *self.origin.get_or_insert([obs.base[0], obs.base[1]]);
        let holding = obs.gripper.holding == Some(self.target.id);
        loop {
            let in_hand = matches!(
                self.phase,
                Phase::Plan
                    | Phase::Base(_)
                    | Phase::Via(_)
                    | Phase::Stage { .. }
                    | Phase::Lower { .. }
            );
            if in_hand && !holding {
                return SkillCommand::failed(if self.plan.is_some() {
                    format!("dropped {name} on the way")
                } else {
                    format!("not holding {name}")
                });
            }
            match &mut self.phase {
                Phase::Plan => {
                    let held = *self.held.get_or_insert_with(|| HeldOffset::measure(obs));
                    let ctx = self.context(obs, held);
                    if let Some(plan) = ctx.plan(obs.base, SPOT_STEP, 300) {
                        let via = [
                            obs.grasp_point[0],
                            obs.grasp_point[1],
                            corrected(obs, plan.stages[0])[2],
                        ];
                        let motion = ArmMotion::new(
                            obs.grasp_point,
                            &obs.arm,
                            vec![Waypoint::new(via, plan.pitch, 0.3)],
                        );
                        self.plan = Some(plan);
                        self.phase = Phase::Via(motion);
                        continue;
                    }
                    // Not reachable from here: find the nearest free spot and move towards it.
                    let Some(spot) = ctx.any_free_spot(xy(obs.base), obs.target.yaw) else {
                        return SkillCommand::failed(format!("no free spot for {name} on {place}"));
                    };
                    if self.moves >= 2 {
                        return SkillCommand::failed(format!(
                            "no free spot on {place} within reach"
                        ));
                    }
                    let clearance = self.robot.base_radius + 0.03;
                    let pose = choose_pose_around(
                        self.grid.as_ref(),
                        obs.base,
                        origin,
                        spot,
                        MAX_SHIFT,
                        clearance,
                        |b| ctx.plan(b, 2.0 * SPOT_STEP, 30).is_some(),
                    );
                    let Some(pose) = pose else {
                        return SkillCommand::failed(format!(
                            "no free spot on {place} reachable from any base pose within {MAX_SHIFT} m"
                        ));
                    };
                    self.moves += 1;
                    self.phase = Phase::Base(BaseMove::new(pose, self.robot.base_radius, 0.02));
                }
                Phase::Base(mv) => match mv.step(obs.base, &obs.lidar) {
                    BaseStep::Moving(v) => {
                        return SkillCommand {
                            base: v,
                            ..SkillCommand::idle()
                        };
                    }
                    BaseStep::Arrived | BaseStep::Blocked => self.phase = Phase::Plan,
                },
                Phase::Via(motion) => {
                    match motion.step(&self.robot.arm, obs.base, &obs.arm, obs.grasp_point) {
                        MotionStep::Moving(q) => return arm(q),
                        MotionStep::Arrived(_) | MotionStep::Unreachable | MotionStep::Stalled => {
                            // The via point only helps; go on to the first stage either way.
                            let Some(plan) = self.plan.clone() else {
                                return SkillCommand::failed("internal: no plan");
                            };
                            let Some(motion) = self.stage_motion(obs, &plan, 0) else {
                                return SkillCommand::failed("internal: empty plan");
                            };
                            self.phase = if plan.stages.len() == 1 {
                                Phase::Lower {
                                    motion,
                                    offset_z: observed_offset(obs)[2],
                                }
                            } else {
                                Phase::Stage { k: 0, motion }
                            };
                        }
                    }
                }
                Phase::Stage { k, motion } => {
                    let Some(plan) = &self.plan else {
                        return SkillCommand::failed("internal: no plan");
                    };
                    let Some(&center) = plan.stages.get(*k) else {
                        return SkillCommand::failed("internal: bad stage");
                    };
                    motion.retarget_last(corrected(obs, center));
                    match motion.step(&self.robot.arm, obs.base, &obs.arm, obs.grasp_point) {
                        MotionStep::Moving(q) => return arm(q),
                        MotionStep::Arrived(q) => {
                            let next = *k + 1;
                            let plan = plan.clone();
                            let Some(motion) = self.stage_motion(obs, &plan, next) else {
                                return SkillCommand::failed("internal: bad stage");
                            };
                            self.phase = if next + 1 == plan.stages.len() {
                                Phase::Lower {
                                    motion,
                                    offset_z: observed_offset(obs)[2],
                                }
                            } else {
                                Phase::Stage { k: next, motion }
                            };
                            return arm(q);
                        }
                        MotionStep::Unreachable => {
                            return SkillCommand::failed(format!("the arm cannot reach {place}"));
                        }
                        MotionStep::Stalled => {
                            return SkillCommand::failed(format!(
                                "the arm stalled on the way to {place}"
                            ));
                        }
                    }
                }
                Phase::Lower { motion, offset_z } => {
                    let Some(plan) = &self.plan else {
                        return SkillCommand::failed("internal: no plan");
                    };
                    let bottom = obs.target.position[2] - plan.half_height;
                    let touching = observed_offset(obs)[2] - *offset_z > 0.01;
                    if bottom <= plan.surface_z + RELEASE_GAP + 0.003 || touching {
                        self.phase = Phase::Release { ticks: 0 };
                        return SkillCommand {
                            gripper: GripperCommand::Open,
                            ..SkillCommand::idle()
                        };
                    }
                    // Closed loop on the object: its centre over the spot, its bottom at the gap.
                    let Some(&release) = plan.stages.last() else {
                        return SkillCommand::failed("internal: empty plan");
                    };
                    motion.retarget_last(corrected(obs, release));
                    match motion.step(&self.robot.arm, obs.base, &obs.arm, obs.grasp_point) {
                        MotionStep::Moving(q) => return arm(q),
                        MotionStep::Arrived(_) => {
                            self.phase = Phase::Release { ticks: 0 };
                            return SkillCommand {
                                gripper: GripperCommand::Open,
                                ..SkillCommand::idle()
                            };
                        }
                        MotionStep::Unreachable => {
                            return SkillCommand::failed(format!("the arm cannot lower {name}"));
                        }
                        MotionStep::Stalled => {
                            return SkillCommand::failed(format!(
                                "the arm stalled lowering {name}"
                            ));
                        }
                    }
                }
                Phase::Release { ticks } => {
                    *ticks += 1;
                    if obs.gripper.holding.is_none() {
                        let Some(plan) = &self.plan else {
                            return SkillCommand::failed("internal: no plan");
                        };
                        let points = plan
                            .retract
                            .iter()
                            .map(|p| Waypoint::new(*p, plan.pitch, 0.15))
                            .collect();
                        self.phase =
                            Phase::Retract(ArmMotion::new(obs.grasp_point, &obs.arm, points));
                        continue;
                    }
                    if *ticks > 10 {
                        return SkillCommand::failed(format!("the gripper did not release {name}"));
                    }
                    return SkillCommand {
                        gripper: GripperCommand::Open,
                        ..SkillCommand::idle()
                    };
                }
                Phase::Retract(motion) => {
                    match motion.step(&self.robot.arm, obs.base, &obs.arm, obs.grasp_point) {
                        MotionStep::Moving(q) => return arm(q),
                        _ => {
                            self.phase = Phase::Settle {
                                ticks: 0,
                                last: obs.target.position,
                                still: 0,
                            }
                        }
                    }
                }
                Phase::Settle { ticks, last, still } => {
                    *ticks += 1;
                    let moved = dist3(*last, obs.target.position);
                    *last = obs.target.position;
                    *still = if moved < 1e-3 { *still + 1 } else { 0 };
                    if *still >= 3 || *ticks > 45 {
                        return SkillCommand::done();
                    }
                    return SkillCommand::idle();
                }
            }
        }
    }
}

fn arm(q: ik::Joints) -> SkillCommand {
    SkillCommand {
        arm: ArmCommand::Position(q),
        ..SkillCommand::idle()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn surface(occupied: Vec<[f64; 3]>) -> Surface {
        Surface {
            center: [1.0, 1.0, 0.7],
            yaw: 0.0,
            half_size: [0.22, 0.22],
            inside: true,
            closed: false,
            clearance: 1.0,
            occupied,
        }
    }

    #[test]
    fn footprints_fit_between_occupied_circles() {
        // A spoon (circle of 0.081) near the front; a banana lying along x fits behind it.
        let s = surface(vec![[1.0, 0.92, 0.081]]);
        let keep = Keepouts::default();
        let half = [0.09, 0.02];
        assert!(
            !spot_fits(&s, [1.0, 0.95], 0.0, half, &keep),
            "on the spoon"
        );
        assert!(spot_fits(&s, [1.0, 1.06], 0.0, half, &keep), "behind it");
        assert!(
            !spot_fits(&s, [1.0, 1.06], FRAC_PI_2, half, &keep),
            "crosswise it touches the spoon"
        );
        assert!(
            !spot_fits(&s, [1.15, 1.1], 0.0, half, &keep),
            "over the edge"
        );
    }

    #[test]
    fn drawers_are_used_only_where_pulled_out() {
        let s = surface(vec![]);
        // Slides out along -y by 0.2: the front edge is at y = 0.78, usable y < 0.98.
        let keep = Keepouts {
            exposed: Some(([0.0, -1.0], 0.2)),
            handle: None,
        };
        assert!(spot_fits(&s, [1.0, 0.9], 0.0, [0.04, 0.04], &keep));
        assert!(!spot_fits(&s, [1.0, 0.95], 0.0, [0.04, 0.04], &keep));
        let keep = Keepouts {
            exposed: None,
            handle: Some(([1.0, 0.7], 0.15)),
        };
        assert!(!spot_fits(&s, [1.0, 0.85], 0.0, [0.04, 0.04], &keep));
        assert!(spot_fits(&s, [1.0, 0.95], 0.0, [0.04, 0.04], &keep));
    }

    #[test]
    fn grasp_for_inverts_the_yaw_frame_offset() {
        let robot = RobotSpec::default();
        let held = HeldOffset {
            offset: [0.05, 0.0, -0.06],
            yaw: 0.0,
        };
        let base = [0.0, 0.0, 0.3];
        let center = [0.7, 0.3, 0.85];
        let (g, yaw) = grasp_for(&robot, base, center, &held);
        let w = held.world(yaw);
        assert!(dist3([g[0] + w[0], g[1] + w[1], g[2] + w[2]], center) < 1e-9);
        let local = world_to_base(base, g);
        let arm_yaw = (local[1] - robot.arm.shoulder[1]).atan2(local[0] - robot.arm.shoulder[0]);
        assert!((wrap_angle(base[2] + arm_yaw - yaw)).abs() < 1e-6);
    }
}
