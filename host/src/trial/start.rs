//! The robot's start pose of a trial: the scene's, moved by a seeded random offset where the
//! base fits.

use super::TrialSpec;
use crate::journal::round4;
use crate::world::grid;
use rand::{Rng, SeedableRng};

/// The robot's start: the scene's start pose moved by a seeded random offset, kept only where the
/// base fits (16 tries, else the scene's pose).
pub(super) fn start_pose(spec: &TrialSpec) -> [f64; 3] {
    let scene = &spec.task.scene;
    let nominal = scene.robot_start;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(spec.seed);
    let grid = grid::static_grid(scene, spec.robot.base_height + grid::HEIGHT_MARGIN);
    let radius = spec.robot.base_radius + 0.05;
    for _ in 0..16 {
        let j = spec.settings.start_jitter;
        let y = spec.settings.start_yaw_jitter;
        let candidate = [
            nominal[0] + rng.random_range(-j..=j),
            nominal[1] + rng.random_range(-j..=j),
            nominal[2] + rng.random_range(-y..=y),
        ];
        if j == 0.0 && y == 0.0 {
            break;
        }
        if grid::base_fits(&grid, [candidate[0], candidate[1]], radius) {
            return candidate.map(round4);
        }
    }
    nominal
}
