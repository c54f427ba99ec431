//! The `put` skill: place the held object on a free spot of the place's surfaces.
//!
//! The object's offset from the grasp point is measured in the gripper frame at the first tick,
//! so the grasp point that puts the object's centre at a chosen spot can be computed for any
//! gripper pitch. Candidate spots are sampled on every surface of the place (inside the
//! rectangle with a margin of the object's radius, on a drawer only where it is pulled out),
//! away from the occupied footprints by their radius plus the object's radius plus a margin,
//! and kept when the whole placing motion is reachable by IK from the current base pose (else
//! the base turns and drives up to 0.6 m along the line to the best spot). Surfaces with room
//! above are served top-down (the object comes down from 0.12 m above its spot); shelves inside
//! a container are served by horizontal insertion. The object is lowered until its bottom is
//! about 0.02 m above the surface (or it touches), released, the hand retracts, and the skill
//! waits for the object to come to rest.

use crate::common::{check_observation, check_request, info};
use crate::geom::{dist2, from_box_frame, link_rotation, normalize2, to_box_frame, xy};
use crate::grid::InflatedGrid;
use crate::ik;
use crate::motion::{ArmMotion, MotionStep, Waypoint};
use crate::reposition::{BaseMove, BaseStep, choose_pose};
use homie_plugin_api::kinematics::{base_to_world, world_to_base};
use homie_plugin_api::{
    Action, ArmCommand, GripperCommand, JointKind, PluginError, RobotSpec, Skill, SkillCommand,
    SkillInfo, SkillObservation, SkillRequest, SkillStatus, Surface, TargetInfo,
};
use nalgebra::Vector3;
use std::f64::consts::FRAC_PI_2;

/// Height of the object's bottom above the surface at release, m.
pub const RELEASE_GAP: f64 = 0.02;
/// Height above the release pose where a top-down placement starts, m.
pub const PRE_PLACE: f64 = 0.12;
/// Extra distance between the object and occupied footprints or surface edges, m.
pub const SPOT_MARGIN: f64 = 0.03;
/// Spacing of candidate spots, m.
pub const SPOT_STEP: f64 = 0.03;
/// Free height above the object needed for a top-down placement, m.
pub const TOP_DOWN_CLEARANCE: f64 = 0.30;
/// Largest base shift for reaching, m.
pub const MAX_SHIFT: f64 = 0.6;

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
    /// Assumed half height of the object as held.
    pub half_height: f64,
    /// Grasp points: the approach (last one is the release pose).
    pub approach: Vec<[f64; 3]>,
    /// Grasp points after the release.
    pub retract: Vec<[f64; 3]>,
}

/// Candidate spots on a surface, nearest to `prefer` first: inside the rectangle by `radius` +
/// margin, clear of the occupied footprints, and on a drawer (`exposed`: the slide axis and how
/// far it is pulled out) only on the part that is out.
pub fn free_spots(
    surface: &Surface,
    radius: f64,
    step: f64,
    exposed: Option<([f64; 2], f64)>,
    prefer: [f64; 2],
) -> Vec<[f64; 2]> {
    let c = xy(surface.center);
    let m = radius + SPOT_MARGIN;
    let (hx, hy) = (surface.half_size[0] - m, surface.half_size[1] - m);
    if hx < 0.0 || hy < 0.0 {
        return vec![];
    }
    let front = exposed.map(|(axis, _)| {
        let corners = [[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]];
        corners
            .iter()
            .map(|k| {
                let p = from_box_frame(
                    c,
                    surface.yaw,
                    [k[0] * surface.half_size[0], k[1] * surface.half_size[1]],
                );
                p[0] * axis[0] + p[1] * axis[1]
            })
            .fold(f64::NEG_INFINITY, f64::max)
    });
    let nx = (hx / step).floor() as i64;
    let ny = (hy / step).floor() as i64;
    let mut out = Vec::new();
    for i in -nx..=nx {
        for j in -ny..=ny {
            let p = from_box_frame(c, surface.yaw, [i as f64 * step, j as f64 * step]);
            if let (Some((axis, out_by)), Some(front)) = (exposed, front) {
                if p[0] * axis[0] + p[1] * axis[1] < front - out_by + m {
                    continue;
                }
            }
            if surface
                .occupied
                .iter()
                .any(|o| dist2(p, [o[0], o[1]]) < o[2].max(0.0) + radius + SPOT_MARGIN)
            {
                continue;
            }
            out.push(p);
        }
    }
    out.sort_by(|a, b| {
        dist2(*a, prefer)
            .total_cmp(&dist2(*b, prefer))
            .then(a[0].total_cmp(&b[0]))
            .then(a[1].total_cmp(&b[1]))
    });
    out
}

/// The grasp point that puts the held object's centre at `center`, for gripper pitch `pitch`
/// and the object's offset `offset` in the gripper frame (fixed-point iteration on the arm's
/// yaw, which depends on the grasp point).
pub fn grasp_for(
    robot: &RobotSpec,
    base: [f64; 3],
    center: [f64; 3],
    pitch: f64,
    offset: &Vector3<f64>,
) -> [f64; 3] {
    let shoulder = robot.arm.shoulder;
    let mut g = center;
    for _ in 0..6 {
        let local = world_to_base(base, g);
        let yaw = base[2] + (local[1] - shoulder[1]).atan2(local[0] - shoulder[0]);
        let w = link_rotation(yaw, pitch) * offset;
        g = [center[0] - w.x, center[1] - w.y, center[2] - w.z];
    }
    g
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
    /// The object's offset from the grasp point in the gripper frame.
    pub offset: Vector3<f64>,
}

impl PlaceContext<'_> {
    fn radius(&self) -> f64 {
        let h = self.object.half_extents;
        h[0].hypot(h[1])
    }

    fn exposed(&self) -> Option<([f64; 2], f64)> {
        let j = self.place.joint.as_ref()?;
        (j.kind == JointKind::Prismatic).then_some(())?;
        Some((
            normalize2([j.axis[0], j.axis[1]])?,
            self.drawer_out.unwrap_or(j.position),
        ))
    }

    fn top_down(&self, s: &Surface) -> bool {
        let height = 2.0 * self.object.half_extents[2];
        !s.inside || s.clearance >= height + TOP_DOWN_CLEARANCE || self.exposed().is_some()
    }

    /// The best placement reachable from `base`, trying spots at `step` spacing; at most
    /// `limit` spots are tried per surface.
    pub fn plan(&self, base: [f64; 3], step: f64, limit: usize) -> Option<PlacePlan> {
        let shoulder = base_to_world(base, self.robot.arm.shoulder);
        let prefer = {
            let (s, c) = base[2].sin_cos();
            [base[0] + 0.75 * c, base[1] + 0.75 * s]
        };
        let mut best: Option<(f64, PlacePlan)> = None;
        for (i, s) in self.place.surfaces.iter().enumerate() {
            let top = self.top_down(s);
            let h = self.object.half_extents;
            let half_height = if top { h[2] } else { h[0].max(h[1]).max(h[2]) };
            if !top && s.clearance < 2.0 * half_height + RELEASE_GAP + 0.02 {
                continue;
            }
            let pitches: &[f64] = if top {
                &[-FRAC_PI_2, -1.3]
            } else {
                &[0.0, -0.2, 0.2]
            };
            let spots = free_spots(s, self.radius(), step, self.exposed(), prefer);
            for spot in spots.into_iter().take(limit) {
                let Some(plan) = pitches.iter().find_map(|&pitch| {
                    self.plan_spot(base, shoulder, i, s, spot, top, pitch, half_height)
                }) else {
                    continue;
                };
                let cost = dist2(spot, prefer);
                if best.as_ref().is_none_or(|(b, _)| cost < *b) {
                    best = Some((cost, plan));
                }
                break;
            }
        }
        best.map(|(_, p)| p)
    }

    #[allow(clippy::too_many_arguments)]
    fn plan_spot(
        &self,
        base: [f64; 3],
        shoulder: [f64; 3],
        index: usize,
        s: &Surface,
        spot: [f64; 2],
        top: bool,
        pitch: f64,
        half_height: f64,
    ) -> Option<PlacePlan> {
        let z = s.center[2] + half_height + RELEASE_GAP;
        let g = |c: [f64; 3]| grasp_for(self.robot, base, c, pitch, &self.offset);
        let (approach, retract) = if top {
            let release = g([spot[0], spot[1], z]);
            let pre = g([spot[0], spot[1], z + PRE_PLACE]);
            (
                vec![pre, release],
                vec![[release[0], release[1], release[2] + PRE_PLACE]],
            )
        } else {
            let u = normalize2([spot[0] - shoulder[0], spot[1] - shoulder[1]])?;
            let out = insertion_distance(s, spot, u) + self.radius() + 0.06;
            let lifted = z + 0.015;
            let outside = g([spot[0] - u[0] * out, spot[1] - u[1] * out, lifted]);
            let inside = g([spot[0], spot[1], lifted]);
            let release = g([spot[0], spot[1], z]);
            let back = [
                release[0] - u[0] * out,
                release[1] - u[1] * out,
                release[2] + 0.01,
            ];
            (vec![outside, inside, release], vec![back])
        };
        let ok = approach
            .iter()
            .chain(retract.iter())
            .all(|p| ik::solve(&self.robot.arm, world_to_base(base, *p), pitch, None).is_some());
        ok.then(|| PlacePlan {
            surface: index,
            spot,
            surface_z: s.center[2],
            top_down: top,
            pitch,
            half_height,
            approach,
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

/// The object's offset from the grasp point in the gripper frame, from an observation.
pub fn held_offset(obs: &SkillObservation) -> Vector3<f64> {
    let yaw = obs.base[2] + obs.arm[1];
    let pitch = ik::gripper_pitch(&obs.arm);
    let w = Vector3::new(
        obs.target.position[0] - obs.grasp_point[0],
        obs.target.position[1] - obs.grasp_point[1],
        obs.target.position[2] - obs.grasp_point[2],
    );
    link_rotation(yaw, pitch).inverse() * w
}

/// The `put` skill.
#[derive(Debug, Default)]
pub struct Put {
    state: Option<State>,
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
    offset: Option<Vector3<f64>>,
    plan: Option<PlacePlan>,
    phase: Phase,
    moves: u32,
}

#[derive(Debug)]
enum Phase {
    Plan,
    Base(BaseMove),
    Approach(ArmMotion),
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
    Finished(SkillStatus),
}

impl Skill for Put {
    fn info(&self) -> SkillInfo {
        info("put", vec![Action::Put])
    }

    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
        self.state = None;
        if request.action != Action::Put {
            return Err(PluginError::InvalidRequest(format!(
                "put cannot {}",
                request.action.lower()
            )));
        }
        check_request(request).map_err(PluginError::InvalidRequest)?;
        let place = request
            .place
            .clone()
            .ok_or_else(|| PluginError::InvalidRequest("put needs a place".into()))?;
        self.state = Some(State {
            robot: request.robot.clone(),
            target: request.target.clone(),
            place,
            grid: InflatedGrid::new(&request.map, request.robot.base_radius).ok(),
            origin: None,
            offset: None,
            plan: None,
            phase: Phase::Plan,
            moves: 0,
        });
        Ok(())
    }

    fn step(&mut self, obs: &SkillObservation) -> Result<SkillCommand, PluginError> {
        let state = self
            .state
            .as_mut()
            .ok_or_else(|| PluginError::InvalidRequest("step before begin".into()))?;
        if let Phase::Finished(status) = &state.phase {
            return Ok(SkillCommand {
                status: status.clone(),
                ..SkillCommand::idle()
            });
        }
        let cmd = match check_observation(obs) {
            Ok(()) => state.tick(obs),
            Err(e) => SkillCommand::failed(e),
        };
        if cmd.status != SkillStatus::Running {
            state.phase = Phase::Finished(cmd.status.clone());
        }
        Ok(cmd)
    }

    fn end(&mut self) {
        self.state = None;
    }
}

impl State {
    fn context(&self, obs: &SkillObservation, offset: Vector3<f64>) -> PlaceContext<'_> {
        PlaceContext {
            robot: &self.robot,
            object: &self.target,
            place: &self.place,
            drawer_out: obs.place.as_ref().and_then(|p| p.joint_position),
            offset,
        }
    }

    fn tick(&mut self, obs: &SkillObservation) -> SkillCommand {
        let name = self.target.name.clone();
        let place = self.place.name.clone();
        let origin = *self.origin.get_or_insert([obs.base[0], obs.base[1]]);
        let holding = obs.gripper.holding == Some(self.target.id);
        loop {
            match &mut self.phase {
                Phase::Plan => {
                    if !holding {
                        return SkillCommand::failed(format!("not holding {name}"));
                    }
                    let offset = *self.offset.get_or_insert_with(|| held_offset(obs));
                    let ctx = self.context(obs, offset);
                    if let Some(plan) = ctx.plan(obs.base, SPOT_STEP, 400) {
                        let mut points = vec![Waypoint::new(
                            [obs.grasp_point[0], obs.grasp_point[1], plan.approach[0][2]],
                            plan.pitch,
                            0.3,
                        )];
                        points.extend(
                            plan.approach[..plan.approach.len() - 1]
                                .iter()
                                .map(|p| Waypoint::new(*p, plan.pitch, 0.25)),
                        );
                        self.plan = Some(plan);
                        self.phase =
                            Phase::Approach(ArmMotion::new(obs.grasp_point, &obs.arm, points));
                        continue;
                    }
                    // Not reachable from here: find the nearest spot and move towards it.
                    let any_spot = self
                        .place
                        .surfaces
                        .iter()
                        .flat_map(|s| {
                            free_spots(s, ctx.radius(), SPOT_STEP, ctx.exposed(), xy(obs.base))
                        })
                        .next();
                    let Some(spot) = any_spot else {
                        return SkillCommand::failed(format!("no free spot for {name} on {place}"));
                    };
                    if self.moves >= 2 {
                        return SkillCommand::failed(format!(
                            "no free spot on {place} within reach"
                        ));
                    }
                    let clearance = self.robot.base_radius + 0.03;
                    let pose = choose_pose(
                        self.grid.as_ref(),
                        obs.base,
                        origin,
                        spot,
                        MAX_SHIFT,
                        clearance,
                        |b| ctx.plan(b, 2.0 * SPOT_STEP, 40).is_some(),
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
                Phase::Approach(motion) => {
                    if !holding {
                        return SkillCommand::failed(format!("dropped {name} on the way"));
                    }
                    match motion.step(&self.robot.arm, obs.base, &obs.arm, obs.grasp_point) {
                        MotionStep::Moving(q) => return arm(q),
                        MotionStep::Arrived(q) => {
                            let Some(plan) = &self.plan else {
                                return SkillCommand::failed("internal: no plan");
                            };
                            let Some(&release) = plan.approach.last() else {
                                return SkillCommand::failed("internal: empty plan");
                            };
                            let motion = ArmMotion::new(
                                obs.grasp_point,
                                &obs.arm,
                                vec![Waypoint::new(release, plan.pitch, 0.06)],
                            )
                            .with_tolerance(0.006);
                            let offset_z = obs.target.position[2] - obs.grasp_point[2];
                            self.phase = Phase::Lower { motion, offset_z };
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
                    if !holding {
                        return SkillCommand::failed(format!("dropped {name} on the way"));
                    }
                    let Some(plan) = &self.plan else {
                        return SkillCommand::failed("internal: no plan");
                    };
                    let bottom = obs.target.position[2] - plan.half_height;
                    let touching = (obs.target.position[2] - obs.grasp_point[2]) - *offset_z > 0.01;
                    if bottom <= plan.surface_z + RELEASE_GAP + 0.003 || touching {
                        self.phase = Phase::Release { ticks: 0 };
                        return SkillCommand {
                            gripper: GripperCommand::Open,
                            ..SkillCommand::idle()
                        };
                    }
                    // Closed loop on the object: put its centre over the spot.
                    let want = [
                        plan.spot[0],
                        plan.spot[1],
                        plan.surface_z + plan.half_height + RELEASE_GAP,
                    ];
                    let off = [
                        obs.target.position[0] - obs.grasp_point[0],
                        obs.target.position[1] - obs.grasp_point[1],
                        obs.target.position[2] - obs.grasp_point[2],
                    ];
                    motion.retarget_last([want[0] - off[0], want[1] - off[1], want[2] - off[2]]);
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
                            return SkillCommand::failed(format!("the arm stalled lowering {name}"));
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
                    let moved = crate::geom::dist3(*last, obs.target.position);
                    *last = obs.target.position;
                    *still = if moved < 1e-3 { *still + 1 } else { 0 };
                    if *still >= 3 || *ticks > 45 {
                        return SkillCommand::done();
                    }
                    return SkillCommand::idle();
                }
                Phase::Finished(status) => {
                    return SkillCommand {
                        status: status.clone(),
                        ..SkillCommand::idle()
                    };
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
