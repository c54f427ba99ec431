//! Recovering from failed subtasks: feedback sentences, retries, alternatives, and a bound on
//! every trial.

use super::home::Fault;
use super::*;

#[test]
fn far_away_goes_to_the_target_first() {
    let mut h = home();
    let mut trial = Trial::begin(
        &h,
        "Apple to the kitchen table.",
        vec![on(&["apple"], "kitchen_table")],
    );
    h.room = "kitchen".into();
    h.at = Some("apple".into());
    trial.played(Subtask::new(Action::GoTo, "apple"), true);
    let d = trial.next(&h, None);
    assert_eq!(d.subtask, Subtask::new(Action::Pick, "apple"));
    trial.played(Subtask::new(Action::Pick, "apple"), false);
    h.at = None;
    let d = trial.next(&h, Some("Unable to pick, the target is far away"));
    assert_eq!(d.subtask, Subtask::new(Action::GoTo, "apple"));
}

#[test]
fn a_closed_container_in_the_feedback_is_opened() {
    let mut h = home();
    h.room = "kitchen".into();
    h.at = Some("drawer".into());
    let mut trial = Trial::begin(&h, "Spoon into the sink.", vec![inside(&["spoon"], "sink")]);
    // The planner has never seen the spoon, but the host says it is in the closed drawer.
    trial.played(Subtask::new(Action::GoTo, "drawer"), true);
    trial.played(Subtask::new(Action::Pick, "spoon"), false);
    let d = trial.next(
        &h,
        Some("Unable to pick, the drawer is closed, you should open it first"),
    );
    assert_eq!(d.subtask, Subtask::new(Action::Open, "drawer"));
}

#[test]
fn a_name_that_does_not_exist_is_given_up_for_an_alternative() {
    let mut h = home();
    h.room = "kitchen".into();
    h.phantoms.push(("ghost_apple".into(), "kitchen".into()));
    let r = run(
        &mut h,
        "A fruit on the kitchen table.",
        vec![on(&["ghost_apple", "apple"], "kitchen_table")],
        20,
    );
    assert_eq!(
        &r.subtasks[..3],
        [
            "[Go to, ghost_apple] (fail)",
            "[Go to, apple]",
            "[Pick, apple]"
        ]
        .as_slice(),
        "{:?}",
        r.subtasks
    );
    assert!(r.goals_hold && r.ended);
}

#[test]
fn time_outs_are_retried_then_re_approached_then_an_alternative_is_taken() {
    let mut h = home();
    h.room = "kitchen".into();
    h.faults.insert(
        (Action::Pick, "apple".into()),
        vec![Fault::TimeOut, Fault::TooDifficult, Fault::TimeOut],
    );
    let r = run(
        &mut h,
        "A fruit on the kitchen table.",
        vec![on(&["apple", "banana"], "kitchen_table")],
        30,
    );
    assert_eq!(
        &r.subtasks[..7],
        [
            "[Go to, apple]",
            "[Pick, apple] (fail)",
            "[Pick, apple] (fail)",
            "[Go to, apple]",
            "[Pick, apple] (fail)",
            "[Go to, banana]",
            "[Pick, banana]",
        ]
        .as_slice(),
        "{:?}",
        r.subtasks
    );
    assert!(r.goals_hold && r.ended);
}

#[test]
fn a_go_to_that_keeps_failing_is_approached_through_the_support() {
    let mut h = home();
    h.room = "kitchen".into();
    h.faults.insert(
        (Action::GoTo, "apple".into()),
        vec![Fault::TooDifficult, Fault::TooDifficult],
    );
    let r = run(
        &mut h,
        "Apple on the kitchen table.",
        vec![on(&["apple"], "kitchen_table")],
        20,
    );
    assert_eq!(
        &r.subtasks[..4],
        [
            "[Go to, apple] (fail)",
            "[Go to, apple] (fail)",
            "[Go to, counter]",
            "[Pick, apple]",
        ]
        .as_slice(),
        "{:?}",
        r.subtasks
    );
    assert!(r.goals_hold && r.ended);
}

#[test]
fn a_missing_object_is_found_again() {
    let mut h = home();
    h.room = "kitchen".into();
    h.faults
        .insert((Action::Put, "apple".into()), vec![Fault::Missing]);
    let r = run(
        &mut h,
        "Apple on the kitchen table.",
        vec![on(&["apple"], "kitchen_table")],
        20,
    );
    assert_eq!(
        r.subtasks,
        [
            "[Go to, apple]",
            "[Pick, apple]",
            "[Go to, kitchen_table]",
            "[Put, apple, kitchen_table] (fail)",
            "[Go to, apple]",
            "[Pick, apple]",
            "[Go to, kitchen_table]",
            "[Put, apple, kitchen_table]",
            "[End]"
        ]
    );
    assert!(r.goals_hold);
}

#[test]
fn an_open_door_is_closed_when_the_robot_cannot_get_away() {
    let mut h = home();
    h.rooms = vec!["kitchen".into()];
    h.room = "kitchen".into();
    h.faults
        .insert((Action::GoTo, "drawer".into()), vec![Fault::TooDifficult]);
    let r = run(
        &mut h,
        "Look in the fridge, then bring the spoon to the kitchen table.",
        vec![on(&["spoon"], "kitchen_table")],
        20,
    );
    let failed = r
        .subtasks
        .iter()
        .position(|s| s == "[Go to, drawer] (fail)")
        .expect("the go to failed");
    assert_eq!(
        r.subtasks.get(failed + 1).map(String::as_str),
        Some("[Close, fridge]"),
        "{:?}",
        r.subtasks
    );
    assert!(r.ended, "{:?}", r.subtasks);
}

#[test]
fn never_loops_forever_when_everything_fails() {
    for action in [Action::GoTo, Action::Pick, Action::Put, Action::Open] {
        let mut h = home();
        for thing in h.things.clone() {
            h.faults
                .insert((action, thing.name.clone()), vec![Fault::TimeOut; 100]);
        }
        for room in h.rooms.clone() {
            h.faults.insert((action, room), vec![Fault::TimeOut; 100]);
        }
        let r = run(
            &mut h,
            "Milk and apple to the coffee table, and close the fridge.",
            vec![
                on(&["milk"], "coffee_table"),
                on(&["apple"], "coffee_table"),
                goal(GoalKind::Closed, &["fridge"], None),
            ],
            200,
        );
        assert!(r.ended, "{action:?}: {:?}", r.subtasks);
        assert!(
            r.subtasks.len() < 80,
            "{action:?}: {} rounds",
            r.subtasks.len()
        );
    }
}
