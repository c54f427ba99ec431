//! Where Go to should leave the base: the standing goals the built-in `navigate` drives to, and
//! from them the admissible end poses the host offers every Go to skill
//! ([`TargetInfo::viewpoints`]), so that a third-party navigation skill can stop where the
//! built-in manipulation skills expect the base to be.

use crate::approach::{BAND, standing_goals};
use crate::astar::Goal;
use crate::geom::{dist2, xy};
use crate::grid::{Cell, InflatedGrid};
use homie_plugin_api::{MAX_VIEWPOINTS, OccupancyGrid, RobotSpec, TargetInfo, TargetKind};
use std::collections::VecDeque;

/// Clearance kept between the base's edge and obstacles when planning, m.
pub const INFLATION_MARGIN: f64 = 0.07;

/// Margin kept inside a target room's rectangle, m.
pub const ROOM_MARGIN: f64 = 0.3;

/// Footprint distance accepted when nothing within [`BAND`] is free, m.
pub const FAR_BAND: f64 = 0.95;

/// Smallest distance between two offered viewpoints, m (so they spread around the target).
pub const VIEWPOINT_SPACING: f64 = 0.3;

/// Standing cells for a Go to `target`, cheapest preference first: those of
/// [`standing_goals`] within [`BAND`]; when there are none, furniture and objects widen the band
/// to [`FAR_BAND`] and rooms drop their wall margin.
pub fn goto_goals(grid: &InflatedGrid, target: &TargetInfo, base_radius: f64) -> Vec<Goal> {
    let goals = standing_goals(grid, target, BAND, base_radius, ROOM_MARGIN);
    if !goals.is_empty() {
        return goals;
    }
    match target.kind {
        TargetKind::Room => standing_goals(grid, target, BAND, base_radius, 0.0),
        _ => standing_goals(grid, target, (BAND.0, FAR_BAND), base_radius, ROOM_MARGIN),
    }
}

/// The admissible end poses of a Go to `target` for a robot standing at `from`: the cheapest
/// [`goto_goals`] reachable from there on `map`, at least [`VIEWPOINT_SPACING`] apart, at most
/// [`MAX_VIEWPOINTS`], each facing the target's centre. Empty when the map is unusable or no
/// goal is reachable.
pub fn viewpoints(
    map: &OccupancyGrid,
    target: &TargetInfo,
    robot: &RobotSpec,
    from: [f64; 2],
) -> Vec<[f64; 3]> {
    let Ok(grid) = InflatedGrid::new(map, robot.base_radius + INFLATION_MARGIN) else {
        return Vec::new();
    };
    let Some(start) = grid.nearest_free(grid.cell_of(from), 40_000) else {
        return Vec::new();
    };
    let reachable = reachable_cells(&grid, start);
    let (w, _) = grid.size();
    let mut chosen: Vec<[f64; 2]> = Vec::new();
    for goal in goto_goals(&grid, target, robot.base_radius) {
        let index = goal.cell.1 as usize * w + goal.cell.0 as usize;
        if !reachable.get(index).copied().unwrap_or(false) {
            continue;
        }
        let p = grid.center_of(goal.cell);
        if chosen.iter().any(|&q| dist2(p, q) < VIEWPOINT_SPACING) {
            continue;
        }
        chosen.push(p);
        if chosen.len() == MAX_VIEWPOINTS {
            break;
        }
    }
    let centre = xy(target.position);
    chosen
        .into_iter()
        .map(|p| {
            let (dx, dy) = (centre[0] - p[0], centre[1] - p[1]);
            let yaw = if dx == 0.0 && dy == 0.0 {
                0.0
            } else {
                dy.atan2(dx)
            };
            [p[0], p[1], yaw]
        })
        .collect()
}

/// Which cells of `grid` the base can reach from the free cell `start` (row-major, as the
/// grid's cells), through free cells. Four neighbours suffice: the planner's diagonal steps may
/// not cut corners, so each is two free straight steps.
pub fn reachable_cells(grid: &InflatedGrid, start: Cell) -> Vec<bool> {
    let (w, h) = grid.size();
    let mut seen = vec![false; w * h];
    let index = |c: Cell| c.1 as usize * w + c.0 as usize;
    if !grid.free(start) {
        return seen;
    }
    seen[index(start)] = true;
    let mut queue = VecDeque::from([start]);
    while let Some(c) = queue.pop_front() {
        for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
            let n = (c.0 + dx, c.1 + dy);
            if grid.free(n) && !seen[index(n)] {
                seen[index(n)] = true;
                queue.push_back(n);
            }
        }
    }
    seen
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 6 × 4 m room split by a wall at x = 3 with no gap, a 1 × 1 m box at (1.5, 2).
    fn split_room() -> OccupancyGrid {
        let res = 0.05;
        let (w, h) = (120, 80);
        let mut cells = vec![0u8; w * h];
        for y in 0..h {
            for x in 0..w {
                let p = [(x as f64 + 0.5) * res, (y as f64 + 0.5) * res];
                let wall = (p[0] - 3.0).abs() < 0.05;
                let boxed = (p[0] - 1.5).abs() < 0.5 && (p[1] - 2.0).abs() < 0.5;
                let edge = x == 0 || y == 0 || x == w - 1 || y == h - 1;
                if wall || boxed || edge {
                    cells[y * w + x] = 1;
                }
            }
        }
        OccupancyGrid {
            origin: [0.0, 0.0],
            resolution: res,
            width: w,
            height: h,
            cells,
        }
    }

    fn furniture(position: [f64; 3]) -> TargetInfo {
        TargetInfo {
            id: 1,
            name: "box".into(),
            kind: TargetKind::Furniture,
            position,
            yaw: 0.0,
            half_extents: [0.5, 0.5, 0.4],
            joint: None,
            surfaces: Vec::new(),
            support: None,
            viewpoints: Vec::new(),
        }
    }

    #[test]
    fn viewpoints_stand_in_the_band_face_the_target_and_spread_out() {
        let map = split_room();
        let target = furniture([1.5, 2.0, 0.4]);
        let views = viewpoints(&map, &target, &RobotSpec::default(), [0.6, 0.6]);
        assert!(views.len() >= 4, "{views:?}");
        assert!(views.len() <= MAX_VIEWPOINTS);
        for (k, v) in views.iter().enumerate() {
            let d = crate::approach::footprint_distance(&target, [v[0], v[1]]);
            assert!((BAND.0..=BAND.1).contains(&d), "{v:?} at {d}");
            let b = crate::geom::bearing(*v, [1.5, 2.0]);
            assert!(b.abs() < 1e-9, "{v:?} bears {b}");
            for w in &views[..k] {
                assert!(dist2([v[0], v[1]], [w[0], w[1]]) >= VIEWPOINT_SPACING);
            }
        }
    }

    #[test]
    fn a_target_beyond_a_wall_has_no_viewpoint() {
        let map = split_room();
        let target = furniture([1.5, 2.0, 0.4]);
        assert!(viewpoints(&map, &target, &RobotSpec::default(), [4.5, 2.0]).is_empty());
        let bad = OccupancyGrid {
            cells: Vec::new(),
            ..split_room()
        };
        assert!(viewpoints(&bad, &target, &RobotSpec::default(), [0.6, 0.6]).is_empty());
    }

    #[test]
    fn reachability_stops_at_walls() {
        let grid = InflatedGrid::new(&split_room(), 0.3).expect("grid");
        let start = grid.cell_of([0.6, 0.6]);
        let seen = reachable_cells(&grid, start);
        let (w, _) = grid.size();
        let at = |p: [f64; 2]| {
            let c = grid.cell_of(p);
            seen[c.1 as usize * w + c.0 as usize]
        };
        assert!(at([2.5, 3.5]));
        assert!(!at([4.0, 2.0]));
        assert!(!at([1.5, 2.0]));
    }
}
