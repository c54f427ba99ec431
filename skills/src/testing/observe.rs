//! What the host would tell a skill: target descriptions and states, the map with the door
//! panels as they are, requests and observations.

use super::Sim;
use super::SimObject;
use crate::geom;
use homie_plugin_api::{
    Action, JointInfo, JointKind, OccupancyGrid, SkillObservation, SkillRequest, Surface,
    TargetInfo, TargetKind, TargetState,
};

impl Sim {
    /// The object with this id.
    pub fn object(&self, id: u32) -> Option<&SimObject> {
        self.objects.iter().find(|o| o.id == id)
    }

    /// The map as the host would send it now: static scene plus door panels in their current
    /// state.
    pub fn map_now(&self) -> OccupancyGrid {
        let mut map = self.map.clone();
        for j in &self.joints {
            if let Some((a, b)) = j.panel_at(j.position) {
                let c = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
                let yaw = (b[1] - a[1]).atan2(b[0] - a[0]);
                let half = [geom::dist2(a, b) / 2.0, 0.02];
                Self::raster(&mut map, c, yaw, half);
            }
        }
        map
    }

    fn surface_info(&self, i: usize) -> Surface {
        let s = &self.surfaces[i];
        let occupied = self
            .objects
            .iter()
            .filter(|o| o.held.is_none() && o.on == Some(i))
            .map(|o| {
                [
                    o.center[0],
                    o.center[1],
                    o.half_extents[0].hypot(o.half_extents[1]),
                ]
            })
            .collect();
        Surface {
            center: self.surface_center(i),
            yaw: s.yaw,
            half_size: s.half_size,
            inside: s.inside,
            closed: s.inside
                && self
                    .joints
                    .iter()
                    .find(|j| j.id == s.owner || Some(j.id) == s.moves_with)
                    .is_some_and(|j| j.position < j.open_threshold),
            on_link: s.moves_with.is_some(),
            clearance: s.clearance,
            occupied,
        }
    }

    /// What the host would tell a skill about entity `id`.
    pub fn target_info(&self, id: u32) -> Option<TargetInfo> {
        if let Some(o) = self.object(id) {
            return Some(TargetInfo {
                id,
                name: o.name.clone(),
                kind: TargetKind::Object,
                position: o.center,
                yaw: o.yaw,
                half_extents: o.half_extents,
                joint: None,
                surfaces: vec![],
                support: o
                    .on
                    .filter(|_| o.held.is_none())
                    .map(|s| self.surface_info(s)),
                viewpoints: Vec::new(),
            });
        }
        let surfaces: Vec<Surface> = (0..self.surfaces.len())
            .filter(|&i| self.surfaces[i].owner == id)
            .map(|i| self.surface_info(i))
            .collect();
        if let Some(j) = self.joint(id) {
            let joint = JointInfo {
                kind: j.kind,
                anchor: j.anchor,
                axis: j.axis,
                position: j.position,
                lower: j.lower,
                upper: j.upper,
                open_threshold: j.open_threshold,
                closed_threshold: j.closed_threshold,
                handle: j.handle(),
                front: None,
            };
            let joint = JointInfo {
                front: crate::approach::closed_front(&joint),
                ..joint
            };
            // A drawer's box moves with it.
            let position = match j.kind {
                JointKind::Prismatic => j.moved(j.box_center),
                JointKind::Revolute => j.box_center,
            };
            return Some(TargetInfo {
                id,
                name: j.name.clone(),
                kind: TargetKind::Furniture,
                position,
                yaw: j.box_yaw,
                half_extents: j.half_extents,
                joint: Some(joint),
                surfaces,
                support: None,
                viewpoints: Vec::new(),
            });
        }
        let s = self.statics.iter().find(|s| s.id == id)?;
        Some(TargetInfo {
            id,
            name: s.name.clone(),
            kind: s.kind,
            position: s.center,
            yaw: s.yaw,
            half_extents: s.half_extents,
            joint: None,
            surfaces,
            support: None,
            viewpoints: Vec::new(),
        })
    }

    /// A request for `action` on `target` (and `place` for Put).
    pub fn request(
        &self,
        action: Action,
        target: u32,
        place: Option<u32>,
        budget_ticks: u32,
    ) -> Option<SkillRequest> {
        Some(SkillRequest {
            action,
            target: self.target_info(target)?,
            place: match place {
                Some(p) => Some(self.target_info(p)?),
                None => None,
            },
            robot: self.robot.clone(),
            map: self.map_now(),
            budget_ticks,
            attempt: 1,
            seed: 7,
            grasp: homie_plugin_api::GraspModel::Magic,
            observation: Default::default(),
            camera: None,
        })
    }

    fn state_of(&self, id: u32) -> TargetState {
        if let Some(o) = self.object(id) {
            return TargetState {
                position: o.center,
                yaw: o.yaw,
                joint_position: None,
                handle: None,
            };
        }
        if let Some(j) = self.joint(id) {
            let position = match j.kind {
                JointKind::Prismatic => j.moved(j.box_center),
                JointKind::Revolute => j.box_center,
            };
            return TargetState {
                position,
                yaw: j.box_yaw,
                joint_position: Some(j.position),
                handle: Some(j.handle()),
            };
        }
        let s = self.statics.iter().find(|s| s.id == id);
        TargetState {
            position: s.map_or([0.0; 3], |s| s.center),
            yaw: s.map_or(0.0, |s| s.yaw),
            joint_position: None,
            handle: None,
        }
    }

    /// The observation for a skill acting on `target` (and `place`).
    pub fn observe(&self, target: u32, place: Option<u32>) -> SkillObservation {
        SkillObservation {
            tick: self.tick,
            base: self.base,
            base_velocity: self.base_velocity,
            arm: self.arm,
            grasp_point: self.grasp_point(),
            gripper: self.gripper,
            target: self.state_of(target),
            place: place.map(|p| self.state_of(p)),
            lidar: self.lidar(),
            camera: None,
            detection: None,
        }
    }
}
