//! Shortest paths on the floor: the reference of SPL (Habitat's success weighted by path length)
//! and the strata of navigation episodes.
//!
//! The floor is the world's occupancy grid inflated by the base radius; paths run through free
//! cells, 8-connected, never cutting the corner of a blocked cell (as the built-in planner's
//! A*). A path's length is the sum of its cell steps, so it overestimates the true shortest path
//! by at most the octile/Euclidean ratio (about 8 %).

use homie_plugin_api::OccupancyGrid;
use homie_skills::grid::{Cell, InflatedGrid};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// The free floor of a world.
#[derive(Debug, Clone)]
pub(crate) struct Floor {
    grid: InflatedGrid,
}

/// Shortest distances from one start cell to every free cell (Dijkstra).
#[derive(Debug, Clone)]
pub(crate) struct Field<'a> {
    floor: &'a Floor,
    /// Distance in cells, infinite where unreachable.
    distance: Vec<f64>,
    /// The previous cell on a shortest path (`usize::MAX` for the start and unreached cells).
    parent: Vec<usize>,
}

/// A shortest path.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Route {
    /// Its length, m.
    pub(crate) length: f64,
    /// The centres of its cells, from start to goal.
    pub(crate) points: Vec<[f64; 2]>,
}

/// A queue entry: cost so far, then the cell index, ordered for a min-heap.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry(f64, usize);

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Floor {
    /// The floor of `map` for a base of radius `radius`, or `None` for an unusable grid.
    pub(crate) fn new(map: &OccupancyGrid, radius: f64) -> Option<Floor> {
        let grid = InflatedGrid::new(map, radius).ok()?.with_comfort(0.0);
        Some(Floor { grid })
    }

    /// Every cell the base centre may stand in, in row order.
    pub(crate) fn free_cells(&self) -> Vec<Cell> {
        let (w, h) = self.grid.size();
        (0..h as i64)
            .flat_map(|y| (0..w as i64).map(move |x| (x, y)))
            .filter(|&c| self.grid.free(c))
            .collect()
    }

    /// The world centre of a cell.
    pub(crate) fn center(&self, c: Cell) -> [f64; 2] {
        self.grid.center_of(c)
    }

    /// Cell size, m.
    pub(crate) fn resolution(&self) -> f64 {
        self.grid.resolution()
    }

    /// Whether the base centre may stand at `p` (the tests' check of starts).
    #[cfg(test)]
    pub(crate) fn is_free(&self, p: [f64; 2]) -> bool {
        self.grid.free(self.grid.cell_of(p))
    }

    fn index(&self, c: Cell) -> usize {
        c.1 as usize * self.grid.size().0 + c.0 as usize
    }

    fn cell(&self, index: usize) -> Cell {
        let w = self.grid.size().0;
        ((index % w) as i64, (index / w) as i64)
    }

    /// Shortest distances from `start` to every cell, or `None` when the start is not free.
    pub(crate) fn field_from(&self, start: [f64; 2]) -> Option<Field<'_>> {
        let from = self.grid.cell_of(start);
        if !self.grid.free(from) {
            return None;
        }
        let (w, h) = self.grid.size();
        let mut distance = vec![f64::INFINITY; w * h];
        let mut parent = vec![usize::MAX; w * h];
        let mut queue = BinaryHeap::new();
        distance[self.index(from)] = 0.0;
        queue.push(Entry(0.0, self.index(from)));
        while let Some(Entry(cost, index)) = queue.pop() {
            if cost > distance[index] {
                continue;
            }
            let c = self.cell(index);
            for (dx, dy) in homie_skills::grid::NEIGHBOURS {
                let next = (c.0 + dx, c.1 + dy);
                let diagonal = dx != 0 && dy != 0;
                if !self.grid.free(next)
                    || (diagonal
                        && !(self.grid.free((c.0 + dx, c.1)) && self.grid.free((c.0, c.1 + dy))))
                {
                    continue;
                }
                let step = if diagonal {
                    std::f64::consts::SQRT_2
                } else {
                    1.0
                };
                let n = self.index(next);
                if cost + step < distance[n] {
                    distance[n] = cost + step;
                    parent[n] = index;
                    queue.push(Entry(cost + step, n));
                }
            }
        }
        Some(Field {
            floor: self,
            distance,
            parent,
        })
    }
}

impl Field<'_> {
    /// The shortest path into the free cells whose centre satisfies `goal`, or `None` when none
    /// is reachable. Ties go to the cell first in row order.
    pub(crate) fn route_to(&self, goal: impl Fn([f64; 2]) -> bool) -> Option<Route> {
        let mut best: Option<(f64, usize)> = None;
        for (index, &d) in self.distance.iter().enumerate() {
            if d.is_finite()
                && best.is_none_or(|(b, _)| d < b)
                && goal(self.floor.center(self.floor.cell(index)))
            {
                best = Some((d, index));
            }
        }
        let (cells, mut index) = best?;
        let mut points = vec![self.floor.center(self.floor.cell(index))];
        while self.parent[index] != usize::MAX {
            index = self.parent[index];
            points.push(self.floor.center(self.floor.cell(index)));
        }
        points.reverse();
        Some(Route {
            length: cells * self.floor.resolution(),
            points,
        })
    }
}

/// How many times a path passes from one room into another (`room_of` tells a point's room;
/// stretches in no room, such as a doorway's threshold, are skipped).
pub(crate) fn doorways(points: &[[f64; 2]], room_of: impl Fn([f64; 2]) -> Option<usize>) -> u32 {
    let mut last = None;
    let mut passes = 0;
    for &p in points {
        if let Some(room) = room_of(p) {
            if last.is_some_and(|previous| previous != room) {
                passes += 1;
            }
            last = Some(room);
        }
    }
    passes
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4 m × 2 m room split by a wall at x = 2 with a 0.8 m gap at its north end.
    fn two_rooms() -> OccupancyGrid {
        let (width, height) = (80, 40);
        let mut cells = vec![0u8; width * height];
        for y in 0..24 {
            for x in 39..41 {
                cells[y * width + x] = 1;
            }
        }
        OccupancyGrid {
            origin: [0.0, 0.0],
            resolution: 0.05,
            width,
            height,
            cells,
        }
    }

    #[test]
    fn the_route_goes_round_the_wall() {
        let floor = Floor::new(&two_rooms(), 0.2).expect("grid");
        let field = floor.field_from([1.0, 0.5]).expect("free start");
        let route = field
            .route_to(|p| (p[0] - 3.0).hypot(p[1] - 0.5) < 0.1)
            .expect("reachable");
        // Up past the wall's end (y ≈ 1.4) and down again: about 2.8 m, not the 2 m straight line.
        assert!(route.length > 2.6 && route.length < 3.2, "{}", route.length);
        let room_of = |p: [f64; 2]| Some(usize::from(p[0] > 2.0));
        assert_eq!(doorways(&route.points, room_of), 1);
    }

    #[test]
    fn a_start_inside_the_goal_is_zero_and_a_blocked_start_is_none() {
        let floor = Floor::new(&two_rooms(), 0.2).expect("grid");
        let field = floor.field_from([1.0, 0.5]).expect("free start");
        assert_eq!(field.route_to(|_| true).expect("inside").length, 0.0);
        assert!(field.route_to(|p| p[0] > 10.0).is_none());
        assert!(floor.field_from([2.0, 0.5]).is_none());
        assert!(floor.is_free([1.0, 0.5]) && !floor.is_free([2.0, 0.5]));
    }
}
