//! The robot's contacts with the world: which colliders touch one of its colliders, and what
//! its touching costs. After each physics step the host sums the impulses the base and the
//! finger pads exchange with the world ([`ContactLoad`]), leaving out the object the pads hold
//! and the one the benchmark's skill is meant to handle, so a benchmark can tell a skill that
//! brushes past the furniture from one that rams it or knocks the clutter about.

use super::{EntityId, World};
use rapier3d::prelude::*;

/// What the robot's body has exchanged with the world through contacts.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactLoad {
    /// The sum over physics steps of the normal impulses between the robot's base or finger pads
    /// and anything but a held object or the exempt one, N·s.
    pub impulse: f64,
    /// The largest total contact force of the base and pads in any one step, N.
    pub peak_force: f64,
    /// The entity whose contacts with the pads are meant (a pick's or put's object).
    pub exempt: Option<EntityId>,
}

/// The colliders touching `collider` through an active contact, each with the magnitude of the
/// normal impulse of their contact in the last step.
pub(crate) fn touching(
    physics: &PhysicsWorld,
    collider: ColliderHandle,
) -> impl Iterator<Item = (ColliderHandle, f32)> + '_ {
    physics
        .narrow_phase
        .contact_pairs_with(collider)
        .filter(|pair| pair.has_any_active_contact())
        .map(move |pair| {
            let other = if pair.collider1 == collider {
                pair.collider2
            } else {
                pair.collider1
            };
            (other, pair.total_impulse_magnitude())
        })
}

/// The colliders touching `collider` through an active contact, each with the unit normal of
/// that contact pointing from `collider` towards it.
pub(crate) fn touching_along(
    physics: &PhysicsWorld,
    collider: ColliderHandle,
) -> impl Iterator<Item = (ColliderHandle, Vector)> + '_ {
    physics
        .narrow_phase
        .contact_pairs_with(collider)
        .filter_map(move |pair| {
            let manifold = pair
                .manifolds()
                .iter()
                .find(|m| m.data.num_active_contacts() > 0)?;
            let normal = manifold.data.normal;
            Some(if pair.collider1 == collider {
                (pair.collider2, normal)
            } else {
                (pair.collider1, -normal)
            })
        })
}

impl World {
    /// Starts the robot's [`ContactLoad`] afresh (a benchmark measures one attempt), its pads
    /// meant to touch `exempt`.
    pub fn reset_contacts(&mut self, exempt: Option<EntityId>) {
        self.robot.contacts = ContactLoad {
            exempt,
            ..ContactLoad::default()
        };
    }

    /// Adds the last physics step's contacts of the base and pads, one of `dt` s, to the
    /// robot's [`ContactLoad`].
    pub(super) fn measure_contacts(&mut self, dt: f64) {
        let physics = &self.physics;
        let colliders = |id: Option<EntityId>| {
            id.and_then(|id| self.entity(id).body)
                .and_then(|b| physics.bodies.get(b))
                .map_or(&[][..], |b| b.colliders())
        };
        let (held, exempt) = (
            colliders(self.held()),
            colliders(self.robot.contacts.exempt),
        );
        let base = physics
            .bodies
            .get(self.robot.base_body)
            .map_or(&[][..], |b| b.colliders());
        let pads = self.fingers.as_ref().map_or(&[][..], |f| &f.pads[..]);
        let bar = self.robot.handle.and_then(|id| self.bar(id));
        let step: f64 = base
            .iter()
            .chain(pads)
            .flat_map(|&c| touching(physics, c))
            .filter(|(other, _)| {
                !held.contains(other)
                    && !exempt.contains(other)
                    && !pads.contains(other)
                    && Some(*other) != bar
            })
            .map(|(_, impulse)| f64::from(impulse))
            .sum();
        let load = &mut self.robot.contacts;
        load.impulse += step;
        load.peak_force = load.peak_force.max(step / dt);
    }
}
