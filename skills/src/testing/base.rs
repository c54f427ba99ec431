//! The base: unicycle integration at the control rate in sub-steps, each rejected when it would
//! bring the base circle into an occupied world cell or a door panel (rotation alone still
//! allowed).

use super::{DT, SUBSTEPS, Sim};
use crate::geom::{self, wrap_angle};
use homie_plugin_api::SkillCommand;

pub(super) fn seg_point_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    geom::dist2(p, crate::follow::closest_on_segment(p, a, b))
}

impl Sim {
    /// Moves the base by one tick of the command's velocity (clamped to the robot's limits) and
    /// records the velocity achieved.
    pub(super) fn step_base(&mut self, cmd: &SkillCommand) {
        let v = if cmd.base[0].is_finite() {
            cmd.base[0].clamp(
                -self.robot.max_linear_velocity,
                self.robot.max_linear_velocity,
            )
        } else {
            0.0
        };
        let w = if cmd.base[1].is_finite() {
            cmd.base[1].clamp(
                -self.robot.max_angular_velocity,
                self.robot.max_angular_velocity,
            )
        } else {
            0.0
        };
        let start = self.base;
        let h = DT / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            let next = geom::integrate_unicycle(self.base, [v, w], h);
            if !self.base_collides(next) {
                self.base = next;
            } else {
                self.base_collisions += 1;
                let turn = [self.base[0], self.base[1], next[2]];
                if !self.base_collides(turn) {
                    self.base = turn;
                }
            }
        }
        let moved = geom::dist2([start[0], start[1]], [self.base[0], self.base[1]]);
        let dir = if v < 0.0 { -1.0 } else { 1.0 };
        self.base_velocity = [dir * moved / DT, wrap_angle(self.base[2] - start[2]) / DT];
    }

    /// Whether the base circle at `pose` overlaps an occupied world cell or a door panel.
    pub fn base_collides(&self, pose: [f64; 3]) -> bool {
        let r = self.robot.base_radius;
        let g = &self.world;
        let (x0, y0) = g.cell_of([pose[0] - r, pose[1] - r]);
        let (x1, y1) = g.cell_of([pose[0] + r, pose[1] + r]);
        for y in y0..=y1 {
            for x in x0..=x1 {
                if g.is_occupied(x, y) {
                    let c = g.center_of(x, y);
                    let h = g.resolution / 2.0;
                    let dx = ((pose[0] - c[0]).abs() - h).max(0.0);
                    let dy = ((pose[1] - c[1]).abs() - h).max(0.0);
                    if dx.hypot(dy) < r {
                        return true;
                    }
                }
            }
        }
        self.joints.iter().any(|j| {
            j.panel_at(j.position)
                .is_some_and(|(a, b)| seg_point_distance([pose[0], pose[1]], a, b) < r)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use homie_plugin_api::RobotSpec;

    #[test]
    fn base_stops_at_walls() {
        let mut sim = Sim::new(RobotSpec::default(), [4.0, 3.0], 0.05, [3.0, 1.5, 0.0]);
        let cmd = SkillCommand {
            base: [1.0, 0.0],
            ..SkillCommand::idle()
        };
        for _ in 0..60 {
            sim.apply(&cmd);
        }
        assert!(
            sim.base[0] <= 3.95 - 0.3 + 1e-9 && sim.base[0] > 3.5,
            "{:?}",
            sim.base
        );
        assert!(sim.base_collisions > 0);
    }
}
