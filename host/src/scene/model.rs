//! The validated scene model the world is built from.

use homie_plugin_api::JointKind;
use std::path::PathBuf;

/// Which interactions an entity affords. Logic checks derive from these, never from names.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Affordances {
    /// Can be picked up.
    pub graspable: bool,
    /// Has a door or drawer that opens.
    pub openable: bool,
    /// Things can be put inside it.
    pub container: bool,
    /// Things can be put on it.
    pub receptacle: bool,
}

impl Affordances {
    /// Names as written in scene files.
    pub const NAMES: [&'static str; 4] = ["graspable", "openable", "container", "receptacle"];

    /// Sets the named affordance; false for an unknown name.
    pub fn set(&mut self, name: &str) -> bool {
        match name {
            "graspable" => self.graspable = true,
            "openable" => self.openable = true,
            "container" => self.container = true,
            "receptacle" => self.receptacle = true,
            _ => return false,
        }
        true
    }
}

/// A planar frame: position on the floor and yaw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Origin x.
    pub x: f64,
    /// Origin y.
    pub y: f64,
    /// Rotation about z.
    pub yaw: f64,
}

impl Frame {
    /// A local point in world coordinates.
    pub fn point(&self, p: [f64; 3]) -> [f64; 3] {
        let v = self.vector(p);
        [self.x + v[0], self.y + v[1], v[2]]
    }

    /// A local direction in world coordinates.
    pub fn vector(&self, v: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.yaw.sin_cos();
        [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
    }
}

/// An axis-aligned box in some local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalBox {
    /// Centre.
    pub center: [f64; 3],
    /// Half extents.
    pub half: [f64; 3],
}

/// A box in the world, rotated about z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldBox {
    /// Centre.
    pub center: [f64; 3],
    /// Rotation about z.
    pub yaw: f64,
    /// Half extents in its own frame.
    pub half: [f64; 3],
}

impl WorldBox {
    /// A local box of a frame, placed in the world.
    pub fn placed(frame: &Frame, b: &LocalBox) -> WorldBox {
        WorldBox {
            center: frame.point(b.center),
            yaw: frame.yaw,
            half: b.half,
        }
    }

    /// Horizontal distance from a point to this box's footprint (0 inside).
    pub fn footprint_distance(&self, p: [f64; 2]) -> f64 {
        let (s, c) = self.yaw.sin_cos();
        let (dx, dy) = (p[0] - self.center[0], p[1] - self.center[1]);
        let lx = c * dx + s * dy;
        let ly = -s * dx + c * dy;
        let ex = (lx.abs() - self.half[0]).max(0.0);
        let ey = (ly.abs() - self.half[1]).max(0.0);
        ex.hypot(ey)
    }

    /// Whether the footprint contains `p` after growing it by `margin`.
    pub fn footprint_contains(&self, p: [f64; 2], margin: f64) -> bool {
        let (s, c) = self.yaw.sin_cos();
        let (dx, dy) = (p[0] - self.center[0], p[1] - self.center[1]);
        let lx = c * dx + s * dy;
        let ly = -s * dx + c * dy;
        lx.abs() <= self.half[0] + margin && ly.abs() <= self.half[1] + margin
    }
}

/// A named floor region.
#[derive(Debug, Clone, PartialEq)]
pub struct Room {
    /// Name.
    pub name: String,
    /// Aliases.
    pub aliases: Vec<String>,
    /// Lower corner.
    pub min: [f64; 2],
    /// Upper corner.
    pub max: [f64; 2],
}

impl Room {
    /// Whether a floor point lies in the room.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        (self.min[0]..=self.max[0]).contains(&p[0]) && (self.min[1]..=self.max[1]).contains(&p[1])
    }
}

/// A surface objects can rest on.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceDef {
    /// Name, unique within its furniture.
    pub name: String,
    /// Centre of the plane, furniture frame (closed state for link surfaces).
    pub center: [f64; 3],
    /// Half sizes of the rectangle.
    pub half: [f64; 2],
    /// Free height above the plane.
    pub clearance: f64,
    /// Inside a container.
    pub inside: bool,
    /// Moves with the link.
    pub on_link: bool,
}

/// The articulated link of a piece of furniture.
#[derive(Debug, Clone, PartialEq)]
pub struct JointDef {
    /// Hinge or slide.
    pub kind: JointKind,
    /// Hinge point or slide origin, furniture frame.
    pub anchor: [f64; 3],
    /// Unit axis, furniture frame.
    pub axis: [f64; 3],
    /// Limits `[closed, open]`.
    pub range: [f64; 2],
    /// Open at or above.
    pub open_at: f64,
    /// Closed at or below.
    pub closed_at: f64,
    /// Handle point in the closed state, furniture frame.
    pub handle: [f64; 3],
    /// Boxes of the link in the closed state, furniture frame.
    pub parts: Vec<LocalBox>,
    /// Link mass.
    pub mass: f64,
}

/// A piece of furniture.
#[derive(Debug, Clone, PartialEq)]
pub struct Furniture {
    /// Name.
    pub name: String,
    /// Aliases.
    pub aliases: Vec<String>,
    /// Category.
    pub category: String,
    /// Its frame.
    pub frame: Frame,
    /// Affordances.
    pub affordances: Affordances,
    /// Static boxes, furniture frame.
    pub parts: Vec<LocalBox>,
    /// Surfaces.
    pub surfaces: Vec<SurfaceDef>,
    /// Articulated link.
    pub joint: Option<JointDef>,
    /// Display colour.
    pub color: [u8; 3],
}

/// Shape of a small object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObjectShape {
    /// A box with half extents.
    Box([f64; 3]),
    /// A sphere.
    Sphere(f64),
    /// An upright cylinder.
    Cylinder {
        /// Half height.
        half_height: f64,
        /// Radius.
        radius: f64,
    },
}

impl ObjectShape {
    /// Half extents of the bounding box.
    pub fn half_extents(&self) -> [f64; 3] {
        match *self {
            ObjectShape::Box(h) => h,
            ObjectShape::Sphere(r) => [r, r, r],
            ObjectShape::Cylinder {
                half_height,
                radius,
            } => [radius, radius, half_height],
        }
    }

    /// Its narrowest horizontal width: what a parallel gripper closing across it must span, m.
    pub fn grip_width(&self) -> f64 {
        let h = self.half_extents();
        2.0 * h[0].min(h[1])
    }

    /// Radius of the footprint's bounding circle.
    pub fn footprint_radius(&self) -> f64 {
        let h = self.half_extents();
        h[0].hypot(h[1])
    }
}

/// A small dynamic object.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject {
    /// Name.
    pub name: String,
    /// Aliases.
    pub aliases: Vec<String>,
    /// Category.
    pub category: String,
    /// Shape.
    pub shape: ObjectShape,
    /// Index of the furniture it starts on.
    pub furniture: usize,
    /// Index of the surface of that furniture.
    pub surface: usize,
    /// Offset from the surface centre.
    pub offset: [f64; 2],
    /// Rotation about z relative to the furniture.
    pub yaw: f64,
    /// Mass.
    pub mass: f64,
    /// Affordances.
    pub affordances: Affordances,
    /// Display colour.
    pub color: [u8; 3],
}

/// A validated scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Name.
    pub name: String,
    /// The file it was read from.
    pub file: PathBuf,
    /// Floor extent from the origin.
    pub size: [f64; 2],
    /// Wall height.
    pub wall_height: f64,
    /// Robot start pose `[x, y, yaw]`.
    pub robot_start: [f64; 3],
    /// Rooms.
    pub rooms: Vec<Room>,
    /// Walls as boxes.
    pub walls: Vec<WorldBox>,
    /// Furniture.
    pub furniture: Vec<Furniture>,
    /// Small objects.
    pub objects: Vec<SceneObject>,
}

impl Scene {
    /// The room containing a floor point, if any (the first listed wins on overlaps).
    pub fn room_at(&self, p: [f64; 2]) -> Option<&Room> {
        self.rooms.iter().find(|r| r.contains(p))
    }
}
