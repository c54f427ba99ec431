//! The head camera as a skill's sensor: one view along the base heading at the size the skill
//! asked for, with its colour image, its depth image and the box of every entity it shows (what
//! the simulated detector draws its answers from).

use super::mesh::{Palette, world_triangles};
use super::raster::{Camera, EMPTY, Frame, rasterize};
use super::views::{PITCH_DOWN, SIGHT_RANGE, pixel_ray, seen_point, shade};
use crate::world::geometry::vec3;
use crate::world::{EntityId, World};
use homie_plugin_api::{CameraModel, TargetKind};

/// One capture of the head camera.
#[derive(Debug, Clone, PartialEq)]
pub struct Capture {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// R, G, B per pixel, row-major, top row first.
    pub rgb: Vec<u8>,
    /// Depth along the optical axis per pixel, m; 0 where nothing lies within sight range.
    pub depth: Vec<f32>,
    /// Per entity id: the box `[x_min, y_min, x_max, y_max]` of the pixels that show it and
    /// how many they are (a room: the pixels of its floor).
    pub boxes: Vec<Option<SeenBox>>,
}

/// The pixels of one entity in a capture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SeenBox {
    /// `[x_min, y_min, x_max, y_max]`, inclusive.
    pub bbox: [u32; 4],
    /// Pixels that show the entity.
    pub pixels: u32,
}

impl SeenBox {
    fn grow(slot: &mut Option<SeenBox>, x: u32, y: u32) {
        match slot {
            None => {
                *slot = Some(SeenBox {
                    bbox: [x, y, x, y],
                    pixels: 1,
                })
            }
            Some(b) => {
                b.bbox = [
                    b.bbox[0].min(x),
                    b.bbox[1].min(y),
                    b.bbox[2].max(x),
                    b.bbox[3].max(y),
                ];
                b.pixels += 1;
            }
        }
    }
}

/// The pinhole model of the head camera at `width × height` pixels, a frame every
/// `every_ticks` ticks: 90° horizontal field of view, centred principal point, mounted where
/// the robot's head camera is, tilted down like the planner's views.
pub fn head_camera_model(world: &World, width: u32, height: u32, every_ticks: u32) -> CameraModel {
    let focal = f64::from(width) / 2.0;
    CameraModel {
        width,
        height,
        every_ticks,
        fx: focal,
        fy: focal,
        cx: f64::from(width) / 2.0,
        cy: f64::from(height) / 2.0,
        mount: world.robot().spec.head_camera,
        pitch_down: f64::from(PITCH_DOWN),
        max_depth: f64::from(SIGHT_RANGE),
    }
}

/// What the head camera sees now, at `model`'s size: from the robot's true pose, along its
/// heading.
pub fn capture(world: &World, model: &CameraModel) -> Capture {
    let palette = Palette::of(world);
    let triangles = world_triangles(world, &palette);
    let eye = vec3(world.camera_position());
    let yaw = world.robot().pose[2] as f32;
    let camera = Camera::new(eye, yaw, model.pitch_down as f32, SIGHT_RANGE);
    let mut frame = Frame::sized(model.width, model.height);
    rasterize(&camera, &triangles, &mut frame);
    let picture = shade(&camera, &triangles, &frame);
    let rooms: Vec<(EntityId, usize)> = world
        .entities()
        .iter()
        .filter(|e| e.kind == TargetKind::Room)
        .map(|e| (e.id, e.scene_index))
        .collect();
    let mut boxes = vec![None; world.entities().len()];
    let mut depth = vec![0.0f32; frame.inv_depth.len()];
    let width = frame.width as usize;
    for (at, (&inv, &id)) in frame.inv_depth.iter().zip(&frame.triangle).enumerate() {
        let Some(triangle) = triangles.get(id as usize).filter(|_| id != EMPTY) else {
            continue;
        };
        let z = 1.0 / inv;
        let (x, y) = (at % width, at / width);
        let ray = pixel_ray(&camera, &frame, x, y);
        if !(z.is_finite() && z * ray.length() <= SIGHT_RANGE) {
            continue;
        }
        depth[at] = z;
        let seen = match triangle.entity {
            Some(entity) => Some(entity),
            None => {
                let p = seen_point(&camera, ray, z);
                // Only the floor is seen from above; a wall's points are never inside a room.
                (triangle.normal.z > 0.9)
                    .then(|| {
                        rooms.iter().find(|(_, k)| {
                            world.scene().rooms[*k].contains([f64::from(p.x), f64::from(p.y)])
                        })
                    })
                    .flatten()
                    .map(|(id, _)| *id)
            }
        };
        if let Some(slot) = seen.and_then(|e| boxes.get_mut(e.0 as usize)) {
            SeenBox::grow(slot, x as u32, y as u32);
        }
    }
    Capture {
        width: model.width,
        height: model.height,
        rgb: picture.rgb,
        depth,
        boxes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use homie_plugin_api::RobotSpec;
    use std::sync::Arc;

    fn world() -> World {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/apartment.toml");
        let scene = crate::scene::load(&path).expect("bundled scene is valid");
        let start = scene.robot_start;
        World::new(Arc::new(scene), RobotSpec::default(), start)
    }

    #[test]
    fn depth_is_along_the_optical_axis_and_boxes_lie_in_the_image() {
        let world = world();
        let model = head_camera_model(&world, 64, 48, 1);
        let shot = capture(&world, &model);
        assert_eq!(shot.rgb.len(), 64 * 48 * 3);
        assert_eq!(shot.depth.len(), 64 * 48);
        assert!(
            shot.depth
                .iter()
                .all(|d| d.is_finite() && (0.0..=SIGHT_RANGE).contains(d))
        );
        // The camera is tilted down: the bottom row sees the floor (or furniture) close by.
        let bottom = &shot.depth[47 * 64..];
        assert!(bottom.iter().all(|d| *d > 0.0 && *d < 3.0), "{bottom:?}");
        // The floor point under the bottom centre pixel back-projects to the floor.
        let d = f64::from(shot.depth[47 * 64 + 32]);
        let p = model.base_point(32.5, 47.5, d);
        assert!(p[2].abs() < 0.05 || p[2] > 0.0, "{p:?}");
        let seen: Vec<SeenBox> = shot.boxes.iter().flatten().copied().collect();
        assert!(!seen.is_empty(), "the start view shows something");
        for b in seen {
            assert!(b.bbox[0] <= b.bbox[2] && b.bbox[2] < 64);
            assert!(b.bbox[1] <= b.bbox[3] && b.bbox[3] < 48);
            let area = (b.bbox[2] - b.bbox[0] + 1) * (b.bbox[3] - b.bbox[1] + 1);
            assert!(b.pixels >= 1 && b.pixels <= area);
        }
        // The room the robot stands in shows its floor.
        let room = world.base_room().expect("a room");
        assert!(shot.boxes[room.0 as usize].is_some());
    }
}
