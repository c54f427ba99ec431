//! The `replay` planner re-executes a recorded run's answers: with the same skills it reproduces
//! the run; with another skill it separates the planner's part from the skills'; a trial with no
//! recording, or whose recording runs out, ends with the reason recorded.

use homie::experiment::RunSummary;
use homie_tests::{experiment_config, run_experiment};
use std::path::Path;

fn replay_config(
    dir: &Path,
    run: &Path,
    only: &[&str],
    extra: &str,
) -> homie::experiment::Experiment {
    experiment_config(
        dir,
        "replay",
        only,
        1,
        &format!("[planner.options]\nrun = \"{}\"\n\n{extra}", run.display()),
    )
    .expect("loads")
}

fn steps(summary: &RunSummary) -> Vec<Vec<homie_metrics::Step>> {
    summary
        .trials
        .iter()
        .map(|t| t.record.steps.clone())
        .collect()
}

#[test]
fn replaying_a_run_with_the_same_skills_reproduces_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let recorded = dir.path().join("recorded");
    std::fs::create_dir_all(&recorded).expect("mkdir");
    let original = experiment_config(&recorded, "oracle", &["t001", "t003"], 1, "").expect("loads");
    let original = run_experiment(&original, &recorded);

    let replayed = replay_config(dir.path(), &recorded.join("run"), &["t001", "t003"], "");
    let replayed = run_experiment(&replayed, dir.path());
    assert_eq!(steps(&replayed), steps(&original));
    assert_eq!(replayed.metrics.overall.sr.map(|e| e.value), Some(1.0));
}

#[test]
fn a_missing_or_exhausted_recording_ends_the_trial_with_its_reason() {
    let dir = tempfile::tempdir().expect("tempdir");
    let recorded = dir.path().join("recorded");
    std::fs::create_dir_all(&recorded).expect("mkdir");
    let original = experiment_config(&recorded, "oracle", &["t001"], 1, "").expect("loads");
    run_experiment(&original, &recorded);
    // Cut the recording after its first round.
    let journal = recorded.join("run/journals/t001-1.jsonl");
    let text = std::fs::read_to_string(&journal).expect("journal");
    let kept: Vec<&str> = text.lines().take(2).collect();
    std::fs::write(&journal, kept.join("\n") + "\n").expect("write");

    let replayed = replay_config(dir.path(), &recorded.join("run"), &["t001", "t002"], "");
    let summary = run_experiment(&replayed, dir.path());
    assert_eq!(summary.trials.len(), 2, "both trials finished");
    let text = |task: &str| {
        std::fs::read_to_string(dir.path().join(format!("run/journals/{task}-1.jsonl")))
            .expect("journal")
    };
    assert!(
        text("t001").contains("no more recorded answers"),
        "{}",
        text("t001")
    );
    assert!(text("t002").contains("cannot read"), "{}", text("t002"));
    assert!(summary.trials.iter().all(|t| t.record.aborted.is_some()));
}

#[test]
fn replay_needs_its_run_option() {
    let dir = tempfile::tempdir().expect("tempdir");
    let experiment = experiment_config(dir.path(), "replay", &["t001"], 1, "").expect("loads");
    let error = match experiment.run(&dir.path().join("run"), &mut homie::experiment::Silent) {
        Err(error) => error.to_string(),
        Ok(_) => panic!("replay without a run was accepted"),
    };
    assert!(error.contains("needs the option `run`"), "{error}");
}
