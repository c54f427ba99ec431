//! Every error code of the pipeline, triggered by a scripted planner on the bundled apartment,
//! with its exact feedback sentence.

use homie::journal::{EndReason, JournalLine};
use homie::trial::{TrialOutput, TrialSettings};
use homie_metrics::ErrorCode;
use homie_plugin_api::{
    Action, GripperCommand, PluginError, Skill, SkillCommand, SkillInfo, SkillObservation,
    SkillRequest,
};
use homie_tests::{
    answer, builtin_skills, bundled_task, exact_settings, rounds, run_scripted, skills_with,
};

fn script(subtasks: &[&str]) -> Vec<String> {
    subtasks.iter().map(|s| answer(s)).collect()
}

fn run(subtasks: &[&str]) -> TrialOutput {
    run_with(subtasks, exact_settings())
}

fn run_with(subtasks: &[&str], settings: TrialSettings) -> TrialOutput {
    run_scripted(
        &bundled_task("t001"),
        script(subtasks),
        &mut builtin_skills(),
        settings,
    )
}

/// Asserts that round `round` failed with `code` and exactly `sentence`, and that the error was
/// recorded for that round.
fn assert_round_error(output: &TrialOutput, round: u32, code: ErrorCode, sentence: &str) {
    let record = rounds(output)
        .into_iter()
        .find(|r| r.round == round)
        .unwrap_or_else(|| panic!("no round {round}"));
    assert!(!record.success, "round {round} should fail");
    assert_eq!(record.feedback.as_deref(), Some(sentence), "round {round}");
    assert!(
        output
            .record
            .errors
            .iter()
            .any(|e| e.round == round && e.code == code),
        "round {round}: {code} not recorded in {:?}",
        output.record.errors
    );
}

fn end_reason(output: &TrialOutput) -> EndReason {
    match output.journal.last() {
        Some(JournalLine::End { end, .. }) => end.clone(),
        other => panic!("journal does not end with an end line: {other:?}"),
    }
}

#[test]
fn f1_unknown_action_and_unknown_model() {
    let mut answers = script(&["[Jump, apple]"]);
    answers.push("Analysis: go.\nSubtask: [Go to, sofa]\nModel: teleporter".to_string());
    answers.push(answer("[End]"));
    let output = run_scripted(
        &bundled_task("t001"),
        answers,
        &mut builtin_skills(),
        exact_settings(),
    );
    assert_round_error(
        &output,
        1,
        ErrorCode::F1,
        "jump is not in the action list! You should only choose actions in the list.",
    );
    assert_round_error(
        &output,
        2,
        ErrorCode::F1,
        "go to is not in the action list! You should only choose actions in the list.",
    );
    assert_eq!(end_reason(&output), EndReason::PlannerEnd);
    assert_eq!(output.record.rounds_used, 3);
}

#[test]
fn f1_five_unparseable_answers_force_an_end() {
    let answers = vec!["I would like to think about this first.".to_string(); 6];
    let output = run_scripted(
        &bundled_task("t001"),
        answers,
        &mut builtin_skills(),
        exact_settings(),
    );
    assert_eq!(end_reason(&output), EndReason::FormatFailures);
    assert_eq!(output.record.rounds_used, 0);
    assert!(!output.record.ended_by_planner);
    let f1 = output
        .record
        .errors
        .iter()
        .filter(|e| e.code == ErrorCode::F1)
        .count();
    assert_eq!(f1, 5, "each failed ask is an F1 error");
    let round = rounds(&output)[0];
    assert_eq!(round.asks.len(), 5);
    assert!(round.asks.iter().all(|a| a.parse_error.is_some()));
    // Re-asks carry the format feedback in their prompt.
    assert!(
        round.asks[1].prompt.contains("is not in the action list!"),
        "{}",
        round.asks[1].prompt
    );
}

#[test]
fn f2_unknown_target() {
    let output = run(&["[Go to, unicorn]", "[End]"]);
    assert_round_error(
        &output,
        1,
        ErrorCode::F2,
        "unicorn does not exist! Please choose another object",
    );
}

#[test]
fn d1_target_far_away_and_l_checks_before_it() {
    let output = run(&[
        "[Pick, remote]",
        "[Put, remote, sofa]",
        "[Open, sofa]",
        "[Pick, milk]",
        "[End]",
    ]);
    assert_round_error(
        &output,
        1,
        ErrorCode::D1,
        "Unable to pick, the target is far away",
    );
    assert_round_error(
        &output,
        2,
        ErrorCode::L2,
        "Unable to put, the hand is empty",
    );
    assert_round_error(
        &output,
        3,
        ErrorCode::L4,
        "Can not open sofa! Please choose another object",
    );
    assert_round_error(
        &output,
        4,
        ErrorCode::L3,
        "Unable to pick, the fridge is closed, you should open it first",
    );
    // The history the planner saw in the last round lists every failure.
    let last = rounds(&output)
        .last()
        .map(|r| r.asks[0].prompt.clone())
        .unwrap_or_default();
    assert!(
        last.contains("Historical Execution: (1) Pick, remote(fail) (2) Put, remote, sofa(fail) (3) Open, sofa(fail) (4) Pick, milk(fail) "),
        "{last}"
    );
}

#[test]
fn l1_hand_full_and_l3_put_into_closed_fridge() {
    let output = run(&[
        "[Go to, remote]",
        "[Pick, remote]",
        "[Pick, book]",
        "[Put, remote, fridge]",
        "[Open, fridge]",
        "[End]",
    ]);
    let all = rounds(&output);
    assert!(
        all[0].success && all[1].success,
        "go to and pick must succeed: {:?}",
        all[1].execution
    );
    assert_eq!(all[1].inventory, vec!["remote".to_string()]);
    assert_round_error(
        &output,
        3,
        ErrorCode::L1,
        "Unable to pick, the hand is full",
    );
    assert_round_error(
        &output,
        4,
        ErrorCode::L3,
        "Unable to put, the fridge is closed, you should open it first",
    );
    assert_round_error(
        &output,
        5,
        ErrorCode::L1,
        "Unable to open, the hand is full",
    );
    // A rejected subtask keeps what its names resolved to, which its scored step counts by.
    let grounding = all[3]
        .grounding
        .as_ref()
        .expect("names of the rejected put");
    assert_eq!(grounding.target.as_deref(), Some("remote"));
    assert!(grounding.place.is_some(), "{grounding:?}");
    assert_eq!(output.record.steps[3].place, grounding.place);
}

/// The scored record is derived from the journal: read back from its bytes, the journal gives
/// the record it carries, whatever happened in the rounds (format failures, rejections,
/// executions, the planner's End).
#[test]
fn the_record_is_derived_from_the_journal_alone() {
    let output = run(&[
        "Subtask: nonsense",
        "[Go to, remote]",
        "[Pick, unicorn]",
        "[Pick, remote]",
        "[Pick, book]",
        "[Put, remote, fridge]",
        "[End]",
    ]);
    assert!(
        output.record.errors.len() >= 3,
        "{:?}",
        output.record.errors
    );
    let bytes = homie::journal::to_bytes(&output.journal).expect("encodes");
    let text = String::from_utf8(bytes).expect("utf-8");
    let read = homie::journal::from_text(&text).expect("decodes");
    assert_eq!(read, output.journal);
    let derived = homie::journal::record::of_journal(&bundled_task("t001"), &read);
    assert_eq!(derived.as_ref(), Some(&output.record));
    match output.journal.last() {
        Some(JournalLine::End { record, .. }) => assert_eq!(record.as_ref(), &output.record),
        other => panic!("no end line: {other:?}"),
    }
}

#[test]
fn d2_target_too_close() {
    let mut settings = exact_settings();
    settings.distance.near = 1.5;
    let output = run_with(&["[Go to, remote]", "[Pick, remote]", "[End]"], settings);
    assert!(rounds(&output)[0].success);
    assert_round_error(
        &output,
        2,
        ErrorCode::D2,
        "Unable to pick, the target is too close",
    );
}

#[test]
fn e1_three_failed_attempts() {
    let mut settings = exact_settings();
    settings.execution.navigation_ticks = 2;
    let output = run_with(&["[Go to, sofa]", "[End]"], settings);
    assert_round_error(
        &output,
        1,
        ErrorCode::E1,
        "Unable to go to, the subtask is too difficult to perform",
    );
    let execution = rounds(&output)[0].execution.clone().expect("executed");
    assert_eq!(execution.attempts.len(), 3);
    assert_eq!(output.record.attempts.len(), 3);
    assert!(
        output
            .record
            .attempts
            .iter()
            .all(|a| a.action == Action::GoTo && !a.success)
    );
}

/// A put skill that gives up at once, keeping the object.
struct GiveUpPut;

/// A put skill that turns the robot around and drops the object on the floor.
struct DropPut;

fn put_info(name: &str) -> SkillInfo {
    SkillInfo::new(name, "0", vec![Action::Put])
}

impl Skill for GiveUpPut {
    fn info(&self) -> SkillInfo {
        put_info("put")
    }
    fn begin(&mut self, _: &SkillRequest) -> Result<(), PluginError> {
        Ok(())
    }
    fn step(&mut self, _: &SkillObservation) -> Result<SkillCommand, PluginError> {
        Ok(SkillCommand::failed("no free spot"))
    }
}

impl Skill for DropPut {
    fn info(&self) -> SkillInfo {
        put_info("put")
    }
    fn begin(&mut self, _: &SkillRequest) -> Result<(), PluginError> {
        Ok(())
    }
    fn step(&mut self, observation: &SkillObservation) -> Result<SkillCommand, PluginError> {
        Ok(if observation.tick < 64 {
            SkillCommand {
                base: [0.0, 1.5],
                ..SkillCommand::idle()
            }
        } else {
            SkillCommand {
                gripper: GripperCommand::Open,
                ..SkillCommand::done()
            }
        })
    }
}

#[test]
fn e_failed_put_keeps_the_object() {
    let mut skills = skills_with(Action::Put, Box::new(GiveUpPut));
    let answers = script(&[
        "[Go to, remote]",
        "[Pick, remote]",
        "[Put, remote, coffee_table]",
        "[End]",
    ]);
    let output = run_scripted(
        &bundled_task("t001"),
        answers,
        &mut skills,
        exact_settings(),
    );
    assert_round_error(&output, 3, ErrorCode::E, "Unable to put, time out");
    assert_eq!(rounds(&output)[2].inventory, vec!["remote".to_string()]);
    assert_eq!(
        rounds(&output)[2]
            .execution
            .as_ref()
            .map(|e| e.attempts.len()),
        Some(1)
    );
}

#[test]
fn e2_put_that_loses_the_object() {
    let mut skills = skills_with(Action::Put, Box::new(DropPut));
    let answers = script(&[
        "[Go to, remote]",
        "[Pick, remote]",
        "[Put, remote, coffee_table]",
        "[End]",
    ]);
    let output = run_scripted(
        &bundled_task("t001"),
        answers,
        &mut skills,
        exact_settings(),
    );
    assert_round_error(
        &output,
        3,
        ErrorCode::E2,
        "Unable to put, and the object is missing",
    );
    assert!(
        rounds(&output)[2].inventory.is_empty(),
        "a lost object leaves the inventory"
    );
}
