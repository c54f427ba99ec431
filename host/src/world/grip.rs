//! Static friction for the object the fingers pinch.
//!
//! The solver's contact friction is regularized: an object squeezed well inside its friction
//! cone still creeps through the pads under a steady load (about a millimetre a tick for a
//! 0.2 kg bottle held by 2 × 16 N at μ = 1.2, a capacity twenty times its weight), so anything
//! held would sink out of the fingers within seconds however firm the grasp. Real pads stick
//! until the load exceeds what friction can give. So after each physics step, while both pads
//! touch the object and nothing else does, the host compares the [`Load`] of carrying the
//! object rigidly with the hand (its weight and the hand's acceleration) with what the pads'
//! friction can give. Within that the object sticks: it keeps its pose in the hand and moves
//! with it. Beyond it, it slides as the solver lets it, and sticks again where it stops.

use super::step::SUBSTEPS;
use super::{EntityId, World};
use rapier3d::prelude::*;

/// Steps of the hand's velocity history: one control tick.
const HISTORY: usize = SUBSTEPS as usize;

/// Where the pinched object sits in the hand while it sticks.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Grip {
    entity: EntityId,
    /// The object's pose in the hand's frame.
    in_hand: Pose,
    /// The hand's velocity at the object's centre of mass over the last [`HISTORY`] steps, the
    /// oldest first, m/s. The load is judged by the hand's mean acceleration over a control
    /// tick: within a tick the arm's servo reaches its commanded joints in jerks that no real
    /// arm makes.
    carry_velocities: [Vector; HISTORY],
}

/// What carrying an object rigidly with the hand asks of the pads' friction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Load {
    /// Force across the fingers' axis (along the pads), N.
    pub(crate) along_pads: f32,
    /// Torque about the fingers' axis, N·m.
    pub(crate) twist: f32,
}

impl Load {
    /// The load of `mass` kg whose centre of mass lies `lever` from the hand's centre, moving
    /// with `acceleration` under `gravity`, for fingers closing along the unit `axis`: the force
    /// the contacts must give is `mass · (acceleration − gravity)`.
    pub(crate) fn of(
        mass: f32,
        lever: Vector,
        acceleration: Vector,
        gravity: Vector,
        axis: Vector,
    ) -> Load {
        let force = mass * (acceleration - gravity);
        Load {
            along_pads: (force - axis * force.dot(axis)).length(),
            twist: lever.cross(force).dot(axis).abs(),
        }
    }

    /// Whether pads with friction coefficient `mu`, squeezing with `normal` N in all, carry the
    /// load: the force and the twist (over the pads' half height `half_height`, where friction
    /// resists turning) together within `mu · normal`.
    pub(crate) fn holds(&self, mu: f32, normal: f32, half_height: f32) -> bool {
        self.along_pads + self.twist / half_height <= mu * normal
    }
}

/// The pads' normal impulses on a body in the last step, and whether anything else touches it.
struct Contacts {
    pads: [f32; 2],
    other: bool,
}

impl World {
    /// Applies static friction to the pinched object after a physics step of `dt` s (see the
    /// module's documentation).
    pub(super) fn hold_by_static_friction(&mut self, dt: f32) {
        let Some(fingers) = &self.fingers else {
            return;
        };
        let (hand, pads, held) = (fingers.hand, fingers.pads, fingers.held);
        let grip = fingers.grip.filter(|g| Some(g.entity) == held);
        let half_height = (fingers.spec.pad_height / 2.0) as f32;
        let pad_friction = fingers.friction();
        let next = held.and_then(|id| {
            let body = self.entity(id).body?;
            let contacts = self.contacts(body, pads);
            if contacts.other || contacts.pads.contains(&0.0) {
                return None;
            }
            let mu = pad_friction.max(self.body_friction(body));
            let normal = contacts.pads.iter().sum::<f32>() / dt;
            self.stick(id, body, hand, grip, dt, |load| {
                load.holds(mu, normal, half_height)
            })
        });
        if let Some(fingers) = &mut self.fingers {
            fingers.grip = next;
        }
    }

    /// Sticks `body` to the hand when `holds` says the pads' friction carries its [`Load`],
    /// else leaves it to slide; the grip to keep for the next step.
    fn stick(
        &mut self,
        entity: EntityId,
        body: RigidBodyHandle,
        hand: RigidBodyHandle,
        grip: Option<Grip>,
        dt: f32,
        holds: impl Fn(Load) -> bool,
    ) -> Option<Grip> {
        let bodies = &self.physics.bodies;
        let (hand_body, object) = (bodies.get(hand)?, bodies.get(body)?);
        let hand_pose = *hand_body.position();
        let (linvel, angvel) = (hand_body.linvel(), hand_body.angvel());
        let carry = move |at: Vector| linvel + angvel.cross(at - hand_pose.translation);
        let com = object.mass_properties().world_com;
        let mut carry_velocities = grip.map_or([carry(com); HISTORY], |g| g.carry_velocities);
        let acceleration = (carry(com) - carry_velocities[0]) / (dt * HISTORY as f32);
        carry_velocities.rotate_left(1);
        carry_velocities[HISTORY - 1] = carry(com);
        let load = Load::of(
            object.mass(),
            com - hand_pose.translation,
            acceleration,
            self.physics.gravity,
            hand_pose.rotation * Vector::Y,
        );
        let local_com = object.mass_properties().local_mprops.local_com;
        let in_hand = match grip {
            Some(g) if holds(load) => {
                let pose = hand_pose * g.in_hand;
                let object = self.physics.bodies.get_mut(body)?;
                object.set_position(pose, true);
                object.set_linvel(carry(pose.transform_point(local_com)), true);
                object.set_angvel(angvel, true);
                g.in_hand
            }
            _ => hand_pose.inv_mul(object.position()),
        };
        Some(Grip {
            entity,
            in_hand,
            carry_velocities,
        })
    }

    /// The pads' normal impulses on `body`, and whether any other collider touches it.
    fn contacts(&self, body: RigidBodyHandle, pads: [ColliderHandle; 2]) -> Contacts {
        let physics = &self.physics;
        let mut contacts = Contacts {
            pads: [0.0; 2],
            other: false,
        };
        let colliders = physics.bodies.get(body).map_or(&[][..], |b| b.colliders());
        for &collider in colliders {
            for (other, impulse) in super::contact::touching(physics, collider) {
                match pads.iter().position(|&p| p == other) {
                    Some(i) => contacts.pads[i] += impulse,
                    None => contacts.other = true,
                }
            }
        }
        contacts
    }

    /// The friction coefficient of `body`'s first collider.
    fn body_friction(&self, body: RigidBodyHandle) -> f32 {
        let physics = &self.physics;
        physics
            .bodies
            .get(body)
            .and_then(|b| b.colliders().first())
            .and_then(|c| physics.colliders.get(*c))
            .map_or(0.0, |c| c.friction())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GRAVITY: Vector = Vector::new(0.0, 0.0, -9.81);

    #[test]
    fn a_load_within_the_pads_friction_holds_and_beyond_it_slides() {
        let axis = Vector::Y;
        // A 0.2 kg bottle held at its centre, still: its weight, 1.96 N, along the pads.
        let still = Load::of(0.2, Vector::ZERO, Vector::ZERO, GRAVITY, axis);
        assert!((still.along_pads - 1.962).abs() < 1e-3 && still.twist < 1e-6);
        assert!(still.holds(1.2, 32.0, 0.015));
        assert!(
            !still.holds(0.05, 32.0, 0.015),
            "slippery pads let it slide"
        );
        // Swung at 40 m/s², a 1 kg box asks more than 2 × 16 N at μ 1.2 can give.
        let swung = Load::of(1.0, Vector::ZERO, Vector::X * 40.0, GRAVITY, axis);
        assert!(!swung.holds(1.2, 32.0, 0.015));
        // Along the fingers' axis the squeeze itself carries it: no friction is asked.
        let pushed = Load::of(1.0, Vector::ZERO, axis * 9.81, Vector::ZERO, axis);
        assert!(pushed.along_pads < 1e-5);
        // Held 7 cm off its centre of mass, the weight twists it about the fingers' axis.
        let off = Load::of(
            0.2,
            Vector::new(0.07, 0.0, 0.0),
            Vector::ZERO,
            GRAVITY,
            axis,
        );
        assert!((off.twist - 0.2 * 9.81 * 0.07).abs() < 1e-4);
        assert!(off.holds(1.2, 32.0, 0.015) && !off.holds(1.2, 8.0, 0.015));
    }
}
