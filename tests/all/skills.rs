//! The built-in skills on the bundled apartment, through the full pipeline: canonical cases and
//! failure cases.

use homie::trial::TrialOutput;
use homie_tests::{answer, builtin_skills, bundled_task, exact_settings, rounds, run_scripted};

fn run(subtasks: &[&str]) -> TrialOutput {
    let answers = subtasks.iter().map(|s| answer(s)).collect();
    run_scripted(
        &bundled_task("t001"),
        answers,
        &mut builtin_skills(),
        exact_settings(),
    )
}

fn successes(output: &TrialOutput) -> Vec<bool> {
    rounds(output).iter().map(|r| r.success).collect()
}

#[test]
fn navigate_to_furniture_objects_and_rooms() {
    let output = run(&[
        "[Go to, sofa]",
        "[Go to, kitchen]",
        "[Go to, bowl]",
        "[Go to, dining_room]",
        "[End]",
    ]);
    assert_eq!(
        successes(&output),
        vec![true, true, true, true, true],
        "{:#?}",
        rounds(&output)
    );
    assert!(
        rounds(&output)[1].base_path > 2.0,
        "the base drove to the kitchen"
    );
}

#[test]
fn pick_and_put_on_a_table() {
    let output = run(&[
        "[Go to, remote]",
        "[Pick, remote]",
        "[Go to, dining_table]",
        "[Put, remote, dining_table]",
        "[End]",
    ]);
    assert_eq!(successes(&output), vec![true; 5], "{:#?}", rounds(&output));
    assert!(output.record.goal_satisfied.is_some());
}

#[test]
fn open_and_close_the_fridge_and_a_drawer() {
    let output = run(&[
        "[Go to, fridge]",
        "[Open, fridge]",
        "[Close, fridge]",
        "[Go to, bottom_drawer]",
        "[Open, bottom_drawer]",
        "[Pick, fork]",
        "[Go to, kitchen_table]",
        "[Put, fork, kitchen_table]",
        "[End]",
    ]);
    assert_eq!(successes(&output), vec![true; 9], "{:#?}", rounds(&output));
}

#[test]
fn put_into_the_open_fridge() {
    let output = run(&[
        "[Go to, fridge]",
        "[Open, fridge]",
        "[Go to, apple]",
        "[Pick, apple]",
        "[Go to, fridge]",
        "[Put, apple, fridge]",
        "[End]",
    ]);
    assert_eq!(successes(&output), vec![true; 7], "{:#?}", rounds(&output));
}

fn run_hard(task: &str, subtasks: &[&str]) -> TrialOutput {
    let tasks = homie::task::load(&homie_tests::root().join("tests/fixtures/hard_tasks.toml"))
        .expect("fixture tasks");
    let task = std::sync::Arc::new(
        tasks
            .into_iter()
            .find(|t| t.id == task)
            .expect("fixture task"),
    );
    let answers = subtasks.iter().map(|s| answer(s)).collect();
    run_scripted(&task, answers, &mut builtin_skills(), exact_settings())
}

#[test]
fn navigation_to_an_enclosed_target_fails_with_too_difficult() {
    let output = run_hard("vault", &["[Go to, gold]", "[End]"]);
    let round = rounds(&output)[0];
    assert!(!round.success);
    assert_eq!(
        round.feedback.as_deref(),
        Some("Unable to go to, the subtask is too difficult to perform")
    );
    let attempts = &round.execution.as_ref().expect("executed").attempts;
    assert_eq!(attempts.len(), 3);
    assert!(
        attempts.iter().all(|a| a.ticks < 300),
        "no path must be detected quickly: {attempts:?}"
    );
}

#[test]
fn pick_beyond_reach_fails_after_three_attempts() {
    let output = run_hard("coin", &["[Go to, wide_table]", "[Pick, coin]", "[End]"]);
    let all = rounds(&output);
    assert!(all[0].success, "{:?}", all[0].execution);
    assert!(!all[1].success);
    assert_eq!(
        all[1].feedback.as_deref(),
        Some("Unable to pick, the subtask is too difficult to perform")
    );
    assert_eq!(
        output
            .record
            .attempts
            .iter()
            .filter(|a| a.action == homie_plugin_api::Action::Pick)
            .count(),
        3
    );
}

#[test]
fn a_released_door_stays_where_it_was_left() {
    use homie::world::World;
    use homie_plugin_api::{Action, RobotSpec, SkillCommand, Subtask};
    use homie_tests::{entity, execute_direct};

    let task = bundled_task("t008");
    let mut world = World::new(
        task.scene.clone(),
        RobotSpec::default(),
        task.scene.robot_start,
    );
    let mut skills = builtin_skills();
    for action in [Action::GoTo, Action::Open] {
        let execution = execute_direct(&mut world, &mut skills, Subtask::new(action, "fridge"));
        assert!(execution.success, "{action}: {execution:?}");
    }
    let fridge = entity(&world, "fridge");
    let opened = world.joint_position(fridge).expect("joint");
    for _ in 0..90 {
        world.control_step(&SkillCommand::idle());
    }
    let later = world.joint_position(fridge).expect("joint");
    assert!(
        (later - opened).abs() < 0.05,
        "door drifted from {opened:.3} to {later:.3}"
    );
}

#[test]
fn skills_fail_on_closed_containers_when_called_past_the_checks() {
    use homie::world::World;
    use homie_plugin_api::{Action, RobotSpec, Subtask};
    use homie_tests::{entity, execute_direct};

    let task = bundled_task("t003");
    let mut world = World::new(
        task.scene.clone(),
        RobotSpec::default(),
        task.scene.robot_start,
    );
    let mut skills = builtin_skills();
    assert!(
        execute_direct(
            &mut world,
            &mut skills,
            Subtask::new(Action::GoTo, "fridge")
        )
        .success
    );
    // The milk is behind the closed door: the pick must fail, and the door stays closed.
    let pick = execute_direct(&mut world, &mut skills, Subtask::new(Action::Pick, "milk"));
    assert!(!pick.success, "picked through a closed door: {pick:?}");
    assert_eq!(world.held(), None);
    assert_eq!(world.is_closed(entity(&world, "fridge")), Some(true));
    // Holding the apple, a put into the closed top drawer fails and keeps the apple in hand.
    for subtask in [
        Subtask::new(Action::GoTo, "apple"),
        Subtask::new(Action::Pick, "apple"),
        Subtask::new(Action::GoTo, "top_drawer"),
    ] {
        assert!(
            execute_direct(&mut world, &mut skills, subtask.clone()).success,
            "{subtask}"
        );
    }
    let put = execute_direct(&mut world, &mut skills, Subtask::put("apple", "top_drawer"));
    assert!(!put.success, "put into a closed drawer: {put:?}");
    assert_ne!(
        world.support_of(entity(&world, "apple")).map(|s| s.0),
        Some(entity(&world, "top_drawer"))
    );
}
