//! Finding the target with the head camera before a pick under the perception observation.
//!
//! The base stands still while the camera's frames come in; every frame in which the detector
//! boxes the target whole gives an estimate of its box ([`crate::perceive`]). Once
//! [`AGREEING`] estimates agree, their combination becomes the target the grasp is planned on.
//! When no whole box comes for [`LOOK_AROUND_AFTER`] frames the base first backs away (at most
//! [`BACK_AWAY`]; a low object close by lies below the image, and from further off the camera
//! sees into a low shelf under the board above it), then turns on the spot, at most once round.
//! A box cut by the image's bottom starts the back-away at once; one cut by its side sets the
//! way the base turns. Meanwhile the lidar and the depth images build a map
//! ([`crate::explore::map::LocalMap`]) on which the pick then looks all round the object for a
//! stance, as it does on a privileged map.

use super::{Phase, State};
use crate::common::info as builtin_info;
use crate::explore::map::LocalMap;
use crate::geom::{wrap_angle, xy};
use crate::perceive::{Estimates, estimate};
use crate::phase::{Turn, base_move};
use crate::reposition::{BaseMove, BaseStep};
use homie_plugin_api::{
    Action, CameraModel, CameraRequest, Detection, RobotSpec, SkillCommand, SkillInfo,
    SkillObservation, SkillRequest,
};
use std::f64::consts::TAU;

/// The camera the skill asks for: 240 × 180 pixels, 10 frames a second.
pub const CAMERA: CameraRequest = CameraRequest {
    width: 240,
    height: 180,
    every_ticks: 3,
};
/// Frames whose estimates must agree before the grasp is planned on them.
pub const AGREEING: usize = 4;
/// Frames without a whole box after which the base moves to look for the target (backing away
/// first, then turning).
pub const LOOK_AROUND_AFTER: u32 = 5;
/// Frames the look may take in all (12 s at 10 frames a second).
pub const MAX_FRAMES: u32 = 120;
/// Turning rate while looking for the target, rad/s.
const LOOK_RATE: f64 = 0.6;
/// Farthest the base backs away to see the target, m.
pub const BACK_AWAY: f64 = 0.5;

/// The description of `look_pick`.
pub(super) fn info() -> SkillInfo {
    let mut info = builtin_info("look_pick", vec![Action::Pick]);
    info.perception = true;
    info.camera = Some(CAMERA);
    info.profiles.push("perception".to_string());
    info
}

/// How the base moves while looking.
#[derive(Debug)]
enum Motion {
    /// Standing still.
    Still,
    /// Backing away.
    Back(BaseMove),
    /// Turning on the spot.
    Turn,
}

/// The look's progress.
#[derive(Debug)]
pub(crate) struct Look {
    camera: Option<CameraModel>,
    /// What the lidar and the depth images showed, from the first tick on.
    map: Option<LocalMap>,
    /// Height up to which the depth images' points are obstacles: the base's top.
    overhead: f64,
    estimates: Estimates,
    frames: u32,
    /// Frames since the last whole box.
    unseen: u32,
    motion: Motion,
    /// Whether the base has backed away already.
    backed: bool,
    /// Whether the latest box was cut by the image's bottom.
    cut_below: bool,
    /// Angle turned so far, and the heading last seen.
    turned: f64,
    last: Option<f64>,
    /// Turning direction (+1 left, −1 right).
    side: f64,
}

impl Look {
    /// The look of an attempt asked for by `request` (which carries the granted camera).
    pub(crate) fn new(request: &SkillRequest) -> Look {
        Look {
            camera: request.camera,
            map: None,
            overhead: request.robot.base_height + 0.05,
            estimates: Estimates::default(),
            frames: 0,
            unseen: 0,
            motion: Motion::Still,
            backed: false,
            cut_below: false,
            turned: 0.0,
            last: None,
            side: 1.0,
        }
    }

    /// Adds the tick's frame, if it brought one: whether it brought a whole box.
    fn sense(&mut self, obs: &SkillObservation) -> bool {
        let map = self.map.get_or_insert_with(|| LocalMap::new(xy(obs.base)));
        map.add_scan(&obs.lidar, obs.base);
        let (Some(frame), Some(camera)) = (&obs.camera, &self.camera) else {
            return false;
        };
        self.frames += 1;
        let camera = *camera;
        // A frame of another size than the granted camera's is not used at all.
        let granted = frame.width == camera.width && frame.height == camera.height;
        if granted && frame.is_well_formed() {
            map.add_depth(frame, &camera, obs.base, self.overhead);
        }
        let detection = obs.detection.as_ref().filter(|_| granted);
        let usable = detection.and_then(|d| estimate(d, frame, &camera, obs.base));
        if let (Some(d), None) = (detection, usable) {
            self.cut(d, &camera);
        }
        match usable {
            Some(e) => {
                self.estimates.add(e);
                self.unseen = 0;
                self.cut_below = false;
                true
            }
            None => {
                self.unseen += 1;
                false
            }
        }
    }

    /// Notes where a box not seen whole is cut by the image: below, or on a side (which sets
    /// the way to turn).
    fn cut(&mut self, detection: &Detection, camera: &CameraModel) {
        let [x0, _, x1, y1] = detection.bbox;
        self.cut_below = y1.saturating_add(1) >= camera.height;
        if x0 == 0 {
            self.side = 1.0;
        } else if x1.saturating_add(1) >= camera.width {
            self.side = -1.0;
        }
    }

    /// The base command this tick: still while boxes come; else backing away (once), then
    /// turning (once round). `None` when there is nothing left to try.
    fn motion(
        &mut self,
        obs: &SkillObservation,
        whole: bool,
        robot: &RobotSpec,
    ) -> Option<[f64; 2]> {
        if let Some(last) = self.last {
            self.turned += wrap_angle(obs.base[2] - last).abs();
        }
        self.last = Some(obs.base[2]);
        if whole {
            self.motion = Motion::Still;
        }
        let lost = self.unseen >= LOOK_AROUND_AFTER || self.cut_below;
        if matches!(self.motion, Motion::Still) && lost {
            self.motion = if !self.backed {
                self.backed = true;
                let (s, c) = obs.base[2].sin_cos();
                let pose = [
                    obs.base[0] - c * BACK_AWAY,
                    obs.base[1] - s * BACK_AWAY,
                    obs.base[2],
                ];
                Motion::Back(base_move(pose, robot))
            } else if self.turned < TAU {
                Motion::Turn
            } else {
                return None;
            };
        }
        match &mut self.motion {
            Motion::Still => Some([0.0, 0.0]),
            Motion::Back(mv) => match mv.step(obs.base, &obs.lidar) {
                BaseStep::Moving(v) => Some(v),
                BaseStep::Arrived | BaseStep::Blocked => {
                    self.motion = Motion::Still;
                    self.unseen = 0;
                    self.cut_below = false;
                    Some([0.0, 0.0])
                }
            },
            Motion::Turn if self.turned < TAU => Some([0.0, self.side * LOOK_RATE]),
            Motion::Turn => None,
        }
    }
}

impl State {
    /// One tick of the look: the grasp is planned once enough frames agree on the target's box.
    pub(super) fn look(&mut self, look: &mut Look, obs: &SkillObservation) -> Turn<Phase> {
        let name = self.target.name.clone();
        if look.camera.is_none() {
            return Turn::fail("look_pick needs the head camera, and none was granted");
        }
        let whole = look.sense(obs);
        if whole && let Some(seen) = look.estimates.combined(AGREEING) {
            self.target = seen.target_info(self.target.id, &name, self.target.kind);
            self.perceived = true;
            self.grid = look
                .map
                .as_ref()
                .and_then(|m| m.inflated(self.robot.base_radius));
            return Turn::Enter(Phase::Plan);
        }
        match look
            .motion(obs, whole, &self.robot)
            .filter(|_| look.frames < MAX_FRAMES)
        {
            Some(base) => Turn::Reply(SkillCommand {
                base,
                ..SkillCommand::idle()
            }),
            None => Turn::fail(format!(
                "{name} was not made out: {} of {} frames showed it whole",
                look.estimates.len(),
                look.frames
            )),
        }
    }
}
