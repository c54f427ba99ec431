//! The bounds of a scene, checked before anything is built from it: the floor's size (the
//! occupancy grids are allocated from it), how many pieces of each kind it holds, the walls'
//! height and thickness, masses, and the names planners read.

use super::format::SceneFile;
use std::ops::Range;

/// The longest side of a scene's floor, m (the navigation grid of a 100 × 100 m floor holds
/// about 4 million cells).
pub const MAX_SIDE: f64 = 100.0;
/// The highest wall, m.
pub const MAX_WALL_HEIGHT: f64 = 10.0;
/// The thickest wall, m.
pub const MAX_WALL_THICKNESS: f64 = 1.0;
/// The heaviest object, kg.
pub const MAX_OBJECT_MASS: f64 = 50.0;
/// The heaviest door or drawer, kg.
pub const MAX_LINK_MASS: f64 = 500.0;
/// Rooms in a scene.
pub const MAX_ROOMS: usize = 100;
/// Walls in a scene.
pub const MAX_WALLS: usize = 1000;
/// Pieces of furniture in a scene.
pub const MAX_FURNITURE: usize = 500;
/// Objects in a scene.
pub const MAX_OBJECTS: usize = 1000;
/// Boxes of one piece of furniture (static parts, and the parts of its link).
pub const MAX_PARTS: usize = 64;
/// Surfaces of one piece of furniture.
pub const MAX_SURFACES: usize = 16;
/// Aliases of one room, piece of furniture or object.
pub const MAX_ALIASES: usize = 16;

/// A list of a scene longer than its bound.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct TooMany {
    /// The list's field (`object`, `furniture.parts`).
    pub(super) field: &'static str,
    /// Its length.
    pub(super) count: usize,
    /// Its bound.
    pub(super) max: usize,
    /// Where to point: the first entry past the bound, or the entry holding the list.
    pub(super) span: Range<usize>,
}

/// The first list of `file` longer than its bound.
pub(super) fn too_many(file: &SceneFile) -> Option<TooMany> {
    let list = |field, count, max, span: Option<Range<usize>>| TooMany {
        field,
        count,
        max,
        span: span.unwrap_or(0..0),
    };
    let top = [
        list(
            "room",
            file.rooms.len(),
            MAX_ROOMS,
            file.rooms.get(MAX_ROOMS).map(|r| r.name.span()),
        ),
        list(
            "wall",
            file.walls.len(),
            MAX_WALLS,
            file.walls.get(MAX_WALLS).map(|w| w.from.span()),
        ),
        list(
            "furniture",
            file.furniture.len(),
            MAX_FURNITURE,
            file.furniture.get(MAX_FURNITURE).map(|f| f.name.span()),
        ),
        list(
            "object",
            file.objects.len(),
            MAX_OBJECTS,
            file.objects.get(MAX_OBJECTS).map(|o| o.name.span()),
        ),
    ];
    let furniture = file.furniture.iter().flat_map(|f| {
        let at = Some(f.name.span());
        let link_parts = f.joint.as_ref().map_or(0, |j| j.parts.get_ref().len());
        [
            list(
                "furniture.parts",
                f.parts.len() + link_parts,
                MAX_PARTS,
                at.clone(),
            ),
            list(
                "furniture.surface",
                f.surfaces.len(),
                MAX_SURFACES,
                at.clone(),
            ),
            list("furniture.aliases", f.aliases.len(), MAX_ALIASES, at),
        ]
    });
    let rooms = file.rooms.iter().map(|r| {
        list(
            "room.aliases",
            r.aliases.len(),
            MAX_ALIASES,
            Some(r.name.span()),
        )
    });
    let objects = file.objects.iter().map(|o| {
        list(
            "object.aliases",
            o.aliases.len(),
            MAX_ALIASES,
            Some(o.name.span()),
        )
    });
    top.into_iter()
        .chain(furniture)
        .chain(rooms)
        .chain(objects)
        .find(|list| list.count > list.max)
}
