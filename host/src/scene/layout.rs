//! The scene's layout as a whole, checked once every piece is valid on its own: nothing that
//! cannot be built or driven in. Furniture inside a wall or inside other furniture, a robot
//! starting inside furniture, and objects on a surface inside each other would each make a
//! scene every trial of which fails (or explodes in the physics), so they are load errors.
//!
//! Footprints are rectangles rotated about z; two overlap when they share more than
//! [`TOLERANCE`] along every separating axis (the separating-axis test), so pieces that touch
//! (a cabinet against a wall, two boxes side by side) pass.

use super::model::{LocalBox, Scene, WorldBox};
use homie_plugin_api::RobotSpec;

/// How deep two pieces may sink into each other before they count as overlapping, m.
pub(super) const TOLERANCE: f64 = 0.01;

/// A rectangle on the floor, rotated about z.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Footprint {
    center: [f64; 2],
    half: [f64; 2],
    yaw: f64,
}

impl Footprint {
    fn of(b: &WorldBox) -> Footprint {
        Footprint {
            center: [b.center[0], b.center[1]],
            half: [b.half[0], b.half[1]],
            yaw: b.yaw,
        }
    }

    fn axes(&self) -> [[f64; 2]; 2] {
        let (s, c) = self.yaw.sin_cos();
        [[c, s], [-s, c]]
    }

    /// Half the width of its shadow on the unit `axis`.
    fn radius_along(&self, axis: [f64; 2]) -> f64 {
        let [u, v] = self.axes();
        self.half[0] * dot(u, axis).abs() + self.half[1] * dot(v, axis).abs()
    }
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// How deep `a` and `b` overlap: the least overlap of their shadows over the four axes of the
/// two rectangles (negative when they are apart).
fn depth(a: &Footprint, b: &Footprint) -> f64 {
    let offset = [b.center[0] - a.center[0], b.center[1] - a.center[1]];
    a.axes()
        .into_iter()
        .chain(b.axes())
        .map(|axis| a.radius_along(axis) + b.radius_along(axis) - dot(offset, axis).abs())
        .fold(f64::INFINITY, f64::min)
}

/// Whether the z ranges of two boxes share more than [`TOLERANCE`].
fn heights_overlap(a: &WorldBox, b: &WorldBox) -> bool {
    let (a0, a1) = (a.center[2] - a.half[2], a.center[2] + a.half[2]);
    let (b0, b1) = (b.center[2] - b.half[2], b.center[2] + b.half[2]);
    a1.min(b1) - a0.max(b0) > TOLERANCE
}

/// Whether two boxes sink into each other by more than [`TOLERANCE`].
fn boxes_overlap(a: &WorldBox, b: &WorldBox) -> bool {
    heights_overlap(a, b) && depth(&Footprint::of(a), &Footprint::of(b)) > TOLERANCE
}

/// The static parts of furniture `index`, in the world.
fn parts(scene: &Scene, index: usize) -> Vec<WorldBox> {
    let furniture = &scene.furniture[index];
    furniture
        .parts
        .iter()
        .map(|part| WorldBox::placed(&furniture.frame, part))
        .collect()
}

/// What is wrong with the layout, and which piece it is about.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) enum Problem {
    /// Furniture `index` sinks into a wall.
    FurnitureInWall(usize),
    /// Furniture `index` sinks into furniture `other` (listed earlier).
    FurnitureInFurniture(usize, usize),
    /// The robot's base, at its start, overlaps furniture `index` (`None`: a wall).
    StartBlocked(Option<usize>),
    /// Object `index` sinks into object `other` (listed earlier) on the same surface.
    ObjectInObject(usize, usize),
}

/// The first problem of `scene`'s layout, if any.
pub(super) fn problem(scene: &Scene) -> Option<Problem> {
    let placed: Vec<Vec<WorldBox>> = (0..scene.furniture.len())
        .map(|i| parts(scene, i))
        .collect();
    for (index, boxes) in placed.iter().enumerate() {
        if boxes
            .iter()
            .any(|b| scene.walls.iter().any(|w| boxes_overlap(b, w)))
        {
            return Some(Problem::FurnitureInWall(index));
        }
        for (other, earlier) in placed[..index].iter().enumerate() {
            if boxes
                .iter()
                .any(|b| earlier.iter().any(|e| boxes_overlap(b, e)))
            {
                return Some(Problem::FurnitureInFurniture(index, other));
            }
        }
    }
    start_problem(scene, &placed).or_else(|| objects_problem(scene))
}

/// Whether the robot's base fits at its start: no wall or static part below the base's top
/// within its radius.
fn start_problem(scene: &Scene, placed: &[Vec<WorldBox>]) -> Option<Problem> {
    let robot = RobotSpec::default();
    let start = [scene.robot_start[0], scene.robot_start[1]];
    let blocks = |b: &WorldBox| {
        b.center[2] - b.half[2] < robot.base_height
            && b.footprint_distance(start) < robot.base_radius - TOLERANCE
    };
    if scene.walls.iter().any(blocks) {
        return Some(Problem::StartBlocked(None));
    }
    placed
        .iter()
        .position(|boxes| boxes.iter().any(blocks))
        .map(|index| Problem::StartBlocked(Some(index)))
}

/// The footprint of object `index` where it starts, in the world.
fn object_box(scene: &Scene, index: usize) -> WorldBox {
    let object = &scene.objects[index];
    let furniture = &scene.furniture[object.furniture];
    let surface = &furniture.surfaces[object.surface];
    let half = object.shape.half_extents();
    let local = LocalBox {
        center: [
            surface.center[0] + object.offset[0],
            surface.center[1] + object.offset[1],
            surface.center[2] + half[2],
        ],
        half,
    };
    WorldBox {
        center: furniture.frame.point(local.center),
        yaw: furniture.frame.yaw + object.yaw,
        half,
    }
}

/// Two objects on the same surface that sink into each other.
fn objects_problem(scene: &Scene) -> Option<Problem> {
    let boxes: Vec<WorldBox> = (0..scene.objects.len())
        .map(|i| object_box(scene, i))
        .collect();
    for (index, object) in scene.objects.iter().enumerate() {
        let found = (0..index).find(|&other| {
            let earlier = &scene.objects[other];
            (earlier.furniture, earlier.surface) == (object.furniture, object.surface)
                && depth(&Footprint::of(&boxes[index]), &Footprint::of(&boxes[other])) > TOLERANCE
        });
        if let Some(other) = found {
            return Some(Problem::ObjectInObject(index, other));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(x: f64, y: f64, hx: f64, hy: f64, yaw: f64) -> Footprint {
        Footprint {
            center: [x, y],
            half: [hx, hy],
            yaw,
        }
    }

    #[test]
    fn touching_rectangles_do_not_overlap_sinking_ones_do() {
        let a = rect(0.0, 0.0, 1.0, 1.0, 0.0);
        assert!(depth(&a, &rect(2.0, 0.0, 1.0, 1.0, 0.0)).abs() < 1e-12);
        assert!(depth(&a, &rect(1.9, 0.0, 1.0, 1.0, 0.0)) > TOLERANCE);
        assert!(depth(&a, &rect(3.0, 0.0, 1.0, 1.0, 0.0)) < 0.0);
        // A diamond whose corner reaches 0.05 into the square.
        let corner = 1.0 + std::f64::consts::SQRT_2 * 0.5 - 0.05;
        let diamond = rect(corner, 0.0, 0.5, 0.5, std::f64::consts::FRAC_PI_4);
        assert!((depth(&a, &diamond) - 0.05).abs() < 1e-9);
    }
}
