//! Exploring for what has not been seen: rooms, the containers the goals and the instruction
//! name, containers near other goal objects, basins looked into from close by.

use super::home::{Fault, furniture, move_to, object};
use super::*;
use homie_plugin_api::Relation;

#[test]
fn explores_rooms_then_the_container_the_instruction_names() {
    let mut h = home();
    let r = run(
        &mut h,
        "Take the milk out of the fridge and put it on the kitchen table.",
        vec![on(&["milk"], "kitchen_table")],
        20,
    );
    assert_eq!(
        r.subtasks,
        [
            "[Go to, kitchen]",
            "[Go to, fridge]",
            "[Open, fridge]",
            "[Pick, milk]",
            "[Go to, kitchen_table]",
            "[Put, milk, kitchen_table]",
            "[End]"
        ]
    );
    assert!(r.goals_hold);
}

#[test]
fn an_opened_container_whose_inside_does_not_show_is_looked_at_again() {
    let mut h = home();
    h.blind.push("drawer".into());
    let r = run(
        &mut h,
        "Get the spoon out of the drawer and put it in the sink.",
        vec![inside(&["spoon"], "sink")],
        20,
    );
    assert_eq!(
        r.subtasks,
        [
            "[Go to, kitchen]",
            "[Go to, drawer]",
            "[Open, drawer]",
            "[Go to, drawer]",
            "[Pick, spoon]",
            "[Go to, sink]",
            "[Put, spoon, sink]",
            "[End]"
        ]
    );
    assert!(r.goals_hold);
}

#[test]
fn exploration_visits_new_rooms_before_opening_unnamed_containers() {
    let mut h = home();
    let r = run(
        &mut h,
        "Bring me something to read, I am on the sofa.",
        vec![on(&["book"], "sofa")],
        20,
    );
    // Rooms not entered come first (in the given order), then the closed containers seen.
    assert_eq!(
        r.subtasks,
        [
            "[Go to, kitchen]",
            "[Go to, study]",
            "[Go to, cabinet]",
            "[Open, cabinet]",
            "[Pick, book]",
            "[Go to, sofa]",
            "[Put, book, sofa]",
            "[End]"
        ]
    );
    assert!(r.goals_hold);
}

#[test]
fn ends_when_an_object_is_nowhere_to_be_found() {
    let mut h = home();
    let r = run(
        &mut h,
        "Bring the unicorn to the sofa.",
        vec![on(&["unicorn"], "sofa")],
        40,
    );
    assert!(r.ended, "{:?}", r.subtasks);
    // It looked everywhere before giving up: every room and every closed container.
    for looked in [
        "[Go to, kitchen]",
        "[Go to, study]",
        "[Open, fridge]",
        "[Open, drawer]",
        "[Open, cabinet]",
        "[Go to, living_room]",
    ] {
        assert!(
            r.subtasks.iter().any(|s| s == looked),
            "{looked} in {:?}",
            r.subtasks
        );
    }
    assert!(
        r.answers
            .last()
            .is_some_and(|a| a.contains("Nothing is left to try"))
    );
}

#[test]
fn furniture_is_looked_for_in_rooms_not_in_containers() {
    let mut h = home();
    h.room = "kitchen".into();
    let r = run(
        &mut h,
        "Banana into the cabinet.",
        vec![inside(&["banana"], "cabinet")],
        20,
    );
    // The closed fridge and drawer are not opened to find a cabinet.
    assert_eq!(
        &r.subtasks[..5],
        [
            "[Go to, living_room]",
            "[Go to, study]",
            "[Go to, cabinet]",
            "[Open, cabinet]",
            "[Go to, banana]"
        ]
        .as_slice(),
        "{:?}",
        r.subtasks
    );
    assert!(r.goals_hold && r.ended);
}

#[test]
fn a_container_the_goals_name_is_searched_first() {
    let mut h = home();
    h.room = "kitchen".into();
    let r = run(
        &mut h,
        "Bring something to eat with to the table and close what you open.",
        vec![
            on(&["spoon"], "kitchen_table"),
            goal(GoalKind::Closed, &["drawer"], None),
        ],
        20,
    );
    assert_eq!(
        r.subtasks,
        [
            "[Go to, drawer]",
            "[Open, drawer]",
            "[Pick, spoon]",
            "[Go to, kitchen_table]",
            "[Put, spoon, kitchen_table]",
            "[Go to, drawer]",
            "[Close, drawer]",
            "[End]"
        ]
    );
}

#[test]
fn containers_near_other_goal_objects_come_before_new_rooms() {
    let mut h = home();
    h.things.push(furniture("desk", "study"));
    h.things.push(object("pen", "study", Relation::On, "desk"));
    h.room = "study".into();
    let r = run(
        &mut h,
        "Pen and book to the desk.",
        vec![on(&["book"], "desk"), on(&["pen"], "desk")],
        20,
    );
    // The pen was seen in the study: its closed cabinet is opened before other rooms.
    assert_eq!(
        &r.subtasks[..3],
        ["[Go to, cabinet]", "[Open, cabinet]", "[Pick, book]"].as_slice(),
        "{:?}",
        r.subtasks
    );
    assert!(r.goals_hold && r.ended);
}

#[test]
fn a_container_that_would_not_open_is_not_explored_again() {
    let mut h = home();
    h.rooms = vec!["kitchen".into()];
    h.room = "kitchen".into();
    move_to(&mut h, "book", "kitchen", Relation::In, "fridge");
    h.faults
        .insert((Action::Open, "drawer".into()), vec![Fault::TooDifficult]);
    let r = run(
        &mut h,
        "Book on the kitchen table.",
        vec![on(&["book"], "kitchen_table")],
        20,
    );
    assert_eq!(
        &r.subtasks[..5],
        [
            "[Go to, drawer]",
            "[Open, drawer] (fail)",
            "[Go to, fridge]",
            "[Open, fridge]",
            "[Pick, book]"
        ]
        .as_slice(),
        "{:?}",
        r.subtasks
    );
    assert!(r.goals_hold && r.ended);
}

#[test]
fn a_basin_a_goal_puts_things_in_is_looked_into() {
    let mut h = home();
    h.room = "kitchen".into();
    h.things
        .push(object("sponge", "kitchen", Relation::In, "sink"));
    h.blind.push("sink".into());
    let r = run(
        &mut h,
        "Sponge to the kitchen table, apple into the sink.",
        vec![on(&["sponge"], "kitchen_table"), inside(&["apple"], "sink")],
        20,
    );
    assert_eq!(
        &r.subtasks[..3],
        ["[Go to, sink]", "[Go to, sponge]", "[Pick, sponge]"].as_slice(),
        "{:?}",
        r.subtasks
    );
    assert!(r.goals_hold && r.ended);
}
