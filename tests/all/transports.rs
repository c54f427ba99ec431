//! One table, four transports: the built-in `pick` skill, and the same skill as a native library,
//! a WebAssembly component and a process, each bound to Pick in the same experiment. Every row
//! must give the built-in row's trial records (the same steps, errors and attempt outcomes):
//! the transport carries the contract and changes nothing (proxy equals direct).

use homie::experiment::RunSummary;
use homie_metrics::TrialRecord;
use homie_tests::artifacts::{NATIVE_PICK, PROCESS_PICK};
use homie_tests::guests::guests;
use homie_tests::{assert_all_succeed, experiment_config, run_experiment};

/// The tasks every row runs: both need a Pick (t003 from inside a container).
const TASKS: [&str; 2] = ["t001", "t003"];

/// Each row: its name and the `[plugins.pick-*]` entry that carries the skill (none: built in).
fn rows() -> [(&'static str, Option<String>); 4] {
    let entry = |kind: &str, location: String| {
        Some(format!(
            "[skills]\npick = \"carried\"\n\n[plugins.carried]\nkind = \"{kind}\"\n{location}\n"
        ))
    };
    [
        ("builtin", None),
        ("native", entry("native", format!("path = {NATIVE_PICK:?}"))),
        (
            "wasm",
            entry(
                "wasm",
                format!("path = {:?}", guests().pick.display().to_string()),
            ),
        ),
        (
            "process",
            entry("process", format!("command = {PROCESS_PICK:?}")),
        ),
    ]
}

/// Runs the row's experiment.
fn run(name: &str, extra: Option<&str>) -> RunSummary {
    let dir = tempfile::tempdir().expect("tempdir");
    let experiment = experiment_config(dir.path(), "oracle", &TASKS, 1, extra.unwrap_or(""))
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let summary = run_experiment(&experiment, dir.path());
    assert_eq!(summary.trials.len(), TASKS.len(), "{name}");
    summary
}

fn records(summary: &RunSummary) -> Vec<TrialRecord> {
    summary.trials.iter().map(|t| t.record.clone()).collect()
}

#[test]
fn every_transport_gives_the_built_in_records() {
    let [(_, builtin), rest @ ..] = rows();
    let direct = run("builtin", builtin.as_deref());
    assert_all_succeed(&direct);
    for (name, entry) in rest {
        let carried = run(name, entry.as_deref());
        assert_all_succeed(&carried);
        assert_eq!(records(&carried), records(&direct), "{name} differs");
    }
}
