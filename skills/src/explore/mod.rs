//! The `explore` skill (Go to under the perception observation): it is told only its target's
//! name and kind, and finds it with the head camera, the depth image, the lidar and the
//! detector's boxes.
//!
//! It maps as it goes ([`map::LocalMap`], in the odometry frame), turns once on the spot to
//! look around, then drives from frontier to frontier of the known free space (the nearest one
//! at least 1 m away each time) until the detector's boxes agree on where the target is
//! ([`sighting::Sightings`]).
//! Then it plans on its map to a place 0.45–0.9 m from the target (a room: onto the seen
//! floor), drives there, turns to face the target and reports done once the detector boxes it
//! again from there; when it does not (a wrong box), or its map has no free place near the
//! target, the target is given up and the search goes on. It fails when no frontier is left or
//! it stays stuck.

pub mod map;
pub mod sighting;

use crate::astar::{self, Goal};
use crate::common::{Attempt, accept, info, step_attempt, turn_rate};
use crate::follow::{FollowParams, PurePursuit};
use crate::geom::{bearing, dist2, wrap_angle};
use crate::grid::InflatedGrid;
use crate::navigate::INFLATION_MARGIN;
use homie_plugin_api::{
    Action, CameraModel, CameraRequest, PluginError, RobotSpec, Skill, SkillCommand, SkillInfo,
    SkillObservation, SkillRequest, TargetKind,
};
use map::{LocalMap, RESOLUTION};
use sighting::{Sightings, sighting};

/// The camera the skill asks for: 240 × 180 pixels, 10 frames a second.
pub const CAMERA: CameraRequest = CameraRequest {
    width: 240,
    height: 180,
    every_ticks: 3,
};

/// Distances from the target the base stops within, m.
const STAND: (f64, f64) = (0.45, 0.9);
/// Distances the base may stop within when the map leaves no place in [`STAND`], m.
const WIDE_STAND: (f64, f64) = (0.3, 1.0);
/// Extra path cost of a place outside the preferred band, cells.
const OUTSIDE_BAND_COST: f64 = 20.0;
/// Distance from the seen point of a room's floor the base stops within, m.
const ROOM_STAND: f64 = 0.8;
/// Frames within which, facing the target from its standing place, the detector must box it
/// again; otherwise the target is given up as a wrong box and the search goes on.
const CONFIRM_FRAMES: u64 = 15;
/// Heading error under which the base faces the target, rad.
const FACING: f64 = 0.08;
/// Turning rate while looking around, rad/s.
const LOOK_RATE: f64 = 1.0;
/// Ticks without progress before the base counts as stuck (2 s).
const STUCK_TICKS: u32 = 60;
/// Times the skill may be stuck before it gives up.
const MAX_STUCK: u32 = 4;
/// Nearest distance of the frontier the base drives to next, m.
const FRONTIER_DISTANCE: f64 = 1.0;
/// Ticks between re-plans towards a found target (its estimate sharpens as the base nears).
const REPLAN_TICKS: u32 = 30;

/// The `explore` skill.
#[derive(Debug, Default)]
pub struct Explore {
    state: Option<Attempt<State>>,
}

impl Explore {
    /// A fresh skill.
    pub fn new() -> Self {
        Explore::default()
    }
}

#[derive(Debug)]
struct State {
    robot: RobotSpec,
    name: String,
    kind: TargetKind,
    camera: Option<CameraModel>,
    map: LocalMap,
    sightings: Sightings,
    phase: Phase,
    /// Pose and tick of the last progress check.
    check: ([f64; 3], u32),
    stuck: u32,
    /// Control ticks of the attempt.
    budget: u32,
    /// Frontiers driven to so far.
    frontiers: u32,
    /// Whether the tried frontiers were already forgotten once for a second search.
    searched_again: bool,
}

#[derive(Debug)]
enum Phase {
    /// Turning on the spot: the heading last seen and the angle turned so far.
    Look { last: f64, turned: f64 },
    /// Driving to a frontier.
    Explore(PurePursuit),
    /// Driving to the found target, planned at the given tick towards the given estimate.
    Approach(PurePursuit, u32, [f64; 3]),
    /// Turning to face the found target, since the given tick.
    Face(u32),
}

impl Skill for Explore {
    fn info(&self) -> SkillInfo {
        SkillInfo {
            perception: true,
            camera: Some(CAMERA),
            profiles: vec!["emmoe".to_string(), "perception".to_string()],
            ..info("explore", vec![Action::GoTo])
        }
    }

    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
        self.state = None;
        accept(request, Action::GoTo, "explore")?;
        self.state = Some(Attempt::new(State {
            robot: request.robot.clone(),
            name: request.target.name.clone(),
            kind: request.target.kind,
            camera: request.camera,
            map: LocalMap::new([0.0, 0.0]),
            sightings: Sightings::default(),
            phase: Phase::Look {
                last: f64::NAN,
                turned: 0.0,
            },
            check: ([0.0; 3], 0),
            stuck: 0,
            budget: request.budget_ticks,
            frontiers: 0,
            searched_again: false,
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

impl State {
    fn tick(&mut self, obs: &SkillObservation) -> SkillCommand {
        if obs.tick == 0 {
            self.map = LocalMap::new([obs.base[0], obs.base[1]]);
            self.check = (obs.base, 0);
        }
        self.sense(obs);
        if obs.tick.saturating_add(1) >= self.budget {
            return SkillCommand::failed(self.out_of_time());
        }
        if self.target().is_some() && matches!(self.phase, Phase::Look { .. } | Phase::Explore(_)) {
            self.phase = Phase::Approach(PurePursuit::new(Vec::new(), self.params()), 0, [0.0; 3]);
        }
        match self.phase {
            Phase::Look { .. } => self.look(obs),
            Phase::Explore(_) => self.explore(obs),
            Phase::Approach(..) => self.approach(obs),
            Phase::Face(_) => self.face(obs),
        }
    }

    /// Adds the tick's scan, depth image and detection.
    fn sense(&mut self, obs: &SkillObservation) {
        self.map.add_scan(&obs.lidar, obs.base);
        let (Some(frame), Some(camera)) = (&obs.camera, &self.camera) else {
            return;
        };
        if !frame.is_well_formed() || frame.width != camera.width || frame.height != camera.height {
            return;
        }
        self.map
            .add_depth(frame, camera, obs.base, self.robot.base_height + 0.05);
        let seen = obs
            .detection
            .as_ref()
            .and_then(|d| sighting(d, frame, camera, obs.base, self.kind));
        self.sightings.add_frame(seen);
    }

    fn target(&self) -> Option<[f64; 3]> {
        self.sightings.target()
    }

    fn params(&self) -> FollowParams {
        FollowParams::new(
            self.robot.base_radius,
            self.robot.max_linear_velocity,
            self.robot.max_angular_velocity,
        )
    }

    fn grid(&self) -> Option<InflatedGrid> {
        self.map.inflated(self.robot.base_radius + INFLATION_MARGIN)
    }

    /// One full turn on the spot, then on to the next frontier.
    fn look(&mut self, obs: &SkillObservation) -> SkillCommand {
        let Phase::Look { last, turned } = &mut self.phase else {
            return SkillCommand::idle();
        };
        if last.is_finite() {
            *turned += wrap_angle(obs.base[2] - *last).abs();
        }
        *last = obs.base[2];
        if *turned < std::f64::consts::TAU {
            return SkillCommand {
                base: [0.0, LOOK_RATE.min(self.robot.max_angular_velocity)],
                ..SkillCommand::idle()
            };
        }
        self.next_frontier(obs)
    }

    /// Plans to the nearest untried frontier; fails when none is left.
    fn next_frontier(&mut self, obs: &SkillObservation) -> SkillCommand {
        let path = self.grid().and_then(|grid| {
            let start = self.map.cell_of([obs.base[0], obs.base[1]]);
            let start = grid.nearest_free(start, 400)?;
            self.map.path_to_frontier(&grid, start, FRONTIER_DISTANCE)
        });
        match path {
            Some(path) => {
                self.frontiers += 1;
                self.phase = Phase::Explore(PurePursuit::new(path, self.params()));
                self.check = (obs.base, obs.tick);
                self.explore(obs)
            }
            None if !self.searched_again => {
                // Look again from here with every frontier open once more: what a full turn
                // shows now may open new ones.
                self.searched_again = true;
                self.map.forget_tried();
                self.phase = Phase::Look {
                    last: f64::NAN,
                    turned: 0.0,
                };
                self.look(obs)
            }
            None => {
                SkillCommand::failed(format!("{} not found: nothing left to explore", self.name))
            }
        }
    }

    /// Why the attempt is ending with its budget spent: what the skill was doing.
    fn out_of_time(&self) -> String {
        match self.phase {
            Phase::Look { .. } | Phase::Explore(_) => format!(
                "{} not found in time ({} frontiers explored)",
                self.name, self.frontiers
            ),
            Phase::Approach(..) | Phase::Face(_) => {
                format!("out of time on the way to {}", self.name)
            }
        }
    }

    /// Drives to the frontier, then on to the next (the camera looks where the base drives, the
    /// lidar all around: turning on the spot again costs more time than it finds targets).
    fn explore(&mut self, obs: &SkillObservation) -> SkillCommand {
        let Phase::Explore(follower) = &mut self.phase else {
            return SkillCommand::idle();
        };
        let out = follower.step(obs.base, Some(&obs.lidar));
        let end = follower.path().last().copied();
        if out.reached || self.stalled(obs) {
            if let Some(end) = end {
                self.map.mark_tried(end, 1.0);
            }
            if self.stuck > MAX_STUCK {
                return SkillCommand::failed(format!("stuck while looking for {}", self.name));
            }
            return self.next_frontier(obs);
        }
        SkillCommand {
            base: out.base,
            ..SkillCommand::idle()
        }
    }

    /// Whether the base made no progress for [`STUCK_TICKS`]; counts it.
    fn stalled(&mut self, obs: &SkillObservation) -> bool {
        let (pose, tick) = self.check;
        if obs.tick.saturating_sub(tick) < STUCK_TICKS {
            return false;
        }
        self.check = (obs.base, obs.tick);
        let moved = dist2([pose[0], pose[1]], [obs.base[0], obs.base[1]]);
        let turned = wrap_angle(pose[2] - obs.base[2]).abs();
        let stalled = moved < 0.05 && turned < 0.2;
        self.stuck += u32::from(stalled);
        stalled
    }

    /// Drives to a standing place by the found target, re-planning as its estimate sharpens.
    fn approach(&mut self, obs: &SkillObservation) -> SkillCommand {
        let Some(target) = self.target() else {
            return SkillCommand::idle();
        };
        let Phase::Approach(_, planned, aim) = &self.phase else {
            return SkillCommand::idle();
        };
        let stale = obs.tick >= planned + REPLAN_TICKS
            || dist2([aim[0], aim[1]], [target[0], target[1]]) > 0.2;
        if stale || *planned == 0 {
            match self.plan_approach(obs.base, target) {
                Some(path) if path.len() <= 1 => {
                    self.phase = Phase::Face(obs.tick);
                    return self.face(obs);
                }
                Some(path) => {
                    let follower = PurePursuit::new(path, self.params());
                    self.phase = Phase::Approach(follower, obs.tick.max(1), target);
                }
                None => return self.give_up_target(obs),
            }
        }
        let Phase::Approach(follower, ..) = &mut self.phase else {
            return SkillCommand::idle();
        };
        let out = follower.step(obs.base, Some(&obs.lidar));
        if out.reached {
            self.phase = Phase::Face(obs.tick);
            return self.face(obs);
        }
        if self.stalled(obs) && self.stuck > MAX_STUCK {
            return SkillCommand::failed(format!("stuck on the way to {}", self.name));
        }
        SkillCommand {
            base: out.base,
            ..SkillCommand::idle()
        }
    }

    /// Gives the locked target up (no standing place near it on the map, or not boxed again
    /// from there: a wrong box) and searches on from a fresh look around.
    fn give_up_target(&mut self, obs: &SkillObservation) -> SkillCommand {
        self.sightings.reject();
        self.phase = Phase::Look {
            last: f64::NAN,
            turned: 0.0,
        };
        self.look(obs)
    }

    /// The path to the nearest standing place by `target` (a single point when the base
    /// already stands in one).
    fn plan_approach(&self, base: [f64; 3], target: [f64; 3]) -> Option<Vec<[f64; 2]>> {
        let grid = self.grid()?;
        let here = [base[0], base[1]];
        let goal = [target[0], target[1]];
        let (near, far) = match self.kind {
            TargetKind::Room => (0.0, ROOM_STAND),
            _ => STAND,
        };
        let d = dist2(here, goal);
        if (near..=far).contains(&d) {
            return Some(vec![here]);
        }
        let start = grid.nearest_free(self.map.cell_of(here), 400)?;
        // The preferred band, and around it, at a cost, whatever the map leaves free.
        let (wide_near, wide_far) = (near.min(WIDE_STAND.0), far.max(WIDE_STAND.1));
        let reach = (wide_far / RESOLUTION).ceil() as i64;
        let centre = self.map.cell_of(goal);
        let mut goals = Vec::new();
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let cell = (centre.0 + dx, centre.1 + dy);
                let r = dist2(self.map.center_of(cell), goal);
                if (wide_near..=wide_far).contains(&r) && grid.free(cell) {
                    let preferred = (near..=far).contains(&r);
                    let cost = if preferred { 0.0 } else { OUTSIDE_BAND_COST };
                    goals.push(Goal { cell, cost });
                }
            }
        }
        let path = astar::search(&grid, start, &goals)?;
        Some(self.map.waypoints(&path.cells))
    }

    /// Turns to face the target and reports done once the detector boxes it again (a room:
    /// done on arrival); gives the target up when it does not, and looks on.
    fn face(&mut self, obs: &SkillObservation) -> SkillCommand {
        let (Some(target), &Phase::Face(since)) = (self.target(), &self.phase) else {
            return SkillCommand::failed(format!("lost sight of {}", self.name));
        };
        if self.kind == TargetKind::Room {
            return SkillCommand::done();
        }
        let b = bearing(obs.base, [target[0], target[1]]);
        if b.abs() > FACING {
            // The confirmation's time counts once the base faces the target.
            self.phase = Phase::Face(obs.tick);
        } else {
            if self.sightings.seen_within(3) {
                return SkillCommand::done();
            }
            let every = self.camera.map_or(1, |c| c.every_ticks.max(1));
            if u64::from(obs.tick.saturating_sub(since)) > CONFIRM_FRAMES * u64::from(every) {
                return self.give_up_target(obs);
            }
            return SkillCommand::idle();
        }
        SkillCommand {
            base: [0.0, turn_rate(b, self.robot.max_angular_velocity.min(1.0))],
            ..SkillCommand::idle()
        }
    }
}
