//! Whole experiments: the bundled default configuration, planners that always end, and the run
//! directory.

use homie::trial::{TrialSpec, run_trial};
use homie_metrics::score;
use homie_planners::ScriptedPlanner;
use homie_plugin_api::RobotSpec;
use homie_tests::{answer, builtin_skills, bundled_tasks, root};
use std::sync::Arc;

#[test]
fn the_bundled_suite_validates_and_the_oracle_solves_every_task() {
    // `homie validate --solve` on the bundled suite and the default configuration.
    let report =
        homie::validate::validate(&[root().join("scenes/suite.toml"), root().join("config.toml")]);
    assert!(report.passed(), "{}", report.render());
    let suite: Vec<_> = report.loaded[..100].to_vec();
    let dir = tempfile::tempdir().expect("tempdir");
    let results =
        homie::validate::solve::solve(suite, 2025, dir.path(), &mut homie::experiment::Silent)
            .expect("runs");
    assert_eq!(results.len(), 100);
    let unsolved: Vec<_> = results
        .iter()
        .filter(|r| r.successes < homie::validate::solve::NEEDED)
        .collect();
    assert!(unsolved.is_empty(), "the oracle cannot finish {unsolved:?}");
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
    assert_eq!(journals, 300);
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
    assert_eq!(report.overall.sr.map(|e| e.value), Some(0.0));
    assert_eq!(
        report.overall.ser.map(|e| e.value),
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
