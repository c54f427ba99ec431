//! The physical grasp: a kinematic hand at the grasp point, turned with the base, the shoulder
//! yaw and the arm's total pitch, carrying two finger pads on prismatic joints whose motors
//! squeeze with a bounded force. An object is held once both pads press it with their inner
//! faces, and while both still touch it; friction alone carries it (static friction,
//! [`super::grip`]), so a poor grasp or a fast motion lets it slip or drop.

use super::grip::Grip;
use super::groups::{FINGER_GROUPS, NO_ENTITY};
use super::handles::HandleGrip;
use super::{EntityId, World};
use homie_plugin_api::GripperSpec;
use rapier3d::prelude::*;

/// Half the thickness of a pad, m.
const PAD_HALF_THICKNESS: f32 = 0.006;
/// Mass of a pad with its finger, kg (lighter pads against objects of 0.2–1 kg leave the
/// contact solver badly conditioned: the pads chatter and let go).
const PAD_MASS: f32 = 0.1;
/// Friction of a pad (rubber on the scene's surfaces).
const PAD_FRICTION: f32 = 1.2;
/// Least cosine between a pad's contact normal and the way across to the other pad for the
/// contact to squeeze what it touches (60°: the inner face and the edges beside it, not the
/// pad's tip or back).
const INNER_FACE_COS: f32 = 0.5;
/// Stiffness of a finger's position motor, N/m: a 1 cm squeeze already reaches 50 N.
const MOTOR_STIFFNESS: f32 = 5000.0;
/// Damping of a finger's position motor, N·s/m.
const MOTOR_DAMPING: f32 = 60.0;
/// Share of the motor force a pad squeezes with once it touches: the fingers are linked like a
/// parallel gripper's, both driven to the same offset just inside their mean, so they centre
/// what they hold (the rest of the force corrects an off-centre pair) instead of letting it
/// drift between two saturated motors.
const SQUEEZE_SHARE: f64 = 0.8;

/// The hand and its two fingers.
#[derive(Debug, Clone)]
pub(crate) struct Fingers {
    pub(super) spec: GripperSpec,
    pub(super) hand: RigidBodyHandle,
    pub(super) pads: [ColliderHandle; 2],
    joints: [ImpulseJointHandle; 2],
    /// The motors' current target (the pad centre's offset from the hand's axis), m; it moves
    /// towards the open or closed position at the finger speed.
    target: f64,
    /// Whether the fingers are closing.
    closing: bool,
    /// The object the pads hold ([`Fingers::pinched`]).
    pub(crate) held: Option<EntityId>,
    /// Where the held object sticks in the hand ([`super::grip`]).
    pub(super) grip: Option<Grip>,
    /// The handle the pads hold ([`super::handles`]).
    pub(super) handle: Option<HandleGrip>,
}

/// The pad centre's offset when the fingers are fully open and fully closed, m.
fn travel(spec: &GripperSpec) -> (f64, f64) {
    let half = f64::from(PAD_HALF_THICKNESS);
    (spec.max_opening / 2.0 + half, half)
}

/// The hand's rotation: yaw about z, then the pitch that raises the pointing (x) axis.
pub(crate) fn hand_rotation(yaw: f64, pitch: f64) -> Rotation {
    Rotation::from_rotation_z(yaw as f32) * Rotation::from_rotation_y(-pitch as f32)
}

impl Fingers {
    /// A hand at `pose` with its fingers open.
    pub(crate) fn spawn(physics: &mut PhysicsWorld, spec: GripperSpec, pose: Pose) -> Fingers {
        let hand = physics.insert_body(RigidBodyBuilder::kinematic_position_based().pose(pose));
        let (open, _) = travel(&spec);
        let half = [
            (spec.pad_length / 2.0) as f32,
            PAD_HALF_THICKNESS,
            (spec.pad_height / 2.0) as f32,
        ];
        let mut pads = Vec::new();
        let mut joints = Vec::new();
        for side in [1.0f32, -1.0] {
            let axis = Vector::new(0.0, side, 0.0);
            let offset = Pose::from_translation(axis * open as f32);
            let pad = physics.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(pose * offset)
                    .ccd_enabled(true)
                    .gravity_scale(0.0),
            );
            pads.push(
                physics.insert_collider(
                    ColliderBuilder::cuboid(half[0], half[1], half[2])
                        .mass(PAD_MASS)
                        .friction(PAD_FRICTION)
                        .friction_combine_rule(CoefficientCombineRule::Max)
                        .collision_groups(FINGER_GROUPS)
                        .user_data(NO_ENTITY),
                    Some(pad),
                ),
            );
            let joint = PrismaticJointBuilder::new(axis)
                .limits([0.0, open as f32 + 0.01])
                .motor_model(MotorModel::ForceBased)
                .motor_position(open as f32, MOTOR_STIFFNESS, MOTOR_DAMPING)
                .motor_max_force(spec.max_force as f32)
                .contacts_enabled(false);
            joints.push(physics.insert_impulse_joint(hand, pad, joint));
        }
        Fingers {
            spec,
            hand,
            pads: [pads[0], pads[1]],
            joints: [joints[0], joints[1]],
            target: open,
            closing: false,
            held: None,
            grip: None,
            handle: None,
        }
    }

    /// The pads' friction coefficient (combined with an object's by taking the larger).
    pub(super) fn friction(&self) -> f32 {
        PAD_FRICTION
    }

    /// Whether `collider` is one of the pads (part of the robot, never of the scenery).
    pub(crate) fn owns(&self, collider: ColliderHandle) -> bool {
        self.pads.contains(&collider)
    }

    /// The largest gap between the pads, m.
    pub(crate) fn max_opening(&self) -> f64 {
        self.spec.max_opening
    }

    /// Whether the fingers are closing (or closed).
    pub(crate) fn closing(&self) -> bool {
        self.closing
    }

    /// Starts closing (`true`) or opening the fingers.
    pub(crate) fn set_closing(&mut self, closing: bool) {
        self.closing = closing;
    }

    /// Moves the hand to `pose` for the coming physics step and the motors' target one step
    /// further towards open or closed.
    pub(crate) fn drive(&mut self, physics: &mut PhysicsWorld, pose: Pose, dt: f64) {
        if let Some(body) = physics.bodies.get_mut(self.hand) {
            body.set_next_kinematic_position(pose);
        }
        let (open, closed) = travel(&self.spec);
        let goal = if self.closing { closed } else { open };
        let step = self.spec.speed * dt;
        self.target += (goal - self.target).clamp(-step, step);
        let [a, b] = self.pad_offsets(physics);
        let squeeze = SQUEEZE_SHARE * self.spec.max_force / f64::from(MOTOR_STIFFNESS);
        let target = self.target.max((a + b) / 2.0 - squeeze);
        for joint in self.joints {
            if let Some(joint) = physics.impulse_joints.get_mut(joint, true) {
                joint.data.set_motor_position(
                    JointAxis::LinX,
                    target as f32,
                    MOTOR_STIFFNESS,
                    MOTOR_DAMPING,
                );
            }
        }
    }

    /// How far each pad's centre is from the hand's axis, outwards along its own side, m.
    fn pad_offsets(&self, physics: &PhysicsWorld) -> [f64; 2] {
        let Some(hand) = physics.bodies.get(self.hand).map(|b| *b.position()) else {
            return [0.0; 2];
        };
        let offset = |pad: ColliderHandle, side: f32| {
            physics
                .colliders
                .get(pad)
                .and_then(|c| c.parent())
                .and_then(|b| physics.bodies.get(b))
                .map_or(0.0, |b| {
                    f64::from(hand.inv_mul(b.position()).translation.y * side)
                })
        };
        [offset(self.pads[0], 1.0), offset(self.pads[1], -1.0)]
    }

    /// The colliders pad `k` touches with `faces`. A pad takes hold only with its inner face,
    /// the one turned to the other pad (the contact's normal within 60° of the way across to
    /// it): what a pad's tip or back touches is not between the pads, so closing them does not
    /// pinch it. What the pads hold stays held while both touch it with any face (it may turn
    /// in the grip).
    pub(super) fn touched_by(
        &self,
        physics: &PhysicsWorld,
        k: usize,
        faces: Faces,
    ) -> Vec<ColliderHandle> {
        let Some(hand) = physics.bodies.get(self.hand) else {
            return Vec::new();
        };
        // Pad 0 sits on the hand's +y side, pad 1 on its -y side.
        let side = if k == 0 { -1.0 } else { 1.0 };
        let inward = hand.position().rotation * Vector::new(0.0, side, 0.0);
        super::contact::touching_along(physics, self.pads[k])
            .filter(|(_, normal)| faces == Faces::Any || normal.dot(inward) >= INNER_FACE_COS)
            .map(|(other, _)| other)
            .collect()
    }

    /// Whether both pads touch `collider` with `faces`.
    pub(super) fn both_touch(
        &self,
        physics: &PhysicsWorld,
        collider: ColliderHandle,
        faces: Faces,
    ) -> bool {
        (0..2).all(|k| self.touched_by(physics, k, faces).contains(&collider))
    }

    /// The entities pad `k` touches with `faces` now.
    fn touching(world: &World, fingers: &Fingers, k: usize, faces: Faces) -> Vec<EntityId> {
        let physics = &world.physics;
        fingers
            .touched_by(physics, k, faces)
            .into_iter()
            .filter_map(|other| {
                let tag = physics.colliders.get(other)?.user_data;
                (tag != NO_ENTITY).then_some(EntityId(tag as u32))
            })
            .collect()
    }

    /// The graspable object the pads hold: the one they held while both still touch it, or
    /// one both squeeze with their inner faces.
    pub(crate) fn pinched(world: &World) -> Option<EntityId> {
        let fingers = world.fingers.as_ref()?;
        let both = |faces| {
            let second = Fingers::touching(world, fingers, 1, faces);
            Fingers::touching(world, fingers, 0, faces)
                .into_iter()
                .filter(move |id| second.contains(id))
        };
        if let Some(kept) = fingers.held.filter(|&id| both(Faces::Any).any(|t| t == id)) {
            return Some(kept);
        }
        both(Faces::Inner).find(|id| {
            world.entities.get(id.0 as usize).is_some_and(|e| {
                e.kind == homie_plugin_api::TargetKind::Object && e.affordances.graspable
            })
        })
    }
}

/// Which of a pad's contacts count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Faces {
    /// Only those on its inner face, for taking hold.
    Inner,
    /// Any, for keeping hold.
    Any,
}

#[cfg(test)]
pub(super) mod tests {
    use super::super::tests::apartment;
    use super::super::{EntityId, World, WorldSettings};
    use homie_plugin_api::kinematics::world_to_base;
    use homie_plugin_api::{ArmCommand, GraspModel, GripperCommand, RobotSpec, SkillCommand};

    /// The apartment with the robot at `start` under `grasp`, and the entity named `name`.
    pub(in crate::world) fn standing(
        start: [f64; 3],
        grasp: GraspModel,
        name: &str,
    ) -> (World, EntityId) {
        let settings = WorldSettings {
            grasp,
            ..WorldSettings::default()
        };
        let world = World::with_settings(apartment(), RobotSpec::default(), start, settings, 1);
        let id = world
            .entities()
            .iter()
            .find(|e| e.name == name)
            .expect("the apartment has it")
            .id;
        (world, id)
    }

    /// Standing south of the kitchen counter's apple, facing it, with the physical grasp.
    fn at_the_counter() -> (World, EntityId) {
        let start = [1.1, 1.2, -std::f64::consts::FRAC_PI_2];
        standing(start, GraspModel::Physical, "apple")
    }

    pub(in crate::world) fn command(arm: ArmCommand, gripper: GripperCommand) -> SkillCommand {
        SkillCommand {
            arm,
            gripper,
            ..SkillCommand::idle()
        }
    }

    /// Moves the arm in joint space to put the grasp point at `goal`, the hand horizontal.
    pub(in crate::world) fn swing_to(world: &mut World, goal: [f64; 3]) {
        let arm = world.robot().spec.arm.clone();
        let local = world_to_base(world.robot().pose, goal);
        let q = homie_skills::ik::solve(&arm, local, 0.0, None).expect("reachable");
        for _ in 0..90 {
            world.control_step(&command(ArmCommand::Position(q), GripperCommand::Keep));
        }
    }

    /// Moves the grasp point in a straight line to `goal` over `ticks`, the hand horizontal.
    pub(in crate::world) fn move_to(world: &mut World, goal: [f64; 3], ticks: u32) {
        let arm = world.robot().spec.arm.clone();
        let start = world.robot().grasp_point();
        let mut q = world.robot().arm;
        for k in 1..=ticks + 30 {
            let t = (f64::from(k) / f64::from(ticks)).min(1.0);
            let p = std::array::from_fn(|i| start[i] + (goal[i] - start[i]) * t);
            let local = world_to_base(world.robot().pose, p);
            q = homie_skills::ik::solve_near(&arm, local, 0.0, q[0], &q).expect("reachable");
            world.control_step(&command(ArmCommand::Position(q), GripperCommand::Keep));
        }
    }

    pub(in crate::world) fn wait(world: &mut World, gripper: GripperCommand, ticks: u32) {
        world.control_step(&command(ArmCommand::Hold, gripper));
        for _ in 1..ticks {
            world.control_step(&SkillCommand::idle());
        }
    }

    #[test]
    fn two_fingers_hold_an_object_by_friction_and_let_it_fall_when_they_open() {
        let (mut world, apple) = at_the_counter();
        let center = world.entity_box(apple).center;
        swing_to(&mut world, [center[0], center[1] + 0.15, center[2]]);
        move_to(&mut world, center, 40);
        assert_eq!(world.held(), None, "open fingers hold nothing");
        wait(&mut world, GripperCommand::Close, 30);
        assert_eq!(world.held(), Some(apple));
        move_to(
            &mut world,
            [center[0], center[1] + 0.1, center[2] + 0.2],
            60,
        );
        assert_eq!(world.held(), Some(apple));
        let lifted = world.entity_box(apple).center;
        assert!(lifted[2] > center[2] + 0.15, "{lifted:?} from {center:?}");
        assert!(world.support_of(apple).is_none());
        wait(&mut world, GripperCommand::Open, 90);
        assert_eq!(world.held(), None);
        let fallen = world.entity_box(apple).center;
        assert!(fallen[2] < center[2] + 0.02, "{fallen:?}");
    }

    #[test]
    fn a_pinched_object_sticks_instead_of_creeping_through_the_pads() {
        let (mut world, apple) = at_the_counter();
        let center = world.entity_box(apple).center;
        swing_to(&mut world, [center[0], center[1] + 0.15, center[2]]);
        move_to(&mut world, center, 40);
        wait(&mut world, GripperCommand::Close, 30);
        move_to(&mut world, [center[0], center[1], center[2] + 0.2], 60);
        let offset = |world: &World| {
            let (a, g) = (world.entity_box(apple).center, world.robot().grasp_point());
            [a[0] - g[0], a[1] - g[1], a[2] - g[2]]
        };
        let before = offset(&world);
        // Tipped down and back up four times, 1.2 rad each way over a second.
        let arm = world.robot().spec.arm.clone();
        let lifted = world_to_base(world.robot().pose, world.robot().grasp_point());
        for pitch in [-1.2, 0.0, -1.2, 0.0, -1.2, 0.0, -1.2, 0.0] {
            let mut q = world.robot().arm;
            let from = homie_skills::ik::gripper_pitch(&q);
            for k in 1..=30 {
                let p = from + (pitch - from) * f64::from(k) / 30.0;
                q = homie_skills::ik::solve_near(&arm, lifted, p, q[0], &q).expect("reachable");
                world.control_step(&command(ArmCommand::Position(q), GripperCommand::Keep));
            }
        }
        assert_eq!(world.held(), Some(apple));
        let after = offset(&world);
        let moved = (0..3)
            .map(|i| (after[i] - before[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(moved < 2e-3, "crept {moved} m in the hand");
    }

    #[test]
    fn one_finger_touching_an_object_does_not_lift_it() {
        let (mut world, apple) = at_the_counter();
        let center = world.entity_box(apple).center;
        // Closed fingers beside the apple, then pressed sideways against it with one pad's back.
        swing_to(&mut world, [center[0] - 0.2, center[1] + 0.15, center[2]]);
        wait(&mut world, GripperCommand::Close, 30);
        move_to(&mut world, [center[0] - 0.2, center[1], center[2]], 30);
        move_to(&mut world, [center[0] - 0.045, center[1], center[2]], 40);
        assert_eq!(world.held(), None, "one finger touches, none pinches");
        move_to(
            &mut world,
            [center[0] - 0.045, center[1], center[2] + 0.2],
            40,
        );
        assert_eq!(world.held(), None);
        let after = world.entity_box(apple).center;
        assert!(
            after[2] < center[2] + 0.02,
            "lifted by one finger: {after:?}"
        );
    }

    /// The world after closed fingers pushed the apple on the counter with their tips, the
    /// grasp point driven to 2 cm short of the apple's centre, its contacts counted with the
    /// apple `exempt` or not; and the apple.
    fn pushed_apple(exempt: bool) -> (World, EntityId) {
        let (mut world, apple) = at_the_counter();
        let center = world.entity_box(apple).center;
        swing_to(&mut world, [center[0] - 0.2, center[1] + 0.15, center[2]]);
        wait(&mut world, GripperCommand::Close, 30);
        move_to(&mut world, [center[0] - 0.2, center[1], center[2]], 30);
        world.reset_contacts(exempt.then_some(apple));
        move_to(&mut world, [center[0] - 0.02, center[1], center[2]], 40);
        (world, apple)
    }

    #[test]
    fn closed_pads_pushing_an_object_with_their_tips_move_it_without_holding_it() {
        let (world, apple) = pushed_apple(false);
        let before = at_the_counter().0.entity_box(apple).center;
        let after = world.entity_box(apple).center;
        assert!(after[0] - before[0] > 0.01, "{before:?} → {after:?}");
        assert_eq!(world.held(), None);
    }

    #[test]
    fn pads_pushing_what_they_do_not_hold_are_charged_its_contact_impulse() {
        let pushed = pushed_apple(false).0.robot().contacts;
        assert!(pushed.impulse > 0.01, "{pushed:?}");
        assert!(pushed.peak_force > 1.0, "{pushed:?}");
        // The object the skill is meant to handle is exempt.
        let meant = pushed_apple(true).0.robot().contacts;
        assert_eq!(meant.impulse, 0.0, "{meant:?}");
    }
}
