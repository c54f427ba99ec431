//! Whole experiments: the bundled default configuration, planners that always end, and the run
//! directory.

use homie::experiment::Experiment;
use homie::trial::{TrialSpec, run_trial};
use homie_metrics::score;
use homie_planners::ScriptedPlanner;
use homie_plugin_api::RobotSpec;
use homie_tests::{answer, builtin_skills, bundled_tasks, root};
use std::sync::Arc;

#[test]
fn oracle_with_builtin_skills_solves_the_bundled_tasks() {
    let experiment = Experiment::load(&root().join("config.toml")).expect("default config loads");
    let dir = tempfile::tempdir().expect("tempdir");
    let summary = experiment.run(dir.path(), false, |_, _| {}).expect("run");
    assert_eq!(summary.trials.len(), experiment.tasks.len() * 3);
    let failures: Vec<String> = summary
        .trials
        .iter()
        .filter(|t| !homie_metrics::TrialScore::of(&t.record).success)
        .map(|t| format!("{} #{}", t.record.task_id, t.record.trial + 1))
        .collect();
    let sr = summary.metrics.overall.sr.expect("trials ran");
    assert!(sr >= 0.9, "oracle SR {sr:.2} < 0.9; failed: {failures:?}");
    let goals = summary.metrics.goal_satisfied.expect("tasks have goals");
    assert!(goals >= 0.9, "goal conditions hold in {goals:.2} of trials");
    for file in [
        "config.toml",
        "manifest.json",
        "metrics.json",
        "trials.json",
        "timings.json",
    ] {
        assert!(dir.path().join(file).is_file(), "{file} missing");
    }
    let journals = std::fs::read_dir(dir.path().join("journals"))
        .expect("journals")
        .count();
    assert_eq!(journals, summary.trials.len());
}

#[test]
fn a_planner_that_always_ends_scores_zero() {
    let tasks = bundled_tasks();
    let mut skills = builtin_skills();
    let records: Vec<_> = tasks
        .iter()
        .map(|task| {
            let spec = TrialSpec {
                task: Arc::clone(task),
                trial: 0,
                seed: 3,
                robot: RobotSpec::default(),
                settings: Default::default(),
            };
            let mut planner = ScriptedPlanner::new(vec![answer("[End]")]);
            run_trial(&spec, &mut planner, &mut skills).record
        })
        .collect();
    let report = score(&records);
    assert_eq!(report.overall.sr, Some(0.0));
    assert_eq!(
        report.overall.ser,
        Some(0.0),
        "every trial ended by End, none succeeded"
    );
    assert!(
        records
            .iter()
            .all(|r| r.ended_by_planner && r.rounds_used == 1)
    );
    assert!(records.iter().all(|r| r.goal_satisfied == Some(false)));
}
