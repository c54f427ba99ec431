//! The map the `explore` skill builds as it goes, in its odometry frame: what the lidar passes
//! through (free) and hits (occupied) in the plane of the scan, and what the depth camera shows
//! above that plane and below the top of the base (table tops, shelves: occupied for good) or
//! on the floor (free). Cells nobody has seen are unknown; free cells next to unknown ones are
//! the frontier the skill explores towards.

use crate::grid::{Cell, InflatedGrid, NEIGHBOURS};
use homie_plugin_api::kinematics::base_to_world;
use homie_plugin_api::{CameraFrame, CameraModel, Lidar, OccupancyGrid};
use std::collections::VecDeque;

/// Cell size, m.
pub const RESOLUTION: f64 = 0.1;
/// Cells along each side: the map spans 32 m around the attempt's start.
const SIDE: usize = 320;
/// Lidar evidence: added for a hit, subtracted for a pass, and its bounds.
const HIT: i8 = 3;
const PASS: i8 = 1;
const EVIDENCE: (i8, i8) = (-6, 12);
/// Evidence above which a cell counts as occupied.
const OCCUPIED: i8 = 2;
/// Farthest a beam or a depth pixel is trusted, m.
const TRUSTED_RANGE: f64 = 4.5;
/// Depth points below this height count as floor, m.
const FLOOR_HEIGHT: f64 = 0.06;
/// Every this many pixels along each image axis, one depth sample.
const DEPTH_STRIDE: u32 = 3;

/// The skill's own occupancy map.
#[derive(Debug, Clone)]
pub struct LocalMap {
    origin: [f64; 2],
    /// Lidar evidence per cell: above [`OCCUPIED`] occupied, below 0 free, 0 unknown.
    evidence: Vec<i8>,
    /// Seen by the depth camera as an obstacle above the scan plane.
    overhead: Vec<bool>,
    /// Seen free: passed by a beam or seen as floor.
    seen: Vec<bool>,
    /// Frontier cells already tried.
    tried: Vec<bool>,
}

impl LocalMap {
    /// An unknown map centred on `start`.
    pub fn new(start: [f64; 2]) -> LocalMap {
        let half = SIDE as f64 * RESOLUTION / 2.0;
        let n = SIDE * SIDE;
        LocalMap {
            origin: [start[0] - half, start[1] - half],
            evidence: vec![0; n],
            overhead: vec![false; n],
            seen: vec![false; n],
            tried: vec![false; n],
        }
    }

    fn index(&self, c: Cell) -> Option<usize> {
        let side = SIDE as i64;
        (c.0 >= 0 && c.1 >= 0 && c.0 < side && c.1 < side).then(|| (c.1 * side + c.0) as usize)
    }

    /// The cell containing world point `p`.
    pub fn cell_of(&self, p: [f64; 2]) -> Cell {
        (
            ((p[0] - self.origin[0]) / RESOLUTION).floor() as i64,
            ((p[1] - self.origin[1]) / RESOLUTION).floor() as i64,
        )
    }

    /// The centre of cell `c`.
    pub fn center_of(&self, c: Cell) -> [f64; 2] {
        [
            self.origin[0] + (c.0 as f64 + 0.5) * RESOLUTION,
            self.origin[1] + (c.1 as f64 + 0.5) * RESOLUTION,
        ]
    }

    fn occupied_at(&self, k: usize) -> bool {
        self.evidence[k] > OCCUPIED || self.overhead[k]
    }

    fn known_free_at(&self, k: usize) -> bool {
        self.seen[k] && !self.occupied_at(k)
    }

    /// Adds one scan taken at `pose`.
    pub fn add_scan(&mut self, lidar: &Lidar, pose: [f64; 3]) {
        if !(lidar.angle_min.is_finite() && lidar.angle_increment.is_finite()) {
            return;
        }
        let from = [pose[0], pose[1]];
        for (i, &r) in lidar.ranges.iter().enumerate() {
            if !(r.is_finite() && r >= 0.0) {
                continue;
            }
            let a = pose[2] + lidar.angle_min + i as f64 * lidar.angle_increment;
            let hit = r < lidar.max_range - 1e-6 && r <= TRUSTED_RANGE;
            let reach = r.min(TRUSTED_RANGE);
            let steps = (reach / (RESOLUTION * 0.5)) as usize;
            for s in 0..steps {
                let d = s as f64 * RESOLUTION * 0.5;
                let p = [from[0] + d * a.cos(), from[1] + d * a.sin()];
                if let Some(k) = self.index(self.cell_of(p)) {
                    self.seen[k] = true;
                    self.evidence[k] = (self.evidence[k] - PASS).max(EVIDENCE.0);
                }
            }
            if hit {
                let p = [from[0] + r * a.cos(), from[1] + r * a.sin()];
                if let Some(k) = self.index(self.cell_of(p)) {
                    self.evidence[k] = (self.evidence[k] + HIT).min(EVIDENCE.1);
                }
            }
        }
    }

    /// Adds one depth image taken at `pose` by `camera`; points between the floor and
    /// `top` m are obstacles.
    pub fn add_depth(
        &mut self,
        frame: &CameraFrame,
        camera: &CameraModel,
        pose: [f64; 3],
        top: f64,
    ) {
        for v in (0..frame.height).step_by(DEPTH_STRIDE as usize) {
            for u in (0..frame.width).step_by(DEPTH_STRIDE as usize) {
                let Some(depth) = frame.depth_at(u, v).map(f64::from) else {
                    continue;
                };
                if !(depth > 0.0 && depth <= TRUSTED_RANGE) {
                    continue;
                }
                let local = camera.base_point(f64::from(u) + 0.5, f64::from(v) + 0.5, depth);
                let p = base_to_world(pose, local);
                let Some(k) = self.index(self.cell_of([p[0], p[1]])) else {
                    continue;
                };
                if local[2] < FLOOR_HEIGHT {
                    self.seen[k] = true;
                } else if local[2] <= top {
                    self.overhead[k] = true;
                }
            }
        }
    }

    /// The map as an occupancy grid (unknown cells free), inflated by `radius` for planning.
    pub fn inflated(&self, radius: f64) -> Option<InflatedGrid> {
        let cells = (0..SIDE * SIDE)
            .map(|k| u8::from(self.occupied_at(k)))
            .collect();
        let grid = OccupancyGrid {
            origin: self.origin,
            resolution: RESOLUTION,
            width: SIDE,
            height: SIDE,
            cells,
        };
        InflatedGrid::new(&grid, radius).ok()
    }

    /// Marks the cells within `radius` m of `p` as tried frontier.
    pub fn mark_tried(&mut self, p: [f64; 2], radius: f64) {
        let c = self.cell_of(p);
        let r = (radius / RESOLUTION).ceil() as i64;
        for dy in -r..=r {
            for dx in -r..=r {
                let cell = (c.0 + dx, c.1 + dy);
                if let Some(k) = self.index(cell).filter(|_| dx * dx + dy * dy <= r * r) {
                    self.tried[k] = true;
                }
            }
        }
    }

    /// Forgets which frontier cells were tried.
    pub fn forget_tried(&mut self) {
        self.tried.fill(false);
    }

    /// Whether cell `k` is free, seen, not tried, and next to an unknown cell.
    fn is_frontier(&self, c: Cell) -> bool {
        let Some(k) = self.index(c) else {
            return false;
        };
        if self.tried[k] || !self.known_free_at(k) {
            return false;
        }
        NEIGHBOURS[..4].iter().any(|(dx, dy)| {
            self.index((c.0 + dx, c.1 + dy))
                .is_some_and(|n| !self.seen[n] && !self.occupied_at(n))
        })
    }

    /// The path (world points, from `start`) to the nearest frontier cell at least
    /// `min_distance` m away, through seen-free cells the inflated `grid` lets the base into.
    pub fn path_to_frontier(
        &self,
        grid: &InflatedGrid,
        start: Cell,
        min_distance: f64,
    ) -> Option<Vec<[f64; 2]>> {
        let n = SIDE * SIDE;
        let mut parent = vec![usize::MAX; n];
        let start_k = self.index(start)?;
        parent[start_k] = start_k;
        let mut queue = VecDeque::from([start]);
        let min_cells = (min_distance / RESOLUTION).powi(2);
        while let Some(c) = queue.pop_front() {
            let k = self.index(c)?;
            let far = ((c.0 - start.0).pow(2) + (c.1 - start.1).pow(2)) as f64 >= min_cells;
            if far && self.is_frontier(c) {
                return Some(self.trace(&parent, k, start_k));
            }
            for (dx, dy) in NEIGHBOURS {
                let next = (c.0 + dx, c.1 + dy);
                let Some(m) = self.index(next) else { continue };
                if parent[m] == usize::MAX && grid.free(next) && self.known_free_at(m) {
                    parent[m] = k;
                    queue.push_back(next);
                }
            }
        }
        None
    }

    /// The world points from the start to cell `k`, as [`LocalMap::waypoints`].
    fn trace(&self, parent: &[usize], mut k: usize, start: usize) -> Vec<[f64; 2]> {
        let cell = |k: usize| ((k % SIDE) as i64, (k / SIDE) as i64);
        let mut cells = vec![cell(k)];
        while k != start {
            k = parent[k];
            cells.push(cell(k));
        }
        cells.reverse();
        self.waypoints(&cells)
    }

    /// A path of cells as world points for a follower: every third cell's centre, and the last.
    pub fn waypoints(&self, cells: &[Cell]) -> Vec<[f64; 2]> {
        let mut path: Vec<[f64; 2]> = cells
            .iter()
            .step_by(3)
            .map(|&c| self.center_of(c))
            .collect();
        if let Some(&last) = cells.last() {
            path.push(self.center_of(last));
        }
        path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lidar(ranges: Vec<f64>) -> Lidar {
        let n = ranges.len() as f64;
        Lidar {
            angle_min: -std::f64::consts::PI,
            angle_increment: std::f64::consts::TAU / n,
            max_range: 5.0,
            ranges,
        }
    }

    #[test]
    fn a_scan_frees_what_it_passes_and_marks_what_it_hits() {
        let mut map = LocalMap::new([0.0, 0.0]);
        // A wall 2 m away in every direction.
        for _ in 0..2 {
            map.add_scan(&lidar(vec![2.0; 360]), [0.0, 0.0, 0.0]);
        }
        let at = |map: &LocalMap, p: [f64; 2]| map.index(map.cell_of(p)).expect("inside");
        assert!(map.known_free_at(at(&map, [1.0, 0.0])));
        assert!(map.occupied_at(at(&map, [2.0, 0.0])));
        assert!(!map.seen[at(&map, [3.0, 0.0])]);
        // Enclosed: no frontier inside.
        let grid = map.inflated(0.3).expect("grid");
        assert_eq!(
            map.path_to_frontier(&grid, map.cell_of([0.0, 0.0]), 0.5),
            None
        );
    }

    #[test]
    fn an_open_side_is_a_frontier_to_drive_to() {
        let mut map = LocalMap::new([0.0, 0.0]);
        // Walls 2 m away except ahead (+x), where the beams reach nothing within range.
        let ranges: Vec<f64> = (0..360)
            .map(|i| if (150..210).contains(&i) { 5.0 } else { 2.0 })
            .collect();
        for _ in 0..2 {
            map.add_scan(&lidar(ranges.clone()), [0.0, 0.0, 0.0]);
        }
        let grid = map.inflated(0.3).expect("grid");
        let path = map
            .path_to_frontier(&grid, map.cell_of([0.0, 0.0]), 1.0)
            .expect("a frontier ahead");
        let end = path.last().expect("points");
        let (range, angle) = (end[0].hypot(end[1]), end[1].atan2(end[0]));
        assert!(range > 2.0 && angle.abs() < 0.6, "{end:?}");
        map.mark_tried([0.0, 0.0], 6.0);
        assert_eq!(
            map.path_to_frontier(&grid, map.cell_of([0.0, 0.0]), 1.0),
            None
        );
    }
}
