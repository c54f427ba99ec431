//! A start state beyond the scene's own, for episodes that begin mid-task (as Habitat's skill
//! episodes do): doors and drawers set open, an object already in the hand. It is applied while
//! the world is built, before any skill acts; after it, everything moves through physics.

use super::geometry::yaw_of;
use super::settings::WorldSettings;
use super::{EntityId, World, build};
use crate::scene::{ObjectShape, Scene};
use homie_plugin_api::{GripperCommand, RobotSpec, SkillCommand, TargetKind};
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Control ticks the fingers get to close on an object placed between them.
const CLOSE_TICKS: u32 = 60;
/// Control ticks an object must stay held, under gravity, for a hand-over to count.
const HOLD_TICKS: u32 = 15;

/// What differs from the scene at the start.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct InitialState {
    /// Joint positions of openable furniture: scene name and position (m or rad, clamped to the
    /// joint's range).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub joints: Vec<(String, f64)>,
    /// The object (scene name) in the hand at the start, the arm at rest.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub held: Option<String>,
}

/// Why a start state cannot be set up.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum InitialStateError {
    /// A name is not openable furniture, or not a graspable object, of the scene.
    #[error("{field}: no {what} named {name:?} in the scene")]
    Unknown {
        /// The field (`joints` or `held`).
        field: &'static str,
        /// What the name had to be.
        what: &'static str,
        /// The name.
        name: String,
    },
    /// A joint position is not finite.
    #[error("joints: the position of {name:?} is not finite")]
    NotFinite {
        /// The furniture's name.
        name: String,
    },
    /// The object could not be put into the hand: it does not fit, or slipped out.
    #[error("held: {0}")]
    NotHeld(String),
}

impl World {
    /// Builds the world in `settings` with the robot at `start` and the start state `initial`:
    /// joints set before the objects settle, then the held object put into the hand (closed
    /// around it by the fingers under the physical grasp).
    pub fn with_initial_state(
        scene: Arc<Scene>,
        robot: RobotSpec,
        start: [f64; 3],
        settings: WorldSettings,
        seed: u64,
        initial: &InitialState,
    ) -> Result<World, InitialStateError> {
        let joints = joint_indices(&scene, &initial.joints)?;
        let mut world = build::build(scene, robot, start, settings, seed, &joints);
        if let Some(name) = &initial.held {
            let id = world
                .entities
                .iter()
                .find(|e| {
                    e.kind == TargetKind::Object && e.affordances.graspable && e.name == *name
                })
                .map(|e| e.id)
                .ok_or_else(|| InitialStateError::Unknown {
                    field: "held",
                    what: "graspable object",
                    name: name.clone(),
                })?;
            world.start_holding(id)?;
        }
        Ok(world)
    }

    /// Puts object `id` into the hand: upright at the grasp point, its narrower side across the
    /// fingers; fixed by the magic grasp, or squeezed by the fingers (its weight off until they
    /// have closed) under the physical one.
    fn start_holding(&mut self, id: EntityId) -> Result<(), InitialStateError> {
        let Some(body) = self.entity(id).body else {
            return Err(InitialStateError::NotHeld("the object has no body".into()));
        };
        let hand = self.robot.hand_pose();
        let shape = self.scene.objects[self.entity(id).scene_index].shape;
        let half = shape.half_extents();
        if let Some(fingers) = &self.fingers
            && shape.grip_width() > fingers.max_opening()
        {
            return Err(InitialStateError::NotHeld(
                "it is wider than the open fingers".into(),
            ));
        }
        let across = matches!(shape, ObjectShape::Box(_)) && half[1] > half[0];
        let yaw = yaw_of(hand.rotation)
            + if across {
                std::f64::consts::FRAC_PI_2
            } else {
                0.0
            };
        let pose = super::geometry::yaw_pose(super::geometry::arr3(hand.translation), yaw);
        if let Some(rigid) = self.physics.bodies.get_mut(body) {
            rigid.set_position(pose, true);
            rigid.set_linvel(Vector::ZERO, true);
            rigid.set_angvel(Vector::ZERO, true);
            rigid.set_gravity_scale(0.0, true);
        }
        let close = SkillCommand {
            gripper: GripperCommand::Close,
            ..SkillCommand::idle()
        };
        let mut ticks = 0;
        // One tick with the object weightless at the hand: its colliders follow its body there.
        self.control_step(&SkillCommand::idle());
        self.control_step(&close);
        while self.fingers.is_some() && self.held() != Some(id) && ticks < CLOSE_TICKS {
            self.control_step(&SkillCommand::idle());
            ticks += 1;
        }
        if let Some(rigid) = self.physics.bodies.get_mut(body) {
            rigid.set_gravity_scale(1.0, true);
        }
        for _ in 0..HOLD_TICKS {
            self.control_step(&SkillCommand::idle());
        }
        match self.held() {
            Some(held) if held == id => Ok(()),
            _ => Err(InitialStateError::NotHeld(
                "it slipped out of the hand".into(),
            )),
        }
    }
}

/// The furniture indices of named joint positions, checked.
fn joint_indices(
    scene: &Scene,
    joints: &[(String, f64)],
) -> Result<Vec<(usize, f64)>, InitialStateError> {
    joints
        .iter()
        .map(|(name, q)| {
            let index = scene
                .furniture
                .iter()
                .position(|f| f.name == *name && f.joint.is_some())
                .ok_or_else(|| InitialStateError::Unknown {
                    field: "joints",
                    what: "openable furniture",
                    name: name.clone(),
                })?;
            if !q.is_finite() {
                return Err(InitialStateError::NotFinite { name: name.clone() });
            }
            Ok((index, *q))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::tests::apartment;
    use homie_plugin_api::GraspModel;

    /// In the middle of the kitchen, clear of everything.
    const KITCHEN: [f64; 3] = [2.2, 2.0, 0.0];

    fn build(settings: WorldSettings, initial: &InitialState) -> Result<World, InitialStateError> {
        World::with_initial_state(
            apartment(),
            RobotSpec::default(),
            KITCHEN,
            settings,
            3,
            initial,
        )
    }

    fn id(world: &World, name: &str) -> EntityId {
        world
            .entities()
            .iter()
            .find(|e| e.name == name)
            .map(|e| e.id)
            .expect("entity")
    }

    #[test]
    fn a_drawer_set_open_carries_what_lies_in_it() {
        let closed = build(WorldSettings::default(), &InitialState::default()).expect("builds");
        let open = InitialState {
            joints: vec![("top_drawer".to_string(), 0.4)],
            held: None,
        };
        let world = build(WorldSettings::default(), &open).expect("builds");
        let drawer = id(&world, "top_drawer");
        assert_eq!(world.is_open(drawer), Some(true));
        let q = world.joint_position(drawer).expect("a joint");
        assert!((q - 0.4).abs() < 0.02, "{q}");
        let spoon = id(&world, "spoon");
        let moved = world.entity_box(spoon).center[1] - closed.entity_box(spoon).center[1];
        // The drawer slides along its local -y, the scene's +y (it is turned by π).
        assert!((moved - 0.4).abs() < 0.03, "moved {moved}");
        assert_eq!(world.support_of(spoon).map(|(f, _, _)| f), Some(drawer));
    }

    #[test]
    fn an_object_starts_in_the_hand_under_either_grasp() {
        let initial = InitialState {
            joints: Vec::new(),
            held: Some("mug".to_string()),
        };
        for grasp in [GraspModel::Magic, GraspModel::Physical] {
            let settings = WorldSettings {
                grasp,
                ..WorldSettings::default()
            };
            let mut world = build(settings, &initial).expect("builds");
            let mug = id(&world, "mug");
            assert_eq!(world.held(), Some(mug), "{grasp:?}");
            for _ in 0..30 {
                world.control_step(&SkillCommand::idle());
            }
            assert_eq!(
                world.held(),
                Some(mug),
                "{grasp:?}: still held after a second"
            );
        }
    }

    #[test]
    fn unknown_names_and_bad_positions_name_their_field() {
        let not_openable = InitialState {
            joints: vec![("sofa".to_string(), 0.3)],
            held: None,
        };
        let err = build(WorldSettings::default(), &not_openable)
            .err()
            .expect("refused");
        assert!(err.to_string().starts_with("joints:"), "{err}");
        let nan = InitialState {
            joints: vec![("top_drawer".to_string(), f64::NAN)],
            held: None,
        };
        let err = build(WorldSettings::default(), &nan)
            .err()
            .expect("refused");
        assert!(err.to_string().starts_with("joints:"), "{err}");
        let not_graspable = InitialState {
            joints: Vec::new(),
            held: Some("fridge".to_string()),
        };
        let err = build(WorldSettings::default(), &not_graspable)
            .err()
            .expect("refused");
        assert!(err.to_string().starts_with("held:"), "{err}");
    }

    #[test]
    fn an_object_too_wide_for_the_fingers_is_not_held() {
        let settings = WorldSettings {
            grasp: GraspModel::Physical,
            ..WorldSettings::default()
        };
        let pillow = InitialState {
            joints: Vec::new(),
            held: Some("pillow".to_string()),
        };
        let err = build(settings, &pillow).err().expect("too wide");
        assert!(err.to_string().starts_with("held:"), "{err}");
    }
}
