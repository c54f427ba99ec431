//! The same task, seed and plugins give byte-identical journals.

use homie::journal;
use homie::trial::{TrialSettings, TrialSpec, run_trial};
use homie_planners::OraclePlanner;
use homie_plugin_api::RobotSpec;
use homie_tests::{builtin_skills, bundled_task};

fn journal(seed: u64) -> Vec<u8> {
    let spec = TrialSpec {
        task: bundled_task("t003"),
        trial: 0,
        seed,
        robot: RobotSpec::default(),
        settings: TrialSettings::default(),
    };
    let output = run_trial(&spec, &mut OraclePlanner::new(), &mut builtin_skills());
    journal::to_bytes(&output.journal).expect("encodes")
}

#[test]
fn same_seed_same_journal_bytes() {
    let first = journal(42);
    assert!(!first.is_empty());
    assert_eq!(first, journal(42));
}

#[test]
fn another_seed_moves_the_start() {
    assert_ne!(journal(42), journal(43));
}

/// Every journal of a run directory, by file name.
fn journals(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir.join("journals"))
        .expect("journals")
        .map(|entry| {
            let entry = entry.expect("entry");
            (
                entry.file_name().to_string_lossy().into_owned(),
                std::fs::read(entry.path()).expect("journal"),
            )
        })
        .collect()
}

#[test]
fn parallel_trials_give_the_same_results_as_a_sequential_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let experiment = homie_tests::experiment_config(
        dir.path(),
        "oracle",
        &["t001", "t002", "t004", "t010"],
        2,
        "",
    )
    .expect("loads");
    let run = |workers: u32, name: &str| {
        let mut experiment = experiment.clone();
        experiment.config = experiment
            .config
            .with_workers(workers)
            .with_oversubscribe(true);
        assert_eq!(experiment.workers(), workers as usize);
        let out = dir.path().join(name);
        experiment
            .run(&out, &mut homie::experiment::Silent)
            .expect("runs");
        out
    };
    let sequential = run(1, "sequential");
    let parallel = run(3, "parallel");
    assert_eq!(journals(&sequential).len(), 8);
    assert_eq!(journals(&sequential), journals(&parallel));
    for file in ["trials.json", "metrics.json"] {
        assert_eq!(
            std::fs::read(sequential.join(file)).expect("sequential"),
            std::fs::read(parallel.join(file)).expect("parallel"),
            "{file} differs"
        );
    }
}
