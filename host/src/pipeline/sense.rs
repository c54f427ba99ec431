//! What a skill senses during an attempt: the observation mode it gets (the setting's, when
//! the skill can take it), what that mode withholds from its request and its observations, and
//! the head camera's frames with the simulated detector's box.

use crate::render::{Capture, capture, head_camera_model};
use crate::world::{EntityId, World};
use homie_plugin_api::{
    CameraFrame, CameraModel, Detection, ObservationMode, OccupancyGrid, RawBytes, SkillInfo,
    SkillObservation, SkillRequest, TargetInfo, TargetState,
};

/// Fewest pixels of the target a frame must show for the detector to find it: at the
/// camera's 90° field of view, a 7 cm can 1.5 m away at 128 pixels across.
pub const MIN_DETECTED_PIXELS: u32 = 12;

/// How one attempt senses: its mode and the camera it was granted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensing {
    /// What the skill is told.
    pub mode: ObservationMode,
    /// The head camera, when the skill asked for one.
    pub camera: Option<CameraModel>,
}

impl Sensing {
    /// The sensing of a skill described by `info` in `world`'s setting: perception only for a
    /// skill that declares it can take it; the camera it asks for, or why its request is out
    /// of bounds.
    pub fn for_skill(world: &World, info: &SkillInfo) -> Result<Sensing, String> {
        let mode = if info.perception {
            world.settings().observation
        } else {
            ObservationMode::Privileged
        };
        let camera = match info.camera {
            None => None,
            Some(request) => {
                if let Some((field, problem)) = request.problem() {
                    return Err(format!("the skill's info field camera.{field} {problem}"));
                }
                let (w, h, every) = (request.width, request.height, request.every_ticks);
                Some(head_camera_model(world, w, h, every))
            }
        };
        Ok(Sensing { mode, camera })
    }

    /// Whether this attempt's skill is told less than the privileged observation.
    pub fn perceives(&self) -> bool {
        self.mode == ObservationMode::Perception
    }

    /// The request as this attempt's mode allows it: under perception the target and the
    /// place keep only their id, name and kind, and the map is empty.
    pub fn restrict_request(&self, request: &mut SkillRequest) {
        request.observation = self.mode;
        request.camera = self.camera;
        if !self.perceives() {
            return;
        }
        withhold_info(&mut request.target);
        if let Some(place) = &mut request.place {
            withhold_info(place);
        }
        request.map = OccupancyGrid {
            origin: [0.0, 0.0],
            resolution: request.map.resolution,
            width: 0,
            height: 0,
            cells: Vec::new(),
        };
    }

    /// The observation at control tick `tick`: the sensors', the target's state withheld under
    /// perception, and on the camera's ticks its frame and the detector's box.
    pub fn observe(
        &self,
        world: &mut World,
        tick: u32,
        target: EntityId,
        place: Option<EntityId>,
    ) -> SkillObservation {
        let mut observation = world.skill_observation(tick, target, place);
        if self.perceives() {
            withhold_state(&mut observation.target);
            if let Some(place) = &mut observation.place {
                withhold_state(place);
            }
        }
        if let Some(model) = self
            .camera
            .filter(|m| tick.is_multiple_of(m.every_ticks.max(1)))
        {
            let shot = capture(world, &model);
            observation.detection = detect(world, &shot, target);
            observation.camera = Some(frame_of(shot));
        }
        observation
    }
}

/// A target's description reduced to what perception tells: id, name and kind.
fn withhold_info(info: &mut TargetInfo) {
    *info = TargetInfo {
        id: info.id,
        name: std::mem::take(&mut info.name),
        kind: info.kind,
        position: [0.0; 3],
        yaw: 0.0,
        half_extents: [0.0; 3],
        joint: None,
        surfaces: Vec::new(),
        support: None,
        viewpoints: Vec::new(),
    };
}

/// A target's per-tick state reduced to nothing.
fn withhold_state(state: &mut TargetState) {
    *state = TargetState {
        position: [0.0; 3],
        yaw: 0.0,
        joint_position: None,
        handle: None,
    };
}

/// A capture as the wire carries it.
fn frame_of(shot: Capture) -> CameraFrame {
    let depth = shot.depth.iter().flat_map(|d| d.to_le_bytes()).collect();
    CameraFrame {
        width: shot.width,
        height: shot.height,
        rgb: RawBytes(shot.rgb),
        depth: RawBytes(depth),
    }
}

/// The simulated detector: the box of the target's pixels when it shows at least
/// [`MIN_DETECTED_PIXELS`] of them, unless it misses; otherwise, sometimes, the box of another
/// entity in view. Its confidence is uniform in `[0.5, 1)` either way, so it tells nothing.
fn detect(world: &mut World, shot: &Capture, target: EntityId) -> Option<Detection> {
    let noise = world.settings().noise;
    let seen = shot
        .boxes
        .get(target.0 as usize)
        .copied()
        .flatten()
        .filter(|b| b.pixels >= MIN_DETECTED_PIXELS);
    let bbox = match seen {
        Some(b) => (!world.draw_chance(noise.detector_miss)).then_some(b.bbox)?,
        None => {
            if !world.draw_chance(noise.detector_false_positive) {
                return None;
            }
            let others: Vec<[u32; 4]> = shot
                .boxes
                .iter()
                .enumerate()
                .filter(|(k, _)| *k != target.0 as usize)
                .filter_map(|(_, b)| b.filter(|b| b.pixels >= MIN_DETECTED_PIXELS))
                .map(|b| b.bbox)
                .collect();
            if others.is_empty() {
                return None;
            }
            let pick = (world.draw_uniform() * others.len() as f64) as usize;
            others[pick.min(others.len() - 1)]
        }
    };
    let score = if noise.detector_miss == 0.0 && noise.detector_false_positive == 0.0 {
        1.0
    } else {
        1.0 - 0.5 * world.draw_uniform()
    };
    Some(Detection { bbox, score })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{NoiseSettings, WorldSettings};
    use homie_plugin_api::{Action, CameraRequest, RobotSpec, TargetKind};
    use std::sync::Arc;

    fn world(noise: NoiseSettings) -> World {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/apartment.toml");
        let scene = Arc::new(crate::scene::load(&path).expect("bundled scene is valid"));
        let start = scene.robot_start;
        let settings = WorldSettings {
            observation: ObservationMode::Perception,
            noise,
            ..WorldSettings::default()
        };
        World::with_settings(scene, RobotSpec::default(), start, settings, 7)
    }

    fn info(perception: bool, camera: Option<CameraRequest>) -> SkillInfo {
        SkillInfo {
            perception,
            camera,
            ..SkillInfo::new("s", "1", vec![Action::GoTo])
        }
    }

    const CAMERA: CameraRequest = CameraRequest {
        width: 64,
        height: 48,
        every_ticks: 2,
    };

    /// The furniture the start view shows most of.
    fn in_view(world: &World) -> EntityId {
        let model = head_camera_model(world, 64, 48, 1);
        let shot = capture(world, &model);
        let (k, _) = shot
            .boxes
            .iter()
            .enumerate()
            .filter(|(k, _)| world.entities()[*k].kind == TargetKind::Furniture)
            .filter_map(|(k, b)| Some((k, (*b)?.pixels)))
            .max_by_key(|(_, pixels)| *pixels)
            .expect("some furniture in view");
        EntityId(k as u32)
    }

    #[test]
    fn perception_is_for_skills_that_take_it_and_withholds_every_pose() {
        let mut world = world(NoiseSettings::default());
        let old = Sensing::for_skill(&world, &info(false, None)).expect("valid");
        assert_eq!(old.mode, ObservationMode::Privileged);
        let sensing = Sensing::for_skill(&world, &info(true, Some(CAMERA))).expect("valid");
        assert!(sensing.perceives());
        let target = in_view(&world);
        let mut request = SkillRequest {
            action: Action::GoTo,
            target: world.target_info(target),
            place: None,
            robot: RobotSpec::default(),
            map: world.occupancy_grid(),
            budget_ticks: 10,
            attempt: 1,
            seed: 1,
            grasp: Default::default(),
            observation: Default::default(),
            camera: None,
        };
        sensing.restrict_request(&mut request);
        assert_eq!(request.observation, ObservationMode::Perception);
        assert_eq!(request.camera.map(|c| (c.width, c.height)), Some((64, 48)));
        assert_eq!(request.target.name, world.entity(target).name);
        assert_eq!(request.target.position, [0.0; 3]);
        assert!(request.target.surfaces.is_empty() && request.target.joint.is_none());
        assert_eq!((request.map.width, request.map.height), (0, 0));
        // Frames on the camera's ticks only, each with the target boxed.
        let first = sensing.observe(&mut world, 0, target, None);
        assert_eq!(first.target.position, [0.0; 3]);
        let frame = first.camera.expect("a frame at tick 0");
        assert!(frame.is_well_formed() && (frame.width, frame.height) == (64, 48));
        let detection = first.detection.expect("the target in view is boxed");
        assert_eq!(detection.score, 1.0);
        assert!(
            sensing
                .observe(&mut world, 1, target, None)
                .camera
                .is_none()
        );
        assert!(
            sensing
                .observe(&mut world, 2, target, None)
                .camera
                .is_some()
        );
    }

    #[test]
    fn the_detector_misses_and_errs_at_its_rates() {
        let noise = NoiseSettings {
            detector_miss: 0.5,
            ..NoiseSettings::default()
        };
        let mut lit = world(noise);
        let sensing = Sensing::for_skill(&lit, &info(true, Some(CAMERA))).expect("valid");
        let target = in_view(&lit);
        let seen = (0..200)
            .filter(|k| {
                sensing
                    .observe(&mut lit, k * 2, target, None)
                    .detection
                    .is_some()
            })
            .count();
        assert!((70..130).contains(&seen), "{seen} of 200 frames");
        // A target out of sight: only false positives, at their rate, around something else.
        let noise = NoiseSettings {
            detector_false_positive: 0.3,
            ..NoiseSettings::default()
        };
        let mut world = world(noise);
        let hidden = world
            .entities()
            .iter()
            .find(|e| {
                e.kind == TargetKind::Object
                    && capture(&world, &head_camera_model(&world, 64, 48, 1)).boxes[e.id.0 as usize]
                        .is_none()
            })
            .expect("an object out of view")
            .id;
        let boxes: Vec<Detection> = (0..200)
            .filter_map(|k| sensing.observe(&mut world, k * 2, hidden, None).detection)
            .collect();
        assert!(
            (30..90).contains(&boxes.len()),
            "{} of 200 frames",
            boxes.len()
        );
        assert!(boxes.iter().all(|d| (0.5..=1.0).contains(&d.score)));
    }

    #[test]
    fn a_camera_out_of_bounds_is_refused_naming_its_field() {
        let world = world(NoiseSettings::default());
        let big = CameraRequest {
            width: 4096,
            ..CAMERA
        };
        let err = Sensing::for_skill(&world, &info(true, Some(big))).expect_err("too wide");
        assert!(err.contains("camera.width"), "{err}");
    }
}
