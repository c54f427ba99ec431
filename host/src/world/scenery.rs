//! Read-only access to the world's geometry for drawing it: every collider with its shape,
//! current pose and owner, and the display colours of entities.

use super::groups::{FLOOR, NO_ENTITY};
use super::{EntityId, World};
use homie_plugin_api::TargetKind;
use rapier3d::parry::shape::Shape;
use rapier3d::prelude::Pose;

/// What a collider of the world belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SceneryKind {
    /// The floor slab.
    Floor,
    /// A wall.
    Wall,
    /// A part of a piece of furniture (fixed part or moving link) or a small object.
    Entity(EntityId),
    /// The robot itself.
    Robot,
}

/// One collider as it stands now.
#[derive(Clone, Copy)]
pub struct SceneryPiece<'a> {
    /// Its shape, in its own frame.
    pub shape: &'a dyn Shape,
    /// Its current pose in the world.
    pub pose: Pose,
    /// What it belongs to.
    pub kind: SceneryKind,
}

impl World {
    /// Every collider of the world with its shape, current pose and owner, in a fixed order.
    pub fn scenery(&self) -> impl Iterator<Item = SceneryPiece<'_>> + '_ {
        let robot = [self.robot.base_body, self.robot.gripper_body];
        let hand = self.fingers.as_ref();
        self.physics
            .colliders
            .iter()
            .map(move |(handle, collider)| {
                let of_robot = collider.parent().is_some_and(|p| robot.contains(&p))
                    || hand.is_some_and(|f| f.owns(handle));
                let kind = if of_robot {
                    SceneryKind::Robot
                } else if collider.user_data != NO_ENTITY {
                    match u32::try_from(collider.user_data) {
                        Ok(id) if (id as usize) < self.entities.len() => {
                            SceneryKind::Entity(EntityId(id))
                        }
                        _ => SceneryKind::Wall,
                    }
                } else if collider.collision_groups().memberships.contains(FLOOR) {
                    SceneryKind::Floor
                } else {
                    SceneryKind::Wall
                };
                SceneryPiece {
                    shape: collider.shape(),
                    pose: *collider.position(),
                    kind,
                }
            })
    }

    /// The scene's display colour of a piece of furniture or an object (none for rooms).
    pub fn entity_color(&self, id: EntityId) -> Option<[u8; 3]> {
        let entity = self.entities.get(id.0 as usize)?;
        match entity.kind {
            TargetKind::Furniture => self
                .scene
                .furniture
                .get(entity.scene_index)
                .map(|f| f.color),
            TargetKind::Object => self.scene.objects.get(entity.scene_index).map(|o| o.color),
            TargetKind::Room => None,
        }
    }
}
