//! Where to stand: footprint distances to a target's oriented box and the selection of
//! standing cells (with preference costs) for navigation.

use crate::astar::Goal;
use crate::geom::{self, box_distance, dist2, normalize2, xy};
use crate::grid::InflatedGrid;
use homie_plugin_api::{JointInfo, JointKind, TargetInfo, TargetKind};

/// Horizontal distance from point `p` to the target's footprint (its oriented bounding box in
/// xy; 0 inside), as the host measures Go-to success.
pub fn footprint_distance(target: &TargetInfo, p: [f64; 2]) -> f64 {
    box_distance(
        p,
        xy(target.position),
        target.yaw,
        [target.half_extents[0], target.half_extents[1]],
    )
}

/// Whether `p` lies inside the target's rectangle shrunk by `margin` on every side.
pub fn inside_rect(target: &TargetInfo, p: [f64; 2], margin: f64) -> bool {
    let l = geom::to_box_frame(xy(target.position), target.yaw, p);
    l[0].abs() <= target.half_extents[0] - margin && l[1].abs() <= target.half_extents[1] - margin
}

/// Standing-band limits for objects and furniture (base centre to footprint), m.
pub const BAND: (f64, f64) = (0.40, 0.75);

/// Horizontal outward normal of an articulated front (away from the furniture, perpendicular to
/// the door or drawer front) at the joint's current state.
///
/// For a drawer it is the slide axis. For a door it is the direction in which the handle moves
/// when the door opens (`axis × (handle − anchor)`), which points out of the furniture for a
/// door that swings outwards.
pub fn front_normal(joint: &JointInfo, handle: [f64; 3]) -> Option<[f64; 2]> {
    match joint.kind {
        JointKind::Prismatic => normalize2([joint.axis[0], joint.axis[1]]),
        JointKind::Revolute => {
            let axis = geom::normalize3(joint.axis)?;
            let r = geom::perpendicular(
                [
                    handle[0] - joint.anchor[0],
                    handle[1] - joint.anchor[1],
                    handle[2] - joint.anchor[2],
                ],
                axis,
            );
            let t = geom::cross(axis, r);
            normalize2([t[0], t[1]])
        }
    }
}

/// The opening direction of the closed front: the request's [`JointInfo::front`] when the host
/// gives a finite unit vector (API 0.6), else [`front_normal`] at the [`closed_handle`].
pub fn closed_front(joint: &JointInfo) -> Option<[f64; 2]> {
    joint
        .front
        .filter(|f| f[0].is_finite() && f[1].is_finite() && (f[0].hypot(f[1]) - 1.0).abs() < 1e-6)
        .or_else(|| front_normal(joint, closed_handle(joint)))
}

/// Where the handle is with the joint at its lower (closed) limit: the furniture's front.
pub fn closed_handle(joint: &JointInfo) -> [f64; 3] {
    let back = joint.lower - joint.position;
    match joint.kind {
        JointKind::Revolute => match geom::normalize3(joint.axis) {
            Some(axis) => geom::rotate_about(joint.handle, joint.anchor, axis, back),
            None => joint.handle,
        },
        JointKind::Prismatic => [
            joint.handle[0] + joint.axis[0] * back,
            joint.handle[1] + joint.axis[1] * back,
            joint.handle[2] + joint.axis[2] * back,
        ],
    }
}

/// Horizontal radius of a door's swing (hinge axis to handle), m.
pub fn swing_radius(joint: &JointInfo, handle: [f64; 3]) -> f64 {
    dist2(xy(joint.anchor), xy(handle))
}

/// A good place for the base centre when operating a door or drawer.
///
/// Drawers: in front of the handle, far enough that the drawer can come out. Doors: outside the
/// disc the door sweeps, on the side of the handle, in the direction of the handle half way
/// through the swing from closed to open, so the handle stays within reach for the whole swing.
pub fn articulation_stand_point(
    joint: &JointInfo,
    handle: [f64; 3],
    base_radius: f64,
) -> Option<[f64; 2]> {
    let n = front_normal(joint, handle)?;
    match joint.kind {
        JointKind::Prismatic => {
            let d = 0.75;
            Some([handle[0] + n[0] * d, handle[1] + n[1] * d])
        }
        JointKind::Revolute => {
            let axis = geom::normalize3(joint.axis)?;
            let open = joint.open_threshold.max(joint.position).min(joint.upper);
            let mid = 0.5 * (joint.lower + open);
            let h = geom::rotate_about(handle, joint.anchor, axis, mid - joint.position);
            let dir = normalize2([h[0] - joint.anchor[0], h[1] - joint.anchor[1]])?;
            let r = swing_radius(joint, handle) + base_radius + 0.25;
            Some([joint.anchor[0] + dir[0] * r, joint.anchor[1] + dir[1] * r])
        }
    }
}

/// Standing cells for navigating to `target`, each with a preference cost (in cells, for
/// [`crate::astar::search`]), cheapest preference first. `band` is the range of footprint
/// distances accepted for objects and furniture.
///
/// - Rooms: every free cell inside the rectangle shrunk by `room_margin`, the cost growing
///   steeply with the distance to the room's centre (so the centre is preferred).
///   the distance to the room's centre.
/// - Targets with a joint: cells in the band, cheapest in front of the (closed) handle near
///   [`articulation_stand_point`]; cells behind the front or inside a door's swing cost extra.
/// - Objects: cells in the band, cheaper the closer they are (least reach across the support).
/// - Furniture: cells in the band, cheaper the closer they are.
pub fn standing_goals(
    grid: &InflatedGrid,
    target: &TargetInfo,
    band: (f64, f64),
    base_radius: f64,
    room_margin: f64,
) -> Vec<Goal> {
    let res = grid.resolution();
    let (w, h) = grid.size();
    let mut goals = Vec::new();
    let center = xy(target.position);
    let reach = match target.kind {
        TargetKind::Room => target.half_extents[0].hypot(target.half_extents[1]) + res,
        _ => target.half_extents[0].hypot(target.half_extents[1]) + band.1 + res,
    };
    let (x0, y0) = grid.cell_of([center[0] - reach, center[1] - reach]);
    let (x1, y1) = grid.cell_of([center[0] + reach, center[1] + reach]);
    // The front is judged with the joint closed: an open door's outer face points sideways.
    let art = target.joint.as_ref().and_then(|j| {
        let hp = closed_handle(j);
        let n = closed_front(j)?;
        let stand = articulation_stand_point(j, j.handle, base_radius)?;
        Some((j, hp, n, stand))
    });
    for y in y0.max(0)..=y1.min(h as i64 - 1) {
        for x in x0.max(0)..=x1.min(w as i64 - 1) {
            let c = (x, y);
            if !grid.free(c) {
                continue;
            }
            let p = grid.center_of(c);
            let cost_m = match target.kind {
                TargetKind::Room => {
                    if !inside_rect(target, p, room_margin) {
                        continue;
                    }
                    2.0 * dist2(p, center)
                }
                _ => {
                    let d = footprint_distance(target, p);
                    if d < band.0 || d > band.1 {
                        continue;
                    }
                    match art {
                        Some((j, hp, n, stand)) => {
                            let hp = xy(hp);
                            let ahead = (p[0] - hp[0]) * n[0] + (p[1] - hp[1]) * n[1];
                            let mut c = 2.0 * dist2(p, stand);
                            if ahead < 0.2 {
                                c += 5.0;
                            }
                            if j.kind == JointKind::Revolute
                                && dist2(p, xy(j.anchor))
                                    < swing_radius(j, j.handle) + base_radius + 0.05
                            {
                                c += 3.0;
                            }
                            c
                        }
                        None => 2.0 * (d - band.0),
                    }
                }
            };
            goals.push(Goal {
                cell: c,
                cost: cost_m / res,
            });
        }
    }
    goals.sort_by(|a, b| a.cost.total_cmp(&b.cost).then(a.cell.cmp(&b.cell)));
    goals
}

#[cfg(test)]
mod tests {
    use super::*;
    use homie_plugin_api::OccupancyGrid;

    fn target(kind: TargetKind, pos: [f64; 3], half: [f64; 3]) -> TargetInfo {
        TargetInfo {
            id: 1,
            name: "t".into(),
            kind,
            position: pos,
            yaw: 0.0,
            half_extents: half,
            joint: None,
            viewpoints: Vec::new(),
            surfaces: vec![],
            support: None,
        }
    }

    fn open_grid() -> InflatedGrid {
        let map = OccupancyGrid {
            origin: [0.0, 0.0],
            resolution: 0.05,
            width: 100,
            height: 100,
            cells: vec![0; 10_000],
        };
        InflatedGrid::new(&map, 0.35).expect("grid")
    }

    #[test]
    fn footprint_distance_of_rotated_box() {
        let mut t = target(TargetKind::Furniture, [1.0, 1.0, 0.4], [0.5, 0.2, 0.4]);
        t.yaw = std::f64::consts::FRAC_PI_2;
        assert!((footprint_distance(&t, [1.0, 2.0]) - 0.5).abs() < 1e-9);
        assert!((footprint_distance(&t, [2.0, 1.0]) - 0.8).abs() < 1e-9);
        assert_eq!(footprint_distance(&t, [1.1, 1.3]), 0.0);
    }

    #[test]
    fn furniture_goals_lie_in_the_band_nearest_first() {
        let g = open_grid();
        let t = target(TargetKind::Furniture, [2.5, 2.5, 0.4], [0.5, 0.3, 0.4]);
        let goals = standing_goals(&g, &t, BAND, 0.3, 0.3);
        assert!(!goals.is_empty());
        for goal in &goals {
            let d = footprint_distance(&t, g.center_of(goal.cell));
            assert!((BAND.0..=BAND.1).contains(&d), "{d}");
        }
        let first = footprint_distance(&t, g.center_of(goals[0].cell));
        assert!(first < BAND.0 + 0.05);
    }

    #[test]
    fn room_goals_are_inside_with_margin() {
        let g = open_grid();
        let t = target(TargetKind::Room, [3.0, 2.0, 0.0], [1.0, 0.8, 1.0]);
        let goals = standing_goals(&g, &t, BAND, 0.3, 0.3);
        assert!(!goals.is_empty());
        for goal in &goals {
            assert!(inside_rect(&t, g.center_of(goal.cell), 0.3));
        }
        assert!(dist2(g.center_of(goals[0].cell), [3.0, 2.0]) < 0.05);
    }

    #[test]
    fn door_goals_prefer_the_handle_side_outside_the_swing() {
        let g = open_grid();
        // Fridge at (2.5, 3.0) facing -y; hinge on the +x side, handle near the -x edge.
        let mut t = target(TargetKind::Furniture, [2.5, 3.0, 0.9], [0.4, 0.35, 0.9]);
        let joint = JointInfo {
            kind: JointKind::Revolute,
            anchor: [2.88, 2.63, 0.0],
            axis: [0.0, 0.0, 1.0],
            position: 0.0,
            lower: 0.0,
            upper: 1.9,
            open_threshold: 1.22,
            closed_threshold: 0.1,
            handle: [2.2, 2.59, 1.0],
            front: None,
        };
        let n = front_normal(&joint, joint.handle).expect("normal");
        assert!(n[1] < -0.99, "outward is -y: {n:?}");
        t.joint = Some(joint.clone());
        let goals = standing_goals(&g, &t, BAND, 0.3, 0.3);
        let best = g.center_of(goals[0].cell);
        assert!(best[1] < 2.65 - 0.4, "in front: {best:?}");
        assert!(
            dist2(best, [2.88, 2.63]) >= 0.68 + 0.35,
            "outside the swing: {best:?}"
        );
        assert!(best[0] < 2.5, "on the handle side: {best:?}");
        // A drawer's normal is its slide axis.
        let drawer = JointInfo {
            kind: JointKind::Prismatic,
            axis: [0.0, -1.0, 0.0],
            ..joint
        };
        assert_eq!(front_normal(&drawer, drawer.handle), Some([0.0, -1.0]));
    }
}
