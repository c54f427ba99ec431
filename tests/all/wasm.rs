//! WebAssembly plugins in full runs: the wasm pick skill and keypath planner score like the
//! built-ins, pass conformance (also through a `plugin.toml` manifest), and a misbehaving
//! component (a trap, an endless loop, unbounded allocation) fails only its own subtasks with the
//! reason recorded while the run finishes with every trial intact.

use homie::conformance::{Budgets, check, load_subject};
use homie::experiment::{Experiment, ExperimentError};
use homie_tests::guests::guests;
use homie_tests::{assert_all_succeed, experiment_config, run_experiment};
use std::path::Path;

fn experiment(
    dir: &Path,
    planner: &str,
    only: &[&str],
    extra: &str,
) -> Result<Experiment, ExperimentError> {
    experiment_config(dir, planner, only, 1, extra)
}

/// A `[plugins.NAME]` entry for a component.
fn plugin(name: &str, path: &Path, options: &str) -> String {
    format!(
        "[plugins.{name}]\nkind = \"wasm\"\npath = \"{}\"\n{options}\n",
        path.display()
    )
}

fn journal(dir: &Path, task: &str) -> String {
    std::fs::read_to_string(dir.join(format!("run/journals/{task}-1.jsonl"))).expect("journal")
}

#[test]
fn the_wasm_pick_and_keypath_planner_score_like_the_builtins() {
    let dir = tempfile::tempdir().expect("tempdir");
    let extra = format!(
        "[skills]\npick = \"wpick\"\n\n{}\n{}",
        plugin("wpick", &guests().pick, ""),
        plugin("wkeypath", &guests().keypath, "timeout_seconds = 5")
    );
    let experiment = experiment(dir.path(), "wkeypath", &["t001", "t003"], &extra).expect("loads");
    let summary = run_experiment(&experiment, dir.path());
    assert_eq!(summary.trials.len(), 2);
    assert_all_succeed(&summary);
    assert!(journal(dir.path(), "t003").contains("\"skill\":\"pick\""));
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("run/manifest.json")).expect("manifest"),
    )
    .expect("json");
    let plugins = manifest["plugins"].as_array().expect("plugins listed");
    assert_eq!(plugins.len(), 2, "{plugins:?}");
    let expected = homie::plugins::file_sha256(&guests().pick).expect("hash");
    assert!(
        plugins.iter().any(|p| p["name"] == "wpick"
            && p["transport"] == "wasm"
            && p["files"][0]["sha256"] == expected.as_str()),
        "{plugins:?}"
    );
}

#[test]
fn wasm_plugins_pass_conformance_directly_and_through_a_manifest() {
    let dir = tempfile::tempdir().expect("tempdir");
    let extra = plugin("wpick", &guests().pick, "");
    let experiment = experiment(dir.path(), "oracle", &["t001"], &extra).expect("loads");
    // This test binary runs whole suites on other threads at the same time, so the process's
    // resident memory and the wall-clock latency say nothing about the plugin here: those two
    // budgets are opened wide (the CLI test checks them on a quiet process).
    let budgets = Budgets {
        episodes: 5,
        p99_ms: 1000.0,
        memory_growth_kib: 1 << 30,
        ..Budgets::default()
    };
    let mut subject = load_subject("wpick", Some(&experiment.config)).expect("loads");
    let report = check(&mut subject, &budgets);
    assert!(report.passed, "{}", report.table());

    let version = homie_skills::builtin_skill("pick")
        .expect("built-in pick")
        .info()
        .version;
    let manifest = |version: &str| {
        let path = dir.path().join("plugin.toml");
        std::fs::write(
            &path,
            format!(
                "name = \"pick\"\nversion = \"{version}\"\napi_version = \"{}\"\nrole = \"skill\"\n\
                 actions = [\"Pick\"]\n\n[load]\nkind = \"wasm\"\npath = \"{}\"\n",
                homie_plugin_api::API_VERSION,
                guests().pick.display()
            ),
        )
        .expect("write manifest");
        path
    };
    let path = manifest(&version);
    let mut subject = load_subject(&path.display().to_string(), None).expect("loads");
    let report = check(&mut subject, &budgets);
    assert!(report.passed, "{}", report.table());

    let path = manifest("9.9.9");
    let error = load_subject(&path.display().to_string(), None).expect_err("mismatch");
    assert!(
        error.contains(&format!(
            "version: declared 9.9.9, the plugin reports {version}"
        )),
        "{error}"
    );
}

#[test]
fn a_component_of_another_api_version_is_refused_at_load() {
    let dir = tempfile::tempdir().expect("tempdir");
    let extra = format!(
        "[skills]\npick = \"old\"\n\n{}",
        plugin("old", &guests().wrong_api, "")
    );
    let experiment = experiment(dir.path(), "oracle", &["t001"], &extra).expect("loads");
    let error = match experiment.run(&dir.path().join("run"), &mut homie::experiment::Silent) {
        Err(error) => error.to_string(),
        Ok(_) => panic!("the component was accepted"),
    };
    assert!(error.contains("old") && error.contains("99.0"), "{error}");
}
