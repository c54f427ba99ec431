//! A map of the whole home seen from above: rooms with their names, walls, furniture footprints
//! at their current pose, objects, the base's path, its start and final pose, and numbered
//! subtask markers.

use super::Picture;
use super::text;
use crate::world::World;
use crate::world::scenery::{SceneryKind, SceneryPiece};
use homie_plugin_api::TargetKind;
use rapier3d::prelude::Vector;
use tiny_skia::{
    Color, FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Stroke, Transform,
};

/// Map scale when the home fits, pixels per metre.
const PIXELS_PER_METRE: f64 = 50.0;
/// Longest side of the map, pixels.
const MAX_SIDE: u32 = 1000;
/// Border around the home, pixels.
const MARGIN: f64 = 16.0;

/// Outside the home.
const BACKGROUND: [u8; 3] = [238, 238, 234];
/// Room fills, by room index (cycled).
const ROOM_FILLS: [[u8; 3]; 6] = [
    [250, 240, 222],
    [228, 240, 250],
    [232, 248, 232],
    [248, 232, 240],
    [240, 236, 250],
    [250, 250, 226],
];
/// Room names.
pub(crate) const ROOM_TEXT: [u8; 3] = [96, 96, 104];
/// Walls.
const WALL: [u8; 3] = [70, 70, 76];
/// The base's path, start and final pose.
pub(crate) const TRAIL: [u8; 3] = [30, 100, 220];
/// Marker of a successful subtask.
pub(crate) const SUCCESS: [u8; 3] = [40, 160, 70];
/// Marker of a failed subtask.
pub(crate) const FAILURE: [u8; 3] = [215, 45, 45];
/// Radius of a subtask marker, pixels.
const MARKER_RADIUS: f32 = 9.0;

/// A numbered subtask marker on the top-down map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marker {
    /// Where, on the floor `[x, y]`, m.
    pub position: [f64; 2],
    /// Its number, drawn in it.
    pub number: u32,
    /// Green when it succeeded, red when it failed.
    pub success: bool,
}

/// World floor coordinates to map pixels (north up).
#[derive(Debug, Clone, Copy)]
pub(crate) struct MapFrame {
    scale: f64,
    size: [f64; 2],
}

impl MapFrame {
    pub(crate) fn of(world: &World) -> MapFrame {
        let size = world.scene().size.map(|s| s.max(0.1));
        let room = (f64::from(MAX_SIDE) - 2.0 * MARGIN) / size[0].max(size[1]);
        MapFrame {
            scale: PIXELS_PER_METRE.min(room),
            size,
        }
    }

    fn pixels(&self) -> (u32, u32) {
        let side = |s: f64| ((s * self.scale + 2.0 * MARGIN).ceil() as u32).min(MAX_SIDE);
        (side(self.size[0]), side(self.size[1]))
    }

    /// Pixel coordinates of a floor point.
    pub(crate) fn at(&self, p: [f64; 2]) -> (f32, f32) {
        (
            (MARGIN + p[0] * self.scale) as f32,
            (MARGIN + (self.size[1] - p[1]) * self.scale) as f32,
        )
    }

    fn length(&self, metres: f64) -> f32 {
        (metres * self.scale) as f32
    }
}

fn paint(color: [u8; 3], alpha: u8) -> Paint<'static> {
    let mut paint = Paint::default();
    paint.set_color_rgba8(color[0], color[1], color[2], alpha);
    paint.anti_alias = true;
    paint
}

fn stroke(width: f32) -> Stroke {
    Stroke {
        width,
        line_cap: LineCap::Round,
        line_join: LineJoin::Round,
        ..Stroke::default()
    }
}

fn darker(color: [u8; 3], factor: f32) -> [u8; 3] {
    color.map(|c| (f32::from(c) * factor) as u8)
}

/// Narrowest polygon drawn, pixels: the painter fills nothing narrower.
const MIN_POLYGON_EXTENT: f32 = 0.01;

/// Fills a closed polygon (pixel coordinates) and optionally outlines it.
fn polygon(
    pixmap: &mut Pixmap,
    corners: &[(f32, f32)],
    fill: [u8; 3],
    outline: Option<([u8; 3], f32)>,
) {
    let mut pb = PathBuilder::new();
    for (k, &(x, y)) in corners.iter().enumerate() {
        if k == 0 {
            pb.move_to(x, y);
        } else {
            pb.line_to(x, y);
        }
    }
    pb.close();
    let Some(path) = pb.finish() else { return };
    // A polygon with next to no area (a handle's bar seen edge-on from above) is not drawn:
    // the painter would refuse to fill or outline it, with a warning each time.
    let bounds = path.bounds();
    if bounds.width() < MIN_POLYGON_EXTENT || bounds.height() < MIN_POLYGON_EXTENT {
        return;
    }
    pixmap.fill_path(
        &path,
        &paint(fill, 255),
        FillRule::Winding,
        Transform::identity(),
        None,
    );
    if let Some((color, width)) = outline {
        pixmap.stroke_path(
            &path,
            &paint(color, 255),
            &stroke(width),
            Transform::identity(),
            None,
        );
    }
}

fn disc(pixmap: &mut Pixmap, center: (f32, f32), radius: f32, fill: &Paint<'_>) {
    let Some(path) = PathBuilder::from_circle(center.0, center.1, radius) else {
        return;
    };
    pixmap.fill_path(&path, fill, FillRule::Winding, Transform::identity(), None);
}

fn ring(pixmap: &mut Pixmap, center: (f32, f32), radius: f32, color: [u8; 3], width: f32) {
    let Some(path) = PathBuilder::from_circle(center.0, center.1, radius) else {
        return;
    };
    pixmap.stroke_path(
        &path,
        &paint(color, 255),
        &stroke(width),
        Transform::identity(),
        None,
    );
}

/// The footprint of a collider on the floor (its box's four corners at its current pose; the
/// host only turns furniture about z) and the height of its top.
fn footprint(piece: &SceneryPiece<'_>) -> ([[f64; 2]; 4], f64) {
    let (half, center) = match piece.shape.as_cuboid() {
        Some(c) => (c.half_extents, Vector::ZERO),
        None => {
            let aabb = piece.shape.compute_local_aabb();
            (aabb.half_extents(), aabb.center())
        }
    };
    let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(sx, sy)| {
        let p = piece
            .pose
            .transform_point(center + Vector::new(sx * half.x, sy * half.y, 0.0));
        [f64::from(p.x), f64::from(p.y)]
    });
    let top = f64::from(piece.pose.translation.z + center.z + half.z);
    (corners, top)
}

/// Radius of an object's footprint, m.
fn object_radius(piece: &SceneryPiece<'_>) -> f64 {
    let r = if let Some(ball) = piece.shape.as_ball() {
        ball.radius
    } else if let Some(cylinder) = piece.shape.as_cylinder() {
        cylinder.radius
    } else {
        let h = piece.shape.compute_local_aabb().half_extents();
        h.x.max(h.y)
    };
    f64::from(r)
}

/// A map of the whole home: rooms (named), walls, furniture footprints (doors and drawers at
/// their current pose), objects as dots, the base's path from
/// [`RobotState::trail`](crate::world::RobotState::trail), its start point, its final pose
/// (circle and heading tick), and the numbered `markers` (green: success, red: failure). About
/// 50 pixels per metre, the long side at most 1000 pixels.
pub fn top_down(world: &World, markers: &[Marker]) -> Picture {
    let map = MapFrame::of(world);
    let (width, height) = map.pixels();
    let mut pixmap = Pixmap::new(width, height).expect("the map has a positive, bounded size");
    pixmap.fill(Color::from_rgba8(
        BACKGROUND[0],
        BACKGROUND[1],
        BACKGROUND[2],
        255,
    ));
    draw_rooms(&mut pixmap, &map, world);
    let mut taken = draw_things(&mut pixmap, &map, world);
    draw_room_names(&mut pixmap, &map, world, &mut taken);
    draw_path(&mut pixmap, &map, world);
    let mut placed: Vec<(f32, f32)> = Vec::new();
    for marker in markers {
        let center = free_spot(map.at(marker.position), &placed);
        draw_marker(&mut pixmap, center, marker);
        placed.push(center);
    }
    let rgb = pixmap
        .pixels()
        .iter()
        .flat_map(|p| {
            let c = p.demultiply();
            [c.red(), c.green(), c.blue()]
        })
        .collect();
    Picture { width, height, rgb }
}

/// A pixel rectangle `[left, top, right, bottom]`.
type PixelBox = [f32; 4];

fn bounding(points: &[(f32, f32)]) -> PixelBox {
    points.iter().fold(
        [
            f32::INFINITY,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NEG_INFINITY,
        ],
        |b, &(x, y)| [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)],
    )
}

fn overlap(a: &PixelBox, b: &PixelBox) -> f32 {
    let w = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let h = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    w * h
}

/// The room rectangles, filled.
fn draw_rooms(pixmap: &mut Pixmap, map: &MapFrame, world: &World) {
    for (k, room) in world.scene().rooms.iter().enumerate() {
        let corners = [
            map.at(room.min),
            map.at([room.max[0], room.min[1]]),
            map.at(room.max),
            map.at([room.min[0], room.max[1]]),
        ];
        polygon(pixmap, &corners, ROOM_FILLS[k % ROOM_FILLS.len()], None);
    }
}

/// Furniture footprints (lower parts first, so tops and shelves are not hidden by what stands
/// under them), walls, and objects as dots. Returns the pixel boxes they cover.
fn draw_things(pixmap: &mut Pixmap, map: &MapFrame, world: &World) -> Vec<PixelBox> {
    let mut furniture = Vec::new();
    let mut objects = Vec::new();
    let mut walls = Vec::new();
    for piece in world.scenery() {
        match piece.kind {
            SceneryKind::Entity(id) => match world.entity(id).kind {
                TargetKind::Furniture => furniture.push((id, footprint(&piece))),
                TargetKind::Object => objects.push((id, piece)),
                TargetKind::Room => {}
            },
            SceneryKind::Wall => walls.push(footprint(&piece).0),
            SceneryKind::Floor | SceneryKind::Robot => {}
        }
    }
    furniture.sort_by(|a, b| a.1.1.total_cmp(&b.1.1));
    let mut taken = Vec::new();
    for (id, (quad, _)) in &furniture {
        let color = world.entity_color(*id).unwrap_or([128, 128, 128]);
        let px = quad.map(|p| map.at(p));
        polygon(pixmap, &px, color, Some((darker(color, 0.6), 1.0)));
        taken.push(bounding(&px));
    }
    for quad in &walls {
        polygon(pixmap, &quad.map(|p| map.at(p)), WALL, None);
    }
    for (id, piece) in &objects {
        let color = world.entity_color(*id).unwrap_or([128, 128, 128]);
        let t = piece.pose.translation;
        let (x, y) = map.at([f64::from(t.x), f64::from(t.y)]);
        let radius = map.length(object_radius(piece)).max(3.0);
        disc(pixmap, (x, y), radius, &paint(color, 255));
        ring(pixmap, (x, y), radius, darker(color, 0.5), 1.0);
        taken.push([x - radius, y - radius, x + radius, y + radius]);
    }
    taken
}

/// Each room's name on a label in the corner of the room where it covers the least furniture.
fn draw_room_names(pixmap: &mut Pixmap, map: &MapFrame, world: &World, taken: &mut Vec<PixelBox>) {
    const INSET: f32 = 6.0;
    for (k, room) in world.scene().rooms.iter().enumerate() {
        let (left, top) = map.at([room.min[0], room.max[1]]);
        let (right, bottom) = map.at([room.max[0], room.min[1]]);
        let scale = if text::width(&room.name, 2) as f32 + 2.0 * INSET + 4.0 <= right - left {
            2
        } else {
            1
        };
        let w = text::width(&room.name, scale) as f32 + 4.0;
        let h = (text::GLYPH * scale) as f32 + 4.0;
        let candidates = [
            (left + INSET, top + INSET),
            (right - INSET - w, top + INSET),
            (left + INSET, bottom - INSET - h),
            (right - INSET - w, bottom - INSET - h),
        ];
        let cost = |&(x, y): &(f32, f32)| -> f32 {
            let label = [x, y, x + w, y + h];
            taken.iter().map(|b| overlap(&label, b)).sum()
        };
        let mut best = candidates[0];
        let mut best_cost = cost(&best);
        for c in &candidates[1..] {
            let c_cost = cost(c);
            if c_cost < best_cost {
                (best, best_cost) = (*c, c_cost);
            }
        }
        let (x, y) = best;
        if let Some(rect) = tiny_skia::Rect::from_xywh(x, y, w, h) {
            let fill = ROOM_FILLS[k % ROOM_FILLS.len()];
            pixmap.fill_rect(rect, &paint(fill, 210), Transform::identity(), None);
        }
        text::draw(
            pixmap,
            &room.name,
            x as i32 + 2,
            y as i32 + 2,
            scale,
            ROOM_TEXT,
        );
        taken.push([x, y, x + w, y + h]);
    }
}

/// The base's trail, its start and its final pose.
fn draw_path(pixmap: &mut Pixmap, map: &MapFrame, world: &World) {
    let robot = world.robot();
    let trail = &robot.trail;
    if trail.len() >= 2 {
        let mut pb = PathBuilder::new();
        for (k, p) in trail.iter().enumerate() {
            let (x, y) = map.at(*p);
            if k == 0 {
                pb.move_to(x, y);
            } else {
                pb.line_to(x, y);
            }
        }
        if let Some(path) = pb.finish() {
            pixmap.stroke_path(
                &path,
                &paint(TRAIL, 230),
                &stroke(3.0),
                Transform::identity(),
                None,
            );
        }
    }
    if let Some(start) = trail.first() {
        let center = map.at(*start);
        disc(pixmap, center, 5.0, &paint([255, 255, 255], 255));
        ring(pixmap, center, 5.0, TRAIL, 2.0);
    }
    let [x, y, yaw] = robot.pose;
    let center = map.at([x, y]);
    let radius = map.length(robot.spec.base_radius).max(4.0);
    disc(pixmap, center, radius, &paint(TRAIL, 60));
    ring(pixmap, center, radius, darker(TRAIL, 0.7), 2.0);
    let tip = map.at([
        x + yaw.cos() * robot.spec.base_radius * 1.6,
        y + yaw.sin() * robot.spec.base_radius * 1.6,
    ]);
    let mut pb = PathBuilder::new();
    pb.move_to(center.0, center.1);
    pb.line_to(tip.0, tip.1);
    if let Some(path) = pb.finish() {
        pixmap.stroke_path(
            &path,
            &paint(darker(TRAIL, 0.7), 255),
            &stroke(2.5),
            Transform::identity(),
            None,
        );
    }
}

/// Where to draw a marker meant for `at`: there, or, when it would hide an earlier marker (as a
/// Pick does at the spot its Go to ended), the first free place on rings of 6, 12, 18, …
/// places around it, so that a cluster stays beside the spot it belongs to.
fn free_spot(at: (f32, f32), placed: &[(f32, f32)]) -> (f32, f32) {
    let step = 2.0 * MARKER_RADIUS + 2.0;
    let free = |c: (f32, f32)| {
        placed
            .iter()
            .all(|p| (p.0 - c.0).hypot(p.1 - c.1) >= step - 1.0)
    };
    if free(at) {
        return at;
    }
    // Every marker fits on the rings up to the `placed.len()`-th.
    for ring in 1..=placed.len() {
        let places = 6 * ring;
        for k in 0..places {
            let angle = std::f32::consts::TAU * k as f32 / places as f32;
            let radius = step * ring as f32;
            let c = (at.0 + radius * angle.cos(), at.1 - radius * angle.sin());
            if free(c) {
                return c;
            }
        }
    }
    at
}

/// A filled, outlined circle with its number in white.
fn draw_marker(pixmap: &mut Pixmap, center: (f32, f32), marker: &Marker) {
    let color = if marker.success { SUCCESS } else { FAILURE };
    let label = marker.number.to_string();
    let text_width = text::width(&label, 1) as f32;
    let radius = MARKER_RADIUS.max(text_width / 2.0 + 3.0);
    disc(pixmap, center, radius, &paint(color, 255));
    ring(pixmap, center, radius, [255, 255, 255], 1.5);
    text::draw(
        pixmap,
        &label,
        (center.0 - text_width / 2.0).round() as i32,
        (center.1 - text::GLYPH as f32 / 2.0).round() as i32,
        1,
        [255, 255, 255],
    );
}

#[cfg(test)]
mod marker_tests {
    use super::*;

    #[test]
    fn markers_at_one_spot_gather_around_it_without_overlapping() {
        let step = 2.0 * MARKER_RADIUS + 2.0;
        assert_eq!(free_spot((100.0, 50.0), &[]), (100.0, 50.0));
        let mut placed = Vec::new();
        for _ in 0..9 {
            let c = free_spot((100.0, 50.0), &placed);
            placed.push(c);
        }
        assert_eq!(placed[0], (100.0, 50.0));
        assert!((placed[1].0 - (100.0 + step)).abs() < 1e-3 && (placed[1].1 - 50.0).abs() < 1e-3);
        for (i, a) in placed.iter().enumerate() {
            assert!(
                (a.0 - 100.0).hypot(a.1 - 50.0) <= 2.0 * step + 1e-3,
                "stays near: {a:?}"
            );
            for b in &placed[i + 1..] {
                assert!(
                    (a.0 - b.0).hypot(a.1 - b.1) >= step - 1.0,
                    "{a:?} hides {b:?}"
                );
            }
        }
        // Far enough from the others: left where it is.
        assert_eq!(free_spot((300.0, 50.0), &placed), (300.0, 50.0));
    }
}
