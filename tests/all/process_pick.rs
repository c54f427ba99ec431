//! The pick skill as a process plugin passes conformance and scores like the built-in.

use homie::conformance::{Budgets, check_skill};
use homie::experiment::Experiment;
use homie::plugins::process::{Framing, ProcessConfig, ProcessSkill};
use std::time::Duration;

const BINARY: &str = homie_tests::artifacts::PROCESS_PICK;

fn repo() -> std::path::PathBuf {
    homie_tests::root()
}

#[test]
fn passes_conformance() {
    let config = ProcessConfig {
        name: "process-pick".to_string(),
        command: BINARY.into(),
        args: Vec::new(),
        directory: repo(),
        framing: Framing::Length,
        call_timeout: Duration::from_secs(5),
        startup_timeout: Duration::from_secs(5),
    };
    let mut skill = ProcessSkill::load(&config).expect("handshake");
    // Tests share the process and the cores: latency and memory budgets are not meaningful here.
    let budgets = Budgets {
        episodes: 10,
        p99_ms: 1e6,
        memory_growth_kib: u64::MAX / 4,
        ..Budgets::default()
    };
    let report = check_skill(&mut skill, &budgets);
    assert!(report.passed, "{}", report.table());
}

#[test]
fn scores_like_the_builtin_pick() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = dir.path().join("config.toml");
    std::fs::write(
        &config,
        format!(
            "[experiment]\nname = \"p\"\ntasks = [\"{}\"]\ntrials = 1\nonly = [\"t001\", \"t003\"]\n\n[planner]\nname = \"oracle\"\n\n[skills]\npick = \"ppick\"\n\n[plugins.ppick]\nkind = \"process\"\ncommand = \"{BINARY}\"\n",
            repo().join("scenes/tasks").display()
        ),
    )
    .expect("config");
    let experiment = Experiment::load(&config).expect("loads");
    let summary = experiment
        .run(&dir.path().join("run"), &mut homie::experiment::Silent)
        .expect("runs");
    assert_eq!(
        summary.metrics.overall.sr.map(|e| e.value),
        Some(1.0),
        "{:?}",
        summary.trials.iter().map(|t| &t.record).collect::<Vec<_>>()
    );
    let pick = &summary.metrics.skills["Pick"];
    assert!(
        pick.attempts >= 2 && pick.successes == pick.attempts,
        "{pick:?}"
    );
}
