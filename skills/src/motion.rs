//! Cartesian arm motion: the grasp point follows straight segments through world-frame
//! waypoints at a bounded speed, solved by [`crate::ik`] each tick.
//!
//! A reference point advances along the segments only while the measured grasp point keeps up
//! with it, the gripper pitch is interpolated along each segment, and the torso lift moves
//! towards the lift planned for the segment's end no faster than it can follow, the other joints
//! compensating. Via points that cannot be solved at all are skipped. Targets are transformed
//! into the base frame predicted for the end of the tick, so the arm tracks world points while
//! the base moves.

use crate::geom::{dist3, move_toward};
use crate::ik::{self, Joints};
use homie_plugin_api::CONTROL_HZ;
use homie_plugin_api::kinematics::{ArmSpec, world_to_base};
use std::collections::VecDeque;

/// A smooth joint-space move: every joint goes from its start to its goal along one cosine
/// profile, `(1 − cos πt/T) / 2`, so all arrive together with velocity and acceleration zero at
/// both ends. The duration `T` gives the joint that needs longest a peak speed of `share` times
/// its limit; the peak acceleration is then `π/2T` times the peak speed.
#[derive(Debug, Clone, PartialEq)]
pub struct JointMove {
    start: Joints,
    goal: Joints,
    ticks: u32,
    tick: u32,
}

impl JointMove {
    /// A move of `arm` from `start` to `goal` at `share` (0–1] of the joints' speed limits.
    pub fn new(arm: &ArmSpec, start: Joints, goal: Joints, share: f64) -> Self {
        let seconds = (0..start.len())
            .map(|i| {
                let peak = share * arm.limits[i].max_velocity;
                std::f64::consts::FRAC_PI_2 * (goal[i] - start[i]).abs() / peak.max(1e-9)
            })
            .fold(0.0, f64::max);
        JointMove {
            start,
            goal,
            ticks: (seconds * CONTROL_HZ as f64).ceil().max(1.0) as u32,
            tick: 0,
        }
    }

    /// The joint positions for the next tick, or `None` once the goal has been commanded.
    pub fn step(&mut self) -> Option<Joints> {
        if self.tick >= self.ticks {
            return None;
        }
        self.tick += 1;
        let t = f64::from(self.tick) / f64::from(self.ticks);
        let s = (1.0 - (std::f64::consts::PI * t).cos()) / 2.0;
        Some(std::array::from_fn(|i| {
            self.start[i] + (self.goal[i] - self.start[i]) * s
        }))
    }
}

/// A target of the grasp point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// World position of the grasp point.
    pub point: [f64; 3],
    /// Total gripper pitch, rad.
    pub pitch: f64,
    /// Speed of the reference along the segment ending here, m/s.
    pub speed: f64,
}

impl Waypoint {
    /// A waypoint.
    pub fn new(point: [f64; 3], pitch: f64, speed: f64) -> Self {
        Waypoint {
            point,
            pitch,
            speed,
        }
    }
}

/// What the motion asks for this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MotionStep {
    /// Command these joint positions; still moving.
    Moving(Joints),
    /// The last waypoint is reached; hold these joint positions.
    Arrived(Joints),
    /// The reference cannot be solved, nor the waypoint it heads to.
    Unreachable,
    /// The arm did not catch up with the reference for too long.
    Stalled,
}

/// A straight-line Cartesian motion through waypoints.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmMotion {
    waypoints: VecDeque<Waypoint>,
    reference: [f64; 3],
    ref_pitch: f64,
    /// Lift planned for the end of the current segment.
    seg_lift: Option<f64>,
    lift: f64,
    last_q: Joints,
    tolerance: f64,
    lag_limit: f64,
    waiting: u32,
    /// The reference could not be solved; joints go straight to the segment's end.
    jumping: bool,
}

/// Ticks the arm may stay behind the reference before the motion is [`MotionStep::Stalled`].
const STALL_TICKS: u32 = 150;

/// Largest pitch rate of the reference, rad/s.
const PITCH_RATE: f64 = 1.0;

impl ArmMotion {
    /// Starts at the measured grasp point (world) and joint positions.
    pub fn new(grasp_point: [f64; 3], q: &Joints, waypoints: Vec<Waypoint>) -> Self {
        ArmMotion {
            waypoints: waypoints.into(),
            reference: grasp_point,
            ref_pitch: ik::gripper_pitch(q),
            seg_lift: None,
            lift: q[0],
            last_q: *q,
            tolerance: 0.012,
            lag_limit: 0.04,
            waiting: 0,
            jumping: false,
        }
    }

    /// Arrival tolerance of the measured grasp point, m.
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// Moves the last waypoint (closed-loop corrections of the final target).
    pub fn retarget_last(&mut self, point: [f64; 3]) {
        if let Some(w) = self.waypoints.back_mut() {
            w.point = point;
        }
    }

    /// The waypoints still ahead.
    pub fn remaining(&self) -> usize {
        self.waypoints.len()
    }

    /// The current reference point (world).
    pub fn reference(&self) -> [f64; 3] {
        self.reference
    }

    /// Stops where the reference is: the remaining waypoints are dropped.
    pub fn freeze(&mut self) {
        self.waypoints.clear();
        self.jumping = false;
    }

    /// One control tick. `base` is the base pose expected at the end of the tick, `q` and
    /// `grasp` the measured joints and grasp point (world).
    pub fn step(
        &mut self,
        arm: &ArmSpec,
        base: [f64; 3],
        q: &Joints,
        grasp: [f64; 3],
    ) -> MotionStep {
        let dt = 1.0 / CONTROL_HZ as f64;
        let Some(&target) = self.waypoints.front() else {
            return self.hold(arm, base);
        };
        let target_local = world_to_base(base, target.point);
        if self.seg_lift.is_none() {
            self.seg_lift = ik::solve(arm, target_local, target.pitch, None).map(|s| s[0]);
            if self.seg_lift.is_none() && self.waypoints.len() > 1 {
                // An unreachable via point is skipped.
                self.waypoints.pop_front();
                return self.step(arm, base, q, grasp);
            }
        }
        if self.jumping {
            return self.jump(arm, target, target_local, q, grasp);
        }
        if dist3(grasp, self.reference) <= self.lag_limit {
            self.advance_reference(target, dt);
        }
        let Some(s) = self.solve_reference(arm, base, dt) else {
            self.jumping = true;
            self.waiting = 0;
            let lift = self.seg_lift.unwrap_or(q[0]);
            return match ik::solve_near(arm, target_local, target.pitch, lift, q) {
                Some(s) => {
                    self.last_q = s;
                    MotionStep::Moving(s)
                }
                None => MotionStep::Unreachable,
            };
        };
        self.last_q = s;
        self.lift = s[0];
        let at_end = self.reference == target.point && self.ref_pitch == target.pitch;
        if at_end && dist3(grasp, target.point) <= self.tolerance && (q[0] - s[0]).abs() < 0.01 {
            return self.finish_segment(s);
        }
        self.waiting += 1;
        if dist3(grasp, self.reference) <= self.lag_limit && !at_end {
            self.waiting = 0;
        }
        if self.waiting > STALL_TICKS {
            return MotionStep::Stalled;
        }
        MotionStep::Moving(s)
    }

    /// No waypoint is left: hold the arm at the reference.
    fn hold(&mut self, arm: &ArmSpec, base: [f64; 3]) -> MotionStep {
        let local = world_to_base(base, self.reference);
        match ik::solve_near(arm, local, self.ref_pitch, self.lift, &self.last_q) {
            Some(s) => {
                self.last_q = s;
                MotionStep::Arrived(s)
            }
            None => MotionStep::Unreachable,
        }
    }

    /// The reference could not be solved: a joint-space move straight to the segment's end
    /// (`target`, at `target_local` in the base frame).
    fn jump(
        &mut self,
        arm: &ArmSpec,
        target: Waypoint,
        target_local: [f64; 3],
        q: &Joints,
        grasp: [f64; 3],
    ) -> MotionStep {
        // Joint-space move straight to the segment's end.
        let lift = self.seg_lift.unwrap_or(q[0]);
        let Some(s) = ik::solve_near(arm, target_local, target.pitch, lift, q) else {
            return MotionStep::Unreachable;
        };
        self.last_q = s;
        self.lift = s[0];
        if dist3(grasp, target.point) <= self.tolerance && ik::joint_distance(q, &s) < 0.02 {
            self.jumping = false;
            self.reference = target.point;
            self.ref_pitch = target.pitch;
            return self.finish_segment(s);
        }
        self.waiting += 1;
        if self.waiting > 2 * STALL_TICKS {
            return MotionStep::Stalled;
        }
        MotionStep::Moving(s)
    }

    /// Advances the reference point and pitch towards `target` by one tick at the segment's
    /// speed and the pitch rate (whichever is the smaller step), snapping onto it at the end.
    fn advance_reference(&mut self, target: Waypoint, dt: f64) {
        let left = dist3(self.reference, target.point);
        let pitch_left = (target.pitch - self.ref_pitch).abs();
        let frac_pos = if left > 1e-9 {
            (target.speed.max(0.01) * dt / left).min(1.0)
        } else {
            1.0
        };
        let frac_pitch = if pitch_left > 1e-9 {
            (PITCH_RATE * dt / pitch_left).min(1.0)
        } else {
            1.0
        };
        let frac = frac_pos.min(frac_pitch);
        for i in 0..3 {
            self.reference[i] += frac * (target.point[i] - self.reference[i]);
        }
        self.ref_pitch += frac * (target.pitch - self.ref_pitch);
        if frac >= 1.0 {
            self.reference = target.point;
            self.ref_pitch = target.pitch;
        }
    }

    /// Joints that put the grasp point at the reference, with the torso lift moving towards the
    /// segment's no faster than it can follow, nearest the last command.
    fn solve_reference(&self, arm: &ArmSpec, base: [f64; 3], dt: f64) -> Option<Joints> {
        let lift_goal = self.seg_lift.unwrap_or(self.lift);
        let lift_des = move_toward(self.lift, lift_goal, 0.9 * arm.limits[0].max_velocity * dt);
        let local = world_to_base(base, self.reference);
        let prev = self.last_q;
        ik::solve_at_lift(arm, local, self.ref_pitch, lift_des)
            .into_iter()
            .min_by(|a, b| ik::joint_distance(a, &prev).total_cmp(&ik::joint_distance(b, &prev)))
            .or_else(|| ik::solve_near(arm, local, self.ref_pitch, lift_des, &prev))
    }

    fn finish_segment(&mut self, s: Joints) -> MotionStep {
        self.waypoints.pop_front();
        self.seg_lift = None;
        self.waiting = 0;
        if self.waypoints.is_empty() {
            MotionStep::Arrived(s)
        } else {
            MotionStep::Moving(s)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use homie_plugin_api::RobotSpec;
    use homie_plugin_api::kinematics::base_to_world;

    /// Integrates position commands like the host: each joint moves at up to its speed.
    fn apply(arm: &ArmSpec, q: &mut Joints, target: &Joints) {
        let dt = 1.0 / 30.0;
        for i in 0..5 {
            q[i] = move_toward(q[i], target[i], arm.limits[i].max_velocity * dt);
        }
        arm.clamp(q);
    }

    #[test]
    fn a_joint_move_arrives_together_without_jerks() {
        let arm = RobotSpec::default().arm;
        let (start, goal) = ([0.1, 0.5, 0.2, -1.0, 0.3], arm.rest);
        let mut motion = JointMove::new(&arm, start, goal, 0.4);
        let dt = 1.0 / CONTROL_HZ as f64;
        let mut q = start;
        let mut last_v = [0.0; 5];
        let mut ticks = 0;
        while let Some(next) = motion.step() {
            ticks += 1;
            for i in 0..5 {
                let v = (next[i] - q[i]) / dt;
                assert!(
                    v.abs() <= 0.4 * arm.limits[i].max_velocity + 1e-9,
                    "joint {i}: {v}"
                );
                // Smooth: no step in speed bigger than the profile's peak acceleration allows.
                assert!(
                    (v - last_v[i]).abs() <= 0.05 * arm.limits[i].max_velocity,
                    "joint {i}"
                );
                last_v[i] = v;
            }
            q = next;
        }
        assert_eq!(q, goal);
        // The joint that needs longest sets the duration (π/2 · distance / peak speed).
        let longest = (0..5)
            .map(|i| (goal[i] - start[i]).abs() / (0.4 * arm.limits[i].max_velocity))
            .fold(0.0, f64::max);
        let expected = (std::f64::consts::FRAC_PI_2 * longest * CONTROL_HZ as f64).ceil();
        assert_eq!(f64::from(ticks), expected);
        assert_eq!(JointMove::new(&arm, goal, goal, 0.4).step(), Some(goal));
    }

    #[test]
    fn moves_in_straight_lines_through_waypoints() {
        let robot = RobotSpec::default();
        let arm = &robot.arm;
        let base = [1.0, 2.0, 0.5];
        let mut q = arm.rest;
        let start = base_to_world(base, arm.forward(&q));
        let a = base_to_world(base, [0.45, 0.1, 1.05]);
        let b = base_to_world(base, [0.75, 0.1, 1.05]);
        let c = base_to_world(base, [0.75, 0.1, 0.9]);
        let mut m = ArmMotion::new(
            start,
            &q,
            vec![
                Waypoint::new(
                    [start[0], start[1], 1.05],
                    -std::f64::consts::FRAC_PI_2,
                    0.3,
                ),
                Waypoint::new(a, -std::f64::consts::FRAC_PI_2, 0.3),
                Waypoint::new(b, -std::f64::consts::FRAC_PI_2, 0.3),
                Waypoint::new(c, -std::f64::consts::FRAC_PI_2, 0.1),
            ],
        );
        let mut max_off_line: f64 = 0.0;
        let mut arrived = false;
        for tick in 0..600 {
            let grasp = base_to_world(base, arm.forward(&q));
            match m.step(arm, base, &q, grasp) {
                MotionStep::Moving(t) => apply(arm, &mut q, &t),
                MotionStep::Arrived(_) => {
                    arrived = true;
                    break;
                }
                other => panic!("tick {tick}: {other:?}"),
            }
            let g = base_to_world(base, arm.forward(&q));
            // While between b and c the grasp point stays on the vertical line above c.
            if m.remaining() == 1 {
                max_off_line = max_off_line.max((g[0] - c[0]).hypot(g[1] - c[1]));
            }
        }
        assert!(arrived);
        let g = base_to_world(base, arm.forward(&q));
        assert!(dist3(g, c) <= 0.012, "{g:?} vs {c:?}");
        assert!(max_off_line < 0.02, "{max_off_line}");
        assert!((ik::gripper_pitch(&q) + std::f64::consts::FRAC_PI_2).abs() < 0.02);
    }

    #[test]
    fn unreachable_waypoint_is_reported() {
        let robot = RobotSpec::default();
        let arm = &robot.arm;
        let q = arm.rest;
        let base = [0.0, 0.0, 0.0];
        let start = base_to_world(base, arm.forward(&q));
        let mut m = ArmMotion::new(start, &q, vec![Waypoint::new([3.0, 0.0, 0.9], 0.0, 0.3)]);
        let mut saw = false;
        let mut qq = q;
        for _ in 0..300 {
            let grasp = base_to_world(base, arm.forward(&qq));
            match m.step(arm, base, &qq, grasp) {
                MotionStep::Unreachable => {
                    saw = true;
                    break;
                }
                MotionStep::Moving(t) => apply(arm, &mut qq, &t),
                other => panic!("{other:?}"),
            }
        }
        assert!(saw);
    }
}
