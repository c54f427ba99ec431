//! The perception observation (API 0.4): what a skill sees when the host withholds every pose.
//!
//! Under [`ObservationMode::Perception`] a skill is told its target's name and kind only (no
//! pose, no articulation, no surfaces) and gets no occupancy map: it must find the target with
//! its sensors. A skill that asks for the head camera in [`SkillInfo::camera`](crate::SkillInfo)
//! receives a [`CameraFrame`] (RGB and depth) every [`CameraRequest::every_ticks`] control ticks,
//! in either mode, with the intrinsics in [`SkillRequest::camera`](crate::SkillRequest), and,
//! under perception, a simulated detector's [`Detection`] of the target.
//!
//! ## Image encoding
//! Pixels never travel as JSON arrays of numbers. Both images are raw bytes, row-major, top row
//! first, and serialize as one base64 string each (standard alphabet, padded; [`RawBytes`]):
//! - `rgb`: 3 bytes per pixel (R, G, B), `width * height * 3` bytes;
//! - `depth`: one little-endian IEEE-754 `f32` per pixel, `width * height * 4` bytes: the
//!   distance along the optical axis to the nearest surface, m; `0.0` where nothing lies within
//!   [`CameraModel::max_depth`] of the camera.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// What a skill is told about its target and the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ObservationMode {
    /// Today's contract (EMMOE's "with background information"): exact target poses, surfaces,
    /// articulations and the scene's occupancy grid.
    #[default]
    Privileged,
    /// No target pose, no map: the target's name and kind, the sensors (lidar, odometry, joints,
    /// gripper), the camera if asked for, and the detector's bounding box.
    Perception,
}

impl ObservationMode {
    /// Its name in configurations and journals.
    pub fn name(self) -> &'static str {
        match self {
            ObservationMode::Privileged => "privileged",
            ObservationMode::Perception => "perception",
        }
    }

    /// Whether this is the default mode (for `skip_serializing_if`).
    pub fn is_privileged(&self) -> bool {
        *self == ObservationMode::Privileged
    }
}

/// Smallest image side a skill may ask for, pixels.
pub const CAMERA_MIN_SIDE: u32 = 16;
/// Largest image side a skill may ask for, pixels.
pub const CAMERA_MAX_SIDE: u32 = 640;
/// Largest number of pixels of one image (640 × 480).
pub const CAMERA_MAX_PIXELS: u32 = 640 * 480;

/// The head camera a skill asks for: image size and rate. The field of view is fixed at 90°
/// horizontally; the vertical one follows from the aspect ratio.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CameraRequest {
    /// Image width, pixels, in [`CAMERA_MIN_SIDE`]`..=`[`CAMERA_MAX_SIDE`].
    pub width: u32,
    /// Image height, pixels, in the same range; `width * height` at most
    /// [`CAMERA_MAX_PIXELS`].
    pub height: u32,
    /// A frame every this many control ticks (1: every tick), in `1..=`[`CONTROL_HZ`](crate::CONTROL_HZ).
    pub every_ticks: u32,
}

impl CameraRequest {
    /// The first field out of its documented range, with what it must be.
    pub fn problem(&self) -> Option<(&'static str, &'static str)> {
        let side = CAMERA_MIN_SIDE..=CAMERA_MAX_SIDE;
        if !side.contains(&self.width) {
            Some(("width", "must be 16 to 640 pixels"))
        } else if !side.contains(&self.height) {
            Some(("height", "must be 16 to 640 pixels"))
        } else if self.width * self.height > CAMERA_MAX_PIXELS {
            Some(("height", "makes more than 640 × 480 pixels"))
        } else if !(1..=crate::CONTROL_HZ).contains(&self.every_ticks) {
            Some(("every_ticks", "must be 1 to 30 ticks"))
        } else {
            None
        }
    }
}

/// The camera a skill was granted, told in the request: a pinhole model and its mounting.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraModel {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// A frame every this many control ticks, from tick 0.
    pub every_ticks: u32,
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels (from the left edge of the image).
    pub cx: f64,
    /// Principal point y, pixels (from the top edge).
    pub cy: f64,
    /// Optical centre in the base frame, m.
    pub mount: [f64; 3],
    /// Downward tilt of the optical axis below the horizon, rad (the axis points along the base
    /// heading, tilted down; image x grows to the robot's right, image y downwards).
    pub pitch_down: f64,
    /// Sight range, m: a surface farther than this from the optical centre (along the pixel's
    /// ray, so the image's corners reach less deep than its centre) is not seen (depth 0).
    pub max_depth: f64,
}

impl CameraModel {
    /// The camera-frame ray of pixel `(u, v)` at depth 1: `[right, down, forward]`.
    pub fn ray(&self, u: f64, v: f64) -> [f64; 3] {
        [(u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0]
    }

    /// The point seen at pixel `(u, v)` at depth `depth`, in the base frame.
    pub fn base_point(&self, u: f64, v: f64, depth: f64) -> [f64; 3] {
        let [r, d, _] = self.ray(u, v).map(|c| c * depth);
        let (s, c) = self.pitch_down.sin_cos();
        // Optical axis: forward tilted down; image down: down tilted forward.
        let forward = depth * c - d * s;
        let up = -depth * s - d * c;
        [
            self.mount[0] + forward,
            self.mount[1] - r,
            self.mount[2] + up,
        ]
    }
}

/// One frame of the head camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CameraFrame {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Colour: R, G, B bytes per pixel, row-major, top row first.
    pub rgb: RawBytes,
    /// Depth: a little-endian `f32` per pixel, m (0: nothing within range).
    pub depth: RawBytes,
}

impl CameraFrame {
    /// Whether both images have the sizes their width and height imply.
    pub fn is_well_formed(&self) -> bool {
        let pixels = self.width as usize * self.height as usize;
        self.rgb.0.len() == pixels * 3 && self.depth.0.len() == pixels * 4
    }

    /// Depth at pixel `(x, y)`, m (0: nothing); `None` outside the image or for a malformed
    /// frame.
    pub fn depth_at(&self, x: u32, y: u32) -> Option<f32> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let at = (y as usize * self.width as usize + x as usize) * 4;
        let bytes = self.depth.0.get(at..at + 4)?;
        Some(f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]))
    }

    /// Colour at pixel `(x, y)`; `None` outside the image or for a malformed frame.
    pub fn rgb_at(&self, x: u32, y: u32) -> Option<[u8; 3]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let at = (y as usize * self.width as usize + x as usize) * 3;
        let bytes = self.rgb.0.get(at..at + 3)?;
        Some([bytes[0], bytes[1], bytes[2]])
    }
}

/// The simulated detector's answer for the target: a bounding box in the image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// `[x_min, y_min, x_max, y_max]`, pixels, inclusive of the pixels at both ends.
    pub bbox: [u32; 4],
    /// The detector's confidence in `(0, 1]`.
    pub score: f64,
}

impl Detection {
    /// Centre of the box, pixels (pixel centres at `i + 0.5`).
    pub fn center(&self) -> [f64; 2] {
        let [x0, y0, x1, y1] = self.bbox.map(f64::from);
        [(x0 + x1 + 1.0) / 2.0, (y0 + y1 + 1.0) / 2.0]
    }
}

/// Raw bytes that serialize as one base64 string (standard alphabet, padded).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RawBytes(pub Vec<u8>);

impl Serialize for RawBytes {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use base64::Engine;
        serializer.serialize_str(&base64::engine::general_purpose::STANDARD.encode(&self.0))
    }
}

impl<'de> Deserialize<'de> for RawBytes {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<RawBytes, D::Error> {
        use base64::Engine;
        let text = std::borrow::Cow::<'de, str>::deserialize(deserializer)?;
        base64::engine::general_purpose::STANDARD
            .decode(text.as_bytes())
            .map(RawBytes)
            .map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raw_bytes_travel_as_base64() {
        let frame = CameraFrame {
            width: 1,
            height: 1,
            rgb: RawBytes(vec![255, 0, 7]),
            depth: RawBytes(1.5f32.to_le_bytes().to_vec()),
        };
        let json = serde_json::to_string(&frame).expect("json");
        assert_eq!(
            json,
            r#"{"width":1,"height":1,"rgb":"/wAH","depth":"AADAPw=="}"#
        );
        let back: CameraFrame = serde_json::from_str(&json).expect("parse");
        assert_eq!(back, frame);
        assert!(back.is_well_formed());
        assert_eq!(back.depth_at(0, 0), Some(1.5));
        assert_eq!(back.rgb_at(0, 0), Some([255, 0, 7]));
        assert_eq!(back.depth_at(1, 0), None);
        assert!(serde_json::from_str::<RawBytes>(r#""not base64!""#).is_err());
    }

    #[test]
    fn camera_requests_are_bounded_field_by_field() {
        let ok = CameraRequest {
            width: 128,
            height: 96,
            every_ticks: 3,
        };
        assert_eq!(ok.problem(), None);
        let field = |r: CameraRequest| r.problem().map(|p| p.0);
        assert_eq!(field(CameraRequest { width: 8, ..ok }), Some("width"));
        assert_eq!(field(CameraRequest { height: 641, ..ok }), Some("height"));
        let big = CameraRequest {
            width: 640,
            height: 640,
            ..ok
        };
        assert_eq!(field(big), Some("height"));
        assert_eq!(
            field(CameraRequest {
                every_ticks: 0,
                ..ok
            }),
            Some("every_ticks")
        );
    }

    #[test]
    fn a_pixel_back_projects_through_the_mounting() {
        let camera = CameraModel {
            width: 100,
            height: 100,
            every_ticks: 1,
            fx: 50.0,
            fy: 50.0,
            cx: 50.0,
            cy: 50.0,
            mount: [0.1, 0.0, 1.0],
            pitch_down: 0.0,
            max_depth: 8.0,
        };
        let centre = camera.base_point(50.0, 50.0, 2.0);
        assert!((centre[0] - 2.1).abs() < 1e-12 && centre[1].abs() < 1e-12);
        assert!((centre[2] - 1.0).abs() < 1e-12);
        // The right edge of the image is 45° to the right; the bottom edge 45° down.
        let right = camera.base_point(100.0, 50.0, 2.0);
        assert!((right[1] + 2.0).abs() < 1e-12);
        let down = camera.base_point(50.0, 100.0, 2.0);
        assert!((down[2] + 1.0).abs() < 1e-12);
        // Tilted 90° down, the optical axis points at the floor.
        let floor = CameraModel {
            pitch_down: std::f64::consts::FRAC_PI_2,
            ..camera
        }
        .base_point(50.0, 50.0, 1.0);
        assert!((floor[0] - 0.1).abs() < 1e-12 && floor[2].abs() < 1e-12);
    }
}
