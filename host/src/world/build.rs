//! Building a rapier world from a validated scene.

use super::fingers::Fingers;
use super::geometry::{vec3, yaw_pose, yaw_rotation};
use super::groups::{
    FLOOR_GROUPS, LINK_GROUPS, NO_ENTITY, OBJECT_GROUPS, ROBOT_GROUPS, STATIC_GROUPS,
};
use super::noise::Noise;
use super::robot::RobotState;
use super::settings::WorldSettings;
use super::step::{PHYSICS_DT, StepStats};
use super::{Entity, EntityId, Link, World, grid};
use crate::scene::{Affordances, Furniture, JointDef, LocalBox, ObjectShape, Scene, SceneObject};
use homie_plugin_api::{GraspModel, JointKind, RobotSpec, TargetKind};
use rapier3d::control::KinematicCharacterController;
use rapier3d::prelude::*;
use std::sync::Arc;

/// Physics steps run at construction so resting objects settle before the trial starts.
const SETTLE_STEPS: usize = 60;
/// Friction of every surface.
const FRICTION: f32 = 0.9;
/// Damping of door hinges and drawer slides (resists motion so links stay where they are left).
const JOINT_DAMPING: f32 = 4.0;

/// Builds the world; `joints` sets the joint position of openable furniture (by furniture index)
/// before anything settles, carrying what rests on the moving link along.
pub(super) fn build(
    scene: Arc<Scene>,
    spec: RobotSpec,
    start: [f64; 3],
    settings: WorldSettings,
    seed: u64,
    joints: &[(usize, f64)],
) -> World {
    let mut physics = PhysicsWorld::new();
    physics.gravity = Vector::new(0.0, 0.0, -9.81);
    physics.integration_parameters.dt = PHYSICS_DT as f32;

    add_floor_and_walls(&mut physics, &scene);

    let mut entities = Vec::new();
    for (index, room) in scene.rooms.iter().enumerate() {
        let center = [
            (room.min[0] + room.max[0]) / 2.0,
            (room.min[1] + room.max[1]) / 2.0,
            0.0,
        ];
        let half = [
            (room.max[0] - room.min[0]) / 2.0,
            (room.max[1] - room.min[1]) / 2.0,
            0.0,
        ];
        entities.push(Entity {
            id: EntityId(entities.len() as u32),
            name: room.name.clone(),
            aliases: room.aliases.clone(),
            category: "room".to_string(),
            kind: TargetKind::Room,
            affordances: Affordances::default(),
            scene_index: index,
            body: None,
            bounds: LocalBox { center, half },
            link: None,
            surfaces: Vec::new(),
        });
    }
    let link_offsets: Vec<Option<Pose>> = scene
        .furniture
        .iter()
        .enumerate()
        .map(|(index, furniture)| {
            let q = joints.iter().find(|(f, _)| *f == index).map(|(_, q)| *q);
            Some(link_offset(furniture.joint.as_ref()?, q?))
        })
        .collect();
    for (index, furniture) in scene.furniture.iter().enumerate() {
        let id = EntityId(entities.len() as u32);
        entities.push(add_furniture(
            &mut physics,
            id,
            index,
            furniture,
            link_offsets[index],
        ));
    }
    for (index, object) in scene.objects.iter().enumerate() {
        let id = EntityId(entities.len() as u32);
        entities.push(add_object(
            &mut physics,
            id,
            index,
            object,
            &scene.furniture,
            &link_offsets,
        ));
    }

    let robot = RobotState::spawn(&mut physics, spec, start);
    let fingers = (settings.grasp == GraspModel::Physical)
        .then(|| Fingers::spawn(&mut physics, robot.spec.gripper, robot.hand_pose()));
    if fingers.is_some() {
        super::handles::add_bars(&mut physics, &mut entities);
    }
    let static_grid = grid::static_grid(&scene, robot.spec.base_height + grid::HEIGHT_MARGIN);
    let mut world = World {
        scene,
        physics,
        entities,
        robot,
        controller: KinematicCharacterController {
            up: Vector::Z,
            ..KinematicCharacterController::default()
        },
        static_grid,
        stats: StepStats::default(),
        noise: Noise::new(settings.noise, seed, start),
        settings,
        fingers,
    };
    for _ in 0..SETTLE_STEPS {
        world.physics.step();
    }
    world
}

fn add_floor_and_walls(physics: &mut PhysicsWorld, scene: &Scene) {
    let (sx, sy) = (scene.size[0] as f32, scene.size[1] as f32);
    let statics = physics.insert_body(RigidBodyBuilder::fixed());
    physics.insert_collider(
        ColliderBuilder::cuboid(sx / 2.0 + 1.0, sy / 2.0 + 1.0, 0.05)
            .translation(Vector::new(sx / 2.0, sy / 2.0, -0.05))
            .collision_groups(FLOOR_GROUPS)
            .friction(FRICTION)
            .user_data(NO_ENTITY),
        Some(statics),
    );
    for wall in &scene.walls {
        let h = wall.half;
        physics.insert_collider(
            ColliderBuilder::cuboid(h[0] as f32, h[1] as f32, h[2] as f32)
                .position(yaw_pose(wall.center, wall.yaw))
                .collision_groups(STATIC_GROUPS)
                .friction(FRICTION)
                .user_data(NO_ENTITY),
            Some(statics),
        );
    }
}

fn box_collider(b: &LocalBox, groups: InteractionGroups, id: EntityId) -> ColliderBuilder {
    ColliderBuilder::cuboid(b.half[0] as f32, b.half[1] as f32, b.half[2] as f32)
        .translation(vec3(b.center))
        .collision_groups(groups)
        .friction(FRICTION)
        .user_data(u128::from(id.0))
}

/// The smallest box holding all of `boxes` (all in one frame).
fn union(boxes: impl IntoIterator<Item = LocalBox>) -> LocalBox {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for b in boxes {
        for k in 0..3 {
            lo[k] = lo[k].min(b.center[k] - b.half[k]);
            hi[k] = hi[k].max(b.center[k] + b.half[k]);
        }
    }
    if !lo[0].is_finite() {
        return LocalBox {
            center: [0.0; 3],
            half: [0.0; 3],
        };
    }
    LocalBox {
        center: [0, 1, 2].map(|k| (lo[k] + hi[k]) / 2.0),
        half: [0, 1, 2].map(|k| (hi[k] - lo[k]) / 2.0),
    }
}

/// The moving link's pose in the furniture frame at joint position `q` (clamped to the joint's
/// range): slid along the axis, or turned about the axis through the anchor.
fn link_offset(def: &JointDef, q: f64) -> Pose {
    let q = q.clamp(def.range[0], def.range[1]);
    let axis = vec3(def.axis);
    match def.kind {
        JointKind::Prismatic => Pose::from_translation(axis * q as f32),
        JointKind::Revolute => {
            let anchor = vec3(def.anchor);
            let turn = Pose::from_parts(Vector::ZERO, Rotation::from_axis_angle(axis, q as f32));
            Pose::from_translation(anchor) * turn * Pose::from_translation(-anchor)
        }
    }
}

fn add_furniture(
    physics: &mut PhysicsWorld,
    id: EntityId,
    index: usize,
    furniture: &Furniture,
    link_offset: Option<Pose>,
) -> Entity {
    let frame = furniture.frame;
    let pose = yaw_pose([frame.x, frame.y, 0.0], frame.yaw);
    let body = physics.insert_body(RigidBodyBuilder::fixed().pose(pose));
    for part in &furniture.parts {
        physics.insert_collider(box_collider(part, STATIC_GROUPS, id), Some(body));
    }
    let link = furniture.joint.as_ref().map(|def| {
        let link_body = physics.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(link_offset.map_or(pose, |offset| pose * offset))
                .angular_damping(1.0)
                .linear_damping(1.0),
        );
        let part_mass = (def.mass / def.parts.len() as f64) as f32;
        for part in &def.parts {
            physics.insert_collider(
                box_collider(part, LINK_GROUPS, id).mass(part_mass),
                Some(link_body),
            );
        }
        let axis = vec3(def.axis);
        let anchor = vec3(def.anchor);
        let limits = [def.range[0] as f32, def.range[1] as f32];
        let joint: GenericJoint = match def.kind {
            JointKind::Revolute => RevoluteJointBuilder::new(axis)
                .local_anchor1(anchor)
                .local_anchor2(anchor)
                .limits(limits)
                .motor_velocity(0.0, JOINT_DAMPING)
                .into(),
            JointKind::Prismatic => PrismaticJointBuilder::new(axis)
                .local_anchor1(anchor)
                .local_anchor2(anchor)
                .limits(limits)
                .motor_velocity(0.0, JOINT_DAMPING * 10.0)
                .into(),
        };
        physics.insert_impulse_joint(body, link_body, joint);
        Link {
            body: link_body,
            def: def.clone(),
            bar: None,
        }
    });
    let closed_link_parts = furniture.joint.iter().flat_map(|j| j.parts.iter().copied());
    Entity {
        id,
        name: furniture.name.clone(),
        aliases: furniture.aliases.clone(),
        category: furniture.category.clone(),
        kind: TargetKind::Furniture,
        affordances: furniture.affordances,
        scene_index: index,
        body: Some(body),
        bounds: union(furniture.parts.iter().copied().chain(closed_link_parts)),
        link,
        surfaces: furniture.surfaces.clone(),
    }
}

fn object_collider(shape: ObjectShape) -> ColliderBuilder {
    match shape {
        ObjectShape::Box(h) => ColliderBuilder::cuboid(h[0] as f32, h[1] as f32, h[2] as f32),
        ObjectShape::Sphere(r) => ColliderBuilder::ball(r as f32),
        ObjectShape::Cylinder {
            half_height,
            radius,
        } => ColliderBuilder::cylinder(half_height as f32, radius as f32).rotation(Vector::new(
            std::f32::consts::FRAC_PI_2,
            0.0,
            0.0,
        )),
    }
}

fn add_object(
    physics: &mut PhysicsWorld,
    id: EntityId,
    index: usize,
    object: &SceneObject,
    furniture: &[Furniture],
    link_offsets: &[Option<Pose>],
) -> Entity {
    let host = &furniture[object.furniture];
    let surface = &host.surfaces[object.surface];
    let half = object.shape.half_extents();
    let local = [
        surface.center[0] + object.offset[0],
        surface.center[1] + object.offset[1],
        surface.center[2] + half[2] + 0.002,
    ];
    // What rests on a moving link set away from closed (a drawer's floor) moves with it.
    let pose = match link_offsets.get(object.furniture) {
        Some(Some(offset)) if surface.on_link => {
            let frame = yaw_pose([host.frame.x, host.frame.y, 0.0], host.frame.yaw);
            frame * *offset * Pose::from_parts(vec3(local), yaw_rotation(object.yaw))
        }
        _ => yaw_pose(host.frame.point(local), host.frame.yaw + object.yaw),
    };
    let body = physics.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(pose)
            .linear_damping(0.2)
            .angular_damping(0.5),
    );
    physics.insert_collider(
        object_collider(object.shape)
            .mass(object.mass as f32)
            .collision_groups(OBJECT_GROUPS)
            .friction(FRICTION)
            .user_data(u128::from(id.0)),
        Some(body),
    );
    Entity {
        id,
        name: object.name.clone(),
        aliases: object.aliases.clone(),
        category: object.category.clone(),
        kind: TargetKind::Object,
        affordances: object.affordances,
        scene_index: index,
        body: Some(body),
        bounds: LocalBox {
            center: [0.0; 3],
            half,
        },
        link: None,
        surfaces: Vec::new(),
    }
}

/// The base's collision cylinder, standing on the floor.
pub(super) fn base_collider(spec: &RobotSpec) -> ColliderBuilder {
    ColliderBuilder::cylinder((spec.base_height / 2.0) as f32, spec.base_radius as f32)
        .rotation(Vector::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0))
        .translation(Vector::new(
            0.0,
            0.0,
            (spec.base_height / 2.0 + 0.01) as f32,
        ))
        .collision_groups(ROBOT_GROUPS)
        .user_data(NO_ENTITY)
}
