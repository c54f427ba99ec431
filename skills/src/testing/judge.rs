//! The host's success checks for Go to, Pick and Put, judged on the simulator's state.

use super::Sim;
use crate::geom;
use homie_plugin_api::TargetKind;

impl Sim {
    /// The host's Go-to check: footprint distance ≤ 1 m and bearing within ±0.6 rad; for rooms,
    /// the base centre inside the rectangle.
    pub fn goto_success(&self, id: u32) -> bool {
        let Some(t) = self.target_info(id) else {
            return false;
        };
        let p = [self.base[0], self.base[1]];
        if t.kind == TargetKind::Room {
            return crate::approach::inside_rect(&t, p, 0.0);
        }
        crate::approach::footprint_distance(&t, p) <= 1.0
            && geom::bearing(self.base, [t.position[0], t.position[1]]).abs() <= 0.6
    }

    /// The host's Pick check: held and its bottom at least 0.05 m above where it rested.
    pub fn pick_success(&self, id: u32) -> bool {
        self.object(id).is_some_and(|o| {
            self.gripper.holding == Some(id)
                && o.center[2] - o.half_extents[2] >= o.rest_bottom + 0.05
        })
    }

    /// The host's Put check: released and resting on a surface of `place`.
    pub fn put_success(&self, id: u32, place: u32) -> bool {
        self.object(id).is_some_and(|o| {
            o.held.is_none()
                && o.on.is_some_and(|s| {
                    let surf = &self.surfaces[s];
                    let c = self.surface_center(s);
                    let l = geom::to_box_frame([c[0], c[1]], surf.yaw, [o.center[0], o.center[1]]);
                    surf.owner == place
                        && l[0].abs() <= surf.half_size[0]
                        && l[1].abs() <= surf.half_size[1]
                        && (o.center[2] - o.half_extents[2] - c[2]).abs() <= 0.03
                })
        })
    }
}
