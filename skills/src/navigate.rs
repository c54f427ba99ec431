//! The `navigate` skill (Go to): plan on the inflated map to a standing place near the target,
//! follow the path with pure pursuit, then turn to face the target.
//!
//! At the first tick the skill picks standing cells ([`crate::viewpoints::goto_goals`]),
//! searches a path from the base's cell (or the nearest free cell when the base stands in
//! inflated space) with multi-goal A*, smooths it by line-of-sight shortcuts and follows it.
//! When the base makes no progress for 2 s it re-plans once with the lidar's obstacles added to
//! the map; a second stall fails. It reports `Done` when it stands at the goal facing the
//! target (rooms: when inside), and fails with `no path …` when no standing place is reachable.

use crate::approach::{BAND, footprint_distance, inside_rect};
use crate::astar;
use crate::common::{Attempt, accept, info, step_attempt, turn_rate};
use crate::follow::{FollowParams, PurePursuit, lidar_points};
use crate::geom::{bearing, dist2, wrap_angle, xy};
use crate::grid::InflatedGrid;
pub use crate::viewpoints::INFLATION_MARGIN;
use crate::viewpoints::{ROOM_MARGIN, goto_goals};
use homie_plugin_api::{
    Action, PluginError, RobotSpec, Skill, SkillCommand, SkillInfo, SkillObservation, SkillRequest,
    TargetInfo, TargetKind,
};

/// Ticks without progress before the skill counts as stuck (2 s).
const STUCK_TICKS: u32 = 60;

/// Heading error under which the base counts as facing the target, rad.
const FACING: f64 = 0.05;

/// The `navigate` skill.
#[derive(Debug, Default)]
pub struct Navigate {
    state: Option<Attempt<State>>,
}

#[derive(Debug)]
struct State {
    robot: RobotSpec,
    target: TargetInfo,
    grid: InflatedGrid,
    phase: Phase,
    replans: u32,
    /// Pose and tick of the last progress check.
    check: Option<([f64; 3], u32)>,
    blocked_ticks: u32,
}

#[derive(Debug)]
enum Phase {
    Plan,
    Follow(PurePursuit),
    Face,
}

impl Navigate {
    /// A fresh skill.
    pub fn new() -> Self {
        Navigate::default()
    }
}

impl Skill for Navigate {
    fn info(&self) -> SkillInfo {
        info("navigate", vec![Action::GoTo])
    }

    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
        self.state = None;
        accept(request, Action::GoTo, "navigate")?;
        let radius = request.robot.base_radius + INFLATION_MARGIN;
        let grid = InflatedGrid::new(&request.map, radius)
            .map_err(|e| PluginError::InvalidRequest(e.0))?;
        self.state = Some(Attempt::new(State {
            robot: request.robot.clone(),
            target: request.target.clone(),
            grid,
            phase: Phase::Plan,
            replans: 0,
            check: None,
            blocked_ticks: 0,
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
        loop {
            match &mut self.phase {
                Phase::Plan => match self.plan(obs.base) {
                    Ok(Some(path)) => {
                        let params = FollowParams::new(
                            self.robot.base_radius,
                            self.robot.max_linear_velocity,
                            self.robot.max_angular_velocity,
                        );
                        self.phase = Phase::Follow(PurePursuit::new(path, params));
                        self.check = Some((obs.base, obs.tick));
                        self.blocked_ticks = 0;
                    }
                    Ok(None) => self.phase = Phase::Face,
                    Err(reason) => return SkillCommand::failed(reason),
                },
                Phase::Follow(follower) => {
                    let out = follower.step(obs.base, Some(&obs.lidar));
                    if out.reached {
                        self.phase = Phase::Face;
                        continue;
                    }
                    self.blocked_ticks = if out.blocked {
                        self.blocked_ticks + 1
                    } else {
                        0
                    };
                    let stuck = match self.check {
                        Some((pose, tick)) if obs.tick.saturating_sub(tick) >= STUCK_TICKS => {
                            let moved = dist2(xy3(pose), xy3(obs.base));
                            let turned = wrap_angle(pose[2] - obs.base[2]).abs();
                            self.check = Some((obs.base, obs.tick));
                            moved < 0.05 && turned < 0.2
                        }
                        None => {
                            self.check = Some((obs.base, obs.tick));
                            false
                        }
                        _ => false,
                    } || self.blocked_ticks >= STUCK_TICKS;
                    if stuck {
                        if self.replans >= 1 {
                            return SkillCommand::failed(format!(
                                "stuck: no progress towards {} for 2 s",
                                self.target.name
                            ));
                        }
                        self.replans += 1;
                        let seen = lidar_points(&obs.lidar, obs.base, 3.0);
                        self.grid = self.grid.with_obstacles(&seen);
                        self.phase = Phase::Plan;
                        continue;
                    }
                    return SkillCommand {
                        base: out.base,
                        ..SkillCommand::idle()
                    };
                }
                Phase::Face => {
                    if self.target.kind == TargetKind::Room {
                        return SkillCommand::done();
                    }
                    let b = bearing(obs.base, xy(self.target.position));
                    if b.abs() <= FACING {
                        return SkillCommand::done();
                    }
                    return SkillCommand {
                        base: [0.0, turn_rate(b, self.robot.max_angular_velocity.min(1.0))],
                        ..SkillCommand::idle()
                    };
                }
            }
        }
    }

    /// The path to follow (world points from the base's position), `None` when the base already
    /// stands at a good place, or why there is no path.
    fn plan(&self, base: [f64; 3]) -> Result<Option<Vec<[f64; 2]>>, String> {
        let p = xy3(base);
        let name = &self.target.name;
        let start = self.grid.cell_of(p);
        let here_ok = match self.target.kind {
            TargetKind::Room => inside_rect(&self.target, p, ROOM_MARGIN),
            _ => {
                let d = footprint_distance(&self.target, p);
                self.grid.free(start)
                    && (BAND.0 - 0.05..=BAND.1).contains(&d)
                    && self.replans == 0
                    && self.is_preferred_side(p)
            }
        };
        if here_ok {
            return Ok(None);
        }
        let goals = goto_goals(&self.grid, &self.target, self.robot.base_radius);
        if goals.is_empty() {
            return Err(format!("no path: no free place to stand near {name}"));
        }
        let start_cell = self
            .grid
            .nearest_free(start, 40_000)
            .ok_or_else(|| format!("no path: the robot is boxed in on its way to {name}"))?;
        let path = astar::search(&self.grid, start_cell, &goals).ok_or_else(|| {
            format!("no path to {name}: every place to stand near it is unreachable")
        })?;
        let mut points = vec![p];
        points.extend(path.cells.iter().map(|&c| self.grid.center_of(c)));
        Ok(Some(self.grid.shortcut(points)))
    }

    /// Without a joint every side is fine; with one, the base should be in front of the handle
    /// (judged with the joint closed).
    fn is_preferred_side(&self, p: [f64; 2]) -> bool {
        match &self.target.joint {
            None => true,
            Some(j) => {
                let h = crate::approach::closed_handle(j);
                crate::approach::closed_front(j)
                    .is_some_and(|n| (p[0] - h[0]) * n[0] + (p[1] - h[1]) * n[1] >= 0.2)
            }
        }
    }
}

fn xy3(p: [f64; 3]) -> [f64; 2] {
    [p[0], p[1]]
}
