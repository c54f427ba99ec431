//! The head camera's four first-person views: rasterized scene, flat shading by face normal,
//! a checkered floor, and fog towards the background over the camera's sight range.

use super::Picture;
use super::mesh::{Palette, Surface, Triangle, world_triangles};
use super::raster::{Camera, EMPTY, Frame, rasterize};
use crate::world::World;
use crate::world::geometry::vec3;
use homie_plugin_api::ViewDirection;
use rapier3d::prelude::Vector;

/// Downward tilt of the head camera, rad: enough to see tabletops from a metre away.
pub(crate) const PITCH_DOWN: f32 = 15.0 * std::f32::consts::PI / 180.0;
/// Distance at which everything has faded into the background (fog grows with the square of
/// the distance), m: the camera's sight range.
pub(crate) const SIGHT_RANGE: f32 = 8.0;
/// Background: what a pixel that sees nothing shows, and what fog fades towards.
pub(crate) const SKY: [u8; 3] = [176, 196, 222];
/// The two tones of the floor's 1 m checker.
pub(crate) const FLOOR: [[u8; 3]; 2] = [[158, 148, 136], [140, 131, 120]];

/// The four views of the robot's head camera, in [`ViewDirection::ALL`] order (front, left,
/// back, right): each `size × size` pixels with a 90° field of view, 90° apart.
pub fn first_person_views(world: &World, size: u32) -> [Picture; 4] {
    views_with(world, size, &Palette::of(world))
}

/// [`first_person_views`] with the entities coloured by `palette`.
pub(crate) fn views_with(world: &World, size: u32, palette: &Palette) -> [Picture; 4] {
    let triangles = world_triangles(world, palette);
    let eye = vec3(world.camera_position());
    let heading = world.robot().pose[2];
    let mut frame = Frame::new(size);
    ViewDirection::ALL.map(|direction| {
        frame.clear();
        let yaw = (heading + direction.yaw_offset()) as f32;
        let camera = Camera::new(eye, yaw, PITCH_DOWN, SIGHT_RANGE);
        rasterize(&camera, &triangles, &mut frame);
        shade(&camera, &triangles, &frame)
    })
}

/// The world-space direction (not unit; depth 1 along the optical axis) through the centre of
/// pixel `(x, y)` of `frame`.
pub(super) fn pixel_ray(camera: &Camera, frame: &Frame, x: usize, y: usize) -> Vector {
    let step = 2.0 / frame.width.max(1) as f32;
    let nx = (x as f32 + 0.5) * step - 1.0;
    let ny = frame.height as f32 / frame.width.max(1) as f32 - (y as f32 + 0.5) * step;
    camera.forward + nx * camera.right + ny * camera.up
}

/// The floor point seen along `ray` at depth `depth`.
pub(super) fn seen_point(camera: &Camera, ray: Vector, depth: f32) -> Vector {
    camera.eye + ray * depth
}

/// Turns a rasterized frame into a picture.
pub(super) fn shade(camera: &Camera, triangles: &[Triangle], frame: &Frame) -> Picture {
    let (width, height) = (frame.width as usize, frame.height as usize);
    let sky = SKY.map(f32::from);
    let floor = FLOOR.map(|tone| tone.map(f32::from));
    let mut rgb = vec![0; width * height * 3];
    // (`max(1)`: a 0 × 0 picture has no rows.)
    for (y, row) in rgb.chunks_exact_mut((width * 3).max(1)).enumerate() {
        for (x, out) in row.chunks_exact_mut(3).enumerate() {
            let at = y * width + x;
            let id = frame.triangle[at];
            let color = match triangles.get(id as usize) {
                Some(t) if id != EMPTY => {
                    let depth = 1.0 / frame.inv_depth[at];
                    let ray = pixel_ray(camera, frame, x, y);
                    let base = match t.surface {
                        Surface::Solid(c) => c,
                        Surface::Floor(light) => {
                            let p = seen_point(camera, ray, depth);
                            let parity = (floor_i32(p.x) + floor_i32(p.y)) & 1;
                            floor[parity as usize].map(|c| c * light)
                        }
                    };
                    let far = (depth * ray.length() / SIGHT_RANGE).min(1.0);
                    let fog = far * far;
                    [0, 1, 2].map(|k| base[k] + (sky[k] - base[k]) * fog)
                }
                _ => sky,
            };
            for (o, c) in out.iter_mut().zip(color) {
                // Rounds; `as` saturates to 0..=255 (and maps NaN to 0).
                *o = (c + 0.5) as u8;
            }
        }
    }
    Picture {
        width: frame.width,
        height: frame.height,
        rgb,
    }
}

/// `v.floor()` as an integer, without a call into libm (saturating far outside the home).
fn floor_i32(v: f32) -> i32 {
    let t = v as i32;
    t - i32::from((t as f32) > v)
}

#[cfg(test)]
mod tests {
    use super::floor_i32;

    #[test]
    fn integer_floor_matches_floor() {
        for v in [-2.5f32, -2.0, -1.0e-3, 0.0, 0.2, 1.0, 3.99, 13.5] {
            assert_eq!(floor_i32(v), v.floor() as i32, "{v}");
        }
    }
}
