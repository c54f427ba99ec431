//! Episodes: one skill, one subtask, one start state; and the versioned set they form.

use crate::world::InitialState;
use homie_plugin_api::Action;
use serde::{Deserialize, Serialize};

/// The version of the episode generator: the same version, scenes and seed give the same
/// episodes. It goes up whenever a change would draw different ones.
pub const EPISODE_SET_VERSION: u32 = 1;

/// One episode: the robot at `start` in `scene` (with `initial` applied), asked to perform
/// `action` on `target` (and `place`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    /// Identifier, unique in the set: `<action>-<scene>-<number>`, safe as a file name.
    pub id: String,
    /// The action.
    pub action: Action,
    /// The scene's name.
    pub scene: String,
    /// The base's start `[x, y, yaw]`.
    pub start: [f64; 3],
    /// The start state beyond the scene's (open joints, an object in the hand).
    #[serde(default)]
    pub initial: InitialState,
    /// The target's scene name.
    pub target: String,
    /// The place's scene name (put).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub place: Option<String>,
    /// The stratum results are reported under (e.g. `far, 1 doorway`, `drawer, low`).
    pub stratum: String,
    /// Navigation: the length of the shortest collision-free path from the start into the
    /// region where Go to succeeds, m (SPL's reference).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geodesic: Option<f64>,
    /// Pick: other objects on the target's surface.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clutter: Option<u32>,
}

/// A generated set of episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSet {
    /// [`EPISODE_SET_VERSION`] of the generator that drew it.
    pub version: u32,
    /// The seed it was drawn from.
    pub seed: u64,
    /// Episodes per action asked for.
    pub per_action: u32,
    /// The scenes it was drawn from, by name.
    pub scenes: Vec<String>,
    /// Every episode, by action, then number.
    pub episodes: Vec<Episode>,
}
