//! Where the target is, from the detector's boxes and the depth under them: each box gives one
//! sighting (a point in the odometry frame); a target counts as found only where several
//! sightings agree, so a detector's occasional box around something else leads nowhere.

use homie_plugin_api::kinematics::base_to_world;
use homie_plugin_api::{CameraFrame, CameraModel, Detection, TargetKind};

/// Sightings within this distance of each other (in the plane) agree, m.
const AGREE: f64 = 0.5;
/// Agreeing sightings needed, among the sightings of the last [`WINDOW`] frames, to lock onto
/// a target: the true target is boxed in nearly every frame that shows it, a wrong box only now
/// and then.
const CONFIRMATIONS: usize = 5;
/// Frames a confirmation may span.
const WINDOW: u64 = 10;
/// Sightings kept (the latest).
const KEPT: usize = 120;

/// The point a detection shows, in the odometry frame: the median depth of the central half of
/// the box's bottom quarter (where an object meets its support, furniture the floor: never the
/// background behind a thin object), back-projected through that region's centre. For a room,
/// whose box covers its floor, the box's centre. `None` when the region shows no depth.
pub fn sighting(
    detection: &Detection,
    frame: &CameraFrame,
    camera: &CameraModel,
    pose: [f64; 3],
    kind: TargetKind,
) -> Option<[f64; 3]> {
    let [x0, y0, x1, y1] = detection.bbox;
    let (w, h) = (x1.saturating_sub(x0), y1.saturating_sub(y0));
    let (rows, columns) = if kind == TargetKind::Room {
        (
            y0 + h * 3 / 8..=y0 + h * 5 / 8,
            x0 + w * 3 / 8..=x0 + w * 5 / 8,
        )
    } else {
        (y1 - h / 4..=y1, x0 + w / 4..=x1 - w / 4)
    };
    let mut depths: Vec<f32> = Vec::new();
    for y in rows.clone() {
        for x in columns.clone() {
            if let Some(d) = frame.depth_at(x, y).filter(|d| *d > 0.0) {
                depths.push(d);
            }
        }
    }
    if depths.is_empty() {
        return None;
    }
    depths.sort_by(f32::total_cmp);
    let depth = f64::from(depths[depths.len() / 2]);
    let u = f64::from(columns.start() + columns.end() + 1) / 2.0;
    let v = f64::from(rows.start() + rows.end() + 1) / 2.0;
    let local = camera.base_point(u, v, depth);
    Some(base_to_world(pose, local))
}

/// The sightings of one attempt, and the target they locked onto.
#[derive(Debug, Clone, Default)]
pub struct Sightings {
    /// Frame number and point of each sighting.
    points: Vec<(u64, [f64; 3])>,
    /// Frames seen.
    frames: u64,
    /// The locked target, if any.
    locked: Option<[f64; 3]>,
    /// Targets found wrong (nothing is detected there from close by).
    rejected: Vec<[f64; 3]>,
}

fn agree(a: &[f64; 3], b: &[f64; 3]) -> bool {
    (a[0] - b[0]).hypot(a[1] - b[1]) <= AGREE
}

fn mean<'a>(points: impl Iterator<Item = &'a [f64; 3]>) -> Option<[f64; 3]> {
    let points: Vec<&[f64; 3]> = points.collect();
    let n = points.len() as f64;
    (!points.is_empty())
        .then(|| std::array::from_fn(|k| points.iter().map(|q| q[k]).sum::<f64>() / n))
}

impl Sightings {
    /// Records one camera frame and, if the detector boxed something, its sighting.
    pub fn add_frame(&mut self, sighting: Option<[f64; 3]>) {
        self.frames += 1;
        let Some(p) = sighting.filter(|p| !self.rejected.iter().any(|r| agree(p, r))) else {
            return;
        };
        if self.points.len() == KEPT {
            self.points.remove(0);
        }
        self.points.push((self.frames, p));
        if self.locked.is_none() {
            let recent: Vec<&[f64; 3]> = self
                .points
                .iter()
                .filter(|(frame, _)| frame + WINDOW > self.frames)
                .map(|(_, q)| q)
                .collect();
            let group = recent.iter().filter(|q| agree(&p, q)).count();
            if group >= CONFIRMATIONS {
                self.locked = mean(recent.into_iter().filter(|q| agree(&p, q)));
            }
        }
    }

    /// The target's estimated position: the mean of the sightings that agree with the locked
    /// target.
    pub fn target(&self) -> Option<[f64; 3]> {
        let locked = self.locked?;
        mean(
            self.points
                .iter()
                .map(|(_, q)| q)
                .filter(|q| agree(&locked, q)),
        )
        .or(Some(locked))
    }

    /// Whether the latest of the last `frames` frames brought a sighting of the target.
    pub fn seen_within(&self, frames: u64) -> bool {
        let Some(target) = self.target() else {
            return false;
        };
        self.points
            .iter()
            .rev()
            .take_while(|(frame, _)| frame + frames > self.frames)
            .any(|(_, q)| agree(&target, q))
    }

    /// Gives up the locked target as wrong: its sightings are forgotten and new ones there are
    /// ignored.
    pub fn reject(&mut self) {
        if let Some(target) = self.target() {
            self.points.retain(|(_, q)| !agree(&target, q));
            self.rejected.push(target);
        }
        self.locked = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use homie_plugin_api::RawBytes;

    #[test]
    fn a_target_needs_agreeing_sightings_in_a_few_frames_and_ignores_strays() {
        let mut s = Sightings::default();
        // Strays: the same wrong place, but spread over many frames.
        for k in 0..40 {
            s.add_frame((k % 10 == 0).then_some([5.0, -2.0, 0.5]));
        }
        assert_eq!(s.target(), None);
        for k in 0..5 {
            s.add_frame(Some([1.0 + 0.01 * f64::from(k), 1.0, 0.5]));
        }
        let t = s.target().expect("five agree");
        assert!((t[0] - 1.02).abs() < 1e-9 && (t[1] - 1.0).abs() < 1e-9);
        assert!(s.seen_within(1));
        s.add_frame(None);
        assert!(!s.seen_within(1) && s.seen_within(2));
        s.reject();
        assert_eq!(s.target(), None);
        for _ in 0..10 {
            s.add_frame(Some([1.0, 1.0, 0.5]));
        }
        assert_eq!(s.target(), None, "a rejected place stays rejected");
    }

    #[test]
    fn a_box_back_projects_through_its_depth() {
        let camera = CameraModel {
            width: 20,
            height: 20,
            every_ticks: 1,
            fx: 10.0,
            fy: 10.0,
            cx: 10.0,
            cy: 10.0,
            mount: [0.0, 0.0, 1.0],
            pitch_down: 0.0,
            max_depth: 8.0,
        };
        let depth: Vec<u8> = (0..400).flat_map(|_| 2.0f32.to_le_bytes()).collect();
        let frame = CameraFrame {
            width: 20,
            height: 20,
            rgb: RawBytes(vec![0; 1200]),
            depth: RawBytes(depth),
        };
        let detection = Detection {
            bbox: [8, 8, 11, 11],
            score: 1.0,
        };
        // (The region: rows 11..=11, columns 8..=11, centred on pixel (10, 11.5).)
        let p = sighting(
            &detection,
            &frame,
            &camera,
            [1.0, 0.0, 0.0],
            TargetKind::Object,
        )
        .expect("depth under the box");
        assert!((p[0] - 3.0).abs() < 1e-9 && p[1].abs() < 1e-9, "{p:?}");
        assert!((p[2] - 0.7).abs() < 1e-9, "{p:?}");
    }
}
