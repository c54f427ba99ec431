//! Skill scenarios on the kinematic test simulator (`homie_skills::testing`): each skill's
//! canonical cases and failure cases, judged by the simulator the way the host judges them.

use homie_plugin_api::{Action, RobotSpec, SkillStatus};
use homie_skills::geom::{dist2, dist3};
use homie_skills::ik::gripper_pitch;
use homie_skills::testing::{Sim, run};
use homie_skills::{Navigate, OpenClose, Pick, Put};
use std::f64::consts::{FRAC_PI_2, PI};

const TABLE: u32 = 10;
const SIDE_TABLE: u32 = 11;
const FRIDGE: u32 = 20;
const COUNTER: u32 = 30;
const DRAWER: u32 = 31;
const ROOM: u32 = 40;
const APPLE: u32 = 1;
const CAN: u32 = 2;
const BOWL: u32 = 3;

/// Objects' half extents.
const APPLE_HALF: [f64; 3] = [0.04, 0.04, 0.04];
const CAN_HALF: [f64; 3] = [0.033, 0.033, 0.06];

fn robot() -> RobotSpec {
    RobotSpec::default()
}

/// An 8 m × 6 m kitchen: a table, a fridge against the north wall and a counter with a drawer.
/// Returns the sim and the indices of the table top, the fridge's middle shelf and the drawer
/// surface.
fn kitchen(base: [f64; 3]) -> (Sim, usize, usize, usize) {
    let mut sim = Sim::new(robot(), [8.0, 6.0], 0.05, base);
    sim.add_furniture(TABLE, "table", [6.0, 1.3, 0.4], 0.0, [0.5, 0.4, 0.4], true);
    let top = sim.surfaces.len() - 1;
    let shelf0 = sim.add_fridge(FRIDGE, "fridge", [3.0, 5.5], &[0.45, 0.85, 1.25], 0.36, 1.0);
    let drawer = sim.add_counter_with_drawer(COUNTER, DRAWER, [6.3, 5.55], [0.6, 0.3], 0.9, 0.7);
    (sim, top, shelf0 + 1, drawer)
}

fn go(sim: &mut Sim, target: u32, budget: u32) -> (SkillStatus, u32) {
    let req = sim
        .request(Action::GoTo, target, None, budget)
        .expect("request");
    run(&mut Navigate::new(), &req, sim)
}

fn act(
    sim: &mut Sim,
    action: Action,
    target: u32,
    place: Option<u32>,
    budget: u32,
) -> (SkillStatus, u32) {
    let req = sim.request(action, target, place, budget).expect("request");
    let out = match action {
        Action::GoTo => run(&mut Navigate::new(), &req, sim),
        Action::Pick => run(&mut Pick::new(), &req, sim),
        Action::Put => run(&mut Put::new(), &req, sim),
        Action::Open => run(&mut OpenClose::open(), &req, sim),
        Action::Close => run(&mut OpenClose::close(), &req, sim),
        Action::End => (SkillStatus::Done, 0),
    };
    // The host returns the arm to rest after every attempt.
    sim.reset_arm();
    out
}

fn failed_with(status: &SkillStatus, words: &str) -> bool {
    matches!(status, SkillStatus::Failed(r) if r.contains(words))
}

#[test]
fn navigate_across_a_room_around_an_obstacle() {
    let mut sim = Sim::new(robot(), [8.0, 6.0], 0.05, [1.0, 3.0, 0.0]);
    sim.add_furniture(TABLE, "table", [7.0, 3.0, 0.4], 0.0, [0.4, 0.6, 0.4], true);
    // A wall between robot and table, passable only below y = 1.5.
    sim.add_wall([4.0, 3.75], 0.0, [0.1, 2.25]);
    let (status, ticks) = go(&mut sim, TABLE, 1500);
    assert_eq!(
        status,
        SkillStatus::Done,
        "after {ticks} ticks at {:?}",
        sim.base
    );
    assert!(sim.goto_success(TABLE), "{:?}", sim.base);
    assert_eq!(
        sim.base_collisions, 0,
        "the base never pushed into an obstacle"
    );
    // It went around the wall's free end, keeping its distance.
    let at_wall = sim
        .base_trace
        .iter()
        .filter(|p| (p[0] - 4.0).abs() < 0.05)
        .map(|p| p[1])
        .fold(f64::INFINITY, f64::min);
    assert!(
        at_wall < 1.5 - 0.3 && at_wall > 0.35,
        "crossed x = 4 at y = {at_wall}"
    );
    // Stands in the band in front of the table and faces it.
    let d = sim
        .target_info(TABLE)
        .map(|t| homie_skills::approach::footprint_distance(&t, [sim.base[0], sim.base[1]]))
        .unwrap_or(9.0);
    assert!((0.35..=0.8).contains(&d), "footprint distance {d}");
    assert!(homie_skills::geom::bearing(sim.base, [7.0, 3.0]).abs() < 0.06);
    assert!(ticks < 900, "took {ticks} ticks");
}

#[test]
fn navigate_to_a_room_through_a_doorway() {
    let mut sim = Sim::new(robot(), [8.0, 6.0], 0.05, [1.0, 1.0, 0.0]);
    // Wall at x = 4 with a doorway between y = 2.5 and 3.5.
    sim.add_wall([4.0, 1.25], 0.0, [0.05, 1.25]);
    sim.add_wall([4.0, 4.75], 0.0, [0.05, 1.25]);
    sim.add_room(ROOM, "bedroom", [6.0, 3.0], [1.95, 2.95]);
    let (status, ticks) = go(&mut sim, ROOM, 1500);
    assert_eq!(
        status,
        SkillStatus::Done,
        "after {ticks} ticks at {:?}",
        sim.base
    );
    assert!(sim.goto_success(ROOM));
    assert!(sim.base[0] > 4.05 + 0.3, "well inside: {:?}", sim.base);
    assert_eq!(sim.base_collisions, 0);
    // It went through the doorway.
    assert!(
        sim.base_trace
            .iter()
            .filter(|p| (p[0] - 4.0).abs() < 0.05)
            .all(|p| (2.5..=3.5).contains(&p[1]))
    );
}

#[test]
fn navigate_fails_when_the_target_is_walled_in() {
    let mut sim = Sim::new(robot(), [8.0, 6.0], 0.05, [1.0, 3.0, 0.0]);
    sim.add_furniture(TABLE, "table", [6.0, 3.0, 0.4], 0.0, [0.3, 0.3, 0.4], true);
    // A closed ring of walls around the table with 0.6 m inside: room to stand, but no way in.
    sim.add_wall([6.0, 4.0], 0.0, [1.05, 0.05]);
    sim.add_wall([6.0, 2.0], 0.0, [1.05, 0.05]);
    sim.add_wall([5.0, 3.0], 0.0, [0.05, 1.05]);
    sim.add_wall([7.0, 3.0], 0.0, [0.05, 1.05]);
    let (status, ticks) = go(&mut sim, TABLE, 1500);
    assert!(failed_with(&status, "no path"), "{status:?}");
    assert!(ticks <= 2, "fails at once, took {ticks}");
    assert_eq!(sim.base, [1.0, 3.0, 0.0], "did not move");
}

#[test]
fn navigate_fails_on_a_path_blocked_by_an_unmapped_obstacle() {
    let mut sim = Sim::new(robot(), [8.0, 6.0], 0.05, [1.0, 3.0, 0.0]);
    sim.add_wall([4.0, 1.25], 0.0, [0.05, 1.25]);
    sim.add_wall([4.0, 4.75], 0.0, [0.05, 1.25]);
    sim.add_furniture(TABLE, "table", [7.0, 3.0, 0.4], 0.0, [0.4, 0.6, 0.4], true);
    // The doorway is blocked, but the map does not show it: only the lidar sees it.
    sim.add_hidden_obstacle([4.0, 3.0], 0.0, [0.05, 0.5]);
    let (status, ticks) = go(&mut sim, TABLE, 3000);
    assert!(
        failed_with(&status, "no path") || failed_with(&status, "stuck"),
        "{status:?} after {ticks}"
    );
    assert!(ticks < 1200, "gave up in time: {ticks}");
    assert_eq!(
        sim.base_collisions, 0,
        "stopped before touching the obstacle"
    );
    assert!(sim.base[0] < 4.0 - 0.3);
}

#[test]
fn pick_from_a_table_top_after_navigating_to_it() {
    let (mut sim, top, _, _) = kitchen([1.5, 1.5, 0.0]);
    sim.add_object(APPLE, "apple", top, [5.75, 1.2], APPLE_HALF);
    let (status, _) = act(&mut sim, Action::GoTo, APPLE, None, 1500);
    assert_eq!(status, SkillStatus::Done);
    assert!(sim.goto_success(APPLE));
    let req = sim
        .request(Action::Pick, APPLE, None, 900)
        .expect("request");
    let (status, ticks) = run(&mut Pick::new(), &req, &mut sim);
    assert_eq!(status, SkillStatus::Done, "after {ticks} ticks");
    assert!(sim.pick_success(APPLE));
    assert!(
        (gripper_pitch(&sim.arm) + FRAC_PI_2).abs() < 0.03,
        "top-down: {:?}",
        sim.arm
    );
    assert_eq!(
        sim.arm_collisions, 0,
        "arm entered a solid at {:?}",
        sim.first_arm_collision
    );
    let apple = sim.object(APPLE).expect("apple");
    assert!(
        apple.center[2] - 0.04 >= 0.8 + 0.13,
        "lifted about 0.15 m: {:?}",
        apple.center
    );
    assert!(
        dist2([apple.center[0], apple.center[1]], [5.75, 1.2]) < 0.02,
        "lifted straight up"
    );
}

#[test]
fn pick_from_a_fridge_shelf_horizontally() {
    let (mut sim, _, shelf, _) = kitchen([2.95, 4.1, FRAC_PI_2]);
    sim.set_joint(FRIDGE, 1.45);
    sim.add_object(CAN, "can", shelf, [3.0, 5.35], CAN_HALF);
    let (status, ticks) = act(&mut sim, Action::Pick, CAN, None, 1200);
    assert_eq!(
        status,
        SkillStatus::Done,
        "after {ticks} ticks, base {:?}",
        sim.base
    );
    // Check before the arm went back to rest: redo without reset.
    let (mut sim2, _, shelf2, _) = kitchen([2.95, 4.1, FRAC_PI_2]);
    sim2.set_joint(FRIDGE, 1.45);
    sim2.add_object(CAN, "can", shelf2, [3.0, 5.35], CAN_HALF);
    let req = sim2
        .request(Action::Pick, CAN, None, 1200)
        .expect("request");
    let (status, _) = run(&mut Pick::new(), &req, &mut sim2);
    assert_eq!(status, SkillStatus::Done);
    assert!(sim2.pick_success(CAN));
    assert_eq!(
        sim2.arm_collisions, 0,
        "arm entered a solid at {:?}",
        sim2.first_arm_collision
    );
    // Inside the fridge the hand stayed between the shelf and the one above.
    for g in &sim2.trace {
        if (2.6..3.4).contains(&g[0]) && g[1] > 5.15 {
            assert!(
                g[2] > 0.85 && g[2] < 1.25 - 0.05,
                "hand at {g:?} inside the fridge"
            );
        }
    }
    let can = sim2.object(CAN).expect("can");
    assert!(
        can.center[1] < 5.15 - 0.03,
        "pulled out of the fridge: {:?}",
        can.center
    );
    assert!(gripper_pitch(&sim2.arm).abs() < 0.3, "horizontal grasp");
}

#[test]
fn pick_drives_closer_when_the_object_is_out_of_reach() {
    // North of the table (its edge at y = 1.7), 1.0 m from the edge, looking away to the side.
    let (mut sim, top, _, _) = kitchen([6.0, 2.7, -FRAC_PI_2 - 0.5]);
    sim.add_object(APPLE, "apple", top, [6.0, 1.5], APPLE_HALF);
    let start = sim.base;
    let req = sim
        .request(Action::Pick, APPLE, None, 1500)
        .expect("request");
    let (status, ticks) = run(&mut Pick::new(), &req, &mut sim);
    assert_eq!(
        status,
        SkillStatus::Done,
        "after {ticks} ticks at {:?}",
        sim.base
    );
    assert!(sim.pick_success(APPLE));
    let moved = dist2([start[0], start[1]], [sim.base[0], sim.base[1]]);
    assert!(moved > 0.05 && moved <= 0.62, "moved {moved}");
    // Top-down, having turned to face the apple.
    assert!(homie_skills::geom::bearing(sim.base, [6.0, 1.5]).abs() < 0.1);
    assert!(
        (gripper_pitch(&sim.arm) + FRAC_PI_2).abs() < 0.4,
        "{:?}",
        sim.arm
    );
    assert_eq!(sim.base_collisions, 0);
    assert_eq!(sim.arm_collisions, 0, "{:?}", sim.first_arm_collision);
}

#[test]
fn pick_fails_when_no_base_pose_reaches_the_object() {
    let mut sim = Sim::new(robot(), [8.0, 6.0], 0.05, [3.0, 3.0, 0.0]);
    // A big table: its centre is 1.0 m from every edge.
    sim.add_furniture(TABLE, "table", [5.0, 3.0, 0.4], 0.0, [1.0, 1.0, 0.4], true);
    let top = sim.surfaces.len() - 1;
    sim.add_object(APPLE, "apple", top, [5.0, 3.0], APPLE_HALF);
    let (status, ticks) = act(&mut sim, Action::Pick, APPLE, None, 900);
    assert!(failed_with(&status, "out of reach"), "{status:?}");
    assert!(ticks < 300, "{ticks}");
    assert!(!sim.pick_success(APPLE));
    assert_eq!(sim.gripper.holding, None);
    assert!(dist2([sim.base[0], sim.base[1]], [3.0, 3.0]) <= 0.62);
}

#[test]
fn put_on_a_table_between_occupied_spots() {
    let (mut sim, top, _, _) = kitchen([6.0, 0.45, FRAC_PI_2]);
    // Objects near the robot's side of the table.
    sim.add_object(CAN, "can", top, [6.0, 1.05], CAN_HALF);
    sim.add_object(BOWL, "bowl", top, [5.8, 1.1], [0.08, 0.08, 0.04]);
    sim.add_object(4, "cup", top, [6.2, 1.05], [0.04, 0.04, 0.05]);
    // The apple in the gripper, as a pick leaves it.
    sim.add_held_object(APPLE, "apple", APPLE_HALF);
    let occupied: Vec<([f64; 2], f64)> = sim
        .objects
        .iter()
        .filter(|o| o.id != APPLE)
        .map(|o| {
            (
                [o.center[0], o.center[1]],
                o.half_extents[0].hypot(o.half_extents[1]),
            )
        })
        .collect();
    let req = sim
        .request(Action::Put, APPLE, Some(TABLE), 900)
        .expect("request");
    let (status, ticks) = run(&mut Put::new(), &req, &mut sim);
    assert_eq!(status, SkillStatus::Done, "after {ticks} ticks");
    assert!(sim.put_success(APPLE, TABLE));
    let apple = sim.object(APPLE).expect("apple").clone();
    let r = APPLE_HALF[0].hypot(APPLE_HALF[1]);
    for (c, rr) in occupied {
        assert!(
            dist2([apple.center[0], apple.center[1]], c) >= rr + r,
            "apple at {:?} overlaps {c:?}",
            apple.center
        );
    }
    assert!(
        apple.last_drop.is_some_and(|d| d <= 0.03),
        "dropped {:?}",
        apple.last_drop
    );
    assert_eq!(sim.arm_collisions, 0, "{:?}", sim.first_arm_collision);
    // Inside the table top with its margin.
    assert!((apple.center[0] - 6.0).abs() <= 0.5 - r && (apple.center[1] - 1.3).abs() <= 0.4 - r);
}

#[test]
fn put_fails_without_a_free_spot() {
    let mut sim = Sim::new(robot(), [8.0, 6.0], 0.05, [3.0, 2.45, FRAC_PI_2]);
    sim.add_furniture(
        SIDE_TABLE,
        "stool",
        [3.0, 3.0, 0.375],
        0.0,
        [0.15, 0.15, 0.375],
        true,
    );
    let top = sim.surfaces.len() - 1;
    sim.add_object(CAN, "can", top, [3.0, 3.0], CAN_HALF);
    sim.add_held_object(APPLE, "apple", APPLE_HALF);
    let (status, _) = act(&mut sim, Action::Put, APPLE, Some(SIDE_TABLE), 600);
    assert!(failed_with(&status, "no free spot"), "{status:?}");
    assert_eq!(sim.gripper.holding, Some(APPLE), "still holding");
}

#[test]
fn open_and_close_the_fridge_door_after_navigating_to_it() {
    let (mut sim, _, _, _) = kitchen([1.0, 1.0, 0.0]);
    let (status, _) = act(&mut sim, Action::GoTo, FRIDGE, None, 1500);
    assert_eq!(status, SkillStatus::Done);
    assert!(sim.goto_success(FRIDGE));
    let (status, ticks) = act(&mut sim, Action::Open, FRIDGE, None, 1500);
    assert_eq!(
        status,
        SkillStatus::Done,
        "after {ticks} ticks at {:?}",
        sim.base
    );
    let open = sim.joint(FRIDGE).map_or(0.0, |j| j.position);
    assert!(open >= 1.22, "door at {open}");
    assert!(open <= 1.5, "not slammed: {open}");
    assert_eq!(sim.lost_holds, 0);
    assert_eq!(sim.base_collisions, 0);
    assert_eq!(sim.gripper.handle, None, "released");
    let (status, ticks) = act(&mut sim, Action::Close, FRIDGE, None, 1500);
    assert_eq!(
        status,
        SkillStatus::Done,
        "after {ticks} ticks at {:?}",
        sim.base
    );
    let closed = sim.joint(FRIDGE).map_or(9.0, |j| j.position);
    assert!(closed <= 0.1, "door at {closed}");
    assert_eq!(sim.lost_holds, 0);
    assert_eq!(sim.base_collisions, 0);
}

#[test]
fn open_and_close_a_drawer() {
    let (mut sim, _, _, _) = kitchen([4.5, 2.0, 0.0]);
    let (status, _) = act(&mut sim, Action::GoTo, DRAWER, None, 1500);
    assert_eq!(status, SkillStatus::Done);
    let (status, ticks) = act(&mut sim, Action::Open, DRAWER, None, 900);
    assert_eq!(
        status,
        SkillStatus::Done,
        "after {ticks} ticks at {:?}",
        sim.base
    );
    let out = sim.joint(DRAWER).map_or(0.0, |j| j.position);
    assert!((0.3..=0.4).contains(&out), "drawer at {out}");
    assert_eq!(sim.lost_holds, 0);
    assert_eq!(sim.arm_collisions, 0, "{:?}", sim.first_arm_collision);
    let (status, ticks) = act(&mut sim, Action::Close, DRAWER, None, 900);
    assert_eq!(status, SkillStatus::Done, "after {ticks} ticks");
    let out = sim.joint(DRAWER).map_or(9.0, |j| j.position);
    assert!(out <= 0.05, "drawer at {out}");
}

#[test]
fn put_into_an_open_drawer() {
    let (mut sim, _, _, drawer) = kitchen([6.3, 4.25, FRAC_PI_2]);
    sim.set_joint(DRAWER, 0.38);
    sim.add_held_object(APPLE, "apple", APPLE_HALF);
    let (status, ticks) = act(&mut sim, Action::Put, APPLE, Some(DRAWER), 900);
    assert_eq!(status, SkillStatus::Done, "after {ticks} ticks");
    assert!(sim.put_success(APPLE, DRAWER));
    let apple = sim.object(APPLE).expect("apple");
    assert_eq!(apple.on, Some(drawer));
    // It is on the part of the drawer that is out of the counter (front at y = 5.25).
    assert!(apple.center[1] < 5.25 - 0.04, "{:?}", apple.center);
    assert_eq!(sim.arm_collisions, 0, "{:?}", sim.first_arm_collision);
    // Closing the drawer takes the apple in.
    let (status, _) = act(&mut sim, Action::Close, DRAWER, None, 900);
    assert_eq!(status, SkillStatus::Done);
    assert!(sim.object(APPLE).is_some_and(|a| a.center[1] > 5.25));
}

#[test]
fn fetch_a_can_from_the_table_into_the_fridge() {
    let (mut sim, top, shelf, _) = kitchen([1.0, 2.5, 0.0]);
    sim.add_object(CAN, "can", top, [6.1, 1.1], CAN_HALF);
    for (action, target, place) in [
        (Action::GoTo, FRIDGE, None),
        (Action::Open, FRIDGE, None),
        (Action::GoTo, CAN, None),
        (Action::Pick, CAN, None),
        (Action::GoTo, FRIDGE, None),
        (Action::Put, CAN, Some(FRIDGE)),
        (Action::Close, FRIDGE, None),
    ] {
        let (status, ticks) = act(&mut sim, action, target, place, 2000);
        assert_eq!(
            status,
            SkillStatus::Done,
            "{action:?} after {ticks} ticks at {:?}",
            sim.base
        );
    }
    let can = sim.object(CAN).expect("can");
    let on = can.on.map(|s| sim.surfaces[s].owner);
    assert_eq!(on, Some(FRIDGE), "{:?}", can);
    let _ = shelf;
    assert!(sim.joint(FRIDGE).is_some_and(|j| j.position <= 0.1));
    assert_eq!(sim.lost_holds, 0);
    assert_eq!(sim.base_collisions, 0);
}

#[test]
fn skills_fail_on_non_finite_observations_without_panicking() {
    let (mut sim, top, _, _) = kitchen([5.9, 0.4, FRAC_PI_2]);
    sim.add_object(APPLE, "apple", top, [5.9, 1.2], APPLE_HALF);
    let mut skills: Vec<(Action, Box<dyn homie_plugin_api::Skill>)> = vec![
        (Action::GoTo, Box::new(Navigate::new())),
        (Action::Pick, Box::new(Pick::new())),
        (Action::Open, Box::new(OpenClose::open())),
    ];
    for (action, skill) in &mut skills {
        let target = if *action == Action::Open {
            FRIDGE
        } else {
            APPLE
        };
        let req = sim.request(*action, target, None, 100).expect("request");
        skill.begin(&req).expect("begin");
        let mut obs = sim.observe(target, None);
        obs.base[0] = f64::NAN;
        let cmd = skill.step(&obs).expect("step");
        assert!(
            matches!(cmd.status, SkillStatus::Failed(_)),
            "{action:?}: {cmd:?}"
        );
        assert_eq!(cmd.base, [0.0, 0.0]);
        let mut obs = sim.observe(target, None);
        obs.lidar.ranges.iter_mut().for_each(|r| *r = f64::NAN);
        obs.grasp_point[2] = f64::INFINITY;
        skill.begin(&req).expect("begin");
        assert!(matches!(
            skill.step(&obs).expect("step").status,
            SkillStatus::Failed(_)
        ));
    }
    let _ = PI;
    let _ = dist3([0.0; 3], [0.0; 3]);
}

#[test]
fn pick_keeps_a_tall_object_lifted_with_the_arm_at_rest() {
    // A 0.26 m tall box on the 0.9 m counter: held from above it would hang below the counter
    // top once the host returns the arm to rest.
    let (mut sim, _, _, _) = kitchen([5.6, 4.55, FRAC_PI_2]);
    let counter_top = sim
        .surfaces
        .iter()
        .position(|s| s.owner == COUNTER && !s.inside)
        .expect("counter top");
    sim.add_object(5, "cereal", counter_top, [5.6, 5.4], [0.035, 0.095, 0.13]);
    let (status, ticks) = act(&mut sim, Action::Pick, 5, None, 900);
    assert_eq!(status, SkillStatus::Done, "after {ticks} ticks");
    assert_eq!(sim.arm, sim.robot.arm.rest, "the host's reset ran");
    assert!(sim.pick_success(5), "{:?}", sim.object(5));
    assert_eq!(sim.arm_collisions, 0, "{:?}", sim.first_arm_collision);
}

#[test]
fn put_corrects_for_a_hold_that_pitches_with_the_gripper() {
    let (mut sim, top, _, _) = kitchen([6.0, 0.45, FRAC_PI_2]);
    sim.held_pitches = true;
    sim.add_held_object(CAN, "can", CAN_HALF);
    let (status, ticks) = act(&mut sim, Action::Put, CAN, Some(TABLE), 900);
    assert_eq!(status, SkillStatus::Done, "after {ticks} ticks");
    assert!(sim.put_success(CAN, TABLE));
    let can = sim.object(CAN).expect("can");
    assert_eq!(can.on, Some(top));
    assert!(
        can.last_drop.is_some_and(|d| d <= 0.03),
        "dropped {:?}",
        can.last_drop
    );
}

#[test]
fn put_into_the_fridge_inserts_horizontally_between_shelves() {
    let (mut sim, _, shelf, _) = kitchen([2.95, 4.3, FRAC_PI_2]);
    sim.set_joint(FRIDGE, 1.45);
    sim.add_held_object(APPLE, "apple", APPLE_HALF);
    let req = sim
        .request(Action::Put, APPLE, Some(FRIDGE), 900)
        .expect("request");
    let (status, ticks) = run(&mut Put::new(), &req, &mut sim);
    assert_eq!(
        status,
        SkillStatus::Done,
        "after {ticks} ticks at {:?}",
        sim.base
    );
    assert!(sim.put_success(APPLE, FRIDGE));
    let apple = sim.object(APPLE).expect("apple").clone();
    let on = apple.on.expect("resting");
    assert!(sim.surfaces[on].inside);
    assert_eq!(sim.arm_collisions, 0, "{:?}", sim.first_arm_collision);
    // Inside the fridge the hand stayed within one shelf's clearance: it came in sideways.
    let z = sim.surfaces[on].center[2];
    for g in &sim.trace {
        if (2.6..3.4).contains(&g[0]) && g[1] > 5.15 {
            assert!(
                g[2] > z && g[2] < z + 0.36,
                "hand at {g:?} inside the fridge"
            );
        }
    }
    let _ = shelf;
}
