//! Delivering objects to their places and fetching them: alternatives, closed containers,
//! a full hand.

use super::*;
use homie_plugin_api::Relation;

#[test]
fn fetches_a_visible_object_to_a_visible_place() {
    let mut h = home();
    let r = run(
        &mut h,
        "Put the remote on the sofa.",
        vec![on(&["remote"], "sofa")],
        20,
    );
    assert_eq!(
        r.subtasks,
        [
            "[Go to, remote]",
            "[Pick, remote]",
            "[Go to, sofa]",
            "[Put, remote, sofa]",
            "[End]"
        ]
    );
    assert!(r.ended && r.goals_hold);
}

#[test]
fn opens_a_closed_goal_container_before_fetching() {
    let mut h = home();
    let r = run(
        &mut h,
        "Put the banana in the drawer.",
        vec![inside(&["banana"], "drawer")],
        20,
    );
    assert_eq!(
        r.subtasks,
        [
            "[Go to, kitchen]",
            "[Go to, drawer]",
            "[Open, drawer]",
            "[Go to, banana]",
            "[Pick, banana]",
            "[Go to, drawer]",
            "[Put, banana, drawer]",
            "[End]"
        ]
    );
    assert!(r.goals_hold);
}

#[test]
fn picks_the_nearest_seen_alternative() {
    let mut h = home();
    h.room = "kitchen".into();
    h.at = Some("fridge".into());
    h.thing_mut("fridge").expect("fridge").open = true;
    // Only the juice is near the fridge door; the milk is elsewhere.
    h.thing_mut("milk").expect("milk").support = Some((Relation::On, "counter".into()));
    let r = run(
        &mut h,
        "Something cold to drink on the kitchen table, please.",
        vec![on(&["milk", "juice"], "kitchen_table")],
        20,
    );
    // The juice is in the fridge: go to the fridge and take it out.
    assert_eq!(
        &r.subtasks[..2],
        ["[Go to, fridge]", "[Pick, juice]"].as_slice()
    );
    assert!(r.goals_hold && r.ended);
}

#[test]
fn a_put_into_a_closed_container_frees_the_hand_and_opens_it() {
    let mut h = home();
    h.room = "kitchen".into();
    h.at = Some("fridge".into());
    h.held = Some("apple".into());
    h.thing_mut("apple").expect("apple").support = None;
    let r = run(
        &mut h,
        "Apple in the fridge.",
        vec![inside(&["apple"], "fridge")],
        20,
    );
    assert_eq!(
        &r.subtasks[..4],
        [
            "[Go to, counter]",
            "[Put, apple, counter]",
            "[Go to, fridge]",
            "[Open, fridge]"
        ]
        .as_slice(),
        "{:?}",
        r.subtasks
    );
    assert!(r.goals_hold && r.ended, "{:?}", r.subtasks);
}

#[test]
fn a_full_hand_puts_a_stray_object_back_first() {
    let mut h = home();
    h.room = "kitchen".into();
    h.at = Some("counter".into());
    h.held = Some("cereal".into());
    h.thing_mut("cereal").expect("cereal").support = None;
    let mut trial = Trial::begin(&h, "Remote on the sofa.", vec![on(&["remote"], "sofa")]);
    // An L1 on a pick: the hand holds the cereal, which no goal needs.
    trial.played(Subtask::new(Action::GoTo, "counter"), true);
    trial.played(Subtask::new(Action::Pick, "apple"), false);
    let d = trial.next(&h, Some("Unable to pick, the hand is full"));
    // It stands at the counter, a surface it has seen things on.
    assert_eq!(d.subtask, Subtask::put("cereal", "counter"));
    let r = run(
        &mut h,
        "Remote on the sofa.",
        vec![on(&["remote"], "sofa")],
        20,
    );
    assert_eq!(
        &r.subtasks[..2],
        ["[Go to, counter]", "[Put, cereal, counter]"].as_slice()
    );
    assert!(r.goals_hold && r.ended);
}

#[test]
fn a_seen_object_is_picked_before_looking_for_an_unseen_surface() {
    let mut h = home();
    h.room = "kitchen".into();
    let r = run(
        &mut h,
        "Apple on the sofa.",
        vec![on(&["apple"], "sofa")],
        20,
    );
    assert_eq!(
        r.subtasks,
        [
            "[Go to, apple]",
            "[Pick, apple]",
            "[Go to, living_room]",
            "[Go to, sofa]",
            "[Put, apple, sofa]",
            "[End]"
        ]
    );
}
