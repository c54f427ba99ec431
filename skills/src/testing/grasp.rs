//! The magic grasp: on Close, an object whose box is within the grasp radius of the grasp point
//! is held rigidly in a frame that turns with the gripper's yaw (or also with its pitch when
//! [`Sim::held_pitches`] is set); else a handle within the radius is grasped and its joint
//! follows the projection of the grasp point onto its path with a first-order lag, the hold
//! lost beyond the radius. On Open, a released object drops onto the highest surface below it.

use super::base::seg_point_distance;
use super::{DT, Sim};
use crate::geom::{self, dist3, move_toward, wrap_angle};
use homie_plugin_api::{GripperCommand, SkillCommand};
use nalgebra::Vector3;

impl Sim {
    /// Puts object `id` into the gripper as a top-down pick would have left it (its top just
    /// below the grasp point), with the arm wherever it is.
    pub fn hold(&mut self, id: u32) {
        let (yaw, _) = self.gripper_yaw_pitch();
        let rot = self.held_frame();
        if let Some(o) = self.objects.iter_mut().find(|o| o.id == id) {
            let off = Vector3::new(0.0, 0.0, -(o.half_extents[2] + 0.02));
            o.held = Some((rot.inverse() * off, wrap_angle(o.yaw - yaw)));
            o.on = None;
            self.gripper.holding = Some(id);
            self.gripper.closed = true;
        }
        self.update_held();
    }

    /// Applies the command's gripper action at grasp point `g`: closing grasps what is within
    /// reach, opening lets go.
    pub(super) fn step_gripper(&mut self, cmd: &SkillCommand, g: [f64; 3]) {
        match cmd.gripper {
            GripperCommand::Keep => {}
            GripperCommand::Close => {
                self.gripper.closed = true;
                if self.gripper.holding.is_none() && self.gripper.handle.is_none() {
                    self.try_grasp(g);
                }
            }
            GripperCommand::Open => {
                self.gripper.closed = false;
                self.gripper.handle = None;
                if let Some(id) = self.gripper.holding.take() {
                    self.release(id);
                }
            }
        }
    }

    /// Moves a grasped handle's joint towards grasp point `g`; the hold is lost when the handle
    /// ends up beyond the grasp radius.
    pub(super) fn follow_handle(&mut self, g: [f64; 3]) {
        if let Some(id) = self.gripper.handle
            && let Some(k) = self.joints.iter().position(|j| j.id == id)
        {
            let j = &self.joints[k];
            // Like a stiff spring with damping (stiffness / damping = 10 / s): the joint
            // closes part of the gap to the grasp point's projection every tick.
            let want = j.project(g);
            let gain = 1.0 - (-10.0 * DT).exp();
            let next = move_toward(
                j.position,
                j.position + gain * (want - j.position),
                j.max_rate * DT,
            );
            let blocked = j.panel_at(next).is_some_and(|(a, b)| {
                seg_point_distance([self.base[0], self.base[1]], a, b) < self.robot.base_radius
            });
            if !blocked {
                self.move_joint(k, next);
            }
            if dist3(self.joints[k].handle(), g) > self.robot.grasp_radius {
                self.gripper.handle = None;
                self.lost_holds += 1;
            }
        }
    }

    fn try_grasp(&mut self, g: [f64; 3]) {
        let radius = self.robot.grasp_radius;
        let mut best: Option<(f64, usize)> = None;
        for (i, o) in self.objects.iter().enumerate() {
            let l = geom::to_box_frame([o.center[0], o.center[1]], o.yaw, [g[0], g[1]]);
            let dx = (l[0].abs() - o.half_extents[0]).max(0.0);
            let dy = (l[1].abs() - o.half_extents[1]).max(0.0);
            let dz = ((g[2] - o.center[2]).abs() - o.half_extents[2]).max(0.0);
            let d = (dx * dx + dy * dy + dz * dz).sqrt();
            if d <= radius && best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, i));
            }
        }
        if let Some((_, i)) = best {
            let (yaw, _) = self.gripper_yaw_pitch();
            let rot = self.held_frame();
            let o = &mut self.objects[i];
            let off = rot.inverse()
                * Vector3::new(o.center[0] - g[0], o.center[1] - g[1], o.center[2] - g[2]);
            o.held = Some((off, wrap_angle(o.yaw - yaw)));
            o.on = None;
            self.gripper.holding = Some(o.id);
            return;
        }
        let handle = self
            .joints
            .iter()
            .map(|j| (dist3(j.handle(), g), j.id))
            .filter(|(d, _)| *d <= radius)
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((_, id)) = handle {
            self.gripper.handle = Some(id);
        }
    }

    fn release(&mut self, id: u32) {
        let surfaces: Vec<(usize, [f64; 3])> = (0..self.surfaces.len())
            .map(|i| (i, self.surface_center(i)))
            .collect();
        let Some(o) = self.objects.iter_mut().find(|o| o.id == id) else {
            return;
        };
        o.held = None;
        let bottom = o.center[2] - o.half_extents[2];
        let below = surfaces
            .iter()
            .filter(|(i, c)| {
                let s = &self.surfaces[*i];
                let l = geom::to_box_frame([c[0], c[1]], s.yaw, [o.center[0], o.center[1]]);
                l[0].abs() <= s.half_size[0]
                    && l[1].abs() <= s.half_size[1]
                    && c[2] <= bottom + 0.02
            })
            .max_by(|a, b| a.1[2].total_cmp(&b.1[2]));
        let (on, z) = match below {
            Some(&(i, c)) => (Some(i), c[2]),
            None => (None, 0.0),
        };
        o.last_drop = Some(bottom - z);
        o.center[2] = z + o.half_extents[2];
        o.on = on;
        o.rest_bottom = z;
    }
}

#[cfg(test)]
mod tests {
    use super::super::SimObject;
    use super::*;
    use homie_plugin_api::{ArmCommand, RobotSpec};

    #[test]
    fn magic_grasp_holds_and_release_drops_onto_the_surface() {
        let mut sim = Sim::new(RobotSpec::default(), [4.0, 3.0], 0.05, [1.0, 1.5, 0.0]);
        sim.add_furniture(10, "table", [2.0, 1.5, 0.375], 0.0, [0.4, 0.6, 0.375], true);
        let top = sim.surfaces.len() - 1;
        let g = sim.grasp_point();
        // An object right at the grasp point's height, 0.1 m from it: within the radius.
        sim.objects.push(SimObject {
            id: 1,
            name: "can".into(),
            center: [g[0] + 0.13, g[1], g[2]],
            half_extents: [0.03, 0.03, 0.06],
            yaw: 0.0,
            on: None,
            rest_bottom: 0.0,
            last_drop: None,
            held: None,
        });
        sim.apply(&SkillCommand {
            gripper: GripperCommand::Close,
            ..SkillCommand::idle()
        });
        assert_eq!(sim.gripper.holding, Some(1));
        for _ in 0..60 {
            sim.apply(&SkillCommand {
                arm: ArmCommand::Position([0.4, 0.0, 0.0, 0.0, 0.0]),
                ..SkillCommand::idle()
            });
        }
        let g2 = sim.grasp_point();
        assert!(geom::dist3(g2, g) > 0.3, "the arm moved");
        let o = sim.object(1).expect("object").clone();
        assert!(
            (geom::dist3(o.center, g2) - 0.13).abs() < 1e-9,
            "held rigidly"
        );
        // The offset keeps its direction while the gripper pitches (yaw unchanged).
        assert!(
            geom::dist3(o.center, [g2[0] + 0.13, g2[1], g2[2]]) < 1e-9,
            "{:?}",
            o.center
        );
        // With pitching holds it turns up with the gripper's pitch, from rest to horizontal.
        let mut pitched = sim.clone();
        pitched.held_pitches = true;
        pitched.arm = pitched.robot.arm.rest;
        pitched.objects[0].held = None;
        pitched.gripper.holding = None;
        pitched.objects[0].center = [g[0] + 0.13, g[1], g[2]];
        pitched.apply(&SkillCommand {
            gripper: GripperCommand::Close,
            ..SkillCommand::idle()
        });
        for _ in 0..60 {
            pitched.apply(&SkillCommand {
                arm: ArmCommand::Position([0.4, 0.0, 0.0, 0.0, 0.0]),
                ..SkillCommand::idle()
            });
        }
        let rest = RobotSpec::default().arm.rest;
        let up = -(rest[2] + rest[3] + rest[4]);
        let p = pitched.object(1).expect("object").center;
        assert!((p[2] - (1.12 + 0.13 * up.sin())).abs() < 1e-9, "{p:?}");
        // Release over the table: it drops onto the top.
        sim.base = [1.0, 1.5, 0.0];
        sim.objects[0].held = None;
        sim.objects[0].center = [2.0, 1.5, 1.0];
        sim.gripper.holding = Some(1);
        sim.apply(&SkillCommand {
            gripper: GripperCommand::Open,
            ..SkillCommand::idle()
        });
        let o = sim.object(1).expect("object");
        assert_eq!(o.on, Some(top));
        assert!((o.center[2] - 0.81).abs() < 1e-9);
        assert!((o.last_drop.unwrap_or(0.0) - 0.19).abs() < 1e-9);
        assert!(sim.put_success(1, 10));
    }

    #[test]
    fn handle_drags_the_door_along_its_arc() {
        let mut sim = Sim::new(
            RobotSpec::default(),
            [5.0, 5.0],
            0.05,
            [2.0, 1.0, std::f64::consts::FRAC_PI_2],
        );
        sim.add_fridge(20, "fridge", [2.5, 3.5], &[0.85], 0.35, 1.0);
        let j = sim.joint(20).expect("door").clone();
        let h = j.handle();
        // Pretend the grasp point is at the handle by grasping it directly.
        sim.gripper.handle = Some(20);
        sim.gripper.closed = true;
        let rotated = geom::rotate_about(h, j.anchor, j.axis, 0.3);
        let pos = sim.joints[0].project(rotated);
        assert!((pos - 0.3).abs() < 1e-9);
        let closing = geom::rotate_about(h, j.anchor, j.axis, -0.2);
        assert_eq!(
            sim.joints[0].project(closing),
            0.0,
            "clamped at the lower limit"
        );
    }
}
