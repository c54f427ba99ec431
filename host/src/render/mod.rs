//! Pictures of a world, drawn in software on the CPU: the head camera's four first-person views
//! (a z-buffer triangle rasterizer over every collider) and a top-down map of the whole home
//! with the base's path and subtask markers. Both encode to PNG.
//!
//! - [`first_person_views`]: front, left, back, right, each a square 90° view from
//!   [`World::camera_position`](crate::world::World::camera_position), tilted slightly down;
//!   walls, floor (1 m checker), furniture with its doors and drawers, objects and the held
//!   object in their scene colours, shaded by face normal and fading into the background over
//!   the camera's 8 m sight range. The robot's own body is not drawn.
//! - [`capture`]: the head camera as a skill's sensor, at the size the skill asked for: colour,
//!   depth along the optical axis, and the pixels of every entity it shows.
//! - [`top_down`]: rooms, walls, furniture footprints, objects, the base's trail, start and final
//!   pose, and numbered [`Marker`]s.

mod camera;
mod mesh;
mod picture;
mod raster;
mod text;
mod top_down;
mod views;

pub use camera::{Capture, SeenBox, capture, head_camera_model};
pub use picture::{Picture, PngError};
pub use top_down::{Marker, top_down};
pub use views::first_person_views;

#[cfg(test)]
mod tests;
