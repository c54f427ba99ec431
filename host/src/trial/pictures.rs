//! The pictures a trial draws: the head camera's views of each round (also sent to the planner)
//! and the top-down picture of the whole trial.

use crate::render::{Marker, Picture};
use crate::world::World;
use homie_plugin_api::{ViewDirection, ViewImage};

/// A picture a trial drew, to be saved with it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrialPicture {
    /// File name (`round-01-front.png`, `top-down.png`).
    pub name: String,
    /// The PNG file.
    pub png: Vec<u8>,
}

/// A picture as PNG, or nothing (with a warning) when it cannot be encoded.
fn encoded(name: String, picture: &Picture) -> Option<TrialPicture> {
    match picture.to_png() {
        Ok(png) => Some(TrialPicture { name, png }),
        Err(e) => {
            tracing::warn!("cannot encode {name}: {e}");
            None
        }
    }
}

/// Renders the four head-camera views of this round: kept as pictures, and returned for the
/// planner's request.
pub(super) fn view_images(
    world: &World,
    size: u32,
    round: u32,
    pictures: &mut Vec<TrialPicture>,
) -> Vec<ViewImage> {
    use base64::Engine;
    let views = crate::render::first_person_views(world, size);
    ViewDirection::ALL
        .iter()
        .zip(views.iter())
        .filter_map(|(direction, view)| {
            let name = format!("round-{round:02}-{}.png", direction.as_str());
            let picture = encoded(name, view)?;
            let image = ViewImage {
                direction: *direction,
                width: view.width,
                height: view.height,
                png_base64: base64::engine::general_purpose::STANDARD.encode(&picture.png),
            };
            pictures.push(picture);
            Some(image)
        })
        .collect()
}

/// The top-down picture of the world with a marker where each subtask ended.
pub(super) fn top_down(world: &World, markers: &[Marker]) -> Option<TrialPicture> {
    encoded(
        "top-down.png".to_string(),
        &crate::render::top_down(world, markers),
    )
}
