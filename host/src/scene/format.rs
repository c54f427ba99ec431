//! The TOML scene file format, as written by scene authors (see `scenes/README.md`).
//!
//! Coordinates are metres in a z-up world; angles are radians. Furniture parts, surfaces, joints
//! and handles are given in the furniture's own frame (origin on the floor at `position`, rotated
//! by `yaw`).

use serde::Deserialize;
use toml::Spanned;

/// A whole scene file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Scene-wide settings.
    pub scene: SceneHeader,
    /// Where the robot starts.
    pub robot: RobotStart,
    /// Named floor regions.
    #[serde(default, rename = "room")]
    pub rooms: Vec<RoomEntry>,
    /// Walls.
    #[serde(default, rename = "wall")]
    pub walls: Vec<WallEntry>,
    /// Furniture, static or articulated.
    #[serde(default, rename = "furniture")]
    pub furniture: Vec<FurnitureEntry>,
    /// Small dynamic objects.
    #[serde(default, rename = "object")]
    pub objects: Vec<ObjectEntry>,
}

/// `[scene]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneHeader {
    /// Scene name.
    pub name: String,
    /// Extent of the floor `[x, y]`, from the origin.
    pub size: Spanned<[f64; 2]>,
    /// Wall height (default 2.5 m).
    #[serde(default = "default_wall_height")]
    pub wall_height: f64,
}

fn default_wall_height() -> f64 {
    2.5
}

/// `[robot]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotStart {
    /// Start pose `[x, y, yaw]`.
    pub start: Spanned<[f64; 3]>,
}

/// `[[room]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoomEntry {
    /// Unique name.
    pub name: Spanned<String>,
    /// Other names planners may use.
    #[serde(default)]
    pub aliases: Vec<String>,
    /// Lower corner `[x, y]`.
    pub min: [f64; 2],
    /// Upper corner `[x, y]`.
    pub max: Spanned<[f64; 2]>,
}

/// `[[wall]]`: a straight wall segment.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallEntry {
    /// Start point `[x, y]`.
    pub from: Spanned<[f64; 2]>,
    /// End point `[x, y]`.
    pub to: [f64; 2],
    /// Thickness (default 0.1 m).
    #[serde(default = "default_wall_thickness")]
    pub thickness: f64,
}

fn default_wall_thickness() -> f64 {
    0.1
}

/// A box in a local frame: full `size` and centre `at`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxEntry {
    /// Full extents `[x, y, z]`.
    pub size: [f64; 3],
    /// Centre `[x, y, z]` in the local frame.
    pub at: [f64; 3],
}

/// A surface objects can rest on.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceEntry {
    /// Name, unique within its furniture (default `surface<k>`).
    pub name: Option<String>,
    /// Centre of the surface plane in the furniture frame (closed state for link surfaces).
    pub at: [f64; 3],
    /// Full size `[x, y]` of the usable rectangle.
    pub size: Spanned<[f64; 2]>,
    /// Free height above the plane (default 1.0 m).
    #[serde(default = "default_clearance")]
    pub clearance: f64,
    /// Inside a container (default false).
    #[serde(default)]
    pub inside: bool,
    /// Moves with the articulated link (drawer floors; default false).
    #[serde(default)]
    pub on_link: bool,
}

fn default_clearance() -> f64 {
    1.0
}

/// `[furniture.joint]`: the articulated link (door or drawer) of a piece of furniture.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointEntry {
    /// `revolute` or `prismatic`.
    pub kind: Spanned<String>,
    /// Hinge point or slide origin, furniture frame.
    pub anchor: [f64; 3],
    /// Hinge axis or slide direction (opening is positive), furniture frame.
    pub axis: Spanned<[f64; 3]>,
    /// Limits `[closed, fully open]` (rad or m).
    pub range: Spanned<[f64; 2]>,
    /// Counted as open at or above this position.
    pub open_at: Spanned<f64>,
    /// Counted as closed at or below this position.
    pub closed_at: f64,
    /// Handle point in the closed state, furniture frame.
    pub handle: [f64; 3],
    /// Boxes of the moving link in the closed state, furniture frame.
    pub parts: Spanned<Vec<BoxEntry>>,
    /// Link mass (default 5 kg).
    #[serde(default = "default_link_mass")]
    pub mass: f64,
}

fn default_link_mass() -> f64 {
    5.0
}

/// `[[furniture]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FurnitureEntry {
    /// Unique name.
    pub name: Spanned<String>,
    /// Other names planners may use.
    #[serde(default)]
    pub aliases: Vec<String>,
    /// Category (`fridge`, `counter`, …).
    pub category: String,
    /// Floor position `[x, y]` of the furniture frame.
    pub position: [f64; 2],
    /// Orientation about z (default 0).
    #[serde(default)]
    pub yaw: f64,
    /// `receptacle`, `container`, `openable`.
    #[serde(default = "no_affordances")]
    pub affordances: Spanned<Vec<String>>,
    /// Static boxes, furniture frame.
    #[serde(default)]
    pub parts: Vec<BoxEntry>,
    /// Surfaces objects can rest on.
    #[serde(default, rename = "surface")]
    pub surfaces: Vec<SurfaceEntry>,
    /// The articulated link, if any.
    pub joint: Option<JointEntry>,
    /// Display colour `#rrggbb`.
    pub color: Option<String>,
}

/// `[[object]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectEntry {
    /// Unique name.
    pub name: Spanned<String>,
    /// Other names planners may use.
    #[serde(default)]
    pub aliases: Vec<String>,
    /// Category (`apple`, `can`, …).
    pub category: String,
    /// `box`, `sphere` or `cylinder` (default `box`).
    #[serde(default = "default_shape")]
    pub shape: Spanned<String>,
    /// Full extents `[x, y, z]` (sphere: diameter everywhere; cylinder: diameter, diameter, height).
    pub size: Spanned<[f64; 3]>,
    /// Name of the furniture it starts on or in.
    pub on: Spanned<String>,
    /// Name of the surface of that furniture (default: its first surface).
    pub surface: Option<Spanned<String>>,
    /// Offset `[x, y]` from the surface centre, in the surface's frame (default centre).
    #[serde(default)]
    pub at: [f64; 2],
    /// Orientation about z (default 0).
    #[serde(default)]
    pub yaw: f64,
    /// Mass (default 0.2 kg).
    #[serde(default = "default_object_mass")]
    pub mass: f64,
    /// `graspable` and others (default `["graspable"]`).
    #[serde(default = "default_object_affordances")]
    pub affordances: Spanned<Vec<String>>,
    /// Display colour `#rrggbb`.
    pub color: Option<String>,
}

fn default_shape() -> Spanned<String> {
    Spanned::new(0..0, "box".to_string())
}

fn default_object_mass() -> f64 {
    0.2
}

fn no_affordances() -> Spanned<Vec<String>> {
    Spanned::new(0..0, Vec::new())
}

fn default_object_affordances() -> Spanned<Vec<String>> {
    Spanned::new(0..0, vec!["graspable".to_string()])
}
