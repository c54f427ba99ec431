//! Stepping: one control tick = [`SUBSTEPS`] physics steps, with the base moved by a sliding
//! character controller, the arm integrated, and the grasp enforced (the magic grasp's radius)
//! or observed (which object the physical grasp's fingers pinch).

use super::fingers::Fingers;
use super::geometry::{arr3, vec3, yaw_pose};
use super::groups::{ARM_BLOCKERS, BASE_OBSTACLES, HELD_GROUPS, OBJECT_GROUPS, SIGHT_BLOCKERS};
use super::robot::{CommandReport, Hold};
use super::{EntityId, World};
use homie_plugin_api::{
    CONTROL_HZ, GraspRefusal, GripperCommand, PHYSICS_HZ, SkillCommand, TargetKind,
};
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Physics step, s.
pub(super) const PHYSICS_DT: f64 = 1.0 / PHYSICS_HZ as f64;
/// Physics steps per control tick.
pub(super) const SUBSTEPS: u32 = PHYSICS_HZ / CONTROL_HZ;
/// Stiffness of the handle grasp's spring, N/m.
const HANDLE_STIFFNESS: f64 = 400.0;
/// Damping of the handle grasp's spring, N·s/m.
const HANDLE_DAMPING: f64 = 40.0;

/// The heaviest loose object the base shoves aside under the physical grasp, kg.
pub(super) const PUSHABLE_MASS: f32 = 5.0;

/// Whether a collider is a loose object light enough for the base to shove ([`PUSHABLE_MASS`]).
fn is_pushable(collider: &Collider) -> bool {
    collider
        .collision_groups()
        .memberships
        .contains(super::groups::OBJECT)
        && collider.mass() <= PUSHABLE_MASS
}

/// Counters of the work a world has done.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StepStats {
    /// Control ticks stepped.
    pub control_ticks: u64,
    /// Physics steps run.
    pub physics_steps: u64,
    /// Wall-clock nanoseconds spent inside rapier's step (not part of any journal).
    pub physics_nanos: u64,
}

impl World {
    /// Applies one control tick's command and advances physics by one control period.
    pub fn control_step(&mut self, command: &SkillCommand) -> CommandReport {
        let report = self.robot.accept(command);
        self.robot.base_command = self.noise.actuate(self.robot.base_command);
        match command.gripper {
            GripperCommand::Keep => {}
            GripperCommand::Open => self.release(),
            GripperCommand::Close => self.close_gripper(),
        }
        let start = self.robot.pose;
        for done in 0..SUBSTEPS {
            self.substep(SUBSTEPS - done);
        }
        let period = 1.0 / f64::from(CONTROL_HZ);
        let (dx, dy) = (self.robot.pose[0] - start[0], self.robot.pose[1] - start[1]);
        let heading = start[2].cos() * dx + start[2].sin() * dy;
        let turned = super::geometry::wrap_angle(self.robot.pose[2] - start[2]);
        self.robot.velocity = [heading / period, turned / period];
        self.noise.update_odometry(self.robot.pose);
        self.stats.control_ticks += 1;
        report
    }

    /// One physics step, `left` of this control tick's counting this one.
    fn substep(&mut self, left: u32) {
        let dt = PHYSICS_DT;
        // Under the physical grasp the arm's servo spreads the tick's move evenly over its
        // steps (made in the first one, the move would be a velocity spike at the pads); the
        // magic grasp keeps EMMOE's behaviour, each joint at its speed limit to its target.
        let spread = if self.fingers.is_some() { left } else { 1 };
        self.robot
            .integrate_arm(dt, &self.noise.arm_offsets, spread);
        self.move_base(dt);
        let gripper = self.robot.gripper_pose();
        if let Some(body) = self.physics.bodies.get_mut(self.robot.gripper_body) {
            body.set_next_kinematic_position(gripper);
        }
        if let Some(fingers) = &mut self.fingers {
            fingers.drive(&mut self.physics, self.robot.hand_pose(), dt);
        }
        self.pull_handle();
        let started = Instant::now();
        self.physics
            .step_with_events(&super::handles::BarHooks, &());
        self.stats.physics_nanos += started.elapsed().as_nanos() as u64;
        self.stats.physics_steps += 1;
        self.hold_by_static_friction(dt as f32);
        self.measure_contacts(dt);
        self.enforce_grasp_limits();
        self.update_pinch();
        self.update_handle_pinch();
    }

    /// The physical grasp: the object the closing fingers pinch ([`Fingers::pinched`]) is held (and,
    /// like the magic grasp's, stops touching the robot's base); anything else is not.
    fn update_pinch(&mut self) {
        let Some(before) = self.fingers.as_ref().map(|f| f.held) else {
            return;
        };
        let now = Fingers::pinched(self).filter(|_| self.robot.gripper_closed);
        if now == before {
            return;
        }
        for (id, groups) in [(before, OBJECT_GROUPS), (now, HELD_GROUPS)] {
            if let Some(body) = id.and_then(|id| self.entity(id).body) {
                self.set_object_groups(body, groups);
            }
        }
        if let Some(fingers) = &mut self.fingers {
            fingers.held = now;
        }
    }

    /// Moves the base through the sliding character controller: it never enters obstacles. Under
    /// the physical grasp a loose object of at most [`PUSHABLE_MASS`] is no obstacle: the kinematic
    /// base shoves it through their contact, as a real base shoves a dropped remote (under the
    /// magic grasp every object blocks the base, as before).
    fn move_base(&mut self, dt: f64) {
        let [v, w] = self.robot.base_command;
        let pose = self.robot.pose;
        let desired = Vector::new(
            (v * pose[2].cos() * dt) as f32,
            (v * pose[2].sin() * dt) as f32,
            0.0,
        );
        let spec = &self.robot.spec;
        let shape = rapier3d::parry::shape::Cylinder::new(
            (spec.base_height / 2.0) as f32,
            spec.base_radius as f32,
        );
        let shape_pose = Pose::from_parts(
            Vector::new(
                pose[0] as f32,
                pose[1] as f32,
                (spec.base_height / 2.0 + 0.01) as f32,
            ),
            Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2),
        );
        let mut moved = [0.0, 0.0];
        let mut touched = false;
        if v != 0.0 {
            let physical = self.fingers.is_some();
            let blocks =
                |_: ColliderHandle, collider: &Collider| !(physical && is_pushable(collider));
            let filter = QueryFilter::default()
                .groups(BASE_OBSTACLES)
                .exclude_rigid_body(self.robot.base_body)
                .predicate(&blocks);
            let queries = self.physics.query_pipeline_with_filter(filter);
            let movement = self.controller.move_shape(
                dt as f32,
                &queries,
                &shape,
                &shape_pose,
                desired,
                |_| touched = true,
            );
            moved = [
                f64::from(movement.translation.x),
                f64::from(movement.translation.y),
            ];
        }
        let next = [
            pose[0] + moved[0],
            pose[1] + moved[1],
            super::geometry::wrap_angle(pose[2] + w * dt),
        ];
        self.robot.path_length += moved[0].hypot(moved[1]);
        self.robot.collision_steps += u64::from(touched);
        self.robot.pose = next;
        self.robot.record_trail();
        if let Some(body) = self.physics.bodies.get_mut(self.robot.base_body) {
            body.set_next_kinematic_position(yaw_pose([next[0], next[1], 0.0], next[2]));
        }
    }

    /// The handle grasp: a spring-damper pulling the handle towards the grasp point (the magic
    /// grasp), or the pads' friction ([`super::handles`]).
    fn pull_handle(&mut self) {
        if self.fingers.is_some() {
            return self.pull_handle_by_friction();
        }
        let Some(id) = self.robot.handle else { return };
        let Some(handle) = self.handle_world(id) else {
            return;
        };
        let Some(link) = self.link_body(id) else {
            return;
        };
        let grasp = self.robot.grasp_point();
        let Some(body) = self.physics.bodies.get_mut(link) else {
            return;
        };
        let velocity = arr3(body.velocity_at_point(vec3(handle)));
        let force: [f64; 3] = std::array::from_fn(|k| {
            HANDLE_STIFFNESS * (grasp[k] - handle[k]) - HANDLE_DAMPING * velocity[k]
        });
        // A force at a point adds a torque too; clear both, or they accumulate across steps.
        body.reset_forces(false);
        body.reset_torques(false);
        body.add_force_at_point(vec3(force), vec3(handle), true);
    }

    /// Drops a hold or a handle whose grasp point has moved beyond the grasp radius.
    fn enforce_grasp_limits(&mut self) {
        let radius = self.robot.spec.grasp_radius;
        let grasp = self.robot.grasp_point();
        if let Some(hold) = &self.robot.hold {
            let expected = arr3((self.robot.gripper_pose() * hold.offset).translation);
            let actual = self.body_position(hold.entity);
            if actual.is_none_or(|p| distance(p, expected) > radius) {
                self.release_object();
            }
        }
        if let Some(id) = self.robot.handle
            && self
                .handle_world(id)
                .is_none_or(|h| distance(h, grasp) > radius)
        {
            self.release_handle();
        }
    }

    /// Closes the gripper: grasps the nearest graspable object within the grasp radius, else the
    /// nearest handle within it, else closes on nothing (the magic grasp); or lets the fingers
    /// close, holding what they pinch (the physical grasp).
    fn close_gripper(&mut self) {
        if self.robot.gripper_closed {
            return;
        }
        self.robot.gripper_closed = true;
        let grasp = self.robot.grasp_point();
        let radius = self.robot.spec.grasp_radius;
        let object = self.graspable_near(grasp, radius);
        if let Some(fingers) = &mut self.fingers {
            // Objects are held by the fingers' friction alone.
            fingers.set_closing(true);
        } else if let Some(id) = object {
            self.attach(id);
        }
        if object.is_none() && self.fingers.is_none() {
            self.grasp_handle(grasp, radius);
        }
        if object.is_none() && self.robot.handle.is_none() {
            self.robot.refusal = self.refusal_at(grasp, radius);
            if self.robot.refusal.is_some() {
                self.robot.attempt_refusal.clone_from(&self.robot.refusal);
            }
        }
    }

    /// Why a close at `grasp` took hold of nothing though something lay within `radius`: the arm
    /// passes through a door or drawer (named), or (magic grasp) something lies between the grasp
    /// point and the object (named). `None` when nothing was within reach, and for objects under
    /// the physical grasp, whose fingers decide by contact.
    fn refusal_at(&self, grasp: [f64; 3], radius: f64) -> Option<(GraspRefusal, String)> {
        let object = self
            .graspables_within(grasp, radius)
            .filter(|_| self.fingers.is_none())
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(id, _)| id);
        let handle = self.handles_within(grasp, radius).next().map(|(id, _)| id);
        if object.is_none() && handle.is_none() {
            return None;
        }
        let except = match object {
            Some(_) => None,
            None => handle.and_then(|id| self.link_body(id)),
        };
        if let Some(link) = self.link_blocking_arm(except) {
            return Some((GraspRefusal::ArmThroughLink, self.collider_name(link)));
        }
        let id = object?;
        let nearest = self.nearest_surface_point(id, grasp)?;
        let body = self.entity(id).body;
        let blocker = self.segment_hit(grasp, nearest, SIGHT_BLOCKERS, body)?;
        Some((GraspRefusal::Occluded, self.collider_name(blocker)))
    }

    /// The name of the entity a collider belongs to (`something` for walls, the robot and the
    /// floor).
    fn collider_name(&self, collider: ColliderHandle) -> String {
        self.physics
            .colliders
            .get(collider)
            .and_then(|c| self.entities.get(c.user_data as usize))
            .map_or_else(|| "something".to_string(), |e| e.name.clone())
    }

    /// The graspable object nearest to the grasp point within `radius` of its surface, reached
    /// with nothing in between.
    fn graspable_near(&self, grasp: [f64; 3], radius: f64) -> Option<EntityId> {
        // An arm that reaches through a door or drawer front grasps nothing behind it.
        let arm_clear = !self.arm_blocked_by_link(None);
        self.graspables_within(grasp, radius)
            .filter(|_| arm_clear)
            .filter(|(id, _)| self.in_reach_of_gripper(*id, grasp))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(id, _)| id)
    }

    /// Graspable objects within `radius` of the grasp point (of their surface), with that
    /// distance.
    fn graspables_within(
        &self,
        grasp: [f64; 3],
        radius: f64,
    ) -> impl Iterator<Item = (EntityId, f64)> + '_ {
        self.entities
            .iter()
            .filter(|e| e.kind == TargetKind::Object && e.affordances.graspable)
            .filter_map(move |e| Some((e.id, self.surface_distance(e.id, grasp)?)))
            .filter(move |(_, d)| *d <= radius)
    }

    /// Handles of doors and drawers within `radius` of the grasp point, with that distance.
    fn handles_within(
        &self,
        grasp: [f64; 3],
        radius: f64,
    ) -> impl Iterator<Item = (EntityId, f64)> + '_ {
        self.entities
            .iter()
            .filter(|e| e.link.is_some())
            .filter_map(move |e| Some((e.id, distance(self.handle_world(e.id)?, grasp))))
            .filter(move |(_, d)| *d <= radius)
    }

    /// The body of an entity's door or drawer.
    pub(super) fn link_body(&self, id: EntityId) -> Option<RigidBodyHandle> {
        self.entity(id).link.as_ref().map(|l| l.body)
    }

    /// Grasps the nearest handle within `radius` of the grasp point that the arm reaches
    /// without passing through another door or drawer.
    fn grasp_handle(&mut self, grasp: [f64; 3], radius: f64) {
        let handle = self
            .handles_within(grasp, radius)
            .filter(|(id, _)| !self.arm_blocked_by_link(self.link_body(*id)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((id, _)) = handle {
            self.robot.handle = Some(id);
        }
    }

    /// Whether a segment of the arm chain (shoulder, elbow, wrist, grasp point) passes through a
    /// door or drawer other than `except`. The arm is not simulated as colliders, so this is
    /// checked when it grasps.
    pub(super) fn arm_blocked_by_link(&self, except: Option<RigidBodyHandle>) -> bool {
        self.link_blocking_arm(except).is_some()
    }

    /// A collider of the door or drawer (other than `except`'s) that a segment of the arm chain
    /// passes through.
    fn link_blocking_arm(&self, except: Option<RigidBodyHandle>) -> Option<ColliderHandle> {
        let points = self.robot.spec.arm.points(&self.robot.arm);
        let chain = [points.shoulder, points.elbow, points.wrist, points.grasp]
            .map(|p| homie_plugin_api::kinematics::base_to_world(self.robot.pose, p));
        chain
            .windows(2)
            .find_map(|pair| self.segment_hit(pair[0], pair[1], ARM_BLOCKERS, except))
    }

    /// Whether nothing but the object lies between the grasp point and the object's surface.
    fn in_reach_of_gripper(&self, id: EntityId, grasp: [f64; 3]) -> bool {
        let Some(body) = self.entity(id).body else {
            return false;
        };
        let Some(nearest) = self.nearest_surface_point(id, grasp) else {
            return false;
        };
        !self.segment_hits(grasp, nearest, SIGHT_BLOCKERS, Some(body))
    }

    /// Whether the segment from `a` to `b` hits a collider of `groups` (other than `exclude`'s).
    fn segment_hits(
        &self,
        a: [f64; 3],
        b: [f64; 3],
        groups: InteractionGroups,
        exclude: Option<RigidBodyHandle>,
    ) -> bool {
        self.segment_hit(a, b, groups, exclude).is_some()
    }

    /// The first collider of `groups` (other than `exclude`'s) the segment from `a` to `b` hits.
    fn segment_hit(
        &self,
        a: [f64; 3],
        b: [f64; 3],
        groups: InteractionGroups,
        exclude: Option<RigidBodyHandle>,
    ) -> Option<ColliderHandle> {
        let length = distance(a, b);
        if length < 1e-6 {
            return None;
        }
        let direction = vec3([
            (b[0] - a[0]) / length,
            (b[1] - a[1]) / length,
            (b[2] - a[2]) / length,
        ]);
        let mut filter = QueryFilter::default().groups(groups);
        if let Some(body) = exclude {
            filter = filter.exclude_rigid_body(body);
        }
        // Stop just short of `b` so a surface point itself does not count as a hit.
        let reach = (length - 1e-3).max(0.0) as f32;
        self.physics
            .cast_ray(&Ray::new(vec3(a), direction), reach, true, filter)
            .map(|(collider, _)| collider)
    }

    /// Fixes an object to the gripper at its current offset.
    fn attach(&mut self, id: EntityId) {
        let Some(body_handle) = self.entity(id).body else {
            return;
        };
        let Some(object_pose) = self.physics.bodies.get(body_handle).map(|b| *b.position()) else {
            return;
        };
        let gripper = self.robot.gripper_pose();
        let offset = gripper.inv_mul(&object_pose);
        let joint = FixedJointBuilder::new()
            .local_frame1(offset)
            .local_frame2(Pose::IDENTITY);
        let handle = self
            .physics
            .insert_impulse_joint(self.robot.gripper_body, body_handle, joint);
        self.set_object_groups(body_handle, HELD_GROUPS);
        self.robot.hold = Some(Hold {
            entity: id,
            joint: handle,
            offset,
        });
    }

    /// Opens the gripper, releasing whatever it holds.
    fn release(&mut self) {
        self.robot.gripper_closed = false;
        self.robot.refusal = None;
        if let Some(fingers) = &mut self.fingers {
            fingers.set_closing(false);
        }
        self.release_object();
        self.release_handle();
    }

    fn release_object(&mut self) {
        if let Some(hold) = self.robot.hold.take() {
            self.physics.remove_impulse_joint(hold.joint);
            if let Some(body) = self.entity(hold.entity).body {
                self.set_object_groups(body, OBJECT_GROUPS);
            }
        }
    }

    pub(super) fn release_handle(&mut self) {
        if let Some(fingers) = &mut self.fingers {
            fingers.handle = None;
        }
        if let Some(id) = self.robot.handle.take()
            && let Some(body) = self.link_body(id)
            && let Some(body) = self.physics.bodies.get_mut(body)
        {
            body.reset_forces(true);
            body.reset_torques(true);
        }
    }

    fn set_object_groups(&mut self, body: RigidBodyHandle, groups: InteractionGroups) {
        let colliders: Vec<ColliderHandle> = self
            .physics
            .bodies
            .get(body)
            .map(|b| b.colliders().to_vec())
            .unwrap_or_default();
        for handle in colliders {
            if let Some(collider) = self.physics.colliders.get_mut(handle) {
                collider.set_collision_groups(groups);
            }
        }
    }

    /// Distance from a point to the surface of an entity's colliders (0 inside).
    pub fn surface_distance(&self, id: EntityId, point: [f64; 3]) -> Option<f64> {
        self.nearest_surface_point(id, point)
            .map(|p| distance(p, point))
    }

    /// The point of an entity's colliders nearest to `point` (`point` itself when inside).
    fn nearest_surface_point(&self, id: EntityId, point: [f64; 3]) -> Option<[f64; 3]> {
        let body = self.physics.bodies.get(self.entity(id).body?)?;
        body.colliders()
            .iter()
            .filter_map(|h| self.physics.colliders.get(*h))
            .map(|c| {
                arr3(
                    c.shape()
                        .project_point(c.position(), vec3(point), true)
                        .point,
                )
            })
            .min_by(|a, b| distance(*a, point).total_cmp(&distance(*b, point)))
    }

    /// Current world position of an entity's body origin.
    pub(crate) fn body_position(&self, id: EntityId) -> Option<[f64; 3]> {
        let body = self.physics.bodies.get(self.entity(id).body?)?;
        Some(arr3(body.translation()))
    }

    /// Current world position of an openable entity's handle.
    pub fn handle_world(&self, id: EntityId) -> Option<[f64; 3]> {
        let link = self.entity(id).link.as_ref()?;
        let body = self.physics.bodies.get(link.body)?;
        Some(arr3(body.position().transform_point(vec3(link.def.handle))))
    }
}

/// Euclidean distance.
pub(super) fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}
