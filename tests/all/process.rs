//! Process plugins: a Python planner in place of the built-in oracle, both framings, and every
//! fault fixture contained (crash, hang, garbage, wrong versions).

use homie::experiment::{Experiment, ExperimentError, RunSummary};
use homie_tests::{assert_all_succeed, experiment_config, root, run_experiment};
use std::path::Path;

fn experiment(
    dir: &Path,
    planner: &str,
    only: &[&str],
    trials: u32,
    extra: &str,
) -> Result<Experiment, ExperimentError> {
    experiment_config(dir, planner, only, trials, extra)
}

fn plugin(name: &str, script: &Path, options: &str) -> String {
    format!(
        "[plugins.{name}]\nkind = \"process\"\ncommand = \"python3\"\nargs = [\"{}\"]\n{options}\n",
        script.display()
    )
}

fn fixture(name: &str) -> std::path::PathBuf {
    root().join("tests/fixtures/plugins").join(name)
}

fn run(experiment: &Experiment, dir: &Path) -> RunSummary {
    run_experiment(experiment, dir)
}

#[test]
fn a_python_keypath_planner_scores_like_the_oracle() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script = root().join("plugin-api/python/examples/keypath_planner.py");
    let experiment = experiment(
        dir.path(),
        "py",
        &["t001", "t003"],
        1,
        &plugin("py", &script, ""),
    )
    .expect("loads");
    assert_all_succeed(&run(&experiment, dir.path()));
}

#[test]
fn length_framing_works_too() {
    let dir = tempfile::tempdir().expect("tempdir");
    let experiment = experiment(
        dir.path(),
        "ender",
        &["t001"],
        1,
        &plugin("ender", &fixture("end_planner.py"), "framing = \"length\""),
    )
    .expect("loads");
    let summary = run(&experiment, dir.path());
    let record = &summary.trials[0].record;
    assert!(
        record.ended_by_planner && record.rounds_used == 1,
        "{record:?}"
    );
    assert_eq!(summary.metrics.overall.sr.map(|e| e.value), Some(0.0));
}

#[test]
fn stderr_output_does_not_disturb_the_protocol() {
    let dir = tempfile::tempdir().expect("tempdir");
    let experiment = experiment(
        dir.path(),
        "noisy",
        &["t001"],
        1,
        &plugin("noisy", &fixture("stderr_planner.py"), ""),
    )
    .expect("loads");
    let summary = run(&experiment, dir.path());
    assert!(summary.trials[0].record.ended_by_planner);
}

/// Runs two trials with a faulty planner: each trial is aborted with a reason naming the fault,
/// and the run finishes with both trials recorded.
fn assert_contained(fixture_name: &str, options: &str, reason: &str) {
    let dir = tempfile::tempdir().expect("tempdir");
    let experiment = experiment(
        dir.path(),
        "bad",
        &["t001"],
        2,
        &plugin("bad", &fixture(fixture_name), options),
    )
    .expect("loads");
    let summary = run(&experiment, dir.path());
    assert_eq!(summary.trials.len(), 2);
    for trial in &summary.trials {
        let aborted = trial.record.aborted.as_deref().unwrap_or("");
        assert!(
            aborted.contains(reason),
            "{fixture_name}: {aborted:?} does not mention {reason:?}"
        );
    }
    assert_eq!(summary.metrics.overall.aborted, 2);
    assert!(dir.path().join("run/metrics.json").is_file());
}

#[test]
fn a_planner_that_crashes_mid_call_aborts_its_trial_and_is_restarted() {
    assert_contained("crash_planner.py", "", "exited");
}

#[test]
fn a_planner_that_hangs_is_cut_off_at_its_deadline() {
    assert_contained(
        "hang_planner.py",
        "timeout_seconds = 0.5",
        "no answer within 0.5 s",
    );
}

#[test]
fn a_planner_that_writes_garbage_is_rejected() {
    assert_contained("garbage_planner.py", "", "invalid answer");
}

#[test]
fn incompatible_plugins_are_refused_at_load_with_a_clear_error() {
    for (name, expected) in [
        ("wrong_version_planner.py", "incompatible"),
        ("wrong_api_planner.py", "API 99.0"),
    ] {
        let dir = tempfile::tempdir().expect("tempdir");
        let experiment = experiment(
            dir.path(),
            "bad",
            &["t001"],
            1,
            &plugin("bad", &fixture(name), ""),
        )
        .expect("loads");
        let error = match experiment.run(&dir.path().join("run"), &mut homie::experiment::Silent) {
            Err(error) => error.to_string(),
            Ok(_) => panic!("{name} was accepted"),
        };
        assert!(error.contains(expected), "{name}: {error}");
    }
}

#[test]
fn a_skill_that_crashes_fails_its_subtask_and_is_restarted_per_attempt() {
    let dir = tempfile::tempdir().expect("tempdir");
    let extra = format!(
        "[skills]\ngo_to = \"crashy\"\n\n{}",
        plugin("crashy", &fixture("crash_skill.py"), "")
    );
    let experiment = experiment(dir.path(), "oracle", &["t001"], 1, &extra).expect("loads");
    let summary = run(&experiment, dir.path());
    let record = &summary.trials[0].record;
    let go_to: Vec<_> = record
        .attempts
        .iter()
        .filter(|a| a.action == homie_plugin_api::Action::GoTo)
        .collect();
    assert!(
        go_to.len() >= 3 && go_to.iter().all(|a| !a.success),
        "{:?}",
        record.attempts
    );
    let journal =
        std::fs::read_to_string(dir.path().join("run/journals/t001-1.jsonl")).expect("journal");
    assert!(journal.contains("exited"), "the crash reason is recorded");
    assert!(journal.contains("Unable to go to, the subtask is too difficult to perform"));
}

#[test]
fn a_python_pick_skill_scores_like_the_builtin() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script = root().join("plugin-api/python/examples/pick_skill.py");
    let extra = format!(
        "[skills]\npick = \"py-pick\"\n\n{}",
        plugin("py-pick", &script, "timeout_seconds = 5")
    );
    let experiment = experiment(dir.path(), "oracle", &["t001", "t003"], 1, &extra).expect("loads");
    let summary = run(&experiment, dir.path());
    assert_eq!(
        summary.metrics.overall.sr.map(|e| e.value),
        Some(1.0),
        "{:?}",
        summary.trials.iter().map(|t| &t.record).collect::<Vec<_>>()
    );
    let journal =
        std::fs::read_to_string(dir.path().join("run/journals/t003-1.jsonl")).expect("journal");
    assert!(
        journal.contains("\"skill\":\"py-pick\""),
        "the Python skill ran the picks"
    );
}

#[test]
fn a_plugin_that_cannot_start_shows_the_end_of_its_stderr() {
    let dir = tempfile::tempdir().expect("tempdir");
    let experiment = experiment(
        dir.path(),
        "bad",
        &["t001"],
        1,
        &plugin("bad", &fixture("bad_start_planner.py"), ""),
    )
    .expect("loads");
    let error = match experiment.run(&dir.path().join("run"), &mut homie::experiment::Silent) {
        Err(error) => error.to_string(),
        Ok(_) => panic!("a planner that exits at once was accepted"),
    };
    assert!(error.contains("exit status: 2"), "{error}");
    assert!(
        error.contains("cannot open model file `weights.gguf`: no such file"),
        "the plugin's own explanation is shown: {error}"
    );
}

/// Whether process `pid` is still running (not gone, not a zombie).
fn alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Err(_) => false,
        Ok(stat) => stat
            .rsplit_once(") ")
            .is_some_and(|(_, rest)| !rest.starts_with('Z')),
    }
}

#[test]
fn whatever_a_plugin_starts_dies_with_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let pids = dir.path().join("pids");
    let extra = format!(
        "[skills]\ngo_to = \"forky\"\n\n[plugins.forky]\nkind = \"process\"\ncommand = \"python3\"\nargs = [\"{}\", \"{}\"]\n",
        fixture("fork_skill.py").display(),
        pids.display()
    );
    let experiment = experiment(dir.path(), "oracle", &["t001"], 1, &extra).expect("loads");
    let summary = run(&experiment, dir.path());
    assert!(!summary.trials[0].record.attempts.is_empty());
    let started: Vec<u32> = std::fs::read_to_string(&pids)
        .expect("the skill recorded its descendants")
        .lines()
        .map(|line| line.parse().expect("a pid"))
        .collect();
    assert!(
        started.len() >= 3,
        "one descendant per attempt: {started:?}"
    );
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(5);
    while started.iter().any(|&pid| alive(pid)) && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let left: Vec<u32> = started.into_iter().filter(|&pid| alive(pid)).collect();
    assert!(
        left.is_empty(),
        "descendants outlived their plugin: {left:?}"
    );
}

#[test]
fn a_skill_that_keeps_timing_out_is_given_up_on() {
    use homie::journal::AttemptEnd;
    let dir = tempfile::tempdir().expect("tempdir");
    let extra = format!(
        "[skills]\ngo_to = \"hangs\"\n\n{}",
        plugin("hangs", &fixture("hang_skill.py"), "timeout_seconds = 0.3")
    );
    let experiment = experiment(dir.path(), "oracle", &["t001"], 1, &extra).expect("loads");
    let summary = run(&experiment, dir.path());
    let record = &summary.trials[0].record;
    assert!(
        record.aborted.is_none(),
        "the trial goes on: {:?}",
        record.aborted
    );
    let text =
        std::fs::read_to_string(dir.path().join("run/journals/t001-1.jsonl")).expect("the journal");
    let journal = homie::journal::from_text(&text).expect("the journal reads");
    let executions: Vec<_> = homie::journal::rounds(&journal)
        .filter_map(|round| round.execution.clone())
        .collect();
    assert!(executions.len() >= 3, "{executions:?}");
    let called: Vec<_> = executions[..2].iter().flat_map(|e| &e.attempts).collect();
    assert_eq!(
        called.len(),
        4,
        "two attempts in each of two subtasks: {called:?}"
    );
    assert!(
        called
            .iter()
            .all(|a| a.end == AttemptEnd::Unresponsive && !a.success)
    );
    let second = called[1].reason.as_deref().unwrap_or("");
    assert!(second.contains("no answer within 0.3 s"), "{second}");
    assert!(
        second.ends_with("no more attempts: the skill timed out in 2 attempts"),
        "{second}"
    );
    for later in &executions[2..] {
        assert_eq!(later.attempts.len(), 1);
        let attempt = &later.attempts[0];
        assert_eq!(
            (attempt.ticks, attempt.end.clone()),
            (0, AttemptEnd::Unresponsive)
        );
        assert_eq!(
            attempt.reason.as_deref(),
            Some("not called: the skill timed out in 2 subtasks of this trial")
        );
    }
}
