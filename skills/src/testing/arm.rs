//! The arm: joints move towards position targets at their speed limits (or at clamped
//! velocities), the grasp point comes from forward kinematics, held objects follow the gripper,
//! and arm points (or a held object's centre) inside solid boxes are counted.

use super::{DT, Sim, Solid};
use crate::geom::{self, link_rotation, move_toward, wrap_angle};
use homie_plugin_api::kinematics::{ArmSpec, base_to_world};
use homie_plugin_api::{ArmCommand, SkillCommand};

impl Solid {
    fn contains(&self, p: [f64; 3], shrink: f64) -> bool {
        let l = geom::to_box_frame([self.center[0], self.center[1]], self.yaw, [p[0], p[1]]);
        l[0].abs() < self.half[0] - shrink
            && l[1].abs() < self.half[1] - shrink
            && (p[2] - self.center[2]).abs() < self.half[2] - shrink
    }
}

impl Sim {
    /// Moves the arm by one tick of the command (clamped into the joint limits); a held object
    /// follows.
    pub(super) fn step_arm(&mut self, cmd: &SkillCommand) {
        let arm: &ArmSpec = &self.robot.arm;
        match cmd.arm {
            ArmCommand::Hold => {}
            ArmCommand::Position(t) => {
                for ((q, t), l) in self.arm.iter_mut().zip(t).zip(&arm.limits) {
                    if t.is_finite() {
                        *q = move_toward(*q, t, l.max_velocity * DT);
                    }
                }
            }
            ArmCommand::Velocity(vel) => {
                for ((q, v), l) in self.arm.iter_mut().zip(vel).zip(&arm.limits) {
                    if v.is_finite() {
                        *q += v.clamp(-l.max_velocity, l.max_velocity) * DT;
                    }
                }
            }
        }
        let mut q = self.arm;
        self.robot.arm.clamp(&mut q);
        self.arm = q;
        self.update_held();
    }

    /// The grasp point in the world.
    pub fn grasp_point(&self) -> [f64; 3] {
        base_to_world(self.base, self.robot.arm.forward(&self.arm))
    }

    pub(super) fn gripper_yaw_pitch(&self) -> (f64, f64) {
        (
            self.base[2] + self.arm[1],
            self.arm[2] + self.arm[3] + self.arm[4],
        )
    }

    /// The frame held objects are fixed in: turned by the gripper's yaw, and also by its pitch
    /// when [`Sim::held_pitches`] is set.
    pub(super) fn held_frame(&self) -> nalgebra::Rotation3<f64> {
        let (yaw, pitch) = self.gripper_yaw_pitch();
        link_rotation(yaw, if self.held_pitches { pitch } else { 0.0 })
    }

    /// Resets the arm to rest instantly, as the host does after every attempt (a held object
    /// follows).
    pub fn reset_arm(&mut self) {
        self.arm = self.robot.arm.rest;
        self.update_held();
    }

    pub(super) fn update_held(&mut self) {
        let g = self.grasp_point();
        let (yaw, _) = self.gripper_yaw_pitch();
        let rot = self.held_frame();
        for o in &mut self.objects {
            if let Some((off, dyaw)) = o.held {
                let w = rot * off;
                o.center = [g[0] + w.x, g[1] + w.y, g[2] + w.z];
                o.yaw = wrap_angle(yaw + dyaw);
            }
        }
    }

    /// Counts the tick when a point of the arm (or a held object's centre) is inside a solid.
    pub(super) fn account_collisions(&mut self) {
        let arm = &self.robot.arm;
        let pts = arm.points(&self.arm);
        let chain = [pts.shoulder, pts.elbow, pts.wrist, pts.grasp];
        let mut samples = Vec::new();
        for w in chain.windows(2) {
            for k in 0..=6 {
                let t = k as f64 / 6.0;
                let p = [
                    w[0][0] + t * (w[1][0] - w[0][0]),
                    w[0][1] + t * (w[1][1] - w[0][1]),
                    w[0][2] + t * (w[1][2] - w[0][2]),
                ];
                samples.push(base_to_world(self.base, p));
            }
        }
        for o in &self.objects {
            if o.held.is_some() {
                samples.push(o.center);
            }
        }
        if let Some(p) = samples
            .iter()
            .find(|p| self.solids.iter().any(|s| s.contains(**p, 0.005)))
        {
            self.arm_collisions += 1;
            if self.first_arm_collision.is_none() {
                self.first_arm_collision = Some(*p);
            }
        }
    }
}
