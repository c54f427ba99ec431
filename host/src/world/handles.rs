//! Physical handles: under the physical grasp a door's or drawer's handle is a bar the finger
//! pads must close round, and it is held only while both pads touch it, by their friction.
//!
//! Each link gets a vertical bar ([`BAR_RADIUS`], [`BAR_HALF_LENGTH`]) at its handle point
//! (the scenes put handles 3–4 cm out from the front, where a bar on standoffs stands); only
//! the pads touch it. Once the closing pads both press a door's or drawer's bar with their
//! inner faces (`Fingers::touched_by`), the handle is held while both still touch it and the arm
//! does not reach through another door or drawer. The solver's own contact friction
//! creeps under a steady load (see [`super::grip`]), so the hold is a stick–slip contact: the
//! point of the bar where the pads took hold is tied to the hand by a stiff spring-damper
//! across the fingers' axis (along it the pads' contacts push and pull themselves), whose
//! force is capped by what the pads' friction gives, the friction coefficient times the pads'
//! measured squeeze. A pull beyond the cap slides the tie along the bar, as pads slip; a handle
//! that slips out of the pads, or pads that open, let go.

use super::fingers::Faces;
use super::geometry::vec3;
use super::groups::HANDLE_GROUPS;
use super::step::PHYSICS_DT;
use super::{EntityId, World};
use rapier3d::prelude::*;

/// Radius of a handle bar, m.
pub(super) const BAR_RADIUS: f64 = 0.01;
/// Half the length of a handle bar, m.
pub(super) const BAR_HALF_LENGTH: f64 = 0.04;
/// Stiffness of the tie between the pads and the bar, N/m: a 20 N pull stretches it 5 mm.
const TIE_STIFFNESS: f64 = 4000.0;
/// Damping of the tie, N·s/m.
const TIE_DAMPING: f64 = 120.0;

/// The physics hooks that take the solver's friction off the bars' contacts: the tie alone
/// carries the pull across the fingers (the solver's regularized friction would add a second,
/// uncapped pull, as large as the capped one).
pub(super) struct BarHooks;

impl PhysicsHooks for BarHooks {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        // Only the bars ask for this hook.
        if let Some(manifold) = context.rigid_mut() {
            *manifold.friction = 0.0;
        }
    }
}

/// Where the pads hold a handle.
#[derive(Debug, Clone, Copy)]
pub(crate) struct HandleGrip {
    /// The door or drawer.
    pub(crate) entity: EntityId,
    /// The point of the bar the pads hold, in the hand's frame.
    tie: Vector,
}

/// Adds a handle bar to the link of every door and drawer among `entities`.
pub(super) fn add_bars(physics: &mut PhysicsWorld, entities: &mut [super::Entity]) {
    for entity in entities {
        let Some(link) = &mut entity.link else {
            continue;
        };
        let bar = ColliderBuilder::cylinder(BAR_HALF_LENGTH as f32, BAR_RADIUS as f32)
            .rotation(Vector::X * std::f32::consts::FRAC_PI_2)
            .translation(vec3(link.def.handle))
            .density(0.0)
            .collision_groups(HANDLE_GROUPS)
            .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS)
            .user_data(u128::from(entity.id.0));
        let handle = physics.insert_collider(bar, Some(link.body));
        link.bar = Some(handle);
    }
}

impl World {
    /// The handle bar of `id`'s door or drawer, when it has one.
    pub(super) fn bar(&self, id: EntityId) -> Option<ColliderHandle> {
        self.entity(id).link.as_ref()?.bar
    }

    /// The door or drawer whose bar the closing pads hold (see the module's note), unless the
    /// arm reaches through another door or drawer to it.
    fn pinched_handle(&self) -> Option<EntityId> {
        let fingers = self.fingers.as_ref()?;
        if !fingers.closing() {
            return None;
        }
        // The bar held stays held while both pads touch it; another is taken by the pads'
        // inner faces (`Fingers::touched_by`).
        let kept = fingers.handle.map(|g| g.entity).filter(|&id| {
            self.bar(id)
                .is_some_and(|b| fingers.both_touch(&self.physics, b, Faces::Any))
        });
        kept.or_else(|| {
            let (first, second) = (
                fingers.touched_by(&self.physics, 0, Faces::Inner),
                fingers.touched_by(&self.physics, 1, Faces::Inner),
            );
            self.entities
                .iter()
                .find(|e| {
                    let bar = e.link.as_ref().and_then(|l| l.bar);
                    bar.is_some_and(|b| first.contains(&b) && second.contains(&b))
                })
                .map(|e| e.id)
        })
        .filter(|&id| !self.arm_blocked_by_link(self.link_body(id)))
    }

    /// After a physics step: takes hold of the handle the pads pinch, keeping the tie where
    /// the pads took hold, or lets go of the one they no longer pinch.
    pub(super) fn update_handle_pinch(&mut self) {
        let Some(fingers) = &self.fingers else {
            return;
        };
        let now = self.pinched_handle();
        let before = fingers.handle.map(|g| g.entity);
        if now == before {
            return;
        }
        let hand = self.physics.bodies.get(fingers.hand).map(|b| *b.position());
        let grip = now.zip(hand).and_then(|(id, hand)| {
            let tie = hand.inv_mul(&Pose::from_translation(vec3(self.handle_world(id)?)));
            Some(HandleGrip {
                entity: id,
                tie: tie.translation,
            })
        });
        if before.is_some() {
            self.release_handle();
        }
        self.robot.handle = grip.map(|g| g.entity);
        if let Some(fingers) = &mut self.fingers {
            fingers.handle = grip;
        }
    }

    /// Before a physics step: the pads' friction pulls the held handle towards the tie, at most
    /// with the friction coefficient times the pads' squeeze (see the module's documentation).
    pub(super) fn pull_handle_by_friction(&mut self) {
        let Some((grip, hand, squeeze, mu)) = self.fingers.as_ref().and_then(|f| {
            let grip = f.handle?;
            let hand = self.physics.bodies.get(f.hand)?;
            let hand = (*hand.position(), hand.linvel(), hand.angvel());
            let bar = self.bar(grip.entity)?;
            let squeeze: f32 = f
                .pads
                .iter()
                .flat_map(|&pad| super::contact::touching(&self.physics, pad))
                .filter(|(c, _)| *c == bar)
                .map(|(_, impulse)| impulse)
                .sum();
            Some((
                grip,
                hand,
                f64::from(squeeze) / PHYSICS_DT,
                f64::from(f.friction()),
            ))
        }) else {
            return;
        };
        let (Some(handle), Some(link)) =
            (self.handle_world(grip.entity), self.link_body(grip.entity))
        else {
            return;
        };
        let (hand_pose, linvel, angvel) = hand;
        let tie = hand_pose.transform_point(grip.tie);
        let axis = hand_pose.rotation * Vector::Y;
        let across = |v: Vector| v - axis * v.dot(axis);
        let tie_velocity = linvel + angvel.cross(tie - hand_pose.translation);
        let Some(body) = self.physics.bodies.get_mut(link) else {
            return;
        };
        let stretch = across(tie - vec3(handle));
        let relative = across(tie_velocity - body.velocity_at_point(vec3(handle)));
        let mut force = stretch * TIE_STIFFNESS as f32 + relative * TIE_DAMPING as f32;
        let cap = (mu * squeeze) as f32;
        let slipping = force.length() > cap;
        if slipping {
            force = force.normalize_or_zero() * cap;
        }
        body.reset_forces(false);
        body.reset_torques(false);
        body.add_force_at_point(force, vec3(handle), true);
        if slipping {
            // The pads slide along the bar: the tie follows until its pull is what friction gives.
            let held = vec3(handle) + stretch.normalize_or_zero() * (cap / TIE_STIFFNESS as f32);
            let tie = hand_pose.inverse_transform_point(held);
            if let Some(f) = &mut self.fingers {
                f.handle = Some(HandleGrip { tie, ..grip });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::fingers::tests::{move_to, standing, swing_to, wait};
    use super::super::{EntityId, World};
    use homie_plugin_api::{GraspModel, GripperCommand};

    /// Standing in front of the kitchen's top drawer (its front faces +y), facing it, with the
    /// given grasp.
    fn at_the_drawer(grasp: GraspModel) -> (World, EntityId) {
        let start = [2.5, 1.65, -std::f64::consts::FRAC_PI_2];
        standing(start, grasp, "top_drawer")
    }

    /// The open pads brought to the drawer's handle, `aside` m to its side, from 0.12 m in
    /// front of it, and closed; the handle's position.
    fn pinch(world: &mut World, drawer: EntityId, aside: f64) -> [f64; 3] {
        let handle = world.handle_world(drawer).expect("a drawer has a handle");
        swing_to(world, [handle[0] + aside, handle[1] + 0.12, handle[2]]);
        move_to(world, [handle[0] + aside, handle[1], handle[2]], 30);
        wait(world, GripperCommand::Close, 30);
        handle
    }

    #[test]
    fn pads_closed_round_the_bar_pull_a_drawer_open_by_friction() {
        let (mut world, drawer) = at_the_drawer(GraspModel::Physical);
        let handle = pinch(&mut world, drawer, 0.0);
        assert_eq!(world.robot().handle, Some(drawer));
        let before = world.joint_position(drawer).expect("a joint");
        move_to(&mut world, [handle[0], handle[1] + 0.25, handle[2]], 60);
        assert_eq!(world.robot().handle, Some(drawer));
        let pulled = world.joint_position(drawer).expect("a joint") - before;
        assert!((0.22..0.27).contains(&pulled), "pulled {pulled} m");
        wait(&mut world, GripperCommand::Open, 30);
        assert_eq!(world.robot().handle, None, "open pads let go");
    }

    #[test]
    fn a_bar_touched_by_one_pad_is_not_held() {
        let (mut world, drawer) = at_the_drawer(GraspModel::Physical);
        // 7 cm aside, one pad closes onto the bar's side and presses it; the other misses.
        let handle = pinch(&mut world, drawer, 0.07);
        for k in 1..=5 {
            let y = handle[1] + 0.04 * f64::from(k);
            move_to(&mut world, [handle[0] + 0.07, y, handle[2]], 10);
            assert_eq!(world.robot().handle, None, "held by one pad at {y}");
        }
        // The pad's tip may nudge the bar as it slides past; it does not carry it 0.2 m.
        let pulled = world.joint_position(drawer).expect("a joint");
        assert!(pulled < 0.05, "pulled {pulled} m by one pad");
    }

    #[test]
    fn a_pull_faster_than_the_pads_friction_allows_slips_the_handle_out() {
        let (mut world, drawer) = at_the_drawer(GraspModel::Physical);
        let handle = pinch(&mut world, drawer, 0.0);
        assert_eq!(world.robot().handle, Some(drawer));
        // 0.4 m/s: the drawer's slide resists with more than the pads' friction gives.
        move_to(&mut world, [handle[0], handle[1] + 0.2, handle[2]], 15);
        assert_eq!(world.robot().handle, None, "the pull tore the bar out");
        let pulled = world.joint_position(drawer).expect("a joint");
        assert!(pulled < 0.15, "pulled {pulled} m");
    }

    #[test]
    fn the_magic_grasp_has_no_bars() {
        let (world, drawer) = at_the_drawer(GraspModel::Magic);
        assert_eq!(world.bar(drawer), None);
        let (world, drawer) = at_the_drawer(GraspModel::Physical);
        assert!(world.bar(drawer).is_some());
    }
}
