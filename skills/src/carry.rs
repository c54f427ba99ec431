//! Carrying a held object to the rest pose, for the physical grasp. The host judges a pick
//! with the arm tucked, where the object hangs from the hand just in front of the base; held by
//! friction alone it must not be swung there (a fast joint move throws it out of the fingers)
//! nor knocked against the furniture it came from. So the base first backs away from whatever
//! stands above the object's support, then the arm tucks along one smooth joint move
//! ([`JointMove`](crate::motion::JointMove)).

use crate::geom::{box_distance, xy};
use crate::ik::Joints;
use homie_plugin_api::kinematics::base_to_world;
use homie_plugin_api::{RobotSpec, TargetInfo};

/// Margin kept between the carried object and the furniture above its support, m.
pub const CARRY_MARGIN: f64 = 0.05;
/// Farthest the base backs off before the arm tucks, m.
pub const MAX_BACK_OFF: f64 = 0.5;
/// Share of the joints' speed limits the tuck peaks at.
pub const TUCK_SPEED_SHARE: f64 = 0.4;
/// Points along the tuck checked for clearance (besides its start).
const TUCK_SAMPLES: u32 = 10;

/// How far the base must back off (straight back along its heading) before the arm tucks from
/// joints `from`, so that `target`, carried along the tuck, stays [`CARRY_MARGIN`] clear of the
/// furniture around its support: of everything over the support's rectangle but the free slab
/// between the surface and its clearance (a shelf board above, the body below, a cabinet's
/// top). The held object is taken as a ball of its bounding box's half diagonal around the
/// grasp point, whatever way it turned in the fingers, checked at ten points along the tuck.
/// 0 when the tuck is clear from here; at most [`MAX_BACK_OFF`].
pub fn back_off(robot: &RobotSpec, base: [f64; 3], from: &Joints, target: &TargetInfo) -> f64 {
    let Some(support) = &target.support else {
        return 0.0;
    };
    let [hx, hy, hz] = target.half_extents;
    let reach = (hx * hx + hy * hy + hz * hz).sqrt() + CARRY_MARGIN;
    let rest = robot.arm.rest;
    let path: Vec<[f64; 3]> = (0..=TUCK_SAMPLES)
        .map(|k| {
            let s = f64::from(k) / f64::from(TUCK_SAMPLES);
            robot
                .arm
                .forward(&std::array::from_fn(|i| from[i] + (rest[i] - from[i]) * s))
        })
        .collect();
    let clear = |p: [f64; 3]| {
        let beside = box_distance(xy(p), xy(support.center), support.yaw, support.half_size);
        beside >= reach
            || p[2] - reach >= support.center[2]
                && p[2] + reach <= support.center[2] + support.clearance
    };
    let heading = [base[2].cos(), base[2].sin()];
    let steps = (MAX_BACK_OFF / 0.01).round() as u32;
    (0..=steps)
        .map(|k| f64::from(k) * 0.01)
        .find(|t| {
            let shifted = [base[0] - t * heading[0], base[1] - t * heading[1], base[2]];
            path.iter().all(|&p| clear(base_to_world(shifted, p)))
        })
        .unwrap_or(MAX_BACK_OFF)
}

#[cfg(test)]
mod tests {
    use super::*;
    use homie_plugin_api::{Surface, TargetKind};

    /// A 10 cm cube on a shelf board 1 m wide (along y) whose front edge is at x = 1, with
    /// `clearance` free above it.
    fn on_a_shelf(clearance: f64) -> TargetInfo {
        TargetInfo {
            id: 1,
            name: "cube".into(),
            kind: TargetKind::Object,
            position: [1.1, 0.0, 0.85],
            yaw: 0.0,
            half_extents: [0.05, 0.05, 0.05],
            joint: None,
            viewpoints: Vec::new(),
            surfaces: vec![],
            support: Some(Surface {
                center: [1.2, 0.0, 0.8],
                yaw: 0.0,
                half_size: [0.2, 0.5],
                inside: false,
                closed: false,
                on_link: false,
                clearance,
                occupied: vec![],
            }),
        }
    }

    #[test]
    fn backs_off_until_the_tucked_object_clears_the_furniture_above() {
        let robot = RobotSpec::default();
        let rest = robot.arm.rest;
        let at_rest = robot.arm.forward(&rest);
        let target = on_a_shelf(0.3);
        let reach = 0.075f64.hypot(0.05) + CARRY_MARGIN;
        // The tucked hand 5 cm from the shelf's front: back off to `reach` from it.
        let base = [1.0 - 0.05 - at_rest[0], 0.0, 0.0];
        let t = back_off(&robot, base, &rest, &target);
        let expected = reach - 0.05;
        assert!((t - expected).abs() <= 0.011, "{t} against {expected}");
        // Far enough already, or nothing above the board within reach: no move.
        assert_eq!(
            back_off(&robot, [base[0] - 0.5, 0.0, 0.0], &rest, &target),
            0.0
        );
        assert_eq!(back_off(&robot, base, &rest, &on_a_shelf(2.0)), 0.0);
        // Facing away, backing off only brings the hand closer: the move is bounded.
        let away = [1.0 + 0.3, 0.0, std::f64::consts::PI];
        assert_eq!(back_off(&robot, away, &rest, &target), MAX_BACK_OFF);
    }

    #[test]
    fn the_whole_tuck_is_checked_not_only_its_end() {
        let robot = RobotSpec::default();
        let rest = robot.arm.rest;
        // The arm stretched out level towards the shelf, its hand over the board.
        let out = [0.0, 0.0, 0.0, 0.0, 0.0];
        let hand = robot.arm.forward(&out);
        let target = on_a_shelf(0.3);
        let base = [1.05 - hand[0], 0.0, 0.0];
        let from_out = back_off(&robot, base, &out, &target);
        let from_rest = back_off(&robot, base, &rest, &target);
        assert!(from_out > from_rest, "{from_out} against {from_rest}");
    }
}
