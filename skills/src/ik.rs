//! Analytic inverse kinematics of the 5-DOF arm described in
//! [`homie_plugin_api::kinematics`]: torso lift, shoulder yaw and three pitch joints in one
//! vertical plane.
//!
//! Given a grasp point in the base frame and the desired total gripper pitch
//! (`q2 + q3 + q4`; `-π/2` points straight down, `0` is horizontal), the yaw follows from the
//! point's direction seen from the shoulder axis, the wrist from the pitch and the hand length,
//! and the shoulder and elbow pitch from the planar two-link triangle. The torso lift is the one
//! free parameter: it is chosen as close as possible to a preferred value (by default the lift
//! that puts the shoulder at the wrist's height, where the planar reach is largest). Every
//! returned solution is within the joint limits; `None` means unreachable.

use homie_plugin_api::kinematics::{ARM_DOF, ArmSpec};
use std::f64::consts::PI;

/// Joint positions of the arm.
pub type Joints = [f64; ARM_DOF];

/// Lift spacing of the lift search, m.
const LIFT_STEP: f64 = 0.01;

/// Tolerance on joint limits and on the law-of-cosines domain.
const EPS: f64 = 1e-9;

/// Solutions at one fixed torso lift: reaching forward before reaching back over the shoulder,
/// and at each, elbow-up (`q3 ≤ 0`, elbow above the shoulder–wrist line) before elbow-down. Empty when the point is out of reach at this lift or every solution
/// violates a joint limit.
pub fn solve_at_lift(arm: &ArmSpec, p: [f64; 3], pitch: f64, lift: f64) -> Vec<Joints> {
    let mut out = Vec::with_capacity(2);
    if !(p.iter().all(|v| v.is_finite()) && pitch.is_finite() && lift.is_finite()) {
        return out;
    }
    let lim = &arm.limits;
    if lift < lim[0].lower - EPS || lift > lim[0].upper + EPS {
        return out;
    }
    let [l1, l2, l3] = arm.links;
    let sh = [arm.shoulder[0], arm.shoulder[1], arm.shoulder[2] + lift];
    let (dx, dy) = (p[0] - sh[0], p[1] - sh[1]);
    let r = dx.hypot(dy);
    let yaw = if r < 1e-9 { 0.0 } else { dy.atan2(dx) };
    // Reaching forward (radial coordinate r) or backward over the shoulder (yaw turned by π,
    // radial coordinate -r).
    let flipped = if yaw > 0.0 { yaw - PI } else { yaw + PI };
    let (sp, cp) = pitch.sin_cos();
    for (yaw, radial) in [(yaw, r), (flipped, -r)] {
        if !within(yaw, lim[1].lower, lim[1].upper) || (radial < 0.0 && r < 1e-9) {
            continue;
        }
        let wr = radial - l3 * cp;
        let wz = p[2] - sh[2] - l3 * sp;
        let d2 = wr * wr + wz * wz;
        let c3 = (d2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if c3.is_nan() || c3.abs() > 1.0 + EPS {
            continue;
        }
        let base_q3 = c3.clamp(-1.0, 1.0).acos();
        for sign in [-1.0, 1.0] {
            if sign > 0.0 && base_q3 < 1e-12 {
                break; // both branches coincide
            }
            let q3 = sign * base_q3;
            let q2 = wz.atan2(wr) - (l2 * q3.sin()).atan2(l1 + l2 * q3.cos());
            let q2 = closest_in_limits(q2, lim[2].lower, lim[2].upper);
            let q4 = closest_in_limits(pitch - q2 - q3, lim[4].lower, lim[4].upper);
            let q = [lift.clamp(lim[0].lower, lim[0].upper), yaw, q2, q3, q4];
            if q.iter().zip(lim).all(|(v, l)| within(*v, l.lower, l.upper)) {
                out.push(q);
            }
        }
    }
    out
}

/// The lift that puts the shoulder at the height of the wrist for this grasp point and pitch,
/// clamped into the lift's limits.
pub fn natural_lift(arm: &ArmSpec, p: [f64; 3], pitch: f64) -> f64 {
    let wrist_z = p[2] - arm.links[2] * pitch.sin();
    let lim = arm.limits[0];
    let lift = wrist_z - arm.shoulder[2];
    if lift.is_finite() {
        lift.clamp(lim.lower, lim.upper)
    } else {
        lim.lower
    }
}

/// Solves for grasp point `p` (base frame) and total pitch `pitch`, searching the lift outward
/// from `preferred_lift` (default: [`natural_lift`]). Elbow-up solutions are preferred at
/// equal lift.
pub fn solve(
    arm: &ArmSpec,
    p: [f64; 3],
    pitch: f64,
    preferred_lift: Option<f64>,
) -> Option<Joints> {
    for lift in lift_candidates(arm, p, pitch, preferred_lift) {
        if let Some(q) = solve_at_lift(arm, p, pitch, lift).into_iter().next() {
            return Some(q);
        }
    }
    None
}

/// Solves like [`solve`] but picks, at each lift, the solution nearest to `q_prev` in joint
/// space, and starts the lift search at `lift` (for smooth tracking along a path).
pub fn solve_near(
    arm: &ArmSpec,
    p: [f64; 3],
    pitch: f64,
    lift: f64,
    q_prev: &Joints,
) -> Option<Joints> {
    for l in lift_candidates(arm, p, pitch, Some(lift)) {
        let best = solve_at_lift(arm, p, pitch, l)
            .into_iter()
            .min_by(|a, b| joint_distance(a, q_prev).total_cmp(&joint_distance(b, q_prev)));
        if best.is_some() {
            return best;
        }
    }
    None
}

/// Solves for the configuration that the arm can reach from `q` fastest, for tracking a point
/// that moves a little every tick: lifts within one tick's travel of the current one and
/// pitches near `pitch` are tried, and the solution needing the fewest ticks at the joints'
/// speed limits (each `dt` long) wins. `None` when no solution is within `max_ticks`.
pub fn solve_tracking(
    arm: &ArmSpec,
    p: [f64; 3],
    pitch: f64,
    q: &Joints,
    dt: f64,
    max_ticks: f64,
) -> Option<(Joints, f64)> {
    let ls = arm.limits[0].max_velocity * dt * 0.9;
    let lifts = [q[0], q[0] - 0.5 * ls, q[0] + 0.5 * ls, q[0] - ls, q[0] + ls];
    let offsets = [0.0, -0.05, 0.05, -0.1, 0.1, -0.2, 0.2, -0.3, 0.3];
    let ticks = |s: &Joints| {
        s.iter()
            .zip(q)
            .zip(&arm.limits)
            .map(|((a, b), l)| (a - b).abs() / (l.max_velocity * dt).max(1e-9))
            .fold(0.0, f64::max)
    };
    let mut best: Option<(f64, Joints, f64)> = None;
    for &lift in &lifts {
        let lift = lift.clamp(arm.limits[0].lower, arm.limits[0].upper);
        for &off in &offsets {
            let ph = pitch + off;
            for s in solve_at_lift(arm, p, ph, lift) {
                // Small preference for keeping the pitch.
                let cost = ticks(&s) + 0.5 * off.abs();
                if best.as_ref().is_none_or(|(c, _, _)| cost < *c) {
                    best = Some((cost, s, ph));
                }
            }
        }
    }
    best.filter(|(c, _, _)| *c <= max_ticks)
        .map(|(_, s, ph)| (s, ph))
}

/// Tries the pitches in order and returns the first solution with the pitch it used.
pub fn solve_pitches(
    arm: &ArmSpec,
    p: [f64; 3],
    pitches: &[f64],
    preferred_lift: Option<f64>,
) -> Option<(Joints, f64)> {
    pitches
        .iter()
        .find_map(|&pitch| solve(arm, p, pitch, preferred_lift).map(|q| (q, pitch)))
}

/// Total pitch `q2 + q3 + q4` of the gripper for joint positions `q`.
pub fn gripper_pitch(q: &Joints) -> f64 {
    q[2] + q[3] + q[4]
}

/// Largest absolute joint difference between two configurations.
pub fn joint_distance(a: &Joints, b: &Joints) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Lifts to try, nearest the preferred one first, spaced by [`LIFT_STEP`], both limits included.
fn lift_candidates(arm: &ArmSpec, p: [f64; 3], pitch: f64, preferred: Option<f64>) -> Vec<f64> {
    let lim = arm.limits[0];
    let pref = preferred
        .filter(|v| v.is_finite())
        .unwrap_or_else(|| natural_lift(arm, p, pitch))
        .clamp(lim.lower, lim.upper);
    let span = (lim.upper - lim.lower).max(0.0);
    let steps = (span / LIFT_STEP).ceil() as usize + 1;
    let mut lifts = vec![pref];
    for k in 1..=steps {
        let d = k as f64 * LIFT_STEP;
        for l in [pref - d, pref + d] {
            if l >= lim.lower - EPS && l <= lim.upper + EPS {
                lifts.push(l.clamp(lim.lower, lim.upper));
            }
        }
    }
    lifts.push(lim.lower);
    lifts.push(lim.upper);
    lifts
}

fn within(v: f64, lower: f64, upper: f64) -> bool {
    v >= lower - EPS && v <= upper + EPS
}

/// The representative of angle `a` (modulo 2π) nearest to the limit interval.
fn closest_in_limits(a: f64, lower: f64, upper: f64) -> f64 {
    let mid = 0.5 * (lower + upper);
    let k = ((mid - a) / (2.0 * PI)).round();
    a + k * 2.0 * PI
}

#[cfg(test)]
mod tests {
    use super::*;
    use homie_plugin_api::RobotSpec;
    use proptest::prelude::*;
    use std::f64::consts::FRAC_PI_2;

    fn arm() -> ArmSpec {
        RobotSpec::default().arm
    }

    fn err(a: [f64; 3], b: [f64; 3]) -> f64 {
        crate::geom::dist3(a, b)
    }

    #[test]
    fn top_down_grasp_on_a_table() {
        let arm = arm();
        let p = [0.75, 0.1, 0.85];
        let q = solve(&arm, p, -FRAC_PI_2, None).expect("reachable");
        assert!(err(arm.forward(&q), p) < 1e-9, "{q:?}");
        assert!((gripper_pitch(&q) + FRAC_PI_2).abs() < 1e-9);
        assert!(q[3] <= 0.0, "elbow-up preferred: {q:?}");
        let mut c = q;
        arm.clamp(&mut c);
        assert_eq!(c, q);
    }

    #[test]
    fn horizontal_grasp_inside_a_shelf_uses_the_lift() {
        let arm = arm();
        let p = [0.8, -0.2, 1.05];
        let q = solve(&arm, p, 0.0, None).expect("reachable");
        assert!(err(arm.forward(&q), p) < 1e-9);
        // The natural lift puts the shoulder at the wrist height (1.05 m): lift 0.33.
        assert!((q[0] - 0.33).abs() < 1e-9, "{q:?}");
        let tip = arm.points(&q);
        assert!((tip.wrist[2] - 1.05).abs() < 1e-9);
    }

    #[test]
    fn unreachable_points_have_no_solution() {
        let arm = arm();
        // Too far.
        assert!(solve(&arm, [1.4, 0.0, 0.9], 0.0, None).is_none());
        assert!(
            solve_pitches(&arm, [1.4, 0.0, 0.9], &[0.0, -0.5, 0.5, -FRAC_PI_2], None).is_none()
        );
        // Behind the shoulder beyond the yaw limits.
        assert!(solve(&arm, [-0.5, 0.0, 0.9], 0.0, None).is_none());
        // Far above the highest shoulder.
        assert!(solve(&arm, [0.3, 0.0, 2.3], 0.0, None).is_none());
        // Non-finite input.
        assert!(solve(&arm, [f64::NAN, 0.0, 0.9], 0.0, None).is_none());
    }

    #[test]
    fn solve_at_lift_respects_the_given_lift() {
        let arm = arm();
        let p = [0.7, 0.3, 0.8];
        for q in solve_at_lift(&arm, p, -1.0, 0.25) {
            assert_eq!(q[0], 0.25);
            assert!(err(arm.forward(&q), p) < 1e-9);
        }
        assert!(
            solve_at_lift(&arm, p, -1.0, 0.9).is_empty(),
            "lift beyond its limit"
        );
    }

    #[test]
    fn solve_near_keeps_the_elbow_branch() {
        let arm = arm();
        let p = [0.6, 0.0, 0.9];
        let all = solve_at_lift(&arm, p, 0.0, 0.2);
        assert_eq!(all.len(), 2, "{all:?}");
        let down = all[1];
        assert!(down[3] > 0.0);
        let q = solve_near(&arm, [0.61, 0.0, 0.9], 0.0, 0.2, &down).expect("reachable");
        assert!(q[3] > 0.0, "stays elbow-down: {q:?}");
    }

    #[test]
    fn pitch_helper_falls_back_to_other_pitches() {
        let arm = arm();
        // Straight down is out of reach this far out, horizontal is not.
        let p = [1.05, 0.0, 0.95];
        assert!(solve(&arm, p, -FRAC_PI_2, None).is_none());
        let (q, pitch) =
            solve_pitches(&arm, p, &[-FRAC_PI_2, -0.8, 0.0], None).expect("some pitch");
        assert!(pitch == -0.8 || pitch == 0.0);
        assert!(err(arm.forward(&q), p) < 1e-9);
    }

    fn margin_q() -> impl Strategy<Value = Joints> {
        let l = arm().limits;
        let m = 0.05;
        (
            l[0].lower..=l[0].upper,
            (l[1].lower + m)..(l[1].upper - m),
            (l[2].lower + m)..(l[2].upper - m),
            (l[3].lower + m)..(l[3].upper - m),
            (l[4].lower + m)..(l[4].upper - m),
        )
            .prop_map(|(a, b, c, d, e)| [a, b, c, d, e])
    }

    proptest! {
        #[test]
        fn fk_of_ik_at_the_same_lift_is_the_point(q in margin_q()) {
            let arm = arm();
            let p = arm.forward(&q);
            let pitch = gripper_pitch(&q);
            // The shoulder axis itself is a singularity of the yaw.
            let sh = arm.points(&q).shoulder;
            prop_assume!((p[0] - sh[0]).hypot(p[1] - sh[1]) > 1e-3);
            let sols = solve_at_lift(&arm, p, pitch, q[0]);
            prop_assert!(!sols.is_empty(), "no solution for {:?}", q);
            for s in sols {
                prop_assert!(err(arm.forward(&s), p) < 1e-7);
                prop_assert!((crate::geom::wrap_angle(gripper_pitch(&s) - pitch)).abs() < 1e-7);
            }
        }

        #[test]
        fn fk_of_ik_over_the_workspace(q in margin_q()) {
            let arm = arm();
            let p = arm.forward(&q);
            let pitch = gripper_pitch(&q);
            let sh = arm.points(&q).shoulder;
            prop_assume!((p[0] - sh[0]).hypot(p[1] - sh[1]) > 1e-3);
            let s = solve(&arm, p, pitch, None);
            prop_assert!(s.is_some(), "reachable point {:?} not solved", p);
            let s = s.unwrap_or_default();
            prop_assert!(err(arm.forward(&s), p) < 1e-7);
            let mut c = s;
            arm.clamp(&mut c);
            prop_assert_eq!(c, s);
        }

        #[test]
        fn points_beyond_full_reach_are_rejected(
            yaw in -1.5f64..1.5,
            elev in -1.0f64..1.0,
            extra in 0.01f64..1.0,
            pitch in -1.6f64..1.6,
        ) {
            let arm = arm();
            let reach: f64 = arm.links.iter().sum();
            // Farther than the full reach from every possible shoulder position.
            let r = reach + 0.4 + extra;
            let sh = arm.shoulder;
            let p = [sh[0] + r * elev.cos() * yaw.cos(), sh[1] + r * elev.cos() * yaw.sin(), sh[2] + 0.2 + r * elev.sin()];
            prop_assert!(solve(&arm, p, pitch, None).is_none());
        }
    }
}
