//! Small base adjustments for manipulation: choose a base pose on the line towards a point of
//! interest (within a bounded shift) from which a manipulation is feasible, then turn and drive
//! there slowly, watching the lidar.

use crate::common::turn_rate;
use crate::follow::min_range_in_sector;
use crate::geom::{dist2, normalize2, wrap_angle};
use crate::grid::InflatedGrid;
use homie_plugin_api::Lidar;
use std::collections::VecDeque;

/// Distance step between candidate poses, m.
const STEP: f64 = 0.02;

/// Chooses the base pose nearest to the current one from which `feasible` holds: the current
/// pose, then facing `poi` in place, then on the line towards (or away from) `poi`, facing it,
/// at most `max_shift` from `origin` (the pose where the skill started). Candidates must keep
/// `clearance` (m, obstacle surface to base centre) along the straight drive in `grid`.
pub fn choose_pose(
    grid: Option<&InflatedGrid>,
    base: [f64; 3],
    origin: [f64; 2],
    poi: [f64; 2],
    max_shift: f64,
    clearance: f64,
    mut feasible: impl FnMut([f64; 3]) -> bool,
) -> Option<[f64; 3]> {
    if feasible(base) {
        return Some(base);
    }
    let p = [base[0], base[1]];
    let u = normalize2([poi[0] - p[0], poi[1] - p[1]])?;
    let yaw = u[1].atan2(u[0]);
    let facing = [p[0], p[1], yaw];
    if feasible(facing) {
        return Some(facing);
    }
    // Where the base already stands closer to an obstacle than `clearance`, the drive may keep
    // that (smaller) clearance, but the candidate itself must have the full one.
    let start_clearance = grid.map_or(f64::INFINITY, |g| g.clearance_at(p));
    let path_clearance = clearance.min(start_clearance - 0.005);
    let n = (max_shift / STEP).ceil() as i64 + 1;
    for k in 1..=n {
        for s in [k as f64 * STEP, -(k as f64) * STEP] {
            let q = [p[0] + s * u[0], p[1] + s * u[1]];
            if dist2(q, origin) > max_shift + 1e-9 || dist2(q, poi) < 0.2 {
                continue;
            }
            if grid.is_some_and(|g| {
                g.clearance_at(q) < clearance || g.segment_clearance(p, q) < path_clearance
            }) {
                continue;
            }
            let pose = [q[0], q[1], yaw];
            if feasible(pose) {
                return Some(pose);
            }
        }
    }
    None
}

/// Like [`choose_pose`], then also sideways: positions in twelve directions around the base
/// (nearest first, 5 cm apart, at most `max_shift` from `origin`), each facing `poi`.
pub fn choose_pose_around(
    grid: Option<&InflatedGrid>,
    base: [f64; 3],
    origin: [f64; 2],
    poi: [f64; 2],
    max_shift: f64,
    clearance: f64,
    mut feasible: impl FnMut([f64; 3]) -> bool,
) -> Option<[f64; 3]> {
    if let Some(pose) = choose_pose(grid, base, origin, poi, max_shift, clearance, &mut feasible) {
        return Some(pose);
    }
    let p = [base[0], base[1]];
    let start_clearance = grid.map_or(f64::INFINITY, |g| g.clearance_at(p));
    let path_clearance = clearance.min(start_clearance - 0.005);
    let n = (max_shift / 0.05).floor() as i64;
    for k in 2..=n {
        let s = k as f64 * 0.05;
        for d in 0..12 {
            let a = d as f64 * std::f64::consts::PI / 6.0;
            let q = [p[0] + s * a.cos(), p[1] + s * a.sin()];
            if dist2(q, origin) > max_shift + 1e-9 || dist2(q, poi) < 0.2 {
                continue;
            }
            if grid.is_some_and(|g| {
                g.clearance_at(q) < clearance || g.segment_clearance(p, q) < path_clearance
            }) {
                continue;
            }
            let pose = [q[0], q[1], (poi[1] - q[1]).atan2(poi[0] - q[0])];
            if feasible(pose) {
                return Some(pose);
            }
        }
    }
    None
}

/// What a base move asks for this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BaseStep {
    /// Command this `[v, ω]`.
    Moving([f64; 2]),
    /// The pose is reached.
    Arrived,
    /// The lidar shows an obstacle in the way.
    Blocked,
}

/// Turn towards a pose's position, drive straight to it, then turn to its heading; through
/// several such legs one after the other when made [`BaseMove::through`] waypoints.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseMove {
    goal: [f64; 3],
    /// Legs still to drive after the current one.
    then: VecDeque<[f64; 3]>,
    phase: u8,
    base_radius: f64,
    margin: f64,
    speed: f64,
}

impl BaseMove {
    /// A move to `goal` for a base of radius `base_radius`, stopping when an obstacle is closer
    /// than `base_radius + margin` in the direction of travel.
    pub fn new(goal: [f64; 3], base_radius: f64, margin: f64) -> Self {
        BaseMove {
            goal,
            then: VecDeque::new(),
            phase: 0,
            base_radius,
            margin,
            speed: 0.25,
        }
    }

    /// A move through `poses` in order (legs like [`BaseMove::new`]'s); `None` when empty.
    pub fn through(poses: &[[f64; 3]], base_radius: f64, margin: f64) -> Option<Self> {
        let (&first, rest) = poses.split_first()?;
        Some(BaseMove {
            then: rest.iter().copied().collect(),
            ..BaseMove::new(first, base_radius, margin)
        })
    }

    /// The final goal pose.
    pub fn goal(&self) -> [f64; 3] {
        self.then.back().copied().unwrap_or(self.goal)
    }

    /// One tick: the current leg's, the next leg starting in the same tick as one ends.
    pub fn step(&mut self, pose: [f64; 3], lidar: &Lidar) -> BaseStep {
        loop {
            match self.step_leg(pose, lidar) {
                BaseStep::Arrived => match self.then.pop_front() {
                    Some(next) => {
                        self.goal = next;
                        self.phase = 0;
                    }
                    None => return BaseStep::Arrived,
                },
                other => return other,
            }
        }
    }

    /// One tick of the current leg.
    fn step_leg(&mut self, pose: [f64; 3], lidar: &Lidar) -> BaseStep {
        let p = [pose[0], pose[1]];
        let g = [self.goal[0], self.goal[1]];
        let d = dist2(p, g);
        if self.phase == 0 {
            if d < 0.01 {
                self.phase = 2;
            } else {
                // Drive forwards or backwards, whichever needs less turning.
                let dir = (g[1] - p[1]).atan2(g[0] - p[0]);
                let fwd = wrap_angle(dir - pose[2]);
                let back = wrap_angle(dir + std::f64::consts::PI - pose[2]);
                let err = if fwd.abs() <= back.abs() { fwd } else { back };
                if err.abs() < 0.02 {
                    self.phase = 1;
                } else {
                    return BaseStep::Moving([0.0, turn_rate(err, 1.0)]);
                }
            }
        }
        if self.phase == 1 {
            let heading = [pose[2].cos(), pose[2].sin()];
            let s = (g[0] - p[0]) * heading[0] + (g[1] - p[1]) * heading[1];
            if s.abs() < 0.01 || d < 0.01 {
                self.phase = 2;
            } else {
                let v = (1.5 * s).clamp(-self.speed, self.speed);
                let v = if v.abs() < 0.03 {
                    0.03f64.copysign(s)
                } else {
                    v
                };
                let sector = if v > 0.0 { 0.0 } else { std::f64::consts::PI };
                if min_range_in_sector(lidar, sector, 0.6) < self.base_radius + self.margin {
                    return BaseStep::Blocked;
                }
                // Steer back onto the line to the goal.
                let lateral = -(g[0] - p[0]) * heading[1] + (g[1] - p[1]) * heading[0];
                let w = (3.0 * lateral * v.signum()).clamp(-0.3, 0.3);
                return BaseStep::Moving([v, w]);
            }
        }
        let err = wrap_angle(self.goal[2] - pose[2]);
        if err.abs() < 0.02 {
            BaseStep::Arrived
        } else {
            BaseStep::Moving([0.0, turn_rate(err, 1.0)])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::integrate_unicycle;

    fn free_lidar() -> Lidar {
        Lidar {
            angle_min: -std::f64::consts::PI,
            angle_increment: std::f64::consts::PI / 90.0,
            max_range: 5.0,
            ranges: vec![5.0; 180],
        }
    }

    #[test]
    fn chooses_the_nearest_feasible_pose_on_the_line() {
        let base = [0.0, 0.0, 1.0];
        let poi = [2.0, 0.0];
        // Feasible when within 1.0 m of the point and facing it.
        let pose = choose_pose(None, base, [0.0, 0.0], poi, 1.2, 0.0, |p| {
            dist2([p[0], p[1]], poi) <= 1.0 + 1e-9 && wrap_angle(p[2]).abs() < 1e-9
        })
        .expect("pose");
        assert!((pose[0] - 1.0).abs() < 1e-9 && pose[1].abs() < 1e-12);
        assert!(
            choose_pose(None, base, [0.0, 0.0], poi, 0.6, 0.0, |p| dist2(
                [p[0], p[1]],
                poi
            ) <= 1.0)
            .is_none()
        );
    }

    #[test]
    fn base_move_reaches_pose() {
        let mut m = BaseMove::new([1.0, 0.5, 0.3], 0.3, 0.03);
        let mut pose = [0.0, 0.0, 0.0];
        for _ in 0..600 {
            match m.step(pose, &free_lidar()) {
                BaseStep::Moving(c) => pose = integrate_unicycle(pose, c, 1.0 / 30.0),
                BaseStep::Arrived => break,
                BaseStep::Blocked => panic!("blocked"),
            }
        }
        assert!(dist2([pose[0], pose[1]], [1.0, 0.5]) < 0.015, "{pose:?}");
        assert!((pose[2] - 0.3).abs() < 0.03);
    }

    #[test]
    fn a_move_through_waypoints_drives_every_leg() {
        let legs = [[1.0, 0.0, std::f64::consts::FRAC_PI_2], [1.0, 1.0, 3.0]];
        let mut m = BaseMove::through(&legs, 0.3, 0.03).expect("two legs");
        assert_eq!(m.goal(), legs[1]);
        let mut pose = [0.0, 0.0, 0.0];
        let mut passed_first = false;
        for _ in 0..1200 {
            passed_first |= dist2([pose[0], pose[1]], [1.0, 0.0]) < 0.015;
            match m.step(pose, &free_lidar()) {
                BaseStep::Moving(c) => pose = integrate_unicycle(pose, c, 1.0 / 30.0),
                BaseStep::Arrived => break,
                BaseStep::Blocked => panic!("blocked"),
            }
        }
        assert!(passed_first, "the first leg's end was driven through");
        assert!(dist2([pose[0], pose[1]], [1.0, 1.0]) < 0.015, "{pose:?}");
        assert!((pose[2] - 3.0).abs() < 0.03);
        assert!(BaseMove::through(&[], 0.3, 0.03).is_none());
    }

    #[test]
    fn base_move_stops_for_obstacles() {
        let mut lidar = free_lidar();
        lidar.ranges[90] = 0.31;
        let mut m = BaseMove::new([1.0, 0.0, 0.0], 0.3, 0.03);
        assert_eq!(m.step([0.0, 0.0, 0.0], &lidar), BaseStep::Blocked);
    }
}
