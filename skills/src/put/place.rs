//! Planning a placement: how the held object sits in the gripper, the grasp point that puts it
//! somewhere, the spots of the place's surfaces that fit it, and the staged motion onto the
//! best reachable spot.

use super::{
    FINGERS_EDGE_MARGIN, PRE_PLACE, RELEASE_GAP, SPOT_MARGIN, SPOT_STEP, TOP_DOWN_CLEARANCE,
    TOP_MARGIN,
};
use crate::geom::{box_support, dist2, from_box_frame, normalize2, to_box_frame, wrap_angle, xy};
use crate::ik;
use homie_plugin_api::kinematics::{base_to_world, world_to_base};
use homie_plugin_api::{JointKind, RobotSpec, SkillObservation, Surface, TargetInfo};
use std::f64::consts::FRAC_PI_2;

/// How the held object sits in the gripper, measured at the start of the attempt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldOffset {
    /// Offset of the object's centre from the grasp point, in the frame turned by the gripper's
    /// yaw (x along the arm's direction, z up).
    pub offset: [f64; 3],
    /// The object's yaw minus the gripper's yaw.
    pub yaw: f64,
}

impl HeldOffset {
    /// Measures the offset from an observation.
    pub fn measure(obs: &SkillObservation) -> HeldOffset {
        let yaw = obs.base[2] + obs.arm[1];
        let (s, c) = yaw.sin_cos();
        let d = [
            obs.target.position[0] - obs.grasp_point[0],
            obs.target.position[1] - obs.grasp_point[1],
            obs.target.position[2] - obs.grasp_point[2],
        ];
        HeldOffset {
            offset: [c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]],
            yaw: wrap_angle(obs.target.yaw - yaw),
        }
    }

    /// The world offset for a gripper yaw.
    pub fn world(&self, gripper_yaw: f64) -> [f64; 3] {
        let (s, c) = gripper_yaw.sin_cos();
        let o = self.offset;
        [c * o[0] - s * o[1], s * o[0] + c * o[1], o[2]]
    }
}

/// The grasp point that puts the held object's centre at `center`, and the gripper's yaw
/// there (fixed-point iteration: the arm's yaw depends on the grasp point).
pub fn grasp_for(
    robot: &RobotSpec,
    base: [f64; 3],
    center: [f64; 3],
    held: &HeldOffset,
) -> ([f64; 3], f64) {
    let shoulder = robot.arm.shoulder;
    let mut g = center;
    let mut yaw = base[2];
    for _ in 0..8 {
        let local = world_to_base(base, g);
        yaw = base[2] + (local[1] - shoulder[1]).atan2(local[0] - shoulder[0]);
        let w = held.world(yaw);
        g = [center[0] - w[0], center[1] - w[1], center[2] - w[2]];
    }
    (g, yaw)
}

/// Where a surface may not be used: the pulled-out part of a drawer and the handle's reach.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Keepouts {
    /// For a drawer: its slide axis (horizontal unit vector) and how far it is pulled out.
    pub exposed: Option<([f64; 2], f64)>,
    /// A handle: its horizontal position and the radius around it to keep the object out of.
    pub handle: Option<([f64; 2], f64)>,
    /// Distance kept from the surface's edges and a drawer's front, m (at least
    /// [`SPOT_MARGIN`]).
    pub edge_margin: f64,
}

/// Corners of a planar box.
fn corners(center: [f64; 2], yaw: f64, half: [f64; 2]) -> [[f64; 2]; 4] {
    [[1.0, 1.0], [1.0, -1.0], [-1.0, -1.0], [-1.0, 1.0]]
        .map(|k| from_box_frame(center, yaw, [k[0] * half[0], k[1] * half[1]]))
}

/// Whether the object's footprint (box `half` at `yaw`, centred at `center`) fits on `surface`.
pub fn spot_fits(
    surface: &Surface,
    center: [f64; 2],
    yaw: f64,
    half: [f64; 2],
    keep: &Keepouts,
) -> bool {
    let sc = xy(surface.center);
    let cs = corners(center, yaw, half);
    let margin = keep.edge_margin.max(SPOT_MARGIN);
    let inside = cs.iter().all(|p| {
        let l = to_box_frame(sc, surface.yaw, *p);
        l[0].abs() <= surface.half_size[0] - margin && l[1].abs() <= surface.half_size[1] - margin
    });
    if !inside {
        return false;
    }
    if let Some((axis, out)) = keep.exposed {
        // The drawer's front is the surface's farthest extent along the slide axis.
        let front = corners(sc, surface.yaw, surface.half_size)
            .iter()
            .map(|p| p[0] * axis[0] + p[1] * axis[1])
            .fold(f64::NEG_INFINITY, f64::max);
        if cs
            .iter()
            .any(|p| p[0] * axis[0] + p[1] * axis[1] < front - out + margin)
        {
            return false;
        }
    }
    let clear = |p: [f64; 2], r: f64| crate::geom::box_distance(p, center, yaw, half) >= r;
    surface
        .occupied
        .iter()
        .all(|o| clear([o[0], o[1]], o[2].max(0.0) + SPOT_MARGIN))
        && keep.handle.is_none_or(|(h, r)| clear(h, r))
}

/// Candidate centres on a surface, nearest to `prefer` first (a grid of `step` spacing over the
/// rectangle shrunk by `inset`).
pub fn candidate_spots(
    surface: &Surface,
    inset: f64,
    step: f64,
    prefer: [f64; 2],
) -> Vec<[f64; 2]> {
    let (hx, hy) = (surface.half_size[0] - inset, surface.half_size[1] - inset);
    if hx < 0.0 || hy < 0.0 || step.is_nan() || step <= 0.0 {
        return vec![];
    }
    let nx = (hx / step).floor() as i64;
    let ny = (hy / step).floor() as i64;
    let mut out: Vec<[f64; 2]> = (-nx..=nx)
        .flat_map(|i| (-ny..=ny).map(move |j| (i, j)))
        .map(|(i, j)| {
            from_box_frame(
                xy(surface.center),
                surface.yaw,
                [i as f64 * step, j as f64 * step],
            )
        })
        .collect();
    out.sort_by(|a, b| {
        dist2(*a, prefer)
            .total_cmp(&dist2(*b, prefer))
            .then(a[0].total_cmp(&b[0]))
            .then(a[1].total_cmp(&b[1]))
    });
    out
}

/// A planned placement, in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacePlan {
    /// Index of the surface in the place's list.
    pub surface: usize,
    /// Where the object's centre goes (xy).
    pub spot: [f64; 2],
    /// Height of the surface plane.
    pub surface_z: f64,
    /// Whether the object comes down from above (else it is inserted horizontally).
    pub top_down: bool,
    /// Gripper pitch.
    pub pitch: f64,
    /// Half height of the object.
    pub half_height: f64,
    /// Where the object's centre goes, stage by stage (the last is the release pose).
    pub stages: Vec<[f64; 3]>,
    /// Grasp points after the release.
    pub retract: Vec<[f64; 3]>,
}

/// How the object comes onto its spot, in the order they are tried: the first two of each kind
/// only with the fingers ([`PlaceContext::fingers`]), and only where they apply.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Approach {
    /// Top-down, carried over the place's top first ([`PlaceContext::transfer_height`]).
    OverTheTop,
    /// Top-down, from in front of a container's opening ([`PlaceContext::entry`]).
    Through,
    /// Top-down: down from [`PRE_PLACE`] above the release.
    Above,
    /// Horizontally onto a shelf, along the container's opening ([`PlaceContext::entry`]).
    InsertThrough,
    /// Horizontally onto a shelf, from the arm's side.
    Insert,
}

/// The object's centres stage by stage (the last is the release pose), and the grasp points of
/// the retreat after the release.
type Stages = (Vec<[f64; 3]>, Vec<[f64; 3]>);

impl Approach {
    const TOP_DOWN: [Approach; 3] = [Approach::OverTheTop, Approach::Through, Approach::Above];
    const INSERTION: [Approach; 2] = [Approach::InsertThrough, Approach::Insert];
}

/// Everything the planner needs to know about the held object and the place.
#[derive(Debug, Clone)]
pub struct PlaceContext<'a> {
    /// The robot.
    pub robot: &'a RobotSpec,
    /// The held object.
    pub object: &'a TargetInfo,
    /// Where it goes.
    pub place: &'a TargetInfo,
    /// How far the place's drawer is pulled out now, if it is one.
    pub drawer_out: Option<f64>,
    /// The place's handle now, if it has one.
    pub handle: Option<[f64; 3]>,
    /// How the object sits in the gripper.
    pub held: HeldOffset,
    /// The physical grasp, whose fingers hold the object by friction alone, so that a knock
    /// against a basket's rim, a sink's edge, a sofa's arm or a cabinet's frame loosens them:
    /// the object is carried over the place's top ([`PlaceContext::transfer_height`]) and kept
    /// [`FINGERS_EDGE_MARGIN`] from the surface's edges.
    pub fingers: bool,
}

impl PlaceContext<'_> {
    fn half(&self) -> [f64; 2] {
        [self.object.half_extents[0], self.object.half_extents[1]]
    }

    fn keepouts(&self, surface: &Surface) -> Keepouts {
        let exposed = self.place.joint.as_ref().and_then(|j| {
            (j.kind == JointKind::Prismatic)
                .then(|| normalize2([j.axis[0], j.axis[1]]))
                .flatten()
                .map(|axis| (axis, self.drawer_out.unwrap_or(j.position)))
        });
        // A gripper closing within the grasp radius of the handle must not find the object:
        // keep the object's footprint out of that sphere where it reaches the object's height.
        let handle = self
            .handle
            .or_else(|| self.place.joint.as_ref().map(|j| j.handle))
            .map(|h| {
                let r = self.robot.grasp_radius + 0.02;
                let top = surface.center[2] + 2.0 * self.object.half_extents[2];
                let dz = (h[2] - top).max(surface.center[2] - h[2]).max(0.0);
                ([h[0], h[1]], (r * r - dz * dz).max(0.0).sqrt())
            });
        let edge_margin = if self.fingers {
            FINGERS_EDGE_MARGIN
        } else {
            SPOT_MARGIN
        };
        Keepouts {
            exposed,
            handle,
            edge_margin,
        }
    }

    fn top_down(&self, s: &Surface) -> bool {
        let height = 2.0 * self.object.half_extents[2];
        let drawer = self
            .place
            .joint
            .as_ref()
            .is_some_and(|j| j.kind == JointKind::Prismatic);
        !s.inside || s.clearance >= height + TOP_DOWN_CLEARANCE || drawer
    }

    /// The height of the object's centre for carrying it over the place's top before a
    /// top-down placement on `s`: [`TOP_MARGIN`] above the top of the place's bounding box (a
    /// basket's rim, a sink's edge, a sofa's back). `None` when [`PlaceContext::fingers`]
    /// is off, when the free space above `s` does not reach that high (a shelf inside a
    /// cabinet: the object goes in through the front), or when it is no higher than the usual
    /// approach, [`PRE_PLACE`] above the release.
    pub fn transfer_height(&self, s: &Surface) -> Option<f64> {
        if !self.fingers {
            return None;
        }
        let hz = self.object.half_extents[2];
        let release = s.center[2] + hz + RELEASE_GAP;
        let top = self.place.position[2] + self.place.half_extents[2] + hz + TOP_MARGIN;
        let ceiling = s.center[2] + s.clearance - hz - TOP_MARGIN;
        (top <= ceiling && top > release + PRE_PLACE + 0.01).then_some(top)
    }

    /// For the physical grasp and a surface inside a container with a door (not a drawer):
    /// the point (xy) in front of the opening from which the object goes in straight along the
    /// opening's normal to `spot`, outside the place's bounding box by the object's radius and
    /// [`TOP_MARGIN`]. Coming in at a slant from wherever the base stands, the object would
    /// brush the frame.
    pub fn entry(&self, s: &Surface, spot: [f64; 2]) -> Option<[f64; 2]> {
        if !self.fingers || !s.inside || s.on_link {
            return None;
        }
        let p = self.place;
        let front = crate::approach::closed_front(p.joint.as_ref()?)?;
        // The normal of the bounding box's face the front points through.
        let local = to_box_frame([0.0, 0.0], p.yaw, front);
        let axis = if local[0].abs() >= local[1].abs() {
            [local[0].signum(), 0.0]
        } else {
            [0.0, local[1].signum()]
        };
        let normal = from_box_frame([0.0, 0.0], p.yaw, axis);
        let half = [p.half_extents[0], p.half_extents[1]];
        let out = box_support(p.yaw, half, normal)
            - (spot[0] - p.position[0]) * normal[0]
            - (spot[1] - p.position[1]) * normal[1];
        let d = out.max(0.0) + self.half()[0].hypot(self.half()[1]) + TOP_MARGIN;
        Some([spot[0] + normal[0] * d, spot[1] + normal[1] * d])
    }

    /// Free spots of every surface with the object's current yaw (for choosing where to drive).
    pub fn any_free_spot(&self, prefer: [f64; 2], object_yaw: f64) -> Option<[f64; 2]> {
        let half = self.half();
        self.place.surfaces.iter().find_map(|s| {
            let keep = self.keepouts(s);
            candidate_spots(s, half[0].min(half[1]), SPOT_STEP, prefer)
                .into_iter()
                .find(|c| spot_fits(s, *c, object_yaw, half, &keep))
        })
    }

    /// The best placement reachable from `base`, trying spots at `step` spacing; at most
    /// `limit` fitting spots are tried per surface.
    pub fn plan(&self, base: [f64; 3], step: f64, limit: usize) -> Option<PlacePlan> {
        let prefer = {
            let (s, c) = base[2].sin_cos();
            [base[0] + 0.75 * c, base[1] + 0.75 * s]
        };
        let half = self.half();
        let mut best: Option<(f64, PlacePlan)> = None;
        for (i, s) in self.place.surfaces.iter().enumerate() {
            let top = self.top_down(s);
            let hz = self.object.half_extents[2];
            if !top && s.clearance < 2.0 * hz + RELEASE_GAP + 0.04 {
                continue;
            }
            let keep = self.keepouts(s);
            let pitches: &[f64] = if top {
                &[-FRAC_PI_2, -1.3, -1.0]
            } else {
                &[0.0, -0.2, 0.2, -0.4]
            };
            let approaches: &[Approach] = if top {
                &Approach::TOP_DOWN
            } else {
                &Approach::INSERTION
            };
            let mut tried = 0;
            for c in candidate_spots(s, half[0].min(half[1]), step, prefer) {
                let z = s.center[2] + hz + RELEASE_GAP;
                let (_, gripper_yaw) = grasp_for(self.robot, base, [c[0], c[1], z], &self.held);
                if !spot_fits(s, c, gripper_yaw + self.held.yaw, half, &keep) {
                    continue;
                }
                tried += 1;
                if tried > limit {
                    break;
                }
                let found = pitches.iter().find_map(|&pitch| {
                    approaches
                        .iter()
                        .find_map(|&a| self.plan_spot(base, i, s, c, a, pitch))
                });
                if let Some(plan) = found {
                    let cost = dist2(c, prefer);
                    if best.as_ref().is_none_or(|(b, _)| cost < *b) {
                        best = Some((cost, plan));
                    }
                    break;
                }
            }
        }
        best.map(|(_, p)| p)
    }

    /// The object's centre stage by stage down onto `spot` (release height `z`), and the grasp
    /// points of the retreat after the release, for a top-down `approach`; `None` where it does
    /// not apply.
    fn top_down_stages(
        &self,
        base: [f64; 3],
        s: &Surface,
        spot: [f64; 2],
        z: f64,
        approach: Approach,
    ) -> Option<Stages> {
        let mut stages = vec![[spot[0], spot[1], z + PRE_PLACE], [spot[0], spot[1], z]];
        match approach {
            Approach::OverTheTop => stages.insert(0, [spot[0], spot[1], self.transfer_height(s)?]),
            Approach::Through => {
                let entry = self.entry(s, spot)?;
                stages.insert(0, [entry[0], entry[1], z + PRE_PLACE]);
            }
            _ => {}
        }
        let release = grasp_for(self.robot, base, stages[stages.len() - 1], &self.held).0;
        Some((
            stages,
            vec![[release[0], release[1], release[2] + PRE_PLACE]],
        ))
    }

    /// Like [`PlaceContext::top_down_stages`] for a horizontal insertion onto a shelf.
    fn insertion_stages(
        &self,
        base: [f64; 3],
        s: &Surface,
        spot: [f64; 2],
        z: f64,
        approach: Approach,
    ) -> Option<Stages> {
        let (u, out) = if approach == Approach::InsertThrough {
            let entry = self.entry(s, spot)?;
            (
                normalize2([spot[0] - entry[0], spot[1] - entry[1]])?,
                dist2(entry, spot),
            )
        } else {
            let shoulder = base_to_world(base, self.robot.arm.shoulder);
            let u = normalize2([spot[0] - shoulder[0], spot[1] - shoulder[1]])?;
            let r = self.half()[0].hypot(self.half()[1]);
            (u, insertion_distance(s, spot, u) + r + 0.06)
        };
        let lifted = z + 0.015;
        let stages = vec![
            [spot[0] - u[0] * out, spot[1] - u[1] * out, lifted],
            [spot[0], spot[1], lifted],
            [spot[0], spot[1], z],
        ];
        let release = grasp_for(self.robot, base, stages[2], &self.held).0;
        let retract = [
            release[0] - u[0] * out,
            release[1] - u[1] * out,
            release[2] + 0.01,
        ];
        Some((stages, vec![retract]))
    }

    fn plan_spot(
        &self,
        base: [f64; 3],
        index: usize,
        s: &Surface,
        spot: [f64; 2],
        approach: Approach,
        pitch: f64,
    ) -> Option<PlacePlan> {
        let hz = self.object.half_extents[2];
        let z = s.center[2] + hz + RELEASE_GAP;
        let g = |c: [f64; 3]| grasp_for(self.robot, base, c, &self.held).0;
        let (stages, retract) = if Approach::INSERTION.contains(&approach) {
            self.insertion_stages(base, s, spot, z, approach)?
        } else {
            self.top_down_stages(base, s, spot, z, approach)?
        };
        let arm = &self.robot.arm;
        let ok = stages
            .iter()
            .map(|c| g(*c))
            .chain(retract.iter().copied())
            .all(|p| ik::solve(arm, world_to_base(base, p), pitch, None).is_some());
        ok.then(|| PlacePlan {
            surface: index,
            spot,
            surface_z: s.center[2],
            top_down: !Approach::INSERTION.contains(&approach),
            pitch,
            half_height: hz,
            stages,
            retract,
        })
    }
}

/// Distance from `spot` to the edge of the surface rectangle going along `-u`.
fn insertion_distance(s: &Surface, spot: [f64; 2], u: [f64; 2]) -> f64 {
    let l = to_box_frame(xy(s.center), s.yaw, spot);
    let (sn, cs) = s.yaw.sin_cos();
    let d = [-(cs * u[0] + sn * u[1]), -(-sn * u[0] + cs * u[1])];
    let exit = |p: f64, d: f64, h: f64| {
        if d > 1e-9 {
            (h - p) / d
        } else if d < -1e-9 {
            (-h - p) / d
        } else {
            f64::INFINITY
        }
    };
    exit(l[0], d[0], s.half_size[0])
        .min(exit(l[1], d[1], s.half_size[1]))
        .clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::dist3;
    use homie_plugin_api::{JointInfo, TargetKind};

    fn surface(occupied: Vec<[f64; 3]>) -> Surface {
        Surface {
            center: [1.0, 1.0, 0.7],
            yaw: 0.0,
            half_size: [0.22, 0.22],
            inside: true,
            closed: false,
            on_link: true,
            clearance: 1.0,
            occupied,
        }
    }

    #[test]
    fn footprints_fit_between_occupied_circles() {
        // A spoon (circle of 0.081) near the front; a banana lying along x fits behind it.
        let s = surface(vec![[1.0, 0.92, 0.081]]);
        let keep = Keepouts::default();
        let half = [0.09, 0.02];
        assert!(
            !spot_fits(&s, [1.0, 0.95], 0.0, half, &keep),
            "on the spoon"
        );
        assert!(spot_fits(&s, [1.0, 1.06], 0.0, half, &keep), "behind it");
        assert!(
            !spot_fits(&s, [1.0, 1.06], FRAC_PI_2, half, &keep),
            "crosswise it touches the spoon"
        );
        assert!(
            !spot_fits(&s, [1.15, 1.1], 0.0, half, &keep),
            "over the edge"
        );
    }

    #[test]
    fn drawers_are_used_only_where_pulled_out() {
        let s = surface(vec![]);
        // Slides out along -y by 0.2: the front edge is at y = 0.78, usable y < 0.98.
        let keep = Keepouts {
            exposed: Some(([0.0, -1.0], 0.2)),
            handle: None,
            edge_margin: SPOT_MARGIN,
        };
        assert!(spot_fits(&s, [1.0, 0.9], 0.0, [0.04, 0.04], &keep));
        assert!(!spot_fits(&s, [1.0, 0.95], 0.0, [0.04, 0.04], &keep));
        let keep = Keepouts {
            exposed: None,
            handle: Some(([1.0, 0.7], 0.15)),
            edge_margin: SPOT_MARGIN,
        };
        assert!(!spot_fits(&s, [1.0, 0.85], 0.0, [0.04, 0.04], &keep));
        assert!(spot_fits(&s, [1.0, 0.95], 0.0, [0.04, 0.04], &keep));
    }

    /// A basket 0.5 m tall whose floor, 0.1 m up, is open above; and a 10 cm cube in the hand.
    fn basket_and_cube() -> (TargetInfo, TargetInfo) {
        let floor = Surface {
            center: [0.9, 0.0, 0.1],
            half_size: [0.15, 0.15],
            on_link: false,
            clearance: 1.5,
            ..surface(vec![])
        };
        let basket = TargetInfo {
            id: 2,
            name: "basket".into(),
            kind: TargetKind::Furniture,
            position: [0.9, 0.0, 0.25],
            yaw: 0.0,
            half_extents: [0.2, 0.2, 0.25],
            joint: None,
            viewpoints: Vec::new(),
            surfaces: vec![floor],
            support: None,
        };
        let cube = TargetInfo {
            id: 1,
            name: "cube".into(),
            kind: TargetKind::Object,
            half_extents: [0.05, 0.05, 0.05],
            surfaces: Vec::new(),
            ..basket.clone()
        };
        (basket, cube)
    }

    #[test]
    fn the_fingers_carry_an_object_over_a_baskets_rim() {
        let robot = RobotSpec::default();
        let (basket, cube) = basket_and_cube();
        let held = HeldOffset {
            offset: [0.0, 0.0, -0.02],
            yaw: 0.0,
        };
        let ctx = |fingers| PlaceContext {
            robot: &robot,
            object: &cube,
            place: &basket,
            drawer_out: None,
            handle: None,
            held,
            fingers,
        };
        let base = [0.0, 0.0, 0.0];
        // The rim is at 0.5: the cube's centre goes over it at 0.5 + 0.05 + TOP_MARGIN.
        let over = ctx(true)
            .plan(base, SPOT_STEP, 300)
            .expect("a plan over the rim");
        let high = 0.5 + 0.05 + TOP_MARGIN;
        assert_eq!(over.stages.len(), 3);
        assert!((over.stages[0][2] - high).abs() < 1e-9, "{:?}", over.stages);
        assert_eq!(xy(over.stages[0]), over.spot, "straight down from there");
        // The magic grasp keeps the usual approach: PRE_PLACE above the release.
        let usual = ctx(false).plan(base, SPOT_STEP, 300).expect("a plan");
        assert_eq!(usual.stages.len(), 2);
        let heights = |stages: &[[f64; 3]]| stages.iter().map(|p| p[2]).collect::<Vec<_>>();
        assert_eq!(heights(&over.stages[1..]), heights(&usual.stages));
        // No carrying over when the space above the floor ends below the rim (a cabinet's
        // shelf), nor when the rim is lower than the usual approach anyway.
        let mut shelf = basket.clone();
        shelf.surfaces[0].clearance = 0.4;
        assert_eq!(ctx(true).transfer_height(&shelf.surfaces[0]), None);
        let low = TargetInfo {
            half_extents: [0.2, 0.2, 0.1],
            position: [0.9, 0.0, 0.1],
            ..basket.clone()
        };
        let ctx_low = PlaceContext {
            place: &low,
            ..ctx(true)
        };
        assert_eq!(ctx_low.transfer_height(&low.surfaces[0]), None);
    }

    #[test]
    fn the_fingers_go_into_a_cabinet_along_its_opening() {
        let robot = RobotSpec::default();
        let (mut cabinet, cube) = basket_and_cube();
        // A cabinet 0.9 m tall, its door opening towards -x, with a floor 0.6 m below its top
        // shelf: top-down inside, but not over the top.
        cabinet.position = [0.9, 0.0, 0.45];
        cabinet.half_extents = [0.2, 0.2, 0.45];
        cabinet.surfaces[0].clearance = 0.6;
        cabinet.joint = Some(JointInfo {
            kind: JointKind::Revolute,
            axis: [0.0, 0.0, 1.0],
            anchor: [0.7, 0.2, 0.45],
            handle: [0.7, -0.15, 0.45],
            position: 1.5,
            lower: 0.0,
            upper: 1.6,
            open_threshold: 0.8,
            closed_threshold: 0.1,
            front: Some([-1.0, 0.0]),
        });
        let ctx = PlaceContext {
            robot: &robot,
            object: &cube,
            place: &cabinet,
            drawer_out: None,
            handle: None,
            held: HeldOffset {
                offset: [0.0, 0.0, -0.02],
                yaw: 0.0,
            },
            fingers: true,
        };
        let floor = &cabinet.surfaces[0];
        assert_eq!(ctx.transfer_height(floor), None);
        // From a base off to one side the object still comes in square to the front: from
        // outside the box (x = 0.7) by its radius and the margin, at the spot's y.
        let plan = ctx.plan([0.0, -0.3, 0.3], SPOT_STEP, 300).expect("a plan");
        assert_eq!(plan.stages.len(), 3, "{:?}", plan.stages);
        let (entry, spot) = (plan.stages[0], plan.spot);
        assert!((entry[1] - spot[1]).abs() < 1e-9, "{entry:?} for {spot:?}");
        let radius = 0.05f64.hypot(0.05);
        assert!(
            (entry[0] - (0.7 - radius - TOP_MARGIN)).abs() < 1e-9,
            "{entry:?}"
        );
        assert_eq!(
            entry[2], plan.stages[1][2],
            "level with the approach above the spot"
        );
        // Not for the magic grasp, nor for a drawer's floor, reached from above.
        assert_eq!(
            PlaceContext {
                fingers: false,
                ..ctx.clone()
            }
            .entry(floor, spot),
            None
        );
        let drawer = Surface {
            on_link: true,
            ..floor.clone()
        };
        assert_eq!(ctx.entry(&drawer, spot), None);
    }

    #[test]
    fn the_fingers_keep_farther_from_the_edges() {
        let s = surface(vec![]);
        let keep = |edge_margin| Keepouts {
            exposed: None,
            handle: None,
            edge_margin,
        };
        // The cube's side 0.03 m from the surface's edge (x = 1.22).
        let spot = [1.22 - 0.03 - 0.04, 1.0];
        assert!(spot_fits(&s, spot, 0.0, [0.04, 0.04], &keep(SPOT_MARGIN)));
        assert!(!spot_fits(
            &s,
            spot,
            0.0,
            [0.04, 0.04],
            &keep(FINGERS_EDGE_MARGIN)
        ));
        // Never nearer than SPOT_MARGIN, whatever the keepouts say.
        let near = [1.22 - 0.01 - 0.04, 1.0];
        assert!(!spot_fits(&s, near, 0.0, [0.04, 0.04], &keep(0.0)));
    }

    #[test]
    fn grasp_for_inverts_the_yaw_frame_offset() {
        let robot = RobotSpec::default();
        let held = HeldOffset {
            offset: [0.05, 0.0, -0.06],
            yaw: 0.0,
        };
        let base = [0.0, 0.0, 0.3];
        let center = [0.7, 0.3, 0.85];
        let (g, yaw) = grasp_for(&robot, base, center, &held);
        let w = held.world(yaw);
        assert!(dist3([g[0] + w[0], g[1] + w[1], g[2] + w[2]], center) < 1e-9);
        let local = world_to_base(base, g);
        let arm_yaw = (local[1] - robot.arm.shoulder[1]).atan2(local[0] - robot.arm.shoulder[0]);
        assert!((wrap_angle(base[2] + arm_yaw - yaw)).abs() < 1e-6);
    }
}
