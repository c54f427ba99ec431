//! Collision groups and collider tags: who collides with whom, and which entity a collider is.

use rapier3d::prelude::{Group, InteractionGroups, InteractionTestMode};

/// Walls and static furniture parts.
pub const STATIC: Group = Group::GROUP_1;
/// The floor.
pub const FLOOR: Group = Group::GROUP_2;
/// Moving links: doors and drawers.
pub const LINK: Group = Group::GROUP_3;
/// Small objects resting in the scene.
pub const OBJECT: Group = Group::GROUP_4;
/// The robot's base.
pub const ROBOT: Group = Group::GROUP_5;
/// The object in the gripper (ignores the robot, as in Habitat's magic grasp).
pub const HELD: Group = Group::GROUP_6;
/// The finger pads of the physical grasp.
pub const FINGER: Group = Group::GROUP_7;
/// The handle bars of doors and drawers under the physical grasp.
pub const HANDLE: Group = Group::GROUP_8;

const fn groups(memberships: Group, filter: Group) -> InteractionGroups {
    InteractionGroups::new(memberships, filter, InteractionTestMode::And)
}

/// Groups of walls and static furniture.
pub const STATIC_GROUPS: InteractionGroups = groups(STATIC, Group::ALL);
/// Groups of the floor.
pub const FLOOR_GROUPS: InteractionGroups = groups(FLOOR, Group::ALL);
/// Links touch objects and the robot, not their own furniture (the joint holds them in place).
pub const LINK_GROUPS: InteractionGroups = groups(LINK, OBJECT.union(HELD).union(ROBOT));
/// Objects touch everything.
pub const OBJECT_GROUPS: InteractionGroups = groups(OBJECT, Group::ALL);
/// The base touches objects and links through contacts; the character controller keeps it out
/// of static geometry.
pub const ROBOT_GROUPS: InteractionGroups = groups(ROBOT, OBJECT.union(LINK));
/// A held object touches the scene and the finger pads, not the robot's base.
pub const HELD_GROUPS: InteractionGroups = groups(
    HELD,
    STATIC.union(FLOOR).union(LINK).union(OBJECT).union(FINGER),
);
/// Finger pads touch objects (held or not) and handle bars only: they pass through furniture,
/// so a grasp never jams against the scene.
pub const FINGER_GROUPS: InteractionGroups = groups(FINGER, OBJECT.union(HELD).union(HANDLE));
/// Handle bars touch the finger pads only.
pub const HANDLE_GROUPS: InteractionGroups = groups(HANDLE, FINGER);

/// What the base's sliding controller treats as obstacles.
pub const BASE_OBSTACLES: InteractionGroups = groups(ROBOT, STATIC.union(LINK).union(OBJECT));
/// What the arm cannot reach through when it grasps: doors and drawers.
pub const ARM_BLOCKERS: InteractionGroups = groups(Group::ALL, LINK);
/// What blocks the head camera's and the lidar's rays.
pub const SIGHT_BLOCKERS: InteractionGroups = groups(Group::ALL, STATIC.union(LINK).union(OBJECT));

/// Collider tag (`user_data`) for colliders that belong to no entity (walls, floor, robot).
pub const NO_ENTITY: u128 = u128::MAX;
