//! Pure-pursuit path following for the differential base, with a lidar guard.
//!
//! Each tick the follower projects the base onto the path (never moving backwards along it),
//! looks `lookahead` metres further, and steers towards that point on a circular arc. It turns
//! in place when the heading error is large, slows down near the end, and refuses to move
//! forward while the lidar shows an obstacle closer than the base radius plus a margin in front.

use crate::geom::{dist2, wrap_angle};
use homie_plugin_api::Lidar;

/// Follower parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FollowParams {
    /// Cruise speed, m/s.
    pub max_linear: f64,
    /// Largest turning rate, rad/s.
    pub max_angular: f64,
    /// Look-ahead distance along the path, m.
    pub lookahead: f64,
    /// Distance to the end under which the path counts as reached, m.
    pub goal_tolerance: f64,
    /// Distance to the end under which the speed ramps down, m.
    pub slow_radius: f64,
    /// Heading error above which the base turns in place, rad.
    pub turn_in_place: f64,
    /// Base radius, m (for the lidar guard).
    pub base_radius: f64,
    /// Obstacle margin ahead of the base, m.
    pub stop_margin: f64,
    /// Half-width of the lidar sector counted as "ahead", rad.
    pub guard_half_angle: f64,
}

impl FollowParams {
    /// Defaults for a base of the given radius and speed limits.
    pub fn new(base_radius: f64, max_linear: f64, max_angular: f64) -> Self {
        FollowParams {
            max_linear: max_linear.min(0.7),
            max_angular: max_angular.min(1.2),
            lookahead: 0.35,
            goal_tolerance: 0.05,
            slow_radius: 0.6,
            turn_in_place: 0.7,
            base_radius,
            stop_margin: 0.05,
            guard_half_angle: 0.5,
        }
    }
}

/// One tick's output of the follower.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FollowOutput {
    /// Base command `[v, ω]`.
    pub base: [f64; 2],
    /// The end of the path is reached (the command is zero).
    pub reached: bool,
    /// Forward motion was suppressed by the lidar guard.
    pub blocked: bool,
    /// Remaining distance along the path, m.
    pub remaining: f64,
}

/// A pure-pursuit follower along a polyline.
#[derive(Debug, Clone, PartialEq)]
pub struct PurePursuit {
    path: Vec<[f64; 2]>,
    params: FollowParams,
    /// Index of the segment the base was last projected onto.
    segment: usize,
}

impl PurePursuit {
    /// A follower for `path` (at least one point).
    pub fn new(path: Vec<[f64; 2]>, params: FollowParams) -> Self {
        PurePursuit {
            path,
            params,
            segment: 0,
        }
    }

    /// The path being followed.
    pub fn path(&self) -> &[[f64; 2]] {
        &self.path
    }

    /// The command for base pose `pose` (`[x, y, yaw]`), with an optional lidar scan.
    pub fn step(&mut self, pose: [f64; 3], lidar: Option<&Lidar>) -> FollowOutput {
        let stop = FollowOutput {
            base: [0.0, 0.0],
            reached: false,
            blocked: false,
            remaining: 0.0,
        };
        let Some(&end) = self.path.last() else {
            return FollowOutput {
                reached: true,
                ..stop
            };
        };
        if !crate::geom::all_finite(&pose) {
            return stop;
        }
        let p = [pose[0], pose[1]];
        let (proj, seg) = self.project(p);
        self.segment = seg;
        let remaining = dist2(p, proj) + self.length_from(proj, seg);
        let to_end = dist2(p, end);
        let pr = self.params;
        if to_end <= pr.goal_tolerance && seg + 2 >= self.path.len() {
            return FollowOutput {
                reached: true,
                remaining: to_end,
                ..stop
            };
        }
        let target = self.lookahead_point(proj, seg, pr.lookahead);
        let alpha = wrap_angle((target[1] - p[1]).atan2(target[0] - p[0]) - pose[2]);
        let ld = dist2(p, target).max(1e-6);
        let (mut v, mut w);
        if alpha.abs() > pr.turn_in_place {
            v = 0.0;
            w = (2.0 * alpha).clamp(-pr.max_angular, pr.max_angular);
        } else {
            let ramp = (remaining / pr.slow_radius).clamp(0.0, 1.0);
            v = (pr.max_linear * ramp).max(0.08_f64.min(pr.max_linear)) * alpha.cos().max(0.0);
            v = v.min(remaining.max(0.02) * 2.0);
            w = 2.0 * v * alpha.sin() / ld;
            if w.abs() > pr.max_angular {
                v *= pr.max_angular / w.abs();
                w = w.clamp(-pr.max_angular, pr.max_angular);
            }
        }
        let mut blocked = false;
        if v > 0.0
            && lidar.is_some_and(|l| {
                min_range_in_sector(l, 0.0, pr.guard_half_angle) < pr.base_radius + pr.stop_margin
            })
        {
            v = 0.0;
            blocked = true;
        }
        FollowOutput {
            base: [v, w],
            reached: false,
            blocked,
            remaining,
        }
    }

    /// Closest point on the path at or after the current segment (searching a few segments
    /// ahead) and its segment index.
    fn project(&self, p: [f64; 2]) -> ([f64; 2], usize) {
        if self.path.len() < 2 {
            return (self.path[0], 0);
        }
        let last_seg = self.path.len() - 2;
        let mut best = (
            f64::INFINITY,
            self.path[self.segment.min(last_seg)],
            self.segment.min(last_seg),
        );
        let window = 2.0 * self.params.lookahead + 0.5;
        let first = self.segment.min(last_seg);
        for s in first..=last_seg {
            let (a, b) = (self.path[s], self.path[s + 1]);
            if s > first && dist2(p, a) > window {
                break;
            }
            let q = closest_on_segment(p, a, b);
            let d = dist2(p, q);
            if d < best.0 - 1e-12 {
                best = (d, q, s);
            }
        }
        (best.1, best.2)
    }

    fn length_from(&self, proj: [f64; 2], seg: usize) -> f64 {
        if self.path.len() < 2 {
            return 0.0;
        }
        let mut len = dist2(proj, self.path[seg + 1]);
        for s in seg + 1..self.path.len() - 1 {
            len += dist2(self.path[s], self.path[s + 1]);
        }
        len
    }

    fn lookahead_point(&self, proj: [f64; 2], seg: usize, dist: f64) -> [f64; 2] {
        if self.path.len() < 2 {
            return self.path[0];
        }
        let mut left = dist;
        let mut from = proj;
        for s in seg..self.path.len() - 1 {
            let to = self.path[s + 1];
            let d = dist2(from, to);
            if d >= left {
                let t = left / d.max(1e-12);
                return [
                    from[0] + t * (to[0] - from[0]),
                    from[1] + t * (to[1] - from[1]),
                ];
            }
            left -= d;
            from = to;
        }
        self.path[self.path.len() - 1]
    }
}

/// Closest point to `p` on segment `a`–`b`.
pub fn closest_on_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    if l2 < 1e-18 {
        return a;
    }
    let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0);
    [a[0] + t * dx, a[1] + t * dy]
}

/// The shortest valid lidar range among beams within `half_width` of `center` (both relative to
/// the base heading, rad); the scan's maximum range when none is shorter. Non-finite or
/// negative ranges are ignored.
pub fn min_range_in_sector(lidar: &Lidar, center: f64, half_width: f64) -> f64 {
    let mut best = if lidar.max_range.is_finite() {
        lidar.max_range
    } else {
        f64::INFINITY
    };
    if !(lidar.angle_min.is_finite() && lidar.angle_increment.is_finite()) {
        return best;
    }
    for (i, &r) in lidar.ranges.iter().enumerate() {
        if !r.is_finite() || r < 0.0 {
            continue;
        }
        let a = wrap_angle(lidar.angle_min + i as f64 * lidar.angle_increment - center);
        if a.abs() <= half_width && r < best {
            best = r;
        }
    }
    best
}

/// Lidar hit points in the world frame (beams shorter than `max_distance` and than the
/// scan's maximum range).
pub fn lidar_points(lidar: &Lidar, pose: [f64; 3], max_distance: f64) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    if !(lidar.angle_min.is_finite() && lidar.angle_increment.is_finite()) {
        return out;
    }
    for (i, &r) in lidar.ranges.iter().enumerate() {
        if r.is_finite() && r >= 0.0 && r < max_distance && r < lidar.max_range - 1e-6 {
            let a = pose[2] + lidar.angle_min + i as f64 * lidar.angle_increment;
            out.push([pose[0] + r * a.cos(), pose[1] + r * a.sin()]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::integrate_unicycle;

    fn empty_lidar() -> Lidar {
        Lidar {
            angle_min: -std::f64::consts::PI,
            angle_increment: std::f64::consts::PI / 90.0,
            max_range: 5.0,
            ranges: vec![5.0; 180],
        }
    }

    fn simulate(path: Vec<[f64; 2]>, start: [f64; 3], ticks: usize) -> ([f64; 3], bool, f64) {
        let params = FollowParams::new(0.3, 1.0, 1.5);
        let mut f = PurePursuit::new(path.clone(), params);
        let mut pose = start;
        let mut max_dev: f64 = 0.0;
        for _ in 0..ticks {
            let out = f.step(pose, Some(&empty_lidar()));
            if out.reached {
                return (pose, true, max_dev);
            }
            assert!(out.base[0].abs() <= params.max_linear + 1e-12);
            assert!(out.base[1].abs() <= params.max_angular + 1e-12);
            pose = integrate_unicycle(pose, out.base, 1.0 / 30.0);
            let dev = path
                .windows(2)
                .map(|w| {
                    dist2(
                        [pose[0], pose[1]],
                        closest_on_segment([pose[0], pose[1]], w[0], w[1]),
                    )
                })
                .fold(f64::INFINITY, f64::min);
            max_dev = max_dev.max(dev);
        }
        (pose, false, max_dev)
    }

    #[test]
    fn converges_on_a_straight_line_from_an_offset() {
        let (pose, reached, _) = simulate(vec![[0.0, 0.0], [3.0, 0.0]], [0.0, 0.2, 0.0], 600);
        assert!(reached);
        assert!(dist2([pose[0], pose[1]], [3.0, 0.0]) <= 0.05);
    }

    #[test]
    fn follows_an_l_shaped_path_closely() {
        let path = vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]];
        let (pose, reached, dev) = simulate(path, [0.0, 0.0, 0.0], 900);
        assert!(reached, "{pose:?}");
        assert!(dev < 0.2, "deviation {dev}");
    }

    #[test]
    fn turns_in_place_when_facing_away() {
        let mut f = PurePursuit::new(
            vec![[0.0, 0.0], [2.0, 0.0]],
            FollowParams::new(0.3, 1.0, 1.5),
        );
        let out = f.step([0.0, 0.0, std::f64::consts::PI], Some(&empty_lidar()));
        assert_eq!(out.base[0], 0.0);
        assert!(out.base[1].abs() > 0.5);
        let (_, reached, _) = simulate(vec![[0.0, 0.0], [2.0, 0.0]], [0.0, 0.0, 3.0], 600);
        assert!(reached);
    }

    #[test]
    fn slows_near_the_goal() {
        let mut f = PurePursuit::new(
            vec![[0.0, 0.0], [5.0, 0.0]],
            FollowParams::new(0.3, 1.0, 1.5),
        );
        let far = f.step([0.0, 0.0, 0.0], None).base[0];
        let mut g = PurePursuit::new(
            vec![[0.0, 0.0], [5.0, 0.0]],
            FollowParams::new(0.3, 1.0, 1.5),
        );
        let near = g.step([4.8, 0.0, 0.0], None).base[0];
        assert!(far > 0.6 && near < 0.4 && near > 0.0, "{far} {near}");
    }

    #[test]
    fn lidar_obstacle_ahead_stops_forward_motion() {
        let mut lidar = empty_lidar();
        // Beam straight ahead (index 90 is angle 0) sees something at 0.32 m.
        lidar.ranges[90] = 0.32;
        let mut f = PurePursuit::new(
            vec![[0.0, 0.0], [5.0, 0.0]],
            FollowParams::new(0.3, 1.0, 1.5),
        );
        let out = f.step([0.0, 0.0, 0.0], Some(&lidar));
        assert!(out.blocked && out.base[0] == 0.0);
        // Something behind does not matter.
        let mut lidar = empty_lidar();
        lidar.ranges[0] = 0.1;
        let out = f.step([0.0, 0.0, 0.0], Some(&lidar));
        assert!(!out.blocked && out.base[0] > 0.0);
        // Something ahead but farther than radius + margin does not matter.
        let mut lidar = empty_lidar();
        lidar.ranges[90] = 0.36;
        assert!(!f.step([0.0, 0.0, 0.0], Some(&lidar)).blocked);
    }

    #[test]
    fn sector_ranges_ignore_nan() {
        let mut lidar = empty_lidar();
        lidar.ranges[90] = f64::NAN;
        lidar.ranges[91] = 1.0;
        assert_eq!(min_range_in_sector(&lidar, 0.0, 0.1), 1.0);
        assert_eq!(min_range_in_sector(&lidar, std::f64::consts::PI, 0.1), 5.0);
        let pts = lidar_points(&lidar, [1.0, 0.0, 0.0], 2.0);
        assert_eq!(pts.len(), 1);
        assert!(
            dist2(
                pts[0],
                [
                    1.0 + (2.0f64.to_radians()).cos(),
                    (2.0f64.to_radians()).sin()
                ]
            ) < 1e-9
        );
    }
}
