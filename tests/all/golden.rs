//! The bundled default experiment keeps its exact journals: a recorded digest of ten of its
//! trials (every apartment, both splits) guards against any change that moves a single byte, a
//! refactoring of the loop, the pipeline, the skills or the planners included. A change meant to
//! alter behaviour updates [`DIGEST`] in the same commit and says why.

use homie::experiment::{Experiment, Silent};
use sha2::{Digest, Sha256};

/// The tasks checked (their first trial).
const TASKS: [&str; 10] = [
    "t001", "t013", "t026", "t040", "t051", "t063", "t071", "t088", "t091", "t100",
];

/// sha256 over each journal's file name, a NUL byte and its bytes, in file-name order.
const DIGEST: &str = "c0ae7218ad8b33fb5a56cddc0ff471abf78429c9d9aee553decdb455826ead6f";

#[test]
fn the_default_experiment_keeps_its_journals_byte_for_byte() {
    let mut experiment =
        Experiment::load(&homie_tests::root().join("config.toml")).expect("bundled config");
    experiment
        .tasks
        .retain(|task| TASKS.contains(&task.id.as_str()));
    assert_eq!(experiment.tasks.len(), TASKS.len());
    experiment.config = experiment.config.with_trials(1);
    let dir = tempfile::tempdir().expect("tempdir");
    let summary = experiment
        .run(&dir.path().join("run"), &mut Silent)
        .expect("runs");
    assert_eq!(summary.metrics.overall.sr.map(|e| e.value), Some(1.0));
    let mut names: Vec<String> = std::fs::read_dir(dir.path().join("run/journals"))
        .expect("journals")
        .map(|entry| {
            entry
                .expect("entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    names.sort();
    let mut hasher = Sha256::new();
    for name in &names {
        let bytes = std::fs::read(dir.path().join("run/journals").join(name)).expect("journal");
        hasher.update(name.as_bytes());
        hasher.update([0]);
        hasher.update(&bytes);
    }
    let digest: String = hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert_eq!(
        digest, DIGEST,
        "the default experiment's journals changed; if that is intended, record the new digest"
    );
}
