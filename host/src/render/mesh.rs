//! Scene geometry as triangles: every collider tessellated (unit meshes built once, scaled per
//! collider), placed at its current pose, with a flat colour lit by a fixed light.

use crate::world::scenery::{SceneryKind, SceneryPiece};
use crate::world::{EntityId, World};
use rapier3d::parry::shape::{Ball, Cuboid, Cylinder, Shape};
use rapier3d::prelude::Vector;
use std::sync::LazyLock;

/// Segments around a cylinder.
const CYLINDER_SEGMENTS: u32 = 20;
/// Segments around and from pole to pole of a sphere.
const SPHERE_SEGMENTS: (u32, u32) = (16, 8);

/// Colour of the walls.
pub(crate) const WALL: [u8; 3] = [206, 194, 172];
/// Colour of furniture or objects whose colour is unknown.
const UNKNOWN: [u8; 3] = [128, 128, 128];
/// Share of a colour lit whatever the light.
const AMBIENT: f32 = 0.45;

/// A triangle mesh in a shape's own frame.
struct Mesh {
    vertices: Vec<Vector>,
    triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// A mesh of a convex shape centred on the origin, with every triangle wound so its normal
    /// (`(b - a) × (c - a)`) points outwards.
    fn outward((vertices, mut triangles): (Vec<Vector>, Vec<[u32; 3]>)) -> Mesh {
        for t in &mut triangles {
            let [a, b, c] = t.map(|k| vertices[k as usize]);
            if (b - a).cross(c - a).dot(a + b + c) < 0.0 {
                t.swap(1, 2);
            }
        }
        Mesh {
            vertices,
            triangles,
        }
    }
}

/// The unit meshes every collider is scaled from: a cube of half side 1, a cylinder of radius 1
/// and half height 1 along y, a sphere of radius 1.
struct UnitMeshes {
    cube: Mesh,
    cylinder: Mesh,
    sphere: Mesh,
}

static UNIT: LazyLock<UnitMeshes> = LazyLock::new(|| UnitMeshes {
    cube: Mesh::outward(Cuboid::new(Vector::splat(1.0)).to_trimesh()),
    cylinder: Mesh::outward(Cylinder::new(1.0, 1.0).to_trimesh(CYLINDER_SEGMENTS)),
    sphere: Mesh::outward(Ball::new(1.0).to_trimesh(SPHERE_SEGMENTS.0, SPHERE_SEGMENTS.1)),
});

/// A shape as a unit mesh, scaled then offset (in the shape's frame).
fn local_mesh(shape: &dyn Shape) -> (&'static Mesh, Vector, Vector) {
    let unit = &*UNIT;
    if let Some(cuboid) = shape.as_cuboid() {
        (&unit.cube, cuboid.half_extents, Vector::ZERO)
    } else if let Some(cylinder) = shape.as_cylinder() {
        let (r, h) = (cylinder.radius, cylinder.half_height);
        (&unit.cylinder, Vector::new(r, h, r), Vector::ZERO)
    } else if let Some(ball) = shape.as_ball() {
        (&unit.sphere, Vector::splat(ball.radius), Vector::ZERO)
    } else {
        // Shapes the host does not build: their bounding box.
        let aabb = shape.compute_local_aabb();
        (&unit.cube, aabb.half_extents(), aabb.center())
    }
}

/// How a triangle is coloured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Surface {
    /// A flat colour, already lit (linear 0..255 per channel).
    Solid([f32; 3]),
    /// The floor: a checker of two tones, lit by this factor.
    Floor(f32),
}

/// One triangle of the scene in the world, front face counter-clockwise seen from outside.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Triangle {
    /// Corners.
    pub v: [Vector; 3],
    /// Unit outward normal.
    pub normal: Vector,
    /// Its colour.
    pub surface: Surface,
    /// The entity it belongs to (none for walls and the floor).
    pub entity: Option<EntityId>,
}

/// Colours of the scene's entities, by entity id.
#[derive(Debug, Clone)]
pub(crate) struct Palette {
    /// Walls.
    pub wall: [u8; 3],
    /// Furniture and objects, indexed by entity id (rooms: unused).
    pub entities: Vec<[u8; 3]>,
}

impl Palette {
    /// The scene's colours.
    pub(super) fn of(world: &World) -> Palette {
        Palette {
            wall: WALL,
            entities: world
                .entities()
                .iter()
                .map(|e| world.entity_color(e.id).unwrap_or(UNKNOWN))
                .collect(),
        }
    }
}

/// The fixed light's direction (towards the light), unit.
fn light() -> Vector {
    Vector::new(0.35, 0.6, 1.0).normalize()
}

/// Brightness of a face by its normal: ambient plus half-Lambert diffuse, so every side of a
/// box gets a different shade.
pub(crate) fn brightness(normal: Vector) -> f32 {
    let lambert = 0.5 + 0.5 * normal.dot(light());
    AMBIENT + (1.0 - AMBIENT) * lambert
}

/// Every triangle of the world as it stands now, except the robot's own body.
pub(crate) fn world_triangles(world: &World, palette: &Palette) -> Vec<Triangle> {
    let mut triangles = Vec::with_capacity(4096);
    for piece in world.scenery() {
        let (color, entity) = match piece.kind {
            SceneryKind::Robot => continue,
            SceneryKind::Floor => (None, None),
            SceneryKind::Wall => (Some(palette.wall), None),
            SceneryKind::Entity(id) => {
                let color = palette.entities.get(id.0 as usize).copied();
                (Some(color.unwrap_or(UNKNOWN)), Some(id))
            }
        };
        push_piece(&piece, color, entity, &mut triangles);
    }
    triangles
}

/// Tessellates one collider of `entity` into `out`; `color` none for the floor.
fn push_piece(
    piece: &SceneryPiece<'_>,
    color: Option<[u8; 3]>,
    entity: Option<EntityId>,
    out: &mut Vec<Triangle>,
) {
    let (mesh, scale, offset) = local_mesh(piece.shape);
    let placed: Vec<Vector> = mesh
        .vertices
        .iter()
        .map(|v| piece.pose.transform_point(*v * scale + offset))
        .collect();
    for t in &mesh.triangles {
        let v = t.map(|k| placed[k as usize]);
        let cross = (v[1] - v[0]).cross(v[2] - v[0]);
        let length = cross.length();
        // Degenerate (or not finite): nothing to draw.
        if length.is_nan() || length <= 1e-12 {
            continue;
        }
        let normal = cross / length;
        let shade = brightness(normal);
        let surface = match color {
            None => Surface::Floor(shade),
            Some(c) => Surface::Solid(c.map(|x| f32::from(x) * shade)),
        };
        out.push(Triangle {
            v,
            normal,
            surface,
            entity,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_meshes_are_closed_and_wound_outwards() {
        for mesh in [&UNIT.cube, &UNIT.cylinder, &UNIT.sphere] {
            assert!(mesh.triangles.len() >= 12);
            // A closed, outward-wound mesh encloses a positive volume equal to the sum of the
            // signed tetrahedra from the origin.
            let volume: f32 = mesh
                .triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|k| mesh.vertices[k as usize]);
                    a.dot(b.cross(c)) / 6.0
                })
                .sum();
            assert!(volume > 2.5, "volume {volume}");
            for t in &mesh.triangles {
                let [a, b, c] = t.map(|k| mesh.vertices[k as usize]);
                assert!((b - a).cross(c - a).dot(a + b + c) >= 0.0);
            }
        }
        // The unit cube's volume is exactly 8.
        let cube: f32 = UNIT
            .cube
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|k| UNIT.cube.vertices[k as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum();
        assert!((cube - 8.0).abs() < 1e-4, "{cube}");
    }

    #[test]
    fn faces_facing_different_ways_are_shaded_differently() {
        let shades: Vec<f32> = [Vector::X, -Vector::X, Vector::Y, -Vector::Y, Vector::Z]
            .into_iter()
            .map(brightness)
            .collect();
        for (i, a) in shades.iter().enumerate() {
            for b in &shades[i + 1..] {
                assert!((a - b).abs() > 0.03, "{shades:?}");
            }
        }
        assert!(shades.iter().all(|s| (AMBIENT..=1.0).contains(s)));
    }
}
