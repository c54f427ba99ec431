//! The robot description every skill receives, and the arm's forward kinematics.
//!
//! The arm is Fetch-like, mounted on the base:
//! `q[0]` torso lift (prismatic, along base z), `q[1]` shoulder yaw (about base z),
//! `q[2]` shoulder pitch, `q[3]` elbow pitch, `q[4]` wrist pitch (each about the horizontal axis
//! perpendicular to the arm's vertical plane; positive pitch raises the link).
//! The gripper points along the last link.

use serde::{Deserialize, Serialize};

/// Number of arm joints.
pub const ARM_DOF: usize = 5;

/// Limits of one joint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointLimit {
    /// Lowest position (m or rad).
    pub lower: f64,
    /// Highest position (m or rad).
    pub upper: f64,
    /// Largest speed (m/s or rad/s).
    pub max_velocity: f64,
}

/// Geometry and limits of the arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmSpec {
    /// Shoulder position in the base frame with the torso fully down.
    pub shoulder: [f64; 3],
    /// Link lengths: upper arm, forearm, hand (wrist to grasp point).
    pub links: [f64; 3],
    /// Limits of each joint, in joint order.
    pub limits: [JointLimit; ARM_DOF],
    /// The rest ("tucked") pose the host returns the arm to after every attempt.
    pub rest: [f64; ARM_DOF],
}

/// The robot a skill controls.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotSpec {
    /// Radius of the (cylindrical) base, m.
    pub base_radius: f64,
    /// Height of the robot's collision cylinder (base and torso), m. Anything lower than this
    /// (a table top included) blocks the robot.
    pub base_height: f64,
    /// Largest forward/backward speed, m/s.
    pub max_linear_velocity: f64,
    /// Largest turning rate, rad/s.
    pub max_angular_velocity: f64,
    /// Head camera position in the base frame.
    pub head_camera: [f64; 3],
    /// Distance within which a closing gripper grasps an object or a handle, m.
    pub grasp_radius: f64,
    /// The arm.
    pub arm: ArmSpec,
    /// The two-finger gripper of the physical grasp (absent: the default gripper).
    #[serde(default)]
    pub gripper: GripperSpec,
}

/// The two-finger gripper of [`GraspModel::Physical`](crate::GraspModel::Physical). The fingers
/// are pads on either side of the grasp point, facing each other across the hand's lateral axis
/// (horizontal, perpendicular to the arm's vertical plane); each pad is centred on the grasp
/// point along the pointing axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GripperSpec {
    /// Largest gap between the pads, m.
    pub max_opening: f64,
    /// Length of each pad along the pointing axis, m.
    pub pad_length: f64,
    /// Height of each pad across the pointing axis, in the arm's plane, m.
    pub pad_height: f64,
    /// Largest force each finger's motor squeezes with, N.
    pub max_force: f64,
    /// Speed of each finger, m/s.
    pub speed: f64,
}

impl Default for GripperSpec {
    /// A 16 cm parallel gripper with 4 × 3 cm pads squeezing with 20 N per finger.
    fn default() -> Self {
        GripperSpec {
            max_opening: 0.16,
            pad_length: 0.04,
            pad_height: 0.03,
            max_force: 20.0,
            speed: 0.2,
        }
    }
}

impl Default for RobotSpec {
    /// The Fetch-like robot every bundled scene uses.
    fn default() -> Self {
        let limit = |lower, upper, max_velocity| JointLimit {
            lower,
            upper,
            max_velocity,
        };
        RobotSpec {
            base_radius: 0.3,
            base_height: 1.1,
            max_linear_velocity: 1.0,
            max_angular_velocity: 1.5,
            head_camera: [0.05, 0.0, 1.25],
            grasp_radius: 0.15,
            arm: ArmSpec {
                shoulder: [0.12, 0.0, 0.72],
                links: [0.45, 0.4, 0.18],
                limits: [
                    limit(0.0, 0.4, 0.15),
                    limit(-1.7, 1.7, 1.5),
                    limit(-1.6, 1.6, 1.5),
                    limit(-2.6, 2.6, 1.5),
                    limit(-2.2, 2.2, 2.0),
                ],
                rest: [0.4, 0.0, 1.55, -2.6, -0.3],
            },
            gripper: GripperSpec::default(),
        }
    }
}

/// Points of the arm chain in the base frame: shoulder, elbow, wrist, grasp point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmPoints {
    /// Shoulder (after the torso lift).
    pub shoulder: [f64; 3],
    /// Elbow.
    pub elbow: [f64; 3],
    /// Wrist.
    pub wrist: [f64; 3],
    /// Grasp point (end effector).
    pub grasp: [f64; 3],
}

impl ArmSpec {
    /// Forward kinematics: every point of the chain in the base frame for joint positions `q`.
    pub fn points(&self, q: &[f64; ARM_DOF]) -> ArmPoints {
        let (sy, cy) = q[1].sin_cos();
        let dir = |pitch: f64| {
            let (sp, cp) = pitch.sin_cos();
            [cp * cy, cp * sy, sp]
        };
        let add =
            |p: [f64; 3], d: [f64; 3], l: f64| [p[0] + d[0] * l, p[1] + d[1] * l, p[2] + d[2] * l];
        let shoulder = [self.shoulder[0], self.shoulder[1], self.shoulder[2] + q[0]];
        let elbow = add(shoulder, dir(q[2]), self.links[0]);
        let wrist = add(elbow, dir(q[2] + q[3]), self.links[1]);
        let grasp = add(wrist, dir(q[2] + q[3] + q[4]), self.links[2]);
        ArmPoints {
            shoulder,
            elbow,
            wrist,
            grasp,
        }
    }

    /// The grasp point in the base frame for joint positions `q`.
    pub fn forward(&self, q: &[f64; ARM_DOF]) -> [f64; 3] {
        self.points(q).grasp
    }

    /// Clamps joint positions into their limits.
    pub fn clamp(&self, q: &mut [f64; ARM_DOF]) {
        for (value, limit) in q.iter_mut().zip(&self.limits) {
            *value = value.clamp(limit.lower, limit.upper);
        }
    }
}

/// Transforms a base-frame point into the world for a planar base pose `[x, y, yaw]`.
pub fn base_to_world(base: [f64; 3], p: [f64; 3]) -> [f64; 3] {
    let (s, c) = base[2].sin_cos();
    [
        base[0] + c * p[0] - s * p[1],
        base[1] + s * p[0] + c * p[1],
        p[2],
    ]
}

/// Transforms a world point into the base frame of planar base pose `[x, y, yaw]`.
pub fn world_to_base(base: [f64; 3], p: [f64; 3]) -> [f64; 3] {
    let (s, c) = base[2].sin_cos();
    let (dx, dy) = (p[0] - base[0], p[1] - base[1]);
    [c * dx + s * dy, -s * dx + c * dy, p[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-9)
    }

    #[test]
    fn straight_arm_reaches_sum_of_links_forward() {
        let arm = RobotSpec::default().arm;
        let tip = arm.forward(&[0.0; ARM_DOF]);
        let reach: f64 = arm.links.iter().sum();
        assert!(close(tip, [arm.shoulder[0] + reach, 0.0, arm.shoulder[2]]));
    }

    #[test]
    fn yaw_rotates_the_arm_about_z() {
        let arm = RobotSpec::default().arm;
        let tip = arm.forward(&[0.2, std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0]);
        let reach: f64 = arm.links.iter().sum();
        assert!(close(tip, [arm.shoulder[0], reach, arm.shoulder[2] + 0.2]));
    }

    #[test]
    fn base_world_transforms_are_inverse() {
        let base = [1.0, -2.0, 0.7];
        let p = [0.3, 0.4, 1.1];
        assert!(close(world_to_base(base, base_to_world(base, p)), p));
    }

    #[test]
    fn rest_pose_is_within_limits_and_tucked() {
        let robot = RobotSpec::default();
        let mut q = robot.arm.rest;
        robot.arm.clamp(&mut q);
        assert_eq!(q, robot.arm.rest);
        let tip = robot.arm.forward(&q);
        assert!(
            tip[0].hypot(tip[1]) < robot.base_radius + 0.1,
            "rest pose sticks out: {tip:?}"
        );
    }
}
