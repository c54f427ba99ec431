//! The same task, seed and plugins give byte-identical journals.

use homie::experiment::journal_bytes;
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
    journal_bytes(&output.journal)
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
