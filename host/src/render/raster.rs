//! A z-buffer triangle rasterizer: camera transform, back-face and frustum culling, clipping
//! against the near plane, perspective projection, and watertight scan conversion with
//! perspective-correct depth.

use super::mesh::Triangle;
use rapier3d::prelude::Vector;

/// Distance of the near clipping plane from the eye, m.
pub(crate) const NEAR: f32 = 0.02;
/// Marks a pixel no triangle covers.
pub(crate) const EMPTY: u32 = u32::MAX;

/// A pinhole camera with a 90° horizontal field of view (the vertical one follows from the
/// frame's aspect ratio).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Camera {
    /// Eye position.
    pub eye: Vector,
    /// Unit vector to the right of the image.
    pub right: Vector,
    /// Unit vector to the top of the image.
    pub up: Vector,
    /// Unit viewing direction.
    pub forward: Vector,
    /// Depth beyond which nothing is drawn, m.
    pub far: f32,
}

impl Camera {
    /// A camera at `eye` looking along heading `yaw` (rad, about z), tilted `pitch_down` below
    /// the horizon.
    pub(super) fn new(eye: Vector, yaw: f32, pitch_down: f32, far: f32) -> Camera {
        let (sy, cy) = yaw.sin_cos();
        let (sp, cp) = pitch_down.sin_cos();
        let forward = Vector::new(cy * cp, sy * cp, -sp);
        let right = Vector::new(sy, -cy, 0.0);
        Camera {
            eye,
            right,
            up: right.cross(forward),
            forward,
            far,
        }
    }

    /// A world point in camera coordinates: `[right, up, depth]`.
    fn camera_coordinates(&self, p: Vector) -> [f32; 3] {
        let d = p - self.eye;
        [d.dot(self.right), d.dot(self.up), d.dot(self.forward)]
    }
}

/// The render targets of one view: inverse depth and the index of the triangle seen.
pub(crate) struct Frame {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `1 / depth` of the nearest surface per pixel (0: none), row-major, top row first.
    pub inv_depth: Vec<f32>,
    /// Index of the triangle seen per pixel, [`EMPTY`] for none.
    pub triangle: Vec<u32>,
}

impl Frame {
    /// An empty square frame of `size × size` pixels.
    pub(super) fn new(size: u32) -> Frame {
        Frame::sized(size, size)
    }

    /// An empty frame of `width × height` pixels.
    pub(super) fn sized(width: u32, height: u32) -> Frame {
        let n = width as usize * height as usize;
        Frame {
            width,
            height,
            inv_depth: vec![0.0; n],
            triangle: vec![EMPTY; n],
        }
    }

    /// Clears both targets.
    pub(super) fn clear(&mut self) {
        self.inv_depth.fill(0.0);
        self.triangle.fill(EMPTY);
    }
}

/// A projected vertex: pixel coordinates and `1 / depth`.
#[derive(Debug, Clone, Copy)]
struct Projected {
    x: f64,
    y: f64,
    w: f64,
}

/// Draws every triangle into the frame with depth testing.
pub(crate) fn rasterize(camera: &Camera, triangles: &[Triangle], frame: &mut Frame) {
    let aspect = frame.height as f32 / frame.width.max(1) as f32;
    for (index, t) in triangles.iter().enumerate() {
        // Back faces: the eye is behind the triangle's plane.
        if (t.v[0] - camera.eye).dot(t.normal) >= 0.0 {
            continue;
        }
        let c = t.v.map(|p| camera.camera_coordinates(p));
        if outside_frustum(&c, camera.far, aspect) {
            continue;
        }
        let id = index as u32;
        if c.iter().all(|p| p[2] >= NEAR) {
            draw(frame, c.map(|p| project(p, frame)), id);
            continue;
        }
        let mut polygon = [[0.0; 3]; 4];
        let n = clip_near(&c, &mut polygon);
        for k in 1..n.saturating_sub(1) {
            let tri = [polygon[0], polygon[k], polygon[k + 1]];
            draw(frame, tri.map(|p| project(p, frame)), id);
        }
    }
}

/// Whether all three camera-space corners lie outside one plane of the view frustum (`aspect`:
/// height over width).
fn outside_frustum(c: &[[f32; 3]; 3], far: f32, aspect: f32) -> bool {
    c.iter().all(|p| p[2] < NEAR)
        || c.iter().all(|p| p[2] > far)
        || c.iter().all(|p| p[0] > p[2])
        || c.iter().all(|p| -p[0] > p[2])
        || c.iter().all(|p| p[1] > p[2] * aspect)
        || c.iter().all(|p| -p[1] > p[2] * aspect)
}

/// Clips a triangle to `depth >= NEAR` (Sutherland–Hodgman on one plane); writes the polygon's
/// corners (at most four) and returns how many.
fn clip_near(c: &[[f32; 3]; 3], out: &mut [[f32; 3]; 4]) -> usize {
    let mut n = 0;
    for k in 0..3 {
        let a = c[k];
        let b = c[(k + 1) % 3];
        let (a_in, b_in) = (a[2] >= NEAR, b[2] >= NEAR);
        if a_in {
            out[n] = a;
            n += 1;
        }
        if a_in != b_in {
            let t = (NEAR - a[2]) / (b[2] - a[2]);
            out[n] = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), NEAR];
            n += 1;
        }
    }
    n
}

/// Perspective projection of a camera-space point (depth ≥ [`NEAR`]) to pixel coordinates of
/// `frame`: focal length half its width, principal point at its centre.
fn project(p: [f32; 3], frame: &Frame) -> Projected {
    let focal = f64::from(frame.width) / 2.0;
    let aspect = f64::from(frame.height) / f64::from(frame.width.max(1));
    let w = 1.0 / f64::from(p[2]);
    Projected {
        x: (1.0 + f64::from(p[0]) * w) * focal,
        y: (aspect - f64::from(p[1]) * w) * focal,
        w,
    }
}

/// One edge's function `gx·x + gy·y + c`, positive inside the triangle.
#[derive(Debug, Clone, Copy)]
struct Edge {
    gx: f64,
    gy: f64,
    c: f64,
    /// Whether a pixel exactly on the edge belongs to this triangle (the top-left rule's
    /// counterpart: exactly one of two triangles sharing an edge owns it).
    owns_ties: bool,
}

impl Edge {
    /// The edge from `a` to `b`, its function scaled by `sign`. The function is always computed
    /// from the lexicographically smaller endpoint, so two triangles sharing an edge get exactly
    /// opposite values: no cracks, no double coverage.
    fn new(a: Projected, b: Projected, sign: f64) -> Edge {
        let (a, b, sign) = if (a.x, a.y) <= (b.x, b.y) {
            (a, b, sign)
        } else {
            (b, a, -sign)
        };
        let gx = -(b.y - a.y) * sign;
        let gy = (b.x - a.x) * sign;
        let c = ((b.y - a.y) * a.x - (b.x - a.x) * a.y) * sign;
        Edge {
            gx,
            gy,
            c,
            owns_ties: gx > 0.0 || (gx == 0.0 && gy > 0.0),
        }
    }

    fn at(&self, x: f64, y: f64) -> f64 {
        self.gx * x + self.gy * y + self.c
    }

    fn covers(&self, value: f64) -> bool {
        value > 0.0 || (value == 0.0 && self.owns_ties)
    }
}

/// Scan-converts one projected triangle with depth testing.
fn draw(frame: &mut Frame, p: [Projected; 3], id: u32) {
    let area = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[1].y - p[0].y) * (p[2].x - p[0].x);
    if area.is_nan() || area.abs() <= 1e-12 {
        return;
    }
    let sign = area.signum();
    let min_x = p.iter().map(|q| q.x).fold(f64::INFINITY, f64::min);
    let max_x = p.iter().map(|q| q.x).fold(f64::NEG_INFINITY, f64::max);
    let min_y = p.iter().map(|q| q.y).fold(f64::INFINITY, f64::min);
    let max_y = p.iter().map(|q| q.y).fold(f64::NEG_INFINITY, f64::max);
    // Pixels whose centres (i + 0.5) lie within the bounding box.
    let x0 = (min_x - 0.5).ceil().max(0.0);
    let x1 = (max_x - 0.5).floor().min(f64::from(frame.width) - 1.0);
    let y0 = (min_y - 0.5).ceil().max(0.0);
    let y1 = (max_y - 0.5).floor().min(f64::from(frame.height) - 1.0);
    if !(x0 <= x1 && y0 <= y1) {
        return;
    }
    let (x0, x1, y0, y1) = (x0 as usize, x1 as usize, y0 as usize, y1 as usize);
    // Edge k is opposite corner k; its value over |area| is corner k's barycentric weight.
    let edges = [
        Edge::new(p[1], p[2], sign),
        Edge::new(p[2], p[0], sign),
        Edge::new(p[0], p[1], sign),
    ];
    let inv_area = 1.0 / area.abs();
    let weights = [p[0].w * inv_area, p[1].w * inv_area, p[2].w * inv_area];
    let side = frame.width as usize;
    for y in y0..=y1 {
        let py = y as f64 + 0.5;
        let row = y * side;
        // A triangle covers one run of pixels per row: stop at its end.
        let mut entered = false;
        for x in x0..=x1 {
            let px = x as f64 + 0.5;
            let e0 = edges[0].at(px, py);
            let e1 = edges[1].at(px, py);
            let e2 = edges[2].at(px, py);
            if !(edges[0].covers(e0) && edges[1].covers(e1) && edges[2].covers(e2)) {
                if entered {
                    break;
                }
                continue;
            }
            entered = true;
            let w = (e0 * weights[0] + e1 * weights[1] + e2 * weights[2]) as f32;
            let at = row + x;
            if w > frame.inv_depth[at] {
                frame.inv_depth[at] = w;
                frame.triangle[at] = id;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::mesh::Surface;

    fn triangle(v: [Vector; 3]) -> Triangle {
        let normal = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
        Triangle {
            v,
            normal,
            surface: Surface::Solid([255.0, 0.0, 0.0]),
            entity: None,
        }
    }

    /// A square wall of side `2 h` at distance `d` ahead of a camera at the origin looking
    /// along +x, facing the camera, as two triangles.
    fn wall(d: f32, h: f32) -> [Triangle; 2] {
        let corner = |y: f32, z: f32| Vector::new(d, y, z);
        [
            triangle([corner(h, -h), corner(-h, -h), corner(-h, h)]),
            triangle([corner(h, -h), corner(-h, h), corner(h, h)]),
        ]
    }

    fn camera() -> Camera {
        Camera::new(Vector::ZERO, 0.0, 0.0, 10.0)
    }

    fn covered(frame: &Frame) -> usize {
        frame.triangle.iter().filter(|&&t| t != EMPTY).count()
    }

    #[test]
    fn camera_axes_are_orthonormal_and_right_handed() {
        let c = Camera::new(Vector::new(1.0, 2.0, 1.2), 0.7, 0.3, 8.0);
        for (a, b) in [(c.right, c.up), (c.up, c.forward), (c.forward, c.right)] {
            assert!(a.dot(b).abs() < 1e-6);
        }
        assert!((c.right.cross(c.up) + c.forward).length() < 1e-6);
        assert!(c.up.z > 0.0 && c.forward.z < 0.0);
    }

    #[test]
    fn shared_edges_leave_no_cracks_and_no_overlap() {
        // A wall larger than the view, split along a diagonal that runs exactly through 31
        // pixel centres: each pixel is covered by exactly one of the two triangles.
        let [a, b] = wall(1.0, 1.5);
        let mut frames = [Frame::new(31), Frame::new(31)];
        rasterize(&camera(), &[a], &mut frames[0]);
        rasterize(&camera(), &[b], &mut frames[1]);
        for k in 0..31 * 31 {
            let hits = frames.iter().filter(|f| f.triangle[k] != EMPTY).count();
            assert_eq!(hits, 1, "pixel {k}");
        }
        assert!(covered(&frames[0]) > 400 && covered(&frames[1]) > 400);
        // Depth is perspective-correct: 1 / 1 m everywhere on a wall facing the camera.
        let mut frame = Frame::new(31);
        rasterize(&camera(), &[a, b], &mut frame);
        assert_eq!(covered(&frame), 31 * 31);
        assert!(frame.inv_depth.iter().all(|w| (w - 1.0).abs() < 1e-4));
    }

    #[test]
    fn nearer_surfaces_hide_farther_ones_in_any_order() {
        let mut tris = wall(3.0, 5.0).to_vec();
        tris.extend(wall(1.0, 0.2));
        for order in [tris.clone(), tris.into_iter().rev().collect()] {
            let mut frame = Frame::new(40);
            rasterize(&camera(), &order, &mut frame);
            let centre = 20 * 40 + 20;
            assert!((frame.inv_depth[centre] - 1.0).abs() < 1e-4);
            assert!((frame.inv_depth[0] - 1.0 / 3.0).abs() < 1e-4);
        }
    }

    #[test]
    fn back_faces_and_things_behind_are_not_drawn() {
        let mut frame = Frame::new(16);
        let [a, b] = wall(1.0, 0.7);
        let flipped = [a, b].map(|t| triangle([t.v[0], t.v[2], t.v[1]]));
        rasterize(&camera(), &flipped, &mut frame);
        assert_eq!(covered(&frame), 0);
        let behind = [triangle([
            Vector::new(-1.0, 1.0, -1.0),
            Vector::new(-1.0, -1.0, -1.0),
            Vector::new(-1.0, 0.0, 1.0),
        ])];
        rasterize(&camera(), &behind, &mut frame);
        assert_eq!(covered(&frame), 0);
    }

    #[test]
    fn triangles_crossing_the_near_plane_are_clipped_not_dropped() {
        // A floor slab under the camera that extends behind it: the part ahead is drawn below
        // the horizon, nothing above.
        let (z, e) = (-1.0, 100.0);
        let floor = [
            triangle([
                Vector::new(-e, -e, z),
                Vector::new(e, -e, z),
                Vector::new(e, e, z),
            ]),
            triangle([
                Vector::new(-e, -e, z),
                Vector::new(e, e, z),
                Vector::new(-e, e, z),
            ]),
        ];
        let mut frame = Frame::new(20);
        rasterize(&camera(), &floor, &mut frame);
        for y in 0..20 {
            for x in 0..20 {
                let hit = frame.triangle[y * 20 + x] != EMPTY;
                assert_eq!(hit, y >= 10, "pixel {x}, {y}");
            }
        }
        // A wall through the eye itself (depth 0 at the camera) does not panic either.
        let mut frame = Frame::new(20);
        rasterize(&camera(), &wall(0.0, 1.0), &mut frame);
        rasterize(&camera(), &wall(NEAR * 0.5, 1.0), &mut frame);
        assert_eq!(covered(&frame), 0);
    }

    #[test]
    fn clipping_keeps_the_visible_part() {
        let c = [[0.0, 0.0, -1.0], [1.0, 0.0, 1.0], [-1.0, 0.0, 1.0]];
        let mut out = [[0.0; 3]; 4];
        let n = clip_near(&c, &mut out);
        assert_eq!(n, 4);
        assert!(out[..n].iter().all(|p| p[2] >= NEAR - 1e-6));
        let c = [[0.0, 0.0, 1.0], [1.0, 0.0, -1.0], [-1.0, 0.0, -1.0]];
        assert_eq!(clip_near(&c, &mut out), 3);
    }
}
