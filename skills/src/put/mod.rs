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
//!
//! Fingers that hold by friction alone (the physical grasp) come loose at a knock, so with them
//! the held object keeps clear of the place: it is carried over the place's top (a basket's
//! rim, a sink's edge, a sofa's back) where the space above the surface reaches that high, goes
//! into a cabinet or fridge straight along the opening's normal from in front of it, and its
//! spot keeps [`FINGERS_EDGE_MARGIN`] from the surface's edges and a drawer's front.

mod place;

pub use place::{
    HeldOffset, Keepouts, PlaceContext, PlacePlan, candidate_spots, grasp_for, spot_fits,
};

use crate::common::{Attempt, accept, info, step_attempt};
use crate::geom::{dist3, xy};
use crate::grid::InflatedGrid;
use crate::motion::{ArmMotion, MotionStep, Waypoint};
use crate::phase::{
    Arm, MAX_MOVES, Turn, arm, base_move, beside_body, drive, move_clearance, open_gripper,
    run_phases, step_arm, step_motion,
};
use crate::reposition::{BaseMove, choose_pose_around};
use homie_plugin_api::{
    Action, GraspModel, PluginError, RobotSpec, Skill, SkillCommand, SkillInfo, SkillObservation,
    SkillRequest, TargetInfo,
};

/// Height of the object's bottom above the surface at release, m.
pub const RELEASE_GAP: f64 = 0.02;
/// Height above the release pose where a top-down placement starts, m.
pub const PRE_PLACE: f64 = 0.12;
/// Extra distance between the object's footprint and occupied footprints or surface edges, m.
pub const SPOT_MARGIN: f64 = 0.02;
/// Spacing of candidate spots, m.
pub const SPOT_STEP: f64 = 0.03;
/// Clearance between the carried object's bottom and the place's top when it is carried over
/// it ([`PlaceContext::transfer_height`]), m.
pub const TOP_MARGIN: f64 = 0.04;
/// Distance the physical grasp keeps the object's footprint from a surface's edges and a
/// drawer's front, m: a knock against a cabinet's frame loosens the fingers.
pub const FINGERS_EDGE_MARGIN: f64 = 0.05;
/// Free height above the object needed for a top-down placement, m.
pub const TOP_DOWN_CLEARANCE: f64 = 0.30;
/// Largest base shift for reaching, m.
pub const MAX_SHIFT: f64 = 0.6;

/// The `put` skill.
#[derive(Debug, Default)]
pub struct Put {
    state: Option<Attempt<(State, Phase)>>,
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
    moves: u32,
    /// The physical grasp: the object is held by friction only.
    fingers: bool,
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
        let state = State {
            robot: request.robot.clone(),
            target: request.target.clone(),
            place,
            grid: InflatedGrid::new(&request.map, request.robot.base_radius).ok(),
            origin: None,
            held: None,
            plan: None,
            moves: 0,
            fingers: request.grasp == GraspModel::Physical,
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
            fingers: self.fingers,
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

    /// The phase moving the object's centre to stage `k` of `plan`: lowering it for the last
    /// stage (the release pose).
    fn stage(&self, obs: &SkillObservation, plan: &PlacePlan, k: usize) -> Option<Phase> {
        let motion = self.stage_motion(obs, plan, k)?;
        Some(if k + 1 == plan.stages.len() {
            Phase::Lower {
                motion,
                offset_z: observed_offset(obs)[2],
            }
        } else {
            Phase::Stage { k, motion }
        })
    }

    fn tick(&mut self, phase: &mut Phase, obs: &SkillObservation) -> SkillCommand {
        let origin = *self.origin.get_or_insert([obs.base[0], obs.base[1]]);
        let holding = obs.gripper.holding == Some(self.target.id);
        run_phases(phase, |phase| {
            let in_hand = matches!(
                phase,
                Phase::Plan
                    | Phase::Base(_)
                    | Phase::Via(_)
                    | Phase::Stage { .. }
                    | Phase::Lower { .. }
            );
            if in_hand && !holding {
                let name = &self.target.name;
                return Turn::fail(if self.plan.is_some() {
                    format!("dropped {name} on the way")
                } else {
                    format!("not holding {name}")
                });
            }
            match phase {
                Phase::Plan => self.plan(obs, origin),
                Phase::Base(mv) => drive(mv, obs, Phase::Plan),
                Phase::Via(motion) => self.via(motion, obs),
                Phase::Stage { k, motion } => self.advance(*k, motion, obs),
                Phase::Lower { motion, offset_z } => self.lower(motion, *offset_z, obs),
                Phase::Release { ticks } => self.release(ticks, obs),
                Phase::Retract(motion) => match step_motion(motion, &self.robot.arm, obs) {
                    MotionStep::Moving(q) => Turn::Reply(arm(q)),
                    _ => Turn::Enter(Phase::Settle {
                        ticks: 0,
                        last: obs.target.position,
                        still: 0,
                    }),
                },
                Phase::Settle { ticks, last, still } => settle(ticks, last, still, obs),
            }
        })
    }

    /// Plans a placement reachable from here and starts it, or moves the base towards the
    /// nearest free spot first.
    fn plan(&mut self, obs: &SkillObservation, origin: [f64; 2]) -> Turn<Phase> {
        let held = *self.held.get_or_insert_with(|| HeldOffset::measure(obs));
        let ctx = self.context(obs, held);
        if let Some(plan) = ctx.plan(obs.base, SPOT_STEP, 300) {
            let via = beside_body(obs, corrected(obs, plan.stages[0])[2], plan.pitch);
            let motion = ArmMotion::new(obs.grasp_point, &obs.arm, vec![via]);
            self.plan = Some(plan);
            return Turn::Enter(Phase::Via(motion));
        }
        self.move_closer(obs, origin, held)
    }

    /// No placement is reachable from here: find the nearest free spot and move towards it.
    fn move_closer(
        &mut self,
        obs: &SkillObservation,
        origin: [f64; 2],
        held: HeldOffset,
    ) -> Turn<Phase> {
        let (name, place) = (&self.target.name, &self.place.name);
        let ctx = self.context(obs, held);
        let Some(spot) = ctx.any_free_spot(xy(obs.base), obs.target.yaw) else {
            return Turn::fail(format!("no free spot for {name} on {place}"));
        };
        if self.moves >= MAX_MOVES {
            return Turn::fail(format!("no free spot on {place} within reach"));
        }
        let pose = choose_pose_around(
            self.grid.as_ref(),
            obs.base,
            origin,
            spot,
            MAX_SHIFT,
            move_clearance(&self.robot),
            |b| ctx.plan(b, 2.0 * SPOT_STEP, 30).is_some(),
        );
        let Some(pose) = pose else {
            return Turn::fail(format!(
                "no free spot on {place} reachable from any base pose within {MAX_SHIFT} m"
            ));
        };
        self.moves += 1;
        Turn::Enter(Phase::Base(base_move(pose, &self.robot)))
    }

    /// Up or down next to the body; then the first stage.
    fn via(&self, motion: &mut ArmMotion, obs: &SkillObservation) -> Turn<Phase> {
        match step_motion(motion, &self.robot.arm, obs) {
            MotionStep::Moving(q) => Turn::Reply(arm(q)),
            MotionStep::Arrived(_) | MotionStep::Unreachable | MotionStep::Stalled => {
                // The via point only helps; go on to the first stage either way.
                let Some(plan) = &self.plan else {
                    return Turn::fail("internal: no plan");
                };
                match self.stage(obs, plan, 0) {
                    Some(next) => Turn::Enter(next),
                    None => Turn::fail("internal: empty plan"),
                }
            }
        }
    }

    /// Moving the object's centre to stage `k` (corrected by the offset observed each tick);
    /// then the next stage.
    fn advance(&self, k: usize, motion: &mut ArmMotion, obs: &SkillObservation) -> Turn<Phase> {
        let place = &self.place.name;
        let Some(plan) = &self.plan else {
            return Turn::fail("internal: no plan");
        };
        let Some(&center) = plan.stages.get(k) else {
            return Turn::fail("internal: bad stage");
        };
        motion.retarget_last(corrected(obs, center));
        match step_arm(
            motion,
            &self.robot,
            obs,
            || format!("the arm cannot reach {place}"),
            || format!("the arm stalled on the way to {place}"),
        ) {
            Arm::Moving(q) => Turn::Reply(arm(q)),
            Arm::Arrived(q) => match self.stage(obs, plan, k + 1) {
                Some(next) => Turn::Switch(next, arm(q)),
                None => Turn::fail("internal: bad stage"),
            },
            Arm::Failed(command) => Turn::Reply(command),
        }
    }

    /// Lowering the object onto its spot until it is just above the surface or touches; then
    /// the release.
    fn lower(&self, motion: &mut ArmMotion, offset_z: f64, obs: &SkillObservation) -> Turn<Phase> {
        let name = &self.target.name;
        let Some(plan) = &self.plan else {
            return Turn::fail("internal: no plan");
        };
        let bottom = obs.target.position[2] - plan.half_height;
        let touching = observed_offset(obs)[2] - offset_z > 0.01;
        if bottom <= plan.surface_z + RELEASE_GAP + 0.003 || touching {
            return Turn::Switch(Phase::Release { ticks: 0 }, open_gripper());
        }
        // Closed loop on the object: its centre over the spot, its bottom at the gap.
        let Some(&release) = plan.stages.last() else {
            return Turn::fail("internal: empty plan");
        };
        motion.retarget_last(corrected(obs, release));
        match step_arm(
            motion,
            &self.robot,
            obs,
            || format!("the arm cannot lower {name}"),
            || format!("the arm stalled lowering {name}"),
        ) {
            Arm::Moving(q) => Turn::Reply(arm(q)),
            Arm::Arrived(_) => Turn::Switch(Phase::Release { ticks: 0 }, open_gripper()),
            Arm::Failed(command) => Turn::Reply(command),
        }
    }

    /// Opening the gripper until the object is released; then the hand retracts.
    fn release(&self, ticks: &mut u32, obs: &SkillObservation) -> Turn<Phase> {
        *ticks += 1;
        if obs.gripper.holding.is_none() {
            let Some(plan) = &self.plan else {
                return Turn::fail("internal: no plan");
            };
            let points = plan
                .retract
                .iter()
                .map(|p| Waypoint::new(*p, plan.pitch, 0.15))
                .collect();
            return Turn::Enter(Phase::Retract(ArmMotion::new(
                obs.grasp_point,
                &obs.arm,
                points,
            )));
        }
        if *ticks > 10 {
            return Turn::fail(format!("the gripper did not release {}", self.target.name));
        }
        Turn::Reply(open_gripper())
    }
}

/// Waiting for the released object to come to rest (still for 3 ticks, at most 1.5 s).
fn settle(
    ticks: &mut u32,
    last: &mut [f64; 3],
    still: &mut u32,
    obs: &SkillObservation,
) -> Turn<Phase> {
    *ticks += 1;
    let moved = dist3(*last, obs.target.position);
    *last = obs.target.position;
    *still = if moved < 1e-3 { *still + 1 } else { 0 };
    if *still >= 3 || *ticks > 45 {
        return Turn::Reply(SkillCommand::done());
    }
    Turn::Reply(SkillCommand::idle())
}
