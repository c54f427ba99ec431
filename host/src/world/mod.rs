//! The physical world of one trial: a rapier3d simulation of a scene plus the robot.
//!
//! The world is the only mutable state of a trial. Plugins never touch it: skills send
//! [`SkillCommand`](homie_plugin_api::SkillCommand)s that [`World::control_step`] integrates through
//! physics, and everything they and the planner observe is read back through the query methods.

mod build;
mod contact;
mod fingers;
pub mod geometry;
pub mod grid;
mod grip;
pub mod groups;
mod handles;
mod initial;
mod noise;
mod query;
mod robot;
pub mod scenery;
pub mod settings;
mod step;

pub use contact::ContactLoad;
pub use initial::{InitialState, InitialStateError};
pub use robot::{CommandReport, RobotState};
pub use settings::{NoiseSettings, Profile, WorldSettings};
pub use step::StepStats;

use crate::scene::{Affordances, JointDef, LocalBox, Scene, SurfaceDef};
use homie_plugin_api::{JointKind, OccupancyGrid, RobotSpec, TargetKind};
use rapier3d::control::KinematicCharacterController;
use rapier3d::prelude::*;
use std::sync::Arc;

/// Index of an entity (room, furniture or object) in a world; stable for the world's life and
/// identical across worlds built from the same scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct EntityId(pub u32);

/// Something with a name in the world.
#[derive(Debug, Clone)]
pub struct Entity {
    /// Its id.
    pub id: EntityId,
    /// Scene name.
    pub name: String,
    /// Other names.
    pub aliases: Vec<String>,
    /// Category.
    pub category: String,
    /// Room, furniture or object.
    pub kind: TargetKind,
    /// Affordances (none for rooms).
    pub affordances: Affordances,
    /// Index into the scene's rooms, furniture or objects (by `kind`).
    pub scene_index: usize,
    /// The entity's body (fixed for furniture, dynamic for objects; none for rooms).
    body: Option<RigidBodyHandle>,
    /// Its bounding box in the body frame (furniture frame for furniture, closed state).
    bounds: LocalBox,
    /// The articulated link of openable furniture.
    link: Option<Link>,
    /// Surfaces things can rest on.
    surfaces: Vec<SurfaceDef>,
}

/// The moving link of openable furniture.
#[derive(Debug, Clone)]
struct Link {
    body: RigidBodyHandle,
    def: JointDef,
    /// The handle bar the finger pads close round (the physical grasp only).
    bar: Option<ColliderHandle>,
}

/// The physical world of one trial.
pub struct World {
    scene: Arc<Scene>,
    physics: PhysicsWorld,
    entities: Vec<Entity>,
    robot: RobotState,
    controller: KinematicCharacterController,
    static_grid: OccupancyGrid,
    stats: StepStats,
    settings: WorldSettings,
    noise: noise::Noise,
    /// The hand and fingers of the physical grasp (none with the magic grasp).
    fingers: Option<fingers::Fingers>,
}

impl World {
    /// Builds the world for a scene with the robot at `start` (`[x, y, yaw]`) in EMMOE's setting
    /// (no noise, the magic grasp), then lets the objects settle.
    pub fn new(scene: Arc<Scene>, robot: RobotSpec, start: [f64; 3]) -> World {
        World::with_settings(scene, robot, start, WorldSettings::default(), 0)
    }

    /// Builds the world in the execution setting `settings`, its noise drawn from `seed`.
    pub fn with_settings(
        scene: Arc<Scene>,
        robot: RobotSpec,
        start: [f64; 3],
        settings: WorldSettings,
        seed: u64,
    ) -> World {
        build::build(scene, robot, start, settings, seed, &[])
    }

    /// Ends a skill's attempt: the host's own motions (the arm's return to rest) are exact.
    pub fn end_attempt(&mut self) {
        self.noise.end_attempt();
    }

    /// The execution setting.
    pub fn settings(&self) -> &WorldSettings {
        &self.settings
    }

    /// Starts a skill's attempt: draws its noise (joint errors, target errors, heading bias) and
    /// anchors the odometry at the true pose.
    pub fn begin_attempt(&mut self) {
        let revolute = std::array::from_fn(|k| k != 0);
        self.noise.begin_attempt(self.robot.pose, revolute);
        self.robot.attempt_refusal = None;
    }

    /// Whether an event of probability `p` happens, drawn from this world's seeded noise
    /// stream (nothing is drawn when `p` is zero, so a noise-free world stays untouched).
    pub fn draw_chance(&mut self, p: f64) -> bool {
        self.noise.chance(p)
    }

    /// A uniform draw in `[0, 1)` from this world's seeded noise stream.
    pub fn draw_uniform(&mut self) -> f64 {
        self.noise.uniform()
    }

    /// The last grasp the host refused since the attempt began, in words naming what was in
    /// the way (`the arm passes through a door or drawer (top_drawer)`).
    pub fn attempt_refusal(&self) -> Option<String> {
        self.robot
            .attempt_refusal
            .as_ref()
            .map(|(refusal, what)| format!("{} ({what})", refusal.describe()))
    }

    /// The scene this world was built from.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Every entity, rooms first, then furniture, then objects.
    pub fn entities(&self) -> &[Entity] {
        &self.entities
    }

    /// One entity.
    pub fn entity(&self, id: EntityId) -> &Entity {
        &self.entities[id.0 as usize]
    }

    /// The robot's state.
    pub fn robot(&self) -> &RobotState {
        &self.robot
    }

    /// Counters of physics work done so far.
    pub fn stats(&self) -> StepStats {
        self.stats
    }

    /// The object held: fixed by the magic grasp, or touched by both fingers of the physical
    /// one.
    pub fn held(&self) -> Option<EntityId> {
        match &self.fingers {
            Some(fingers) => fingers.held,
            None => self.robot.hold.as_ref().map(|h| h.entity),
        }
    }

    /// The current position of an entity's joint, for openable furniture.
    pub fn joint_position(&self, id: EntityId) -> Option<f64> {
        let entity = self.entity(id);
        let link = entity.link.as_ref()?;
        let parent = self.physics.bodies.get(entity.body?)?.position();
        let child = self.physics.bodies.get(link.body)?.position();
        let relative = parent.inv_mul(child);
        let axis = geometry::vec3(link.def.axis);
        Some(match link.def.kind {
            JointKind::Prismatic => f64::from(relative.translation.dot(axis)),
            JointKind::Revolute => {
                let q = relative.rotation;
                let s = Vec3::new(q.x, q.y, q.z).dot(axis);
                let angle = 2.0 * f64::from(s).atan2(f64::from(q.w));
                geometry::wrap_angle(angle)
            }
        })
    }

    /// Whether openable furniture is open (joint at or past its open threshold).
    pub fn is_open(&self, id: EntityId) -> Option<bool> {
        let open_at = self.entity(id).link.as_ref()?.def.open_at;
        Some(self.joint_position(id)? >= open_at)
    }

    /// Whether openable furniture is closed (joint at or below its closed threshold).
    pub fn is_closed(&self, id: EntityId) -> Option<bool> {
        let closed_at = self.entity(id).link.as_ref()?.def.closed_at;
        Some(self.joint_position(id)? <= closed_at)
    }
}

#[cfg(test)]
pub(crate) mod tests;
