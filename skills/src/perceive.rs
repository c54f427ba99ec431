//! An object's box from what the head camera shows of it, for manipulation under the perception
//! observation: the pixels under the detector's box that have the object's colour,
//! back-projected through their depth.
//!
//! The host draws every entity in one colour, shaded per face by a fixed light, so a face's
//! chromaticity (each channel's share of the pixel's sum) is the entity's own whatever its
//! brightness. The object's colour is the most common chromaticity in the middle of the box
//! among those that also reach all four of the box's edges (the box is the tight box of the
//! object's pixels, so the object touches every edge; the support often does not). The points of
//! the pixels of that colour give the object's top, its bottom (where it meets its support) and
//! its extent across and along the line of sight. What the camera cannot see (the back of an
//! object whose top is out of sight) is taken to be as deep as the object is wide. A surface
//! seen above the object's footprint (a shelf, a cabinet's top) bounds the free height above it,
//! and makes its support count as the inside of a container.
//!
//! One frame's estimate is [`estimate`]; [`Estimates`] keeps those of several frames and
//! combines the ones that agree, so a detector's box around something else is outvoted.

use crate::geom::{dist2, normalize2, xy};
use homie_plugin_api::kinematics::base_to_world;
use homie_plugin_api::{CameraFrame, CameraModel, Detection, Surface, TargetInfo, TargetKind};
use std::collections::BTreeMap;
use std::f64::consts::{FRAC_PI_2, PI};

/// Chromaticity bin width when looking for the object's colour (a share of the pixel's sum).
const CHROMA_BIN: f64 = 0.02;
/// Largest difference of an object pixel's channel shares from the object's colour.
const CHROMA_TOLERANCE: f64 = 0.03;
/// Darkest pixel (sum of its channels) whose chromaticity counts: below it, rounding to bytes
/// blurs the shares.
const MIN_BRIGHTNESS: u32 = 30;
/// Fewest object pixels for an estimate.
const MIN_PIXELS: usize = 12;
/// Share of the points left out at each end of an extent, so a stray pixel moves nothing.
const TRIM: f64 = 0.02;
/// Height of the camera above an object's top from which that top counts as seen, m.
const TOP_SEEN: f64 = 0.02;
/// Margin of a surface above the object over its bottom, for it to count as a ceiling, m.
const CEILING_MARGIN: f64 = 0.01;
/// Free height given above an object when no surface is seen over it, m.
pub const OPEN_CLEARANCE: f64 = 2.0;
/// How far the guessed support reaches beyond the object's footprint, m.
pub const SUPPORT_MARGIN: f64 = 0.15;
/// Frames' estimates within this distance of each other (in the plane) agree, m.
const AGREE: f64 = 0.1;
/// Estimates kept (the latest).
const KEPT: usize = 32;

/// An object's box as the camera saw it, in the odometry frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectEstimate {
    /// Centre of the box.
    pub position: [f64; 3],
    /// Orientation of the box's x axis about z, within (−π/2, π/2].
    pub yaw: f64,
    /// Half extents along the box's own x (its longer side) and y, and up.
    pub half_extents: [f64; 3],
    /// Free height above the object's bottom, when a surface was seen over its footprint.
    pub ceiling: Option<f64>,
}

impl ObjectEstimate {
    /// Height of the object's bottom, where its support is.
    pub fn bottom(&self) -> f64 {
        self.position[2] - self.half_extents[2]
    }

    /// The target description a privileged skill would have had, as far as the camera tells:
    /// the box, and a support under it (inside a container when a ceiling was seen) reaching
    /// [`SUPPORT_MARGIN`] beyond the footprint.
    pub fn target_info(&self, id: u32, name: &str, kind: TargetKind) -> TargetInfo {
        let [hx, hy, _] = self.half_extents;
        let support = Surface {
            center: [self.position[0], self.position[1], self.bottom()],
            yaw: self.yaw,
            half_size: [hx + SUPPORT_MARGIN, hy + SUPPORT_MARGIN],
            inside: self.ceiling.is_some(),
            closed: false,
            on_link: false,
            clearance: self.ceiling.unwrap_or(OPEN_CLEARANCE),
            occupied: Vec::new(),
        };
        TargetInfo {
            id,
            name: name.to_string(),
            kind,
            position: self.position,
            yaw: self.yaw,
            half_extents: self.half_extents,
            joint: None,
            surfaces: Vec::new(),
            support: Some(support),
            viewpoints: Vec::new(),
        }
    }
}

/// A pixel's channel shares (red, green), or `None` when it is too dark to tell.
fn chroma(rgb: [u8; 3]) -> Option<[f64; 2]> {
    let sum = rgb.iter().map(|c| u32::from(*c)).sum::<u32>();
    (sum >= MIN_BRIGHTNESS).then(|| {
        let s = f64::from(sum);
        [f64::from(rgb[0]) / s, f64::from(rgb[1]) / s]
    })
}

fn chroma_bin(c: [f64; 2]) -> (u32, u32) {
    // Shares lie in [0, 1]: the bins are small non-negative integers.
    ((c[0] / CHROMA_BIN) as u32, (c[1] / CHROMA_BIN) as u32)
}

fn bin_centre(bin: (u32, u32)) -> [f64; 2] {
    [
        (f64::from(bin.0) + 0.5) * CHROMA_BIN,
        (f64::from(bin.1) + 0.5) * CHROMA_BIN,
    ]
}

fn matches(c: [f64; 2], colour: [f64; 2]) -> bool {
    (c[0] - colour[0]).abs() <= CHROMA_TOLERANCE && (c[1] - colour[1]).abs() <= CHROMA_TOLERANCE
}

/// Whether pixel `(x, y)` of `frame` has the chromaticity `colour`.
fn shows(frame: &CameraFrame, (x, y): (u32, u32), colour: [f64; 2]) -> bool {
    frame
        .rgb_at(x, y)
        .and_then(chroma)
        .is_some_and(|c| matches(c, colour))
}

/// The object's colour in the box `[x0, y0, x1, y1]`: the most common chromaticity of its middle
/// half that also shows on each of its four edges, or the most common one when none does.
fn object_colour(frame: &CameraFrame, bbox: [u32; 4]) -> Option<[f64; 2]> {
    let [x0, y0, x1, y1] = bbox;
    let (w, h) = (x1 - x0, y1 - y0);
    let mut counts: BTreeMap<(u32, u32), u32> = BTreeMap::new();
    for y in y0 + h / 4..=y1 - h / 4 {
        for x in x0 + w / 4..=x1 - w / 4 {
            if let Some(c) = frame.rgb_at(x, y).and_then(chroma) {
                *counts.entry(chroma_bin(c)).or_default() += 1;
            }
        }
    }
    let mut ranked: Vec<((u32, u32), u32)> = counts.into_iter().collect();
    ranked.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let touches_every_edge = |colour: [f64; 2]| {
        (x0..=x1).any(|x| shows(frame, (x, y0), colour))
            && (x0..=x1).any(|x| shows(frame, (x, y1), colour))
            && (y0..=y1).any(|y| shows(frame, (x0, y), colour))
            && (y0..=y1).any(|y| shows(frame, (x1, y), colour))
    };
    ranked
        .iter()
        .map(|(bin, _)| bin_centre(*bin))
        .find(|c| touches_every_edge(*c))
        .or_else(|| ranked.first().map(|(bin, _)| bin_centre(*bin)))
}

/// The value at share `q` of sorted `values` (0 for none: every caller has some).
fn quantile(values: &[f64], q: f64) -> f64 {
    let Some(last) = values.len().checked_sub(1) else {
        return 0.0;
    };
    let k = (last as f64 * q).round() as usize;
    values[k.min(last)]
}

fn sorted(mut values: Vec<f64>) -> Vec<f64> {
    values.sort_by(f64::total_cmp);
    values
}

/// The object's box from one frame: `pose` is the base's (odometry) pose when the frame was
/// taken. `None` when the box touches the image's border (part of the object is out of view),
/// is malformed, or shows too few pixels of one colour with depth.
pub fn estimate(
    detection: &Detection,
    frame: &CameraFrame,
    camera: &CameraModel,
    pose: [f64; 3],
) -> Option<ObjectEstimate> {
    let [x0, y0, x1, y1] = detection.bbox;
    let inside = x0 > 0 && y0 > 0 && x0 <= x1 && y0 <= y1;
    let clear_of_edges = x1.saturating_add(1) < frame.width && y1.saturating_add(1) < frame.height;
    if !inside || !clear_of_edges || !frame.is_well_formed() {
        return None;
    }
    let colour = object_colour(frame, detection.bbox)?;
    let point = |x: u32, y: u32| {
        // Depth within the camera's range only: 0 is nothing seen, and a frame is data.
        let d = frame
            .depth_at(x, y)
            .filter(|d| *d > 0.0 && f64::from(*d) <= camera.max_depth)?;
        let local = camera.base_point(f64::from(x) + 0.5, f64::from(y) + 0.5, f64::from(d));
        Some(base_to_world(pose, local))
    };
    let mut object = Vec::new();
    for y in y0..=y1 {
        for x in x0..=x1 {
            if let Some(p) = point(x, y).filter(|_| shows(frame, (x, y), colour)) {
                object.push(p);
            }
        }
    }
    if object.len() < MIN_PIXELS {
        return None;
    }
    let eye = base_to_world(pose, camera.mount);
    let mut estimate = box_of(&object, eye, camera.fx)?;
    // A surface seen above the footprint: anything not the object's, over the box's columns.
    let ceiling = (0..=y1)
        .flat_map(|y| (x0..=x1).map(move |x| (x, y)))
        .filter(|&pixel| !shows(frame, pixel, colour))
        .filter_map(|(x, y)| point(x, y))
        .filter(|p| p[2] > estimate.position[2] + estimate.half_extents[2] + CEILING_MARGIN)
        .filter(|p| over_footprint(&estimate, *p))
        .map(|p| p[2] - estimate.bottom())
        .min_by(f64::total_cmp);
    estimate.ceiling = ceiling;
    Some(estimate)
}

/// Whether `p` lies over the estimate's footprint.
fn over_footprint(estimate: &ObjectEstimate, p: [f64; 3]) -> bool {
    let local = crate::geom::to_box_frame(xy(estimate.position), estimate.yaw, xy(p));
    local[0].abs() <= estimate.half_extents[0] && local[1].abs() <= estimate.half_extents[1]
}

/// The box of an object's points seen from `eye` by a camera of focal length `focal` (pixels),
/// one pixel wider and taller than the points reach (they are pixel centres). Where the camera
/// saw the object's top, the footprint is the smallest rectangle round the points' plan view;
/// where it did not (it saw a front only), the box is aligned with the line of sight and as
/// deep as it is wide.
fn box_of(points: &[[f64; 3]], eye: [f64; 3], focal: f64) -> Option<ObjectEstimate> {
    let n = points.len() as f64;
    let middle = [
        points.iter().map(|p| p[0]).sum::<f64>() / n,
        points.iter().map(|p| p[1]).sum::<f64>() / n,
    ];
    let sight = normalize2([middle[0] - eye[0], middle[1] - eye[1]])?;
    let pixel = dist2(xy(eye), middle) / focal;
    let up = sorted(points.iter().map(|p| p[2]).collect());
    let (bottom, top) = (quantile(&up, TRIM), quantile(&up, 1.0 - TRIM) + pixel);
    let height = (top - bottom).max(pixel);
    let top_seen = eye[2] > top + TOP_SEEN;
    let footprint = if top_seen {
        smallest_footprint(points, eye, pixel)
    } else {
        let ([c0, c1], [a0, a1]) = extents(points, eye, sight);
        let width = c1 - c0 + pixel;
        let depth = (a1 - a0).max(width);
        (sight, [a0 + depth / 2.0, (c0 + c1) / 2.0], [depth, width])
    };
    let (axis, [a, c], [depth, width]) = footprint;
    let across = [-axis[1], axis[0]];
    let (depth, width) = (depth.max(pixel), width.max(pixel));
    // The long side first, the yaw within a half turn: the same box seen in two frames gets
    // the same description, so frames combine coordinate by coordinate.
    let (yaw, long, short) = if depth >= width {
        (axis[1].atan2(axis[0]), depth, width)
    } else {
        (across[1].atan2(across[0]), width, depth)
    };
    let yaw = if yaw > FRAC_PI_2 {
        yaw - PI
    } else if yaw <= -FRAC_PI_2 {
        yaw + PI
    } else {
        yaw
    };
    Some(ObjectEstimate {
        position: [
            eye[0] + axis[0] * a + across[0] * c,
            eye[1] + axis[1] * a + across[1] * c,
            bottom + height / 2.0,
        ],
        yaw,
        half_extents: [long / 2.0, short / 2.0, height / 2.0],
        ceiling: None,
    })
}

/// Steps of the footprint's orientation searched over a quarter turn.
const FOOTPRINT_ANGLES: u32 = 45;

/// The trimmed extents of `points` across and along `axis`, relative to `eye`.
fn extents(points: &[[f64; 3]], eye: [f64; 3], axis: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    let relative = |p: &[f64; 3], a: [f64; 2]| (p[0] - eye[0]) * a[0] + (p[1] - eye[1]) * a[1];
    let along = sorted(points.iter().map(|p| relative(p, axis)).collect());
    let across = sorted(
        points
            .iter()
            .map(|p| relative(p, [-axis[1], axis[0]]))
            .collect(),
    );
    (
        [quantile(&across, TRIM), quantile(&across, 1.0 - TRIM)],
        [quantile(&along, TRIM), quantile(&along, 1.0 - TRIM)],
    )
}

/// The smallest rectangle (by area, over [`FOOTPRINT_ANGLES`] orientations) round the points'
/// plan view, grown by `pixel` each way: its axis, its centre (along and across that axis from
/// `eye`) and its sizes (along, across).
fn smallest_footprint(
    points: &[[f64; 3]],
    eye: [f64; 3],
    pixel: f64,
) -> ([f64; 2], [f64; 2], [f64; 2]) {
    (0..FOOTPRINT_ANGLES)
        .map(|k| {
            let angle = f64::from(k) * FRAC_PI_2 / f64::from(FOOTPRINT_ANGLES);
            let axis = [angle.cos(), angle.sin()];
            let ([c0, c1], [a0, a1]) = extents(points, eye, axis);
            let sizes = [a1 - a0 + pixel, c1 - c0 + pixel];
            (axis, [(a0 + a1) / 2.0, (c0 + c1) / 2.0], sizes)
        })
        .min_by(|x, y| (x.2[0] * x.2[1]).total_cmp(&(y.2[0] * y.2[1])))
        .unwrap_or(([1.0, 0.0], [0.0, 0.0], [pixel, pixel]))
}

/// The mean of orientations of boxes (axes, so `y` and `y + π` are one): half the angle of
/// the mean of the doubled angles' unit vectors, within (−π/2, π/2].
fn axis_mean(yaws: impl Iterator<Item = f64>) -> f64 {
    let (s, c) = yaws.fold((0.0, 0.0), |(s, c), y| {
        (s + (2.0 * y).sin(), c + (2.0 * y).cos())
    });
    let mean = s.atan2(c) / 2.0;
    if mean <= -FRAC_PI_2 { mean + PI } else { mean }
}

/// The estimates of several frames.
#[derive(Debug, Clone, Default)]
pub struct Estimates {
    seen: Vec<ObjectEstimate>,
}

impl Estimates {
    /// Records one frame's estimate.
    pub fn add(&mut self, estimate: ObjectEstimate) {
        if self.seen.len() == KEPT {
            self.seen.remove(0);
        }
        self.seen.push(estimate);
    }

    /// Frames recorded.
    pub fn len(&self) -> usize {
        self.seen.len()
    }

    /// Whether no frame was recorded.
    pub fn is_empty(&self) -> bool {
        self.seen.is_empty()
    }

    /// The largest group of estimates that agree with one of them, combined: the median of each
    /// coordinate and extent, the lowest ceiling any of them saw. `None` when the group is
    /// smaller than `needed`.
    pub fn combined(&self, needed: usize) -> Option<ObjectEstimate> {
        let agreeing = |e: &ObjectEstimate| {
            self.seen
                .iter()
                .filter(|o| dist2(xy(e.position), xy(o.position)) <= AGREE)
                .collect::<Vec<_>>()
        };
        let group = self.seen.iter().map(agreeing).fold(Vec::new(), |best, g| {
            if g.len() > best.len() { g } else { best }
        });
        if group.len() < needed.max(1) {
            return None;
        }
        let median = |f: &dyn Fn(&ObjectEstimate) -> f64| {
            quantile(&sorted(group.iter().map(|e| f(e)).collect()), 0.5)
        };
        Some(ObjectEstimate {
            position: std::array::from_fn(|k| median(&|e| e.position[k])),
            yaw: axis_mean(group.iter().map(|e| e.yaw)),
            half_extents: std::array::from_fn(|k| median(&|e| e.half_extents[k])),
            ceiling: group
                .iter()
                .filter_map(|e| e.ceiling)
                .min_by(f64::total_cmp),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use homie_plugin_api::RawBytes;

    /// An axis-aligned box, and the shade of its faces (top, x sides, y sides).
    struct Solid {
        low: [f64; 3],
        high: [f64; 3],
        colour: [f64; 3],
    }

    impl Solid {
        /// The depth (along the optical axis) at which the ray `eye + d · dir` enters the box,
        /// and the face's colour.
        fn hit(&self, eye: [f64; 3], dir: [f64; 3]) -> Option<(f64, [u8; 3])> {
            let (mut near, mut far, mut axis) = (0.0f64, f64::INFINITY, 0);
            for k in 0..3 {
                if dir[k].abs() < 1e-12 {
                    if eye[k] < self.low[k] || eye[k] > self.high[k] {
                        return None;
                    }
                    continue;
                }
                let a = (self.low[k] - eye[k]) / dir[k];
                let b = (self.high[k] - eye[k]) / dir[k];
                let (a, b) = (a.min(b), a.max(b));
                if a > near {
                    near = a;
                    axis = k;
                }
                far = far.min(b);
            }
            let shade = [0.8, 0.9, 1.0][axis];
            (near <= far && near > 0.0)
                .then(|| (near, self.colour.map(|c| (c * shade).round() as u8)))
        }
    }

    fn camera() -> CameraModel {
        CameraModel {
            width: 240,
            height: 180,
            every_ticks: 1,
            fx: 120.0,
            fy: 120.0,
            cx: 120.0,
            cy: 90.0,
            mount: [0.05, 0.0, 1.25],
            pitch_down: 0.26,
            max_depth: 8.0,
        }
    }

    /// A frame of `solids` (the first is the target) from the base at the origin, and the
    /// target's tight box.
    fn render(solids: &[Solid]) -> (CameraFrame, Detection) {
        let camera = camera();
        let (mut rgb, mut depth) = (Vec::new(), Vec::new());
        let mut bbox = [u32::MAX, u32::MAX, 0, 0];
        for y in 0..camera.height {
            for x in 0..camera.width {
                let at = camera.base_point(f64::from(x) + 0.5, f64::from(y) + 0.5, 1.0);
                let dir: [f64; 3] = std::array::from_fn(|k| at[k] - camera.mount[k]);
                let hit = solids
                    .iter()
                    .enumerate()
                    .filter_map(|(i, s)| s.hit(camera.mount, dir).map(|h| (i, h)))
                    .min_by(|a, b| a.1.0.total_cmp(&b.1.0));
                let (d, c) = hit.map_or((0.0, [0, 0, 0]), |(i, (d, c))| {
                    if i == 0 {
                        bbox = [
                            bbox[0].min(x),
                            bbox[1].min(y),
                            bbox[2].max(x),
                            bbox[3].max(y),
                        ];
                    }
                    (d as f32, c)
                });
                rgb.extend_from_slice(&c);
                depth.extend_from_slice(&d.to_le_bytes());
            }
        }
        let frame = CameraFrame {
            width: camera.width,
            height: camera.height,
            rgb: RawBytes(rgb),
            depth: RawBytes(depth),
        };
        (frame, Detection { bbox, score: 1.0 })
    }

    /// A red box 6 × 8 × 12 cm on a brown table top at 0.75 m, a grey wall behind.
    fn can_on_a_table() -> Vec<Solid> {
        vec![
            Solid {
                low: [0.87, 0.06, 0.75],
                high: [0.93, 0.14, 0.87],
                colour: [200.0, 40.0, 40.0],
            },
            Solid {
                low: [0.6, -0.5, 0.7],
                high: [1.4, 0.5, 0.75],
                colour: [120.0, 90.0, 60.0],
            },
            Solid {
                low: [1.4, -2.0, 0.0],
                high: [1.5, 2.0, 2.5],
                colour: [150.0, 150.0, 150.0],
            },
        ]
    }

    #[test]
    fn an_object_on_a_table_is_measured_from_its_pixels() {
        let (frame, detection) = render(&can_on_a_table());
        let e = estimate(&detection, &frame, &camera(), [0.0; 3]).expect("an estimate");
        let [x, y, z] = e.position;
        assert!((x - 0.9).abs() < 0.015 && (y - 0.1).abs() < 0.015, "{e:?}");
        assert!((z - 0.81).abs() < 0.01, "{e:?}");
        assert!((e.bottom() - 0.75).abs() < 0.01, "{e:?}");
        // Its top seen from above: the footprint, 8 cm along y (its long side) and 6 along x.
        assert!((e.half_extents[0] - 0.04).abs() < 0.008, "{e:?}");
        assert!((e.half_extents[1] - 0.03).abs() < 0.008, "{e:?}");
        assert!((e.yaw - FRAC_PI_2).abs() < 0.05, "{e:?}");
        assert!((e.half_extents[2] - 0.06).abs() < 0.01, "{e:?}");
        assert_eq!(e.ceiling, None, "nothing over it");
        let info = e.target_info(7, "can", TargetKind::Object);
        let support = info.support.expect("a support");
        assert!(!support.inside && support.clearance == OPEN_CLEARANCE);
    }

    #[test]
    fn a_shelf_over_the_object_bounds_its_clearance() {
        let mut solids = can_on_a_table();
        solids.push(Solid {
            low: [0.85, -0.5, 0.95],
            high: [1.4, 0.5, 0.97],
            colour: [60.0, 120.0, 60.0],
        });
        let (frame, detection) = render(&solids);
        let e = estimate(&detection, &frame, &camera(), [0.0; 3]).expect("an estimate");
        let ceiling = e.ceiling.expect("the shelf is seen over the footprint");
        assert!((ceiling - 0.22).abs() < 0.015, "{e:?}");
        let support = e
            .target_info(7, "can", TargetKind::Object)
            .support
            .expect("support");
        assert!(support.inside, "under a shelf counts as inside");
    }

    #[test]
    fn an_estimate_follows_the_base_pose_and_refuses_a_cut_box() {
        let (frame, detection) = render(&can_on_a_table());
        let pose = [1.0, 2.0, std::f64::consts::FRAC_PI_2];
        let e = estimate(&detection, &frame, &camera(), pose).expect("an estimate");
        // The base turned a quarter left: its x axis is the world's y, and the box's long side
        // (along the base's y) lies along the world's x.
        assert!((e.position[0] - 0.9).abs() < 0.015, "{e:?}");
        assert!((e.position[1] - 2.9).abs() < 0.015, "{e:?}");
        assert!(e.yaw.abs() < 0.05, "{e:?}");
        let cut = Detection {
            bbox: [0, detection.bbox[1], detection.bbox[2], detection.bbox[3]],
            score: 1.0,
        };
        assert_eq!(estimate(&cut, &frame, &camera(), [0.0; 3]), None);
        let backwards = Detection {
            bbox: [50, 50, 40, 40],
            score: 1.0,
        };
        assert_eq!(estimate(&backwards, &frame, &camera(), [0.0; 3]), None);
    }

    #[test]
    fn hostile_frames_give_no_estimate() {
        let (frame, detection) = render(&can_on_a_table());
        let camera = camera();
        for bad in [f32::NAN, f32::INFINITY, 1e30, -1.0] {
            let mut broken = frame.clone();
            broken.depth = RawBytes(bad.to_le_bytes().repeat(broken.depth.0.len() / 4));
            assert_eq!(
                estimate(&detection, &broken, &camera, [0.0; 3]),
                None,
                "{bad}"
            );
        }
        let mut short = frame.clone();
        short.rgb.0.truncate(10);
        assert_eq!(estimate(&detection, &short, &camera, [0.0; 3]), None);
        for bbox in [[10, 10, 5000, 5000], [10, 10, u32::MAX, u32::MAX]] {
            let outside = Detection { bbox, score: 1.0 };
            assert_eq!(estimate(&outside, &frame, &camera, [0.0; 3]), None);
        }
        assert_eq!(Estimates::default().combined(0), None);
    }

    #[test]
    fn agreeing_estimates_outvote_a_stray_box() {
        let one = |x: f64, half: f64| ObjectEstimate {
            position: [x, 1.0, 0.8],
            yaw: 0.0,
            half_extents: [half, half, 0.05],
            ceiling: None,
        };
        let mut seen = Estimates::default();
        seen.add(one(3.0, 0.2));
        for (x, half) in [(1.0, 0.03), (1.02, 0.05), (1.01, 0.04)] {
            seen.add(one(x, half));
        }
        assert_eq!(seen.combined(4), None, "three agree, four are needed");
        let c = seen.combined(3).expect("three agree");
        assert_eq!(c.position[0], 1.01);
        assert_eq!(c.half_extents[0], 0.04);
        assert_eq!(seen.len(), 4);
        // Orientations are axes: just either side of a half turn average to the half turn.
        let mean = axis_mean([FRAC_PI_2 - 0.02, -FRAC_PI_2 + 0.04].into_iter());
        assert!((mean - (FRAC_PI_2 + 0.01)).abs() < 1e-9 || (mean + FRAC_PI_2 - 0.01).abs() < 1e-9);
    }
}
