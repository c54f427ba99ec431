//! Where to stand for a grasp with fingers. A parallel gripper closes across one horizontal
//! axis, so an elongated object is graspable only from near its long axis, often from another
//! side of its support than the one Go to left the base at. The stance search tries every free
//! place around the object from which a grasp is feasible and returns the route to the one the
//! shortest path on the map reaches, as legs for straight base moves.

use crate::astar::{self, Goal};
use crate::geom::dist2;
use crate::grid::{InflatedGrid, NEIGHBOURS};
use std::collections::BTreeSet;

/// Nearest and farthest horizontal distance from the object's centre to the base centre of a
/// stance, m.
pub const STANCE_RING: (f64, f64) = (0.35, 1.0);
/// Longest route to a stance, m.
pub const MAX_ROUTE: f64 = 4.0;
/// Cells searched for the nearest free cell when the base stands in inflated space.
const NEAREST_FREE_CELLS: usize = 2_000;
/// Route points closer than this to the base are dropped, m.
const MIN_LEG: f64 = 0.05;

/// The poses to drive through, each the end of a straight leg, to the nearest stance from which
/// `feasible` holds: a free cell of `grid` (inflated by the clearance the base keeps) whose
/// centre lies within [`STANCE_RING`] of `poi`, facing `poi`, reached by the shortest path on
/// `grid` shortened by line of sight. Intermediate legs end heading for the next one; the last
/// faces `poi`. `None` when no stance is feasible, or none is reachable within [`MAX_ROUTE`].
pub fn route_to_stance(
    grid: &InflatedGrid,
    base: [f64; 3],
    poi: [f64; 2],
    mut feasible: impl FnMut([f64; 3]) -> bool,
) -> Option<Vec<[f64; 3]>> {
    let (near, far) = STANCE_RING;
    let (x0, y0) = grid.cell_of([poi[0] - far, poi[1] - far]);
    let (x1, y1) = grid.cell_of([poi[0] + far, poi[1] + far]);
    let mut stances = BTreeSet::new();
    for y in y0..=y1 {
        for x in x0..=x1 {
            let cell = (x, y);
            let p = grid.center_of(cell);
            let d = dist2(p, poi);
            if (near..=far).contains(&d) && grid.free(cell) && feasible(facing(p, poi)) {
                stances.insert(cell);
            }
        }
    }
    // The base arrives within a centimetre or two of a stance: prefer stances whose
    // neighbours are feasible too.
    let inner: Vec<Goal> = stances
        .iter()
        .filter(|&&(x, y)| {
            NEIGHBOURS
                .iter()
                .all(|(dx, dy)| stances.contains(&(x + dx, y + dy)))
        })
        .map(|&cell| Goal { cell, cost: 0.0 })
        .collect();
    let goals = if inner.is_empty() {
        stances
            .iter()
            .map(|&cell| Goal { cell, cost: 0.0 })
            .collect()
    } else {
        inner
    };
    if goals.is_empty() {
        return None;
    }
    let here = [base[0], base[1]];
    let start = grid.nearest_free(grid.cell_of(here), NEAREST_FREE_CELLS)?;
    let path = astar::search(grid, start, &goals)?;
    if path.cost * grid.resolution() > MAX_ROUTE {
        return None;
    }
    let mut points = vec![here];
    points.extend(path.cells.iter().map(|&c| grid.center_of(c)));
    let points = grid.shortcut(points);
    let legs: Vec<[f64; 2]> = points
        .into_iter()
        .skip(1)
        .filter(|p| dist2(*p, here) >= MIN_LEG)
        .collect();
    let Some(&last) = legs.last() else {
        // The stance is where the base stands: only turn to face the object.
        return Some(vec![facing(here, poi)]);
    };
    let mut poses: Vec<[f64; 3]> = legs
        .windows(2)
        .map(|w| [w[0][0], w[0][1], heading(w[0], w[1])])
        .collect();
    poses.push(facing(last, poi));
    Some(poses)
}

/// The pose at `p` facing `poi`.
fn facing(p: [f64; 2], poi: [f64; 2]) -> [f64; 3] {
    [p[0], p[1], heading(p, poi)]
}

/// Heading from `a` towards `b`.
fn heading(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[1] - a[1]).atan2(b[0] - a[0])
}

#[cfg(test)]
mod tests {
    use super::*;
    use homie_plugin_api::OccupancyGrid;

    /// A 5 × 5 m room with a 1 × 0.4 m table in the middle (along x).
    fn room_with_a_table() -> InflatedGrid {
        let (w, h) = (100, 100);
        let mut cells = vec![0u8; w * h];
        for y in 46..54 {
            for x in 40..60 {
                cells[y * w + x] = 100;
            }
        }
        let map = OccupancyGrid {
            origin: [0.0, 0.0],
            resolution: 0.05,
            width: w,
            height: h,
            cells,
        };
        InflatedGrid::new(&map, 0.33).expect("grid")
    }

    #[test]
    fn routes_around_the_table_to_the_only_feasible_side() {
        let grid = room_with_a_table();
        let object = [2.75, 2.5];
        // Feasible only from the table's +x end, facing along -x.
        let feasible = |p: [f64; 3]| p[0] > 3.0 && (p[1] - 2.5).abs() < 0.15;
        let base = [2.5, 1.6, std::f64::consts::FRAC_PI_2];
        let poses = route_to_stance(&grid, base, object, feasible).expect("a route");
        let last = *poses.last().expect("legs");
        assert!(feasible(last), "{last:?}");
        let toward = (object[1] - last[1]).atan2(object[0] - last[0]);
        assert!((last[2] - toward).abs() < 1e-9, "faces the object");
        // Every leg stays clear of the table.
        let mut from = [base[0], base[1]];
        for pose in &poses {
            assert!(
                grid.segment_clearance(from, [pose[0], pose[1]]) >= 0.3,
                "{from:?} → {pose:?}"
            );
            from = [pose[0], pose[1]];
        }
    }

    #[test]
    fn no_route_when_nothing_is_feasible_or_only_beyond_the_ring() {
        let grid = room_with_a_table();
        let base = [2.5, 1.6, 0.0];
        assert!(route_to_stance(&grid, base, [2.75, 2.5], |_| false).is_none());
        // Feasible stances exist only more than the ring's radius away.
        assert!(
            route_to_stance(&grid, base, [2.75, 2.5], |p| dist2(
                [p[0], p[1]],
                [2.75, 2.5]
            ) > STANCE_RING.1 + 0.1)
            .is_none()
        );
    }

    #[test]
    fn a_stance_under_the_base_only_turns() {
        let grid = room_with_a_table();
        let base = [2.525, 1.625, 0.0];
        let poses = route_to_stance(&grid, base, [2.525, 2.4], |p| {
            dist2([p[0], p[1]], [2.525, 1.625]) < 0.04
        })
        .expect("a stance");
        assert_eq!(poses.len(), 1);
        assert!((poses[0][2] - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    }
}
