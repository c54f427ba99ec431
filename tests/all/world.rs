//! The execution settings of `[world]` end to end: a `realistic` run (noise and the physical
//! grasp) is as reproducible as the default one, differs from it, and its built-in skills still
//! succeed.

use homie::experiment::{Experiment, Silent};
use homie::world::Profile;
use std::path::Path;

/// Tasks with picks from open surfaces and containers, puts, opens and closes, across scenes.
const TASKS: [&str; 6] = ["t001", "t013", "t026", "t040", "t063", "t091"];

/// Runs the bundled experiment's `TASKS`, one trial each, under `profile` into `dir`; returns
/// each journal's bytes in file-name order.
fn journals(profile: Profile, dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut experiment =
        Experiment::load(&homie_tests::root().join("config.toml")).expect("bundled config");
    experiment
        .tasks
        .retain(|task| TASKS.contains(&task.id.as_str()));
    experiment.config = experiment.config.with_trials(1).with_profile(profile);
    experiment.run(dir, &mut Silent).expect("runs");
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir.join("journals"))
        .expect("journals")
        .map(|entry| {
            let entry = entry.expect("entry");
            let bytes = std::fs::read(entry.path()).expect("journal");
            (entry.file_name().to_string_lossy().into_owned(), bytes)
        })
        .collect();
    files.sort();
    files
}

#[test]
fn a_realistic_run_is_reproducible_differs_from_emmoe_and_its_skills_still_work() {
    let dir = tempfile::tempdir().expect("tempdir");
    let realistic = journals(Profile::Realistic, &dir.path().join("a"));
    let again = journals(Profile::Realistic, &dir.path().join("b"));
    assert_eq!(realistic, again, "the same seed gives the same journals");
    let emmoe = journals(Profile::Emmoe, &dir.path().join("c"));
    assert_eq!(realistic.len(), emmoe.len());
    assert_ne!(realistic, emmoe, "noise and fingers change what happens");
    let config = std::fs::read_to_string(dir.path().join("a/config.toml")).expect("config");
    assert!(config.contains("profile = \"realistic\""), "{config}");
    assert!(config.contains("grasp = \"physical\""), "{config}");
    let metrics: serde_json::Value = serde_json::from_slice(
        &std::fs::read(dir.path().join("a/metrics.json")).expect("metrics.json"),
    )
    .expect("json");
    for action in ["Go to", "Pick", "Put"] {
        let successes = metrics["skills"][action]["successes"].as_u64();
        assert!(
            successes.is_some_and(|n| n > 0),
            "no {action} succeeded: {}",
            metrics["skills"]
        );
    }
}
