use super::*;
use crate::scene;
use homie_plugin_api::{ArmCommand, GraspModel, GripperCommand, Relation, SkillCommand};
use std::path::Path;

pub(crate) fn apartment() -> Arc<Scene> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/apartment.toml");
    Arc::new(scene::load(&path).expect("bundled scene is valid"))
}

fn world_at(start: [f64; 3]) -> World {
    World::new(apartment(), RobotSpec::default(), start)
}

fn id(world: &World, name: &str) -> EntityId {
    world
        .entities()
        .iter()
        .find(|e| e.name == name)
        .expect("entity")
        .id
}

fn drive(world: &mut World, v: f64, w: f64, ticks: u32) {
    let command = SkillCommand {
        base: [v, w],
        ..SkillCommand::idle()
    };
    for _ in 0..ticks {
        world.control_step(&command);
    }
}

#[test]
fn objects_settle_on_their_surfaces() {
    let world = world_at([6.5, 2.0, 0.0]);
    for (object, place, relation) in [
        ("apple", "counter", Relation::On),
        ("milk", "fridge", Relation::In),
        ("short_can", "fridge", Relation::In),
        ("spoon", "top_drawer", Relation::In),
        ("fork", "bottom_drawer", Relation::In),
        ("sponge", "sink", Relation::In),
        ("remote", "coffee_table", Relation::On),
        ("pillow", "sofa", Relation::On),
    ] {
        let support = world.support_of(id(&world, object));
        assert_eq!(
            support.map(|(f, _, r)| (f, r)),
            Some((id(&world, place), relation)),
            "{object}"
        );
    }
    let fridge = id(&world, "fridge");
    assert_eq!(world.is_open(fridge), Some(false));
    assert!(world.joint_position(fridge).is_some_and(|q| q.abs() < 0.01));
}

#[test]
fn the_base_slides_along_walls_and_never_passes_through() {
    // Drive east across the bedroom into the outer wall at x = 14 (inner face at 13.95).
    let mut world = world_at([12.5, 4.2, 0.0]);
    drive(&mut world, 1.0, 0.0, 120);
    let x = world.robot().pose[0];
    assert!(x <= 13.95 - 0.3 + 0.02, "base entered the wall: x = {x}");
    assert!(x > 13.5, "base stopped early: x = {x}");
    // Diagonally into the wall: it slides along it (north, towards the wardrobe).
    let mut world = world_at([12.5, 3.3, 0.5]);
    drive(&mut world, 1.0, 0.0, 120);
    let [x, y, _] = world.robot().pose;
    assert!(x <= 13.95 - 0.3 + 0.02 && y > 4.0, "no slide: {x}, {y}");
}

#[test]
fn the_base_cannot_drive_through_furniture() {
    // Coffee table spans x 6.65..7.75 at y = 4; drive north into it from below.
    let mut world = world_at([7.2, 2.5, std::f64::consts::FRAC_PI_2]);
    drive(&mut world, 0.8, 0.0, 150);
    let y = world.robot().pose[1];
    assert!(y <= 3.7 - 0.3 + 0.02, "base entered the table: y = {y}");
    assert!(world.robot().path_length > 0.5);
}

#[test]
fn magic_grasp_holds_within_radius_only() {
    // Stand in front of the counter facing it (south) near the apple at (1.1, 0.37, 0.94).
    let mut world = world_at([1.1, 1.2, -std::f64::consts::FRAC_PI_2]);
    let apple = id(&world, "apple");
    // Closing far away grasps nothing.
    world.control_step(&SkillCommand {
        gripper: GripperCommand::Close,
        ..SkillCommand::idle()
    });
    assert_eq!(world.held(), None);
    world.control_step(&SkillCommand {
        gripper: GripperCommand::Open,
        ..SkillCommand::idle()
    });
    let q = reach_towards(&world, [1.1, 0.37, 0.94 + 0.08]);
    let reach = SkillCommand {
        arm: ArmCommand::Position(q),
        ..SkillCommand::idle()
    };
    for _ in 0..150 {
        world.control_step(&reach);
    }
    world.control_step(&SkillCommand {
        gripper: GripperCommand::Close,
        ..SkillCommand::idle()
    });
    assert_eq!(world.held(), Some(apple));
    // Lift: the apple follows.
    let mut up = q;
    up[0] += 0.0;
    up[2] += 0.3;
    for _ in 0..60 {
        world.control_step(&SkillCommand {
            arm: ArmCommand::Position(up),
            ..SkillCommand::idle()
        });
    }
    assert_eq!(world.held(), Some(apple));
    assert!(world.support_of(apple).is_none());
    assert!(world.entity_box(apple).center[2] > 1.0);
    // Release: it falls back onto the counter.
    world.control_step(&SkillCommand {
        gripper: GripperCommand::Open,
        ..SkillCommand::idle()
    });
    for _ in 0..60 {
        world.control_step(&SkillCommand::idle());
    }
    assert_eq!(world.held(), None);
    assert_eq!(
        world.support_of(apple).map(|s| s.0),
        Some(id(&world, "counter"))
    );
}

/// A joint configuration (searched on a grid of joint space) whose grasp point lies within
/// 6 cm of the world point `goal`.
fn reach_towards(world: &World, goal: [f64; 3]) -> [f64; 5] {
    let spec = world.robot().spec.clone();
    let mut best = (f64::INFINITY, spec.arm.rest);
    for lift in [0.0, 0.1, 0.2, 0.3, 0.4] {
        for i in 0..40 {
            for j in 0..40 {
                let q = [
                    lift,
                    0.0,
                    -1.6 + 3.2 * i as f64 / 39.0,
                    -2.6 + 5.2 * j as f64 / 39.0,
                    -1.2,
                ];
                let p = homie_plugin_api::kinematics::base_to_world(
                    world.robot().pose,
                    spec.arm.forward(&q),
                );
                let d = step::distance(p, goal);
                if d < best.0 {
                    best = (d, q);
                }
            }
        }
    }
    assert!(
        best.0 < 0.06,
        "no configuration reaches {goal:?}: {}",
        best.0
    );
    best.1
}

#[test]
fn a_grasp_through_a_closed_drawer_is_refused_with_its_reason() {
    // In front of the closed top drawer, reaching for the spoon inside it.
    let mut world = world_at([2.5, 1.35, -std::f64::consts::FRAC_PI_2]);
    let spoon = id(&world, "spoon");
    let mut goal = world.entity_box(spoon).center;
    goal[2] += 0.03;
    let reach = SkillCommand {
        arm: ArmCommand::Position(reach_towards(&world, goal)),
        ..SkillCommand::idle()
    };
    world.begin_attempt();
    for _ in 0..150 {
        world.control_step(&reach);
    }
    world.control_step(&SkillCommand {
        gripper: GripperCommand::Close,
        ..SkillCommand::idle()
    });
    assert_eq!(world.held(), None);
    let seen = world.skill_observation(0, spoon, None).gripper.refused;
    assert_eq!(seen, Some(homie_plugin_api::GraspRefusal::ArmThroughLink));
    let said = world.attempt_refusal().expect("recorded");
    assert!(said.contains("top_drawer"), "{said}");
    world.control_step(&SkillCommand {
        gripper: GripperCommand::Open,
        ..SkillCommand::idle()
    });
    assert_eq!(
        world.skill_observation(1, spoon, None).gripper.refused,
        None
    );
    assert!(
        world.attempt_refusal().is_some(),
        "kept for the attempt's record"
    );
    world.begin_attempt();
    assert_eq!(world.attempt_refusal(), None);
}

#[test]
fn nothing_inside_the_closed_fridge_is_visible() {
    // Facing the fridge from 1.5 m.
    let world = world_at([2.0, 4.0, std::f64::consts::PI]);
    let seen: Vec<String> = world
        .visible(0.0)
        .into_iter()
        .map(|(e, _)| world.entity(e).name.clone())
        .collect();
    assert!(seen.contains(&"fridge".to_string()), "{seen:?}");
    for inside in ["milk", "juice", "short_can"] {
        assert!(
            !seen.contains(&inside.to_string()),
            "{inside} seen through the door: {seen:?}"
        );
    }
    // The kitchen table is behind-left; the counter is to the left (south).
    let left: Vec<String> = world
        .visible(std::f64::consts::FRAC_PI_2)
        .into_iter()
        .map(|(e, _)| world.entity(e).name.clone())
        .collect();
    assert!(left.contains(&"counter".to_string()), "{left:?}");
}

#[test]
fn the_grid_marks_furniture_and_walls_but_not_open_floor() {
    let world = world_at([6.5, 2.0, 0.0]);
    let grid = world.occupancy_grid();
    let occupied = |x: f64, y: f64| {
        let (i, j) = grid.cell_of([x, y]);
        grid.is_occupied(i, j)
    };
    assert!(occupied(7.2, 4.0), "coffee table");
    assert!(occupied(4.5, 1.0), "wall");
    assert!(occupied(0.42, 4.0), "fridge");
    assert!(!occupied(4.5, 3.5), "doorway");
    assert!(!occupied(6.5, 2.0), "open floor");
    assert!(
        occupied(2.6 + 0.2, 2.6),
        "the kitchen table top blocks the robot's body"
    );
    assert!(!occupied(2.6, 3.5), "beside the kitchen table");
}

#[test]
fn same_commands_give_identical_states() {
    let run = || {
        let mut world = world_at([6.5, 2.0, 1.0]);
        drive(&mut world, 0.7, 0.4, 90);
        (
            world.robot().pose,
            world.entity_box(id(&world, "apple")).center,
        )
    };
    assert_eq!(run(), run());
}

#[test]
fn a_target_inside_a_closed_container_says_so() {
    let world = world_at([2.0, 2.0, 0.0]);
    let milk = world.target_info(id(&world, "milk"));
    let shelf = milk.support.expect("the milk rests on a fridge shelf");
    assert!(shelf.inside && shelf.closed, "{shelf:?}");
    let apple = world.target_info(id(&world, "apple"));
    let top = apple.support.expect("the apple rests on the counter");
    assert!(!top.inside && !top.closed, "{top:?}");
}

/// The bedroom with the robot facing east and the apple put down on the floor 0.7 m ahead.
fn apple_on_the_floor_ahead(grasp: GraspModel) -> (World, EntityId) {
    let settings = WorldSettings {
        grasp,
        ..WorldSettings::default()
    };
    let start = [12.0, 4.2, 0.0];
    let mut world = World::with_settings(apartment(), RobotSpec::default(), start, settings, 1);
    let apple = id(&world, "apple");
    let body = world.entity(apple).body.expect("the apple is a body");
    if let Some(body) = world.physics.bodies.get_mut(body) {
        body.set_translation(Vector::new(12.7, 4.2, 0.05), true);
    }
    drive(&mut world, 0.0, 0.0, 30);
    (world, apple)
}

#[test]
fn under_the_physical_grasp_the_base_shoves_a_dropped_object_aside() {
    let (mut world, apple) = apple_on_the_floor_ahead(GraspModel::Physical);
    let before = world.body_position(apple).expect("apple");
    drive(&mut world, 0.5, 0.0, 90);
    let after = world.body_position(apple).expect("apple");
    let x = world.robot().pose[0];
    assert!(x > before[0], "the base stopped at the apple: x = {x}");
    assert!(
        step::distance(before, after) > 0.1,
        "{before:?} → {after:?}"
    );
    assert!(
        after.iter().all(|v| v.is_finite()) && after[2] > -0.01,
        "{after:?}"
    );
}

#[test]
fn under_the_magic_grasp_a_dropped_object_blocks_the_base() {
    let (mut world, apple) = apple_on_the_floor_ahead(GraspModel::Magic);
    let before = world.body_position(apple).expect("apple");
    drive(&mut world, 0.5, 0.0, 90);
    let x = world.robot().pose[0];
    assert!(
        x < before[0] - 0.3,
        "the base drove over the apple: x = {x}"
    );
    assert!(world.robot().collision_steps > 0);
}
