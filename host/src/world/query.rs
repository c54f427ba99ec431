//! Reading the world: bounding boxes, surfaces and supports, what the head camera sees, the lidar,
//! the occupancy grid, and the records skills receive.

use super::geometry::{arr3, vec3, yaw_of};
use super::groups::{NO_ENTITY, SIGHT_BLOCKERS};
use super::step::distance;
use super::{EntityId, World, grid};
use crate::scene::WorldBox;
use homie_plugin_api::kinematics::{ARM_DOF, base_to_world};
use homie_plugin_api::{
    GripperState, JointInfo, Lidar, OccupancyGrid, Relation, SkillObservation, Surface, TargetInfo,
    TargetKind, TargetState,
};
use rapier3d::prelude::*;

/// Half the horizontal field of view of one camera view, rad (90° views).
const HALF_FOV: f64 = std::f64::consts::FRAC_PI_4;
/// Half the vertical field of view, rad.
const HALF_VFOV: f64 = 0.9;
/// Farthest distance the camera sees, m.
const SIGHT_RANGE: f64 = 8.0;
/// Lidar beams over 360°.
const LIDAR_BEAMS: usize = 72;
/// Lidar range, m.
const LIDAR_RANGE: f64 = 6.0;
/// Lidar scan height, m.
const LIDAR_HEIGHT: f64 = 0.2;
/// How far an object's bottom may sit below (penetration) or above a surface and still rest on it.
const SUPPORT_BELOW: f64 = 0.03;
const SUPPORT_ABOVE: f64 = 0.06;

impl World {
    fn body_pose(&self, handle: Option<RigidBodyHandle>) -> Option<Pose> {
        Some(*self.physics.bodies.get(handle?)?.position())
    }

    /// The current bounding box of an entity (furniture: its closed-state box).
    pub fn entity_box(&self, id: EntityId) -> WorldBox {
        let entity = self.entity(id);
        match self.body_pose(entity.body) {
            Some(pose) => WorldBox {
                center: arr3(pose.transform_point(vec3(entity.bounds.center))),
                yaw: yaw_of(pose.rotation),
                half: entity.bounds.half,
            },
            None => WorldBox {
                center: entity.bounds.center,
                yaw: 0.0,
                half: entity.bounds.half,
            },
        }
    }

    /// Pose of the frame a surface of `id` is defined in (the link for link surfaces).
    fn surface_frame(&self, id: EntityId, on_link: bool) -> Option<Pose> {
        let entity = self.entity(id);
        if on_link {
            self.body_pose(entity.link.as_ref().map(|l| l.body))
        } else {
            self.body_pose(entity.body)
        }
    }

    /// The surfaces of an entity in the world, with the footprints of objects resting on them.
    pub fn surfaces(&self, id: EntityId) -> Vec<Surface> {
        let entity = self.entity(id);
        entity
            .surfaces
            .iter()
            .enumerate()
            .filter_map(|(k, s)| {
                let frame = self.surface_frame(id, s.on_link)?;
                let occupied = self
                    .entities
                    .iter()
                    .filter(|o| o.kind == TargetKind::Object && Some(o.id) != self.held())
                    .filter(|o| {
                        self.support_of(o.id)
                            .is_some_and(|(f, sk, _)| f == id && sk == k)
                    })
                    .map(|o| {
                        let b = self.entity_box(o.id);
                        [b.center[0], b.center[1], b.half[0].hypot(b.half[1])]
                    })
                    .collect();
                Some(Surface {
                    center: arr3(frame.transform_point(vec3(s.center))),
                    yaw: yaw_of(frame.rotation),
                    half_size: s.half,
                    inside: s.inside,
                    closed: s.inside && self.is_open(id) == Some(false),
                    on_link: s.on_link,
                    clearance: s.clearance,
                    occupied,
                })
            })
            .collect()
    }

    /// What an object rests on: the furniture, the index of its surface, and on/in.
    pub fn support_of(&self, id: EntityId) -> Option<(EntityId, usize, Relation)> {
        if self.entity(id).kind != TargetKind::Object || self.held() == Some(id) {
            return None;
        }
        let b = self.entity_box(id);
        let bottom = b.center[2] - b.half[2];
        for furniture in self.entities.iter().filter(|e| !e.surfaces.is_empty()) {
            for (k, s) in furniture.surfaces.iter().enumerate() {
                let Some(frame) = self.surface_frame(furniture.id, s.on_link) else {
                    continue;
                };
                let local = frame.inverse_transform_point(vec3(b.center));
                let (dx, dy) = (
                    f64::from(local.x) - s.center[0],
                    f64::from(local.y) - s.center[1],
                );
                let height = bottom - arr3(frame.transform_point(vec3(s.center)))[2];
                if dx.abs() <= s.half[0]
                    && dy.abs() <= s.half[1]
                    && (-SUPPORT_BELOW..=SUPPORT_ABOVE).contains(&height)
                {
                    let relation = if s.inside { Relation::In } else { Relation::On };
                    return Some((furniture.id, k, relation));
                }
            }
        }
        None
    }

    /// Linear speed of an entity's body, m/s (0 for bodiless entities).
    pub fn speed(&self, id: EntityId) -> f64 {
        self.entity(id)
            .body
            .and_then(|b| self.physics.bodies.get(b))
            .map_or(0.0, |b| f64::from(b.linvel().length()))
    }

    /// Horizontal distance from the base centre to an entity's footprint (0 inside it); for
    /// rooms, 0 inside the room.
    pub fn base_distance(&self, id: EntityId) -> f64 {
        let pose = self.robot.pose;
        self.entity_box(id).footprint_distance([pose[0], pose[1]])
    }

    /// Bearing of an entity's centre relative to the base heading, rad in (-π, π].
    pub fn bearing(&self, id: EntityId) -> f64 {
        let pose = self.robot.pose;
        let c = self.entity_box(id).center;
        super::geometry::wrap_angle((c[1] - pose[1]).atan2(c[0] - pose[0]) - pose[2])
    }

    /// The room the base stands in.
    pub fn base_room(&self) -> Option<EntityId> {
        let pose = self.robot.pose;
        self.entities
            .iter()
            .filter(|e| e.kind == TargetKind::Room)
            .find(|e| self.scene.rooms[e.scene_index].contains([pose[0], pose[1]]))
            .map(|e| e.id)
    }

    /// Points sampled on an entity for visibility tests.
    fn sight_points(&self, id: EntityId) -> Vec<[f64; 3]> {
        let b = self.entity_box(id);
        let mut points = vec![
            b.center,
            [b.center[0], b.center[1], b.center[2] + b.half[2] * 0.8],
        ];
        if self.entity(id).kind == TargetKind::Furniture {
            let (s, c) = b.yaw.sin_cos();
            for (fx, fy) in [(0.8, 0.8), (-0.8, 0.8), (0.8, -0.8), (-0.8, -0.8)] {
                let (lx, ly) = (fx * b.half[0], fy * b.half[1]);
                for z in [b.center[2] - b.half[2] * 0.5, b.center[2] + b.half[2] * 0.9] {
                    points.push([
                        b.center[0] + c * lx - s * ly,
                        b.center[1] + s * lx + c * ly,
                        z,
                    ]);
                }
            }
            for surface in self.surfaces(id) {
                points.push([
                    surface.center[0],
                    surface.center[1],
                    surface.center[2] + 0.02,
                ]);
            }
        }
        points
    }

    /// The head camera's position in the world.
    pub fn camera_position(&self) -> [f64; 3] {
        base_to_world(self.robot.pose, self.robot.spec.head_camera)
    }

    /// Whether the head camera, turned `yaw_offset` from the base heading, sees `point` on
    /// entity `id` (nothing else in between).
    fn sees(&self, camera: [f64; 3], yaw: f64, id: EntityId, point: [f64; 3]) -> bool {
        let d = [
            point[0] - camera[0],
            point[1] - camera[1],
            point[2] - camera[2],
        ];
        let range = distance(point, camera);
        let horizontal = d[0].hypot(d[1]);
        if !(1e-6..=SIGHT_RANGE).contains(&range) {
            return false;
        }
        let bearing = super::geometry::wrap_angle(d[1].atan2(d[0]) - yaw);
        if bearing.abs() > HALF_FOV || d[2].atan2(horizontal).abs() > HALF_VFOV {
            return false;
        }
        let ray = Ray::new(vec3(camera), vec3(d.map(|v| v / range)));
        let filter = QueryFilter::default().groups(SIGHT_BLOCKERS);
        match self.physics.cast_ray(&ray, range as f32, true, filter) {
            None => true,
            Some((collider, toi)) => {
                let tag = self
                    .physics
                    .colliders
                    .get(collider)
                    .map_or(NO_ENTITY, |c| c.user_data);
                tag == u128::from(id.0) || f64::from(toi) >= range - 0.02
            }
        }
    }

    /// Entities visible from the head camera turned `yaw_offset` from the base heading, with
    /// their horizontal distance, nearest first. The held object is not listed (it is in the
    /// inventory).
    pub fn visible(&self, yaw_offset: f64) -> Vec<(EntityId, f64)> {
        let camera = self.camera_position();
        let yaw = self.robot.pose[2] + yaw_offset;
        let mut seen: Vec<(EntityId, f64)> = self
            .entities
            .iter()
            .filter(|e| e.kind != TargetKind::Room && Some(e.id) != self.held())
            .filter(|e| {
                self.sight_points(e.id)
                    .into_iter()
                    .any(|p| self.sees(camera, yaw, e.id, p))
            })
            .map(|e| (e.id, self.base_distance(e.id)))
            .collect();
        seen.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        seen
    }

    /// A planar laser scan around the base.
    pub fn lidar(&self) -> Lidar {
        let pose = self.robot.pose;
        let increment = std::f64::consts::TAU / LIDAR_BEAMS as f64;
        let angle_min = -std::f64::consts::PI;
        let filter = QueryFilter::default()
            .groups(SIGHT_BLOCKERS)
            .exclude_rigid_body(self.robot.base_body);
        let origin = vec3([pose[0], pose[1], LIDAR_HEIGHT]);
        let ranges = (0..LIDAR_BEAMS)
            .map(|k| {
                let a = pose[2] + angle_min + k as f64 * increment;
                let ray = Ray::new(origin, vec3([a.cos(), a.sin(), 0.0]));
                self.physics
                    .cast_ray(&ray, LIDAR_RANGE as f32, true, filter)
                    .map_or(LIDAR_RANGE, |(_, toi)| f64::from(toi))
            })
            .collect();
        Lidar {
            angle_min,
            angle_increment: increment,
            max_range: LIDAR_RANGE,
            ranges,
        }
    }

    /// The occupancy grid: static geometry plus every link in its current pose.
    pub fn occupancy_grid(&self) -> OccupancyGrid {
        let mut grid = self.static_grid.clone();
        let height = self.robot.spec.base_height + grid::HEIGHT_MARGIN;
        for entity in &self.entities {
            let Some(link) = &entity.link else { continue };
            let Some(pose) = self.body_pose(Some(link.body)) else {
                continue;
            };
            for part in &link.def.parts {
                grid::mark_box(
                    &mut grid,
                    &WorldBox {
                        center: arr3(pose.transform_point(vec3(part.center))),
                        yaw: yaw_of(pose.rotation),
                        half: part.half,
                    },
                    height,
                );
            }
        }
        grid
    }

    /// The joint of openable furniture, in the world.
    fn joint_info(&self, id: EntityId) -> Option<JointInfo> {
        let entity = self.entity(id);
        let link = entity.link.as_ref()?;
        let parent = self.body_pose(entity.body)?;
        Some(JointInfo {
            kind: link.def.kind,
            anchor: arr3(parent.transform_point(vec3(link.def.anchor))),
            axis: arr3(parent.rotation * vec3(link.def.axis)),
            position: self.joint_position(id)?,
            lower: link.def.range[0],
            upper: link.def.range[1],
            open_threshold: link.def.open_at,
            closed_threshold: link.def.closed_at,
            handle: self.handle_world(id)?,
            front: None,
        })
        .map(|joint| JointInfo {
            front: homie_skills::approach::closed_front(&joint),
            ..joint
        })
    }

    /// Everything a skill is told about a target at the start of an attempt.
    pub fn target_info(&self, id: EntityId) -> TargetInfo {
        let entity = self.entity(id);
        let b = self.entity_box(id);
        let support = self
            .support_of(id)
            .and_then(|(f, k, _)| self.surfaces(f).into_iter().nth(k));
        TargetInfo {
            id: id.0,
            name: entity.name.clone(),
            kind: entity.kind,
            position: b.center,
            yaw: b.yaw,
            half_extents: b.half,
            joint: self.joint_info(id),
            surfaces: self.surfaces(id),
            support,
            viewpoints: Vec::new(),
        }
    }

    /// Per-tick state of a target.
    pub fn target_state(&self, id: EntityId) -> TargetState {
        let b = self.entity_box(id);
        TargetState {
            position: b.center,
            yaw: b.yaw,
            joint_position: self.joint_position(id),
            handle: self.handle_world(id),
        }
    }

    /// What a skill is told about its target (`place: false`) or the place of a Put at the
    /// start of an attempt: [`World::target_info`] moved by this attempt's target pose noise.
    pub fn told_target_info(&self, id: EntityId, place: bool) -> TargetInfo {
        let mut info = self.target_info(id);
        self.target_offset(place).apply_info(&mut info);
        info
    }

    fn target_offset(&self, place: bool) -> super::noise::TargetOffset {
        if place {
            self.noise.place
        } else {
            self.noise.target
        }
    }

    /// The observation a skill receives at control tick `tick`, through the robot's sensors:
    /// the base pose from odometry, the target's state with this attempt's pose error, the lidar
    /// with its range noise and drop-outs.
    pub fn skill_observation(
        &mut self,
        tick: u32,
        target: EntityId,
        place: Option<EntityId>,
    ) -> SkillObservation {
        let arm: [f64; ARM_DOF] = self.robot.arm;
        let (base, grasp_point) = if self.noise.odometry_drifts() {
            let odometry = self.noise.odometry();
            let grasp = self.robot.spec.arm.forward(&arm);
            (
                odometry,
                homie_plugin_api::kinematics::base_to_world(odometry, grasp),
            )
        } else {
            (self.robot.pose, self.robot.grasp_point())
        };
        let mut target_state = self.target_state(target);
        self.noise.target.apply_state(&mut target_state);
        let place = place.map(|p| {
            let mut state = self.target_state(p);
            self.noise.place.apply_state(&mut state);
            state
        });
        let mut lidar = self.lidar();
        self.noise.corrupt_scan(&mut lidar);
        SkillObservation {
            tick,
            base,
            base_velocity: self.robot.velocity,
            arm,
            grasp_point,
            gripper: GripperState {
                closed: self.robot.gripper_closed,
                holding: self.held().map(|h| h.0),
                handle: self.robot.handle.map(|h| h.0),
                refused: self.robot.refusal.as_ref().map(|(r, _)| *r),
            },
            target: target_state,
            place,
            lidar,
            camera: None,
            detection: None,
        }
    }
}
