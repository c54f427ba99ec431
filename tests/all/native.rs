//! Native plugins: the pick skill and the keypath planner as `cdylib`s (built by the tests' build
//! script) score like the built-ins; a panicking skill fails only its subtask; wrong API
//! versions, wrong kinds and sha256 mismatches are refused at load with clear errors.

use homie::experiment::{Experiment, ExperimentError, RunSummary};
use homie::plugins::{Role, file_sha256};
use homie_plugin_api::Action;
use homie_tests::{assert_all_succeed, experiment_config, run_experiment};
use std::path::Path;

use homie_tests::artifacts::{
    NATIVE_KEYPATH as KEYPATH, NATIVE_PANIC as PANIC, NATIVE_PICK as PICK,
    NATIVE_WRONG_API as WRONG_API,
};

fn experiment(
    dir: &Path,
    planner: &str,
    only: &[&str],
    extra: &str,
) -> Result<Experiment, ExperimentError> {
    experiment_config(dir, planner, only, 1, extra)
}

/// A `[plugins.NAME]` entry for a native library.
fn plugin(name: &str, path: &str, options: &str) -> String {
    format!("[plugins.{name}]\nkind = \"native\"\npath = \"{path}\"\n{options}\n")
}

fn run(experiment: &Experiment, dir: &Path) -> RunSummary {
    run_experiment(experiment, dir)
}

/// The error of a run that must be refused at load.
fn load_error(experiment: &Experiment, dir: &Path) -> String {
    match experiment.run(&dir.join("run"), &mut homie::experiment::Silent) {
        Err(error) => error.to_string(),
        Ok(_) => panic!("the plugin was accepted"),
    }
}

#[test]
fn the_native_pick_scores_like_the_builtin() {
    let dir = tempfile::tempdir().expect("tempdir");
    let hash = file_sha256(Path::new(PICK)).expect("the library exists");
    let extra = format!(
        "[skills]\npick = \"npick\"\n\n{}",
        plugin("npick", PICK, &format!("sha256 = \"{hash}\""))
    );
    let experiment = experiment(dir.path(), "oracle", &["t001", "t003"], &extra).expect("loads");
    let summary = run(&experiment, dir.path());
    assert_eq!(summary.trials.len(), 2);
    assert_all_succeed(&summary);
    let picks = summary
        .trials
        .iter()
        .flat_map(|t| &t.record.attempts)
        .filter(|a| a.action == Action::Pick)
        .count();
    assert!(picks >= 2, "the native skill ran every pick");
}

#[test]
fn the_native_keypath_planner_scores_like_the_oracle() {
    let dir = tempfile::tempdir().expect("tempdir");
    let experiment = experiment(
        dir.path(),
        "nkeypath",
        &["t001", "t003"],
        &plugin("nkeypath", KEYPATH, ""),
    )
    .expect("loads");
    let summary = run(&experiment, dir.path());
    assert_eq!(summary.trials.len(), 2);
    assert_all_succeed(&summary);
    let manifest = std::fs::read_to_string(dir.path().join("run/manifest.json")).expect("manifest");
    assert!(manifest.contains("nkeypath"), "{manifest}");
}

#[test]
fn a_native_skill_that_panics_fails_its_subtask_and_the_run_goes_on() {
    let dir = tempfile::tempdir().expect("tempdir");
    let extra = format!(
        "[skills]\npick = \"npanic\"\n\n{}",
        plugin("npanic", PANIC, "")
    );
    let experiment = experiment(dir.path(), "oracle", &["t001"], &extra).expect("loads");
    let summary = run(&experiment, dir.path());
    let record = &summary.trials[0].record;
    let picks: Vec<_> = record
        .attempts
        .iter()
        .filter(|a| a.action == Action::Pick)
        .collect();
    assert!(
        picks.len() >= 3 && picks.iter().all(|a| !a.success),
        "every attempt (on a fresh instance) fails: {:?}",
        record.attempts
    );
    assert!(record.aborted.is_none(), "only the subtask failed");
    assert!(record.rounds_used >= 3, "the trial went on: {record:?}");
    let journal =
        std::fs::read_to_string(dir.path().join("run/journals/t001-1.jsonl")).expect("journal");
    assert!(
        journal.contains("plugin `npanic` panicked in step: native pick exploded at tick 2"),
        "the panic message is recorded"
    );
    assert_eq!(summary.metrics.overall.sr.map(|e| e.value), Some(0.0));
}

#[test]
fn a_wrong_api_version_is_refused_at_load_naming_the_library_and_both_versions() {
    let dir = tempfile::tempdir().expect("tempdir");
    let extra = format!(
        "[skills]\npick = \"future\"\n\n{}",
        plugin("future", WRONG_API, "")
    );
    let experiment = experiment(dir.path(), "oracle", &["t001"], &extra).expect("loads");
    let error = load_error(&experiment, dir.path());
    let host = homie_plugin_api::API_VERSION.to_string();
    assert!(
        error.contains("plugin API 99.0")
            && error.contains(&format!("this host speaks {host}"))
            && error.contains("homie_native_wrong_api")
            && error.contains("`future`"),
        "{error}"
    );
}

#[test]
fn a_sha256_mismatch_is_refused_naming_the_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let wrong = "ab".repeat(32);
    let extra = format!(
        "[skills]\npick = \"npick\"\n\n{}",
        plugin("npick", PICK, &format!("sha256 = \"{wrong}\""))
    );
    let experiment = experiment(dir.path(), "oracle", &["t001"], &extra).expect("loads");
    let error = load_error(&experiment, dir.path());
    assert!(
        error.contains("sha256 mismatch") && error.contains(PICK) && error.contains(&wrong),
        "{error}"
    );
}

#[test]
fn a_library_of_the_wrong_kind_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let experiment =
        experiment(dir.path(), "npick", &["t001"], &plugin("npick", PICK, "")).expect("loads");
    let error = load_error(&experiment, dir.path());
    assert!(error.contains("is a skill, expected a planner"), "{error}");
}

#[test]
fn relative_paths_are_resolved_against_the_config_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = Path::new(PICK).file_name().expect("a file name");
    std::fs::copy(PICK, dir.path().join(file)).expect("copy the library");
    let extra = format!(
        "[skills]\npick = \"npick\"\n\n{}",
        plugin("npick", &file.to_string_lossy(), "")
    );
    let experiment = experiment(dir.path(), "oracle", &["t001"], &extra).expect("loads");
    let skills = homie::experiment::load_skills(&experiment.config).expect("the copy loads");
    assert!(skills.has(Action::Pick));
}

#[test]
fn native_plugins_describe_their_role_version_api_and_actions() {
    let dir = tempfile::tempdir().expect("tempdir");
    let extra = format!(
        "{}\n{}",
        plugin("npick", PICK, ""),
        plugin("nkeypath", KEYPATH, "")
    );
    let experiment = experiment(dir.path(), "oracle", &["t001"], &extra).expect("loads");
    let describe = |name: &str| {
        experiment.config.plugins()[name]
            .open(None)
            .expect("opens")
            .describe()
            .expect("describes")
    };
    let pick = describe("npick");
    assert_eq!(pick.role, Role::Skill);
    assert_eq!(pick.api_version, homie_plugin_api::API_VERSION);
    assert_eq!(pick.actions_text(), "Pick");
    let planner = describe("nkeypath");
    assert_eq!(planner.role, Role::Planner);
    assert_eq!(planner.actions_text(), "plans");
}
