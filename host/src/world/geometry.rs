//! Small conversions between the plugin API's `f64` arrays and rapier's `f32` glam types.

use rapier3d::prelude::{Pose, Rotation, Vector};

/// `[f64; 3]` → rapier vector.
pub fn vec3(v: [f64; 3]) -> Vector {
    Vector::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

/// Rapier vector → `[f64; 3]`.
pub fn arr3(v: Vector) -> [f64; 3] {
    [f64::from(v.x), f64::from(v.y), f64::from(v.z)]
}

/// A rotation about z.
pub fn yaw_rotation(yaw: f64) -> Rotation {
    Rotation::from_rotation_z(yaw as f32)
}

/// A pose at `translation` rotated by `yaw` about z.
pub fn yaw_pose(translation: [f64; 3], yaw: f64) -> Pose {
    Pose::from_parts(vec3(translation), yaw_rotation(yaw))
}

/// The heading (rotation about z) of a rotation: the angle of its rotated x axis in the xy plane.
pub fn yaw_of(rotation: Rotation) -> f64 {
    let x = rotation * Vector::X;
    f64::from(x.y).atan2(f64::from(x.x))
}

/// Wraps an angle into (-π, π].
pub fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let wrapped = (angle + PI).rem_euclid(TAU) - PI;
    if wrapped <= -PI {
        wrapped + TAU
    } else {
        wrapped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_round_trips_through_rotations() {
        for yaw in [-3.0, -1.0, 0.0, 0.5, 3.1] {
            assert!((yaw_of(yaw_rotation(yaw)) - yaw).abs() < 1e-6, "{yaw}");
        }
    }

    #[test]
    fn angles_wrap_into_half_open_interval() {
        use std::f64::consts::PI;
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-12);
        assert!((wrap_angle(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-12);
    }
}
