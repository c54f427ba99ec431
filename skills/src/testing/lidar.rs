//! The planar lidar: beams over 360° from the base centre, cast against the world grid (grid
//! traversal) and the door panels.

use super::Sim;
use homie_plugin_api::Lidar;

impl Sim {
    /// A planar scan from the base centre.
    pub fn lidar(&self) -> Lidar {
        let n = self.lidar_beams.max(1);
        let inc = 2.0 * std::f64::consts::PI / n as f64;
        let angle_min = -std::f64::consts::PI;
        let panels: Vec<([f64; 2], [f64; 2])> = self
            .joints
            .iter()
            .filter_map(|j| j.panel_at(j.position))
            .collect();
        let ranges = (0..n)
            .map(|i| {
                let a = self.base[2] + angle_min + i as f64 * inc;
                let d = [a.cos(), a.sin()];
                let mut r = self.ray_grid([self.base[0], self.base[1]], d);
                for &(p, q) in &panels {
                    if let Some(t) = ray_segment([self.base[0], self.base[1]], d, p, q) {
                        r = r.min(t);
                    }
                }
                r.min(self.lidar_range)
            })
            .collect();
        Lidar {
            angle_min,
            angle_increment: inc,
            max_range: self.lidar_range,
            ranges,
        }
    }

    /// Distance along a ray to the first occupied world cell (grid traversal).
    fn ray_grid(&self, o: [f64; 2], d: [f64; 2]) -> f64 {
        let g = &self.world;
        let res = g.resolution;
        let (mut cx, mut cy) = g.cell_of(o);
        if g.is_occupied(cx, cy) {
            return 0.0;
        }
        let step_x = if d[0] > 0.0 { 1 } else { -1 };
        let step_y = if d[1] > 0.0 { 1 } else { -1 };
        let next_bound = |c: i64, step: i64, origin: f64| {
            origin + (c + if step > 0 { 1 } else { 0 }) as f64 * res
        };
        let mut t_max_x = if d[0].abs() < 1e-12 {
            f64::INFINITY
        } else {
            (next_bound(cx, step_x, g.origin[0]) - o[0]) / d[0]
        };
        let mut t_max_y = if d[1].abs() < 1e-12 {
            f64::INFINITY
        } else {
            (next_bound(cy, step_y, g.origin[1]) - o[1]) / d[1]
        };
        let t_dx = if d[0].abs() < 1e-12 {
            f64::INFINITY
        } else {
            res / d[0].abs()
        };
        let t_dy = if d[1].abs() < 1e-12 {
            f64::INFINITY
        } else {
            res / d[1].abs()
        };
        loop {
            let t;
            if t_max_x < t_max_y {
                t = t_max_x;
                t_max_x += t_dx;
                cx += step_x;
            } else {
                t = t_max_y;
                t_max_y += t_dy;
                cy += step_y;
            }
            if t > self.lidar_range {
                return self.lidar_range;
            }
            if g.is_occupied(cx, cy) {
                return t;
            }
        }
    }
}

fn ray_segment(o: [f64; 2], d: [f64; 2], a: [f64; 2], b: [f64; 2]) -> Option<f64> {
    let e = [b[0] - a[0], b[1] - a[1]];
    let den = d[0] * e[1] - d[1] * e[0];
    if den.abs() < 1e-12 {
        return None;
    }
    let w = [a[0] - o[0], a[1] - o[1]];
    let t = (w[0] * e[1] - w[1] * e[0]) / den;
    let u = (w[0] * d[1] - w[1] * d[0]) / den;
    (t >= 0.0 && (0.0..=1.0).contains(&u)).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use homie_plugin_api::RobotSpec;

    #[test]
    fn lidar_sees_walls_at_the_right_distance() {
        let sim = Sim::new(RobotSpec::default(), [4.0, 3.0], 0.05, [1.0, 1.5, 0.0]);
        let l = sim.lidar();
        // Beam 90 points along +x: the wall cell starts at x = 3.95.
        assert!((l.ranges[90] - 2.95).abs() < 1e-6, "{}", l.ranges[90]);
        // Beam 0 points along -x: the wall cell ends at x = 0.05.
        assert!((l.ranges[0] - 0.95).abs() < 1e-6, "{}", l.ranges[0]);
        // Beam 135 points along +y: the wall starts at y = 2.95.
        assert!((l.ranges[135] - 1.45).abs() < 1e-6, "{}", l.ranges[135]);
    }
}
