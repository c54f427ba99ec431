//! The noise models of [`NoiseSettings`] at work: one seeded generator per world, per-attempt
//! draws (heading bias, joint offsets, target offsets, the odometry anchor) and per-tick draws
//! (velocity scale, odometry increments, lidar). A zero field draws nothing, so a noise-free
//! world consumes no random numbers and behaves exactly as one without this module.

use super::geometry::wrap_angle;
use super::settings::NoiseSettings;
use homie_plugin_api::kinematics::ARM_DOF;
use homie_plugin_api::{Lidar, TargetInfo, TargetState};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Mixed into the trial's seed so the noise stream is independent of the start jitter's.
const NOISE_STREAM: u64 = 0x6E6F_6973_655F_7631;

/// The per-attempt error of a target's description.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct TargetOffset {
    /// Added to every point, m.
    pub shift: [f64; 3],
    /// Added to the yaw, rad.
    pub yaw: f64,
}

impl TargetOffset {
    fn is_zero(&self) -> bool {
        self.shift == [0.0; 3] && self.yaw == 0.0
    }

    fn point(&self, p: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|k| p[k] + self.shift[k])
    }

    /// A target's description as the skill is told it.
    pub(crate) fn apply_info(&self, info: &mut TargetInfo) {
        if self.is_zero() {
            return;
        }
        info.position = self.point(info.position);
        info.yaw = wrap_angle(info.yaw + self.yaw);
        if let Some(joint) = &mut info.joint {
            joint.anchor = self.point(joint.anchor);
            joint.handle = self.point(joint.handle);
        }
        for surface in info.surfaces.iter_mut().chain(info.support.as_mut()) {
            surface.center = self.point(surface.center);
            for spot in &mut surface.occupied {
                spot[0] += self.shift[0];
                spot[1] += self.shift[1];
            }
        }
    }

    /// A target's per-tick state as the skill observes it.
    pub(crate) fn apply_state(&self, state: &mut TargetState) {
        if self.is_zero() {
            return;
        }
        state.position = self.point(state.position);
        state.yaw = wrap_angle(state.yaw + self.yaw);
        state.handle = state.handle.map(|h| self.point(h));
    }
}

/// The noise state of one world.
#[derive(Debug, Clone)]
pub(crate) struct Noise {
    settings: NoiseSettings,
    rng: ChaCha8Rng,
    /// This attempt's turning-rate bias, rad/s.
    heading_bias: f64,
    /// This attempt's steady-state joint errors.
    pub(crate) arm_offsets: [f64; ARM_DOF],
    /// This attempt's errors of the target's and the place's descriptions.
    pub(crate) target: TargetOffset,
    pub(crate) place: TargetOffset,
    /// The odometry estimate and the true pose it was last updated at.
    odometry: [f64; 3],
    last_true: [f64; 3],
}

/// A standard normal draw (Box–Muller).
fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u: f64 = 1.0 - rng.random::<f64>();
    let v: f64 = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

impl Noise {
    /// The noise of a world whose trial has seed `seed`, the robot starting at `start`.
    pub(crate) fn new(settings: NoiseSettings, seed: u64, start: [f64; 3]) -> Noise {
        Noise {
            settings,
            rng: ChaCha8Rng::seed_from_u64(seed ^ NOISE_STREAM),
            heading_bias: 0.0,
            arm_offsets: [0.0; ARM_DOF],
            target: TargetOffset::default(),
            place: TargetOffset::default(),
            odometry: start,
            last_true: start,
        }
    }

    /// `N(0, σ²)`, drawing nothing when `sigma` is zero.
    fn gaussian(&mut self, sigma: f64) -> f64 {
        if sigma == 0.0 {
            0.0
        } else {
            sigma * standard_normal(&mut self.rng)
        }
    }

    /// Whether an event of probability `p` happens, drawing nothing when `p` is zero.
    pub(crate) fn chance(&mut self, p: f64) -> bool {
        p > 0.0 && self.rng.random::<f64>() < p
    }

    /// A uniform draw in `[0, 1)`.
    pub(crate) fn uniform(&mut self) -> f64 {
        self.rng.random::<f64>()
    }

    /// Draws this attempt's errors and anchors the odometry at the true pose.
    pub(crate) fn begin_attempt(&mut self, pose: [f64; 3], revolute: [bool; ARM_DOF]) {
        let s = self.settings;
        self.heading_bias = self.gaussian(s.base_heading_drift);
        for (k, revolute) in revolute.into_iter().enumerate() {
            self.arm_offsets[k] = if revolute {
                self.gaussian(s.arm_tracking)
            } else {
                0.0
            };
        }
        self.target = self.target_offset();
        self.place = self.target_offset();
        self.odometry = pose;
        self.last_true = pose;
    }

    /// Clears the per-attempt errors of the actuators (the host's own motions are exact).
    pub(crate) fn end_attempt(&mut self) {
        self.heading_bias = 0.0;
        self.arm_offsets = [0.0; ARM_DOF];
    }

    fn target_offset(&mut self) -> TargetOffset {
        let sigma = self.settings.target_position;
        TargetOffset {
            shift: [
                self.gaussian(sigma),
                self.gaussian(sigma),
                self.gaussian(sigma),
            ],
            yaw: self.gaussian(self.settings.target_yaw),
        }
    }

    /// The base velocity `[v, ω]` the wheels achieve for a commanded (clamped) one.
    pub(crate) fn actuate(&mut self, command: [f64; 2]) -> [f64; 2] {
        if command == [0.0, 0.0] {
            return command;
        }
        let sigma = self.settings.base_velocity_scale;
        let v = command[0] * (1.0 + self.gaussian(sigma));
        let w = command[1] * (1.0 + self.gaussian(sigma)) + self.heading_bias;
        [v, w]
    }

    /// Integrates one tick's measured motion into the odometry, given the true pose now.
    pub(crate) fn update_odometry(&mut self, pose: [f64; 3]) {
        let s = self.settings;
        if s.odometry_translation == 0.0 && s.odometry_rotation == 0.0 {
            self.odometry = pose;
            self.last_true = pose;
            return;
        }
        let last = self.last_true;
        let (sin, cos) = last[2].sin_cos();
        let (dx, dy) = (pose[0] - last[0], pose[1] - last[1]);
        let distance = dx.hypot(dy);
        let turn = wrap_angle(pose[2] - last[2]);
        let spread = distance.sqrt();
        let forward = cos * dx + sin * dy + self.gaussian(s.odometry_translation * spread);
        let lateral = -sin * dx + cos * dy + self.gaussian(s.odometry_translation * spread);
        let turn = turn + self.gaussian(s.odometry_rotation * (distance + turn.abs()).sqrt());
        let (sin, cos) = self.odometry[2].sin_cos();
        self.odometry = [
            self.odometry[0] + cos * forward - sin * lateral,
            self.odometry[1] + sin * forward + cos * lateral,
            wrap_angle(self.odometry[2] + turn),
        ];
        self.last_true = pose;
    }

    /// The base pose the skill is told: the odometry estimate (the true pose without odometry
    /// noise).
    pub(crate) fn odometry(&self) -> [f64; 3] {
        self.odometry
    }

    /// Whether the odometry can differ from the true pose.
    pub(crate) fn odometry_drifts(&self) -> bool {
        self.settings.odometry_translation > 0.0 || self.settings.odometry_rotation > 0.0
    }

    /// A scan as the sensor reports it: drop-outs, then range errors on the beams that hit.
    pub(crate) fn corrupt_scan(&mut self, scan: &mut Lidar) {
        let s = self.settings;
        if s.lidar_range == 0.0 && s.lidar_dropout == 0.0 {
            return;
        }
        for range in &mut scan.ranges {
            if s.lidar_dropout > 0.0 && self.rng.random::<f64>() < s.lidar_dropout {
                *range = scan.max_range;
            } else if *range < scan.max_range {
                *range = (*range + self.gaussian(s.lidar_range)).clamp(0.0, scan.max_range);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noisy() -> NoiseSettings {
        NoiseSettings {
            base_velocity_scale: 0.1,
            base_heading_drift: 0.1,
            odometry_translation: 0.05,
            odometry_rotation: 0.05,
            arm_tracking: 0.01,
            lidar_range: 0.02,
            lidar_dropout: 0.1,
            target_position: 0.02,
            target_yaw: 0.05,
            ..NoiseSettings::default()
        }
    }

    #[test]
    fn no_noise_changes_nothing() {
        let mut noise = Noise::new(NoiseSettings::default(), 7, [1.0, 2.0, 0.3]);
        noise.begin_attempt([1.0, 2.0, 0.3], [false, true, true, true, true]);
        assert_eq!(noise.actuate([0.5, -0.2]), [0.5, -0.2]);
        assert_eq!(noise.arm_offsets, [0.0; ARM_DOF]);
        assert_eq!(noise.target, TargetOffset::default());
        noise.update_odometry([1.5, 2.0, 0.4]);
        assert_eq!(noise.odometry(), [1.5, 2.0, 0.4]);
        let mut scan = Lidar {
            angle_min: 0.0,
            angle_increment: 0.1,
            max_range: 5.0,
            ranges: vec![1.0, 5.0, 2.5],
        };
        noise.corrupt_scan(&mut scan);
        assert_eq!(scan.ranges, vec![1.0, 5.0, 2.5]);
        assert_eq!(
            noise.rng,
            ChaCha8Rng::seed_from_u64(7 ^ NOISE_STREAM),
            "drew numbers"
        );
    }

    #[test]
    fn the_same_seed_gives_the_same_noise_and_another_seed_other_noise() {
        let run = |seed| {
            let mut noise = Noise::new(noisy(), seed, [0.0; 3]);
            noise.begin_attempt([0.0; 3], [false, true, true, true, true]);
            let mut pose = [0.0; 3];
            for _ in 0..30 {
                pose[0] += 0.03;
                noise.update_odometry(pose);
            }
            (
                noise.actuate([1.0, 0.0]),
                noise.arm_offsets,
                noise.odometry(),
            )
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
        let (_, offsets, _) = run(3);
        assert_eq!(offsets[0], 0.0, "the lift is exact");
        assert!(offsets[1..].iter().all(|o| *o != 0.0));
    }

    #[test]
    fn odometry_drifts_with_distance_and_is_anchored_per_attempt() {
        let mut noise = Noise::new(noisy(), 11, [0.0; 3]);
        noise.begin_attempt([0.0; 3], [false; ARM_DOF]);
        let mut pose = [0.0; 3];
        for _ in 0..300 {
            pose[0] += 0.01;
            noise.update_odometry(pose);
        }
        let error = (noise.odometry()[0] - pose[0]).hypot(noise.odometry()[1] - pose[1]);
        assert!(error > 1e-4 && error < 0.5, "{error}");
        noise.begin_attempt(pose, [false; ARM_DOF]);
        assert_eq!(noise.odometry(), pose);
        // Standing still adds no error.
        noise.update_odometry(pose);
        assert_eq!(noise.odometry(), pose);
    }

    #[test]
    fn the_scan_keeps_its_bounds() {
        let mut noise = Noise::new(noisy(), 5, [0.0; 3]);
        let mut scan = Lidar {
            angle_min: 0.0,
            angle_increment: 0.01,
            max_range: 5.0,
            ranges: vec![0.001; 1000],
        };
        noise.corrupt_scan(&mut scan);
        assert!(scan.ranges.iter().all(|r| (0.0..=5.0).contains(r)));
        let dropped = scan.ranges.iter().filter(|r| **r == 5.0).count();
        assert!((50..=150).contains(&dropped), "{dropped} of 1000 dropped");
    }

    #[test]
    fn a_target_offset_moves_every_point_of_the_description() {
        let offset = TargetOffset {
            shift: [0.1, -0.2, 0.05],
            yaw: 0.1,
        };
        let mut state = TargetState {
            position: [1.0, 1.0, 1.0],
            yaw: 0.0,
            joint_position: Some(0.3),
            handle: Some([2.0, 2.0, 1.0]),
        };
        offset.apply_state(&mut state);
        let near = |a: [f64; 3], b: [f64; 3]| a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12);
        assert!(near(state.position, [1.1, 0.8, 1.05]), "{state:?}");
        assert!(near(state.handle.expect("a handle"), [2.1, 1.8, 1.05]));
        assert!((state.yaw - 0.1).abs() < 1e-12);
        assert_eq!(state.joint_position, Some(0.3));
    }
}
