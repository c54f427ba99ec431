//! Doors and drawers: points attached to the moving part, the handle, the door panel, the
//! projection of a point onto the joint's path, and moving a joint (with what rests in a
//! drawer).

use super::{Sim, SimJoint};
use crate::geom;
use homie_plugin_api::JointKind;

impl SimJoint {
    /// A point rigidly attached to the moving part, at the current position, given where it is
    /// at position 0.
    pub fn moved(&self, p_zero: [f64; 3]) -> [f64; 3] {
        match self.kind {
            JointKind::Revolute => {
                geom::rotate_about(p_zero, self.anchor, self.axis, self.position)
            }
            JointKind::Prismatic => [
                p_zero[0] + self.axis[0] * self.position,
                p_zero[1] + self.axis[1] * self.position,
                p_zero[2] + self.axis[2] * self.position,
            ],
        }
    }

    /// Current handle position.
    pub fn handle(&self) -> [f64; 3] {
        self.moved(self.handle_zero)
    }

    /// Door panel segment at position `pos`.
    pub(super) fn panel_at(&self, pos: f64) -> Option<([f64; 2], [f64; 2])> {
        let e = self.panel_edge_zero?;
        let p = geom::rotate_about([e[0], e[1], self.anchor[2]], self.anchor, self.axis, pos);
        Some(([self.anchor[0], self.anchor[1]], [p[0], p[1]]))
    }

    /// Joint position that brings the handle closest to `p`, clamped into the limits.
    pub(super) fn project(&self, p: [f64; 3]) -> f64 {
        let pos = match self.kind {
            JointKind::Revolute => {
                let r0 = geom::perpendicular(sub(self.handle_zero, self.anchor), self.axis);
                let r = geom::perpendicular(sub(p, self.anchor), self.axis);
                let c = geom::cross(r0, r);
                let s = c[0] * self.axis[0] + c[1] * self.axis[1] + c[2] * self.axis[2];
                s.atan2(dot(r0, r))
            }
            JointKind::Prismatic => dot(sub(p, self.handle_zero), self.axis),
        };
        pos.clamp(self.lower, self.upper)
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Sim {
    /// Current centre of a surface.
    pub fn surface_center(&self, i: usize) -> [f64; 3] {
        let s = &self.surfaces[i];
        match s
            .moves_with
            .and_then(|id| self.joints.iter().find(|j| j.id == id))
        {
            Some(j) => j.moved(s.center),
            None => s.center,
        }
    }

    /// The joint with this id.
    pub fn joint(&self, id: u32) -> Option<&SimJoint> {
        self.joints.iter().find(|j| j.id == id)
    }

    /// Sets a joint's position (e.g. a door already open), moving what rests in a drawer.
    pub fn set_joint(&mut self, id: u32, position: f64) {
        let Some(k) = self.joints.iter().position(|j| j.id == id) else {
            return;
        };
        self.move_joint(k, position);
    }

    /// Sets joint `k` (an index) to `position`, clamped into its limits; objects resting in a
    /// drawer slide with it.
    pub(super) fn move_joint(&mut self, k: usize, position: f64) {
        let old = self.joints[k].position;
        let new = position.clamp(self.joints[k].lower, self.joints[k].upper);
        self.joints[k].position = new;
        if self.joints[k].kind == JointKind::Prismatic {
            let id = self.joints[k].id;
            let axis = self.joints[k].axis;
            let d = new - old;
            for o in &mut self.objects {
                if o.held.is_none()
                    && o.on
                        .is_some_and(|s| self.surfaces[s].moves_with == Some(id))
                {
                    for (c, a) in o.center.iter_mut().zip(axis) {
                        *c += a * d;
                    }
                }
            }
        }
    }
}
