//! Small geometric helpers shared by the skills: angles, planar vectors, oriented boxes and
//! rotations about an axis (through `nalgebra`).

use nalgebra::{Point3, Rotation3, Unit, Vector3};

/// Wraps an angle into `(-π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::PI;
    if !a.is_finite() {
        return a;
    }
    let mut r = a.rem_euclid(2.0 * PI);
    if r > PI {
        r -= 2.0 * PI;
    }
    r
}

/// Moves `current` towards `target` by at most `max_step` (a non-negative amount).
pub fn move_toward(current: f64, target: f64, max_step: f64) -> f64 {
    let d = target - current;
    if d.abs() <= max_step {
        target
    } else {
        current + max_step.copysign(d)
    }
}

/// Euclidean distance between two planar points.
pub fn dist2(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Euclidean distance between two points in space.
pub fn dist3(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The horizontal part `[x, y]` of a point.
pub fn xy(p: [f64; 3]) -> [f64; 2] {
    [p[0], p[1]]
}

/// Whether every component is finite.
pub fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// Bearing of world point `p` seen from a planar pose `[x, y, yaw]`, relative to its heading,
/// in `(-π, π]`.
pub fn bearing(pose: [f64; 3], p: [f64; 2]) -> f64 {
    wrap_angle((p[1] - pose[1]).atan2(p[0] - pose[0]) - pose[2])
}

/// Unit planar vector pointing at angle `a`.
pub fn unit(a: f64) -> [f64; 2] {
    [a.cos(), a.sin()]
}

/// Normalises a planar vector; `None` when it is (nearly) zero or not finite.
pub fn normalize2(v: [f64; 2]) -> Option<[f64; 2]> {
    let n = v[0].hypot(v[1]);
    (n.is_finite() && n > 1e-9).then(|| [v[0] / n, v[1] / n])
}

/// Expresses world point `p` in the frame of a planar box (centre `center`, rotation `yaw`).
pub fn to_box_frame(center: [f64; 2], yaw: f64, p: [f64; 2]) -> [f64; 2] {
    let (s, c) = yaw.sin_cos();
    let (dx, dy) = (p[0] - center[0], p[1] - center[1]);
    [c * dx + s * dy, -s * dx + c * dy]
}

/// Maps a point in the frame of a planar box back into the world.
pub fn from_box_frame(center: [f64; 2], yaw: f64, p: [f64; 2]) -> [f64; 2] {
    let (s, c) = yaw.sin_cos();
    [
        center[0] + c * p[0] - s * p[1],
        center[1] + s * p[0] + c * p[1],
    ]
}

/// Distance from planar point `p` to an oriented rectangle (0 inside).
pub fn box_distance(p: [f64; 2], center: [f64; 2], yaw: f64, half: [f64; 2]) -> f64 {
    let l = to_box_frame(center, yaw, p);
    let dx = (l[0].abs() - half[0]).max(0.0);
    let dy = (l[1].abs() - half[1]).max(0.0);
    dx.hypot(dy)
}

/// Half-width of an oriented rectangle along the (unit) direction `dir`: its support distance.
pub fn box_support(yaw: f64, half: [f64; 2], dir: [f64; 2]) -> f64 {
    let (s, c) = yaw.sin_cos();
    let ax = [c, s];
    let ay = [-s, c];
    (dir[0] * ax[0] + dir[1] * ax[1]).abs() * half[0]
        + (dir[0] * ay[0] + dir[1] * ay[1]).abs() * half[1]
}

/// Rotates point `p` about the line through `anchor` with direction `axis` by `angle`
/// (right-handed). Returns `p` unchanged when the axis is degenerate.
pub fn rotate_about(p: [f64; 3], anchor: [f64; 3], axis: [f64; 3], angle: f64) -> [f64; 3] {
    let axis = Vector3::new(axis[0], axis[1], axis[2]);
    if axis.norm().is_nan() || axis.norm() <= 1e-9 {
        return p;
    }
    let rot = Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle);
    let a = Point3::new(anchor[0], anchor[1], anchor[2]);
    let q = a + rot * (Point3::new(p[0], p[1], p[2]) - a);
    [q.x, q.y, q.z]
}

/// The orientation of the last arm link (yaw about z, then pitch) as a rotation matrix; the
/// frame's x axis points along the link, its y axis is horizontal.
pub fn link_rotation(yaw: f64, pitch: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), -pitch)
}

/// Component of `v` perpendicular to the unit vector `axis`.
pub fn perpendicular(v: [f64; 3], axis: [f64; 3]) -> [f64; 3] {
    let d = v[0] * axis[0] + v[1] * axis[1] + v[2] * axis[2];
    [v[0] - d * axis[0], v[1] - d * axis[1], v[2] - d * axis[2]]
}

/// Cross product.
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Normalises a vector in space; `None` when it is (nearly) zero or not finite.
pub fn normalize3(v: [f64; 3]) -> Option<[f64; 3]> {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (n.is_finite() && n > 1e-9).then(|| [v[0] / n, v[1] / n, v[2] / n])
}

/// Integrates a unicycle pose `[x, y, yaw]` with velocity `[v, ω]` over `dt` (exact arc).
pub fn integrate_unicycle(pose: [f64; 3], vel: [f64; 2], dt: f64) -> [f64; 3] {
    let [v, w] = vel;
    let yaw = pose[2];
    if w.abs() < 1e-9 {
        [
            pose[0] + v * dt * yaw.cos(),
            pose[1] + v * dt * yaw.sin(),
            yaw,
        ]
    } else {
        let ny = yaw + w * dt;
        [
            pose[0] + v / w * (ny.sin() - yaw.sin()),
            pose[1] - v / w * (ny.cos() - yaw.cos()),
            wrap_angle(ny),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    #[test]
    fn wrap_angle_stays_in_range() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-FRAC_PI_2 - 2.0 * PI) + FRAC_PI_2).abs() < 1e-12);
        assert_eq!(wrap_angle(0.3), 0.3);
    }

    #[test]
    fn box_distance_is_zero_inside_and_euclidean_outside() {
        let c = [1.0, 1.0];
        assert_eq!(box_distance([1.2, 0.9], c, 0.3, [0.5, 0.5]), 0.0);
        let d = box_distance([3.0, 1.0], c, 0.0, [0.5, 0.25]);
        assert!((d - 1.5).abs() < 1e-12);
        let d = box_distance([2.0, 2.0], c, 0.0, [0.5, 0.5]);
        assert!((d - 0.5f64.hypot(0.5)).abs() < 1e-12);
        // Rotated by 90°: the long side is now along y.
        let d = box_distance([1.0, 2.5], c, FRAC_PI_2, [1.0, 0.2]);
        assert!((d - 0.5).abs() < 1e-9);
    }

    #[test]
    fn rotation_about_vertical_axis() {
        let p = rotate_about([1.0, 0.0, 0.5], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], FRAC_PI_2);
        assert!(dist3(p, [0.0, 1.0, 0.5]) < 1e-12);
    }

    #[test]
    fn link_rotation_points_along_link() {
        let r = link_rotation(0.4, -0.7);
        let x = r * Vector3::x();
        let expected = [
            (-0.7f64).cos() * 0.4f64.cos(),
            (-0.7f64).cos() * 0.4f64.sin(),
            (-0.7f64).sin(),
        ];
        assert!(dist3([x.x, x.y, x.z], expected) < 1e-12);
        let y = r * Vector3::y();
        assert!(y.z.abs() < 1e-12);
    }

    #[test]
    fn unicycle_integration_follows_arc() {
        let p = integrate_unicycle([0.0, 0.0, 0.0], [1.0, FRAC_PI_2], 1.0);
        let r = 1.0 / FRAC_PI_2;
        assert!((p[0] - r).abs() < 1e-9 && (p[1] - r).abs() < 1e-9);
        assert!((p[2] - FRAC_PI_2).abs() < 1e-12);
    }
}
