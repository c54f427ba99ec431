//! Shards and merges: the shards of any count merged give the unsharded run's bytes; merges
//! refuse missing trials (listing each), trials committed twice with different bytes and shards
//! of another setup; `--shard auto/N` reads the scheduler's index; `homie status` counts them.

use homie::experiment::merge::{self, MergeError};
use homie::experiment::{Experiment, Shard, Silent};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Seven tasks of the suite, one trial each, with `seed`.
fn experiment(dir: &Path, seed: u64) -> Experiment {
    let only = ["t001", "t002", "t003", "t004", "t005", "t006", "t007"];
    homie_tests::experiment_config(dir, "oracle", &only, 1, "").expect("writes the config");
    let text = std::fs::read_to_string(dir.join("config.toml")).expect("reads");
    let text = text.replacen(
        "trials = 1\n",
        &format!("trials = 1\nseed = {seed}\nworkers = 2\n"),
        1,
    );
    std::fs::write(dir.join("config.toml"), text).expect("writes");
    Experiment::load(&dir.join("config.toml")).expect("loads")
}

/// Runs shard `index` of `count` into `<run>/shards/`; returns its directory.
fn run_shard(experiment: &Experiment, run: &Path, index: u32, count: u32) -> PathBuf {
    let mut shard = experiment.clone();
    shard.shard = Some(Shard { index, count });
    let directory = shard.shard_directory(run);
    shard.run(&directory, &mut Silent).expect("the shard runs");
    directory
}

#[test]
fn shards_of_any_count_merged_equal_the_unsharded_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let experiment = experiment(dir.path(), 2025);
    let whole = dir.path().join("whole");
    experiment.run(&whole, &mut Silent).expect("runs");
    let expected = homie_tests::run_files(&whole);
    assert!(expected.keys().any(|p| p.ends_with("t007-1.jsonl")));
    for count in [1u32, 2, 3, 7] {
        let run = dir.path().join(format!("by-{count}"));
        let shards: Vec<PathBuf> = (1..=count)
            .map(|index| run_shard(&experiment, &run, index, count))
            .collect();
        let report = merge::merge(&shards, &run, false).expect("merges");
        assert_eq!(report.records.len(), 7);
        homie_tests::assert_same_run_files(&run, &whole);
        merges_of_subsets_list_what_they_miss(&shards, count, dir.path());
    }
}

/// Every subset of up to 16 drawn (seeded) of `shards` (of `count`), merged with missing trials
/// allowed, misses exactly the trials of the shards left out, and holds the rest.
fn merges_of_subsets_list_what_they_miss(shards: &[PathBuf], count: u32, dir: &Path) {
    let tasks = ["t001", "t002", "t003", "t004", "t005", "t006", "t007"];
    let mut state = 0x2545_f491_4f6c_dd1d_u64 ^ u64::from(count);
    for draw in 0..16 {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let chosen: Vec<u32> = (1..=count).filter(|k| (state >> k) & 1 == 1).collect();
        if chosen.is_empty() {
            continue;
        }
        let subset: Vec<PathBuf> = chosen
            .iter()
            .map(|&k| shards[k as usize - 1].clone())
            .collect();
        let out = dir.join(format!("subset-{count}-{draw}"));
        let report = merge::merge(&subset, &out, true).expect("merges what is there");
        let expected: Vec<String> = tasks
            .iter()
            .enumerate()
            .filter(|(position, _)| {
                !chosen
                    .iter()
                    .any(|&k| Shard { index: k, count }.holds(*position))
            })
            .map(|(_, task)| format!("{task} trial 1"))
            .collect();
        assert_eq!(report.missing, expected, "shards {chosen:?} of {count}");
        assert_eq!(report.records.len() + expected.len(), tasks.len());
    }
}

#[test]
fn a_merge_lists_every_missing_trial_and_refuses_conflicts_and_other_setups() {
    let dir = tempfile::tempdir().expect("tempdir");
    let experiment = experiment(dir.path(), 2025);
    let run = dir.path().join("run");
    let first = run_shard(&experiment, &run, 1, 3);
    let second = run_shard(&experiment, &run, 2, 3);

    // Shard 3 of 3 (t003 and t006) never ran.
    let shards = merge::find_shards(&run).expect("finds the shards");
    assert_eq!(shards, [first.clone(), second.clone()]);
    // A shard still running is not merged.
    let running = homie::experiment::RunDirectory::at(&second)
        .lock()
        .expect("locks");
    let busy = merge::merge(&shards, &run, true).expect_err("a shard is running");
    assert!(
        matches!(
            busy,
            MergeError::RunDir(homie::experiment::RunDirError::Busy { .. })
        ),
        "{busy}"
    );
    drop(running);
    match merge::merge(&shards, &run, false) {
        Err(MergeError::Missing { missing, total }) => {
            assert_eq!(missing, ["t003 trial 1", "t006 trial 1"]);
            assert_eq!(total, 7);
        }
        other => panic!("{other:?}"),
    }
    assert!(
        !run.join("metrics.json").exists(),
        "a refused merge writes nothing"
    );
    let report = merge::merge(&shards, &run, true).expect("merges what is there");
    assert_eq!(report.records.len(), 5);
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("metrics.json")).expect("reads"))
            .expect("json");
    assert_eq!(
        metrics["missing"],
        serde_json::json!(["t003 trial 1", "t006 trial 1"])
    );

    // A copy of shard 1 whose journal differs conflicts with it.
    let copy = dir.path().join("copy");
    std::fs::create_dir_all(copy.join("journals")).expect("mkdir");
    for name in ["manifest.json", "config.toml"] {
        std::fs::copy(first.join(name), copy.join(name)).expect("copies");
    }
    let journal = std::fs::read_to_string(first.join("journals/t001-1.jsonl")).expect("reads");
    let changed = journal.replacen("\"round\":1", "\"round\":1 ", 1);
    assert_ne!(journal, changed);
    std::fs::write(copy.join("journals/t001-1.jsonl"), changed).expect("writes");
    let err =
        merge::merge(&[first.clone(), copy], &dir.path().join("out"), true).expect_err("conflict");
    assert!(
        matches!(err, MergeError::Conflict { ref task, trial: 1, .. } if task == "t001"),
        "{err}"
    );

    // A shard of another seed is another setup.
    let other_dir = dir.path().join("other");
    std::fs::create_dir(&other_dir).expect("mkdir");
    let reseeded = self::experiment(&other_dir, 7);
    let third = run_shard(&reseeded, &other_dir.join("run"), 3, 3);
    let err = merge::merge(&[first, second, third], &dir.path().join("out"), false)
        .expect_err("another setup");
    assert!(err.to_string().contains("experiment.seed"), "{err}");
}

#[test]
fn the_cli_takes_the_shard_from_the_scheduler_and_reports_status() {
    let dir = tempfile::tempdir().expect("tempdir");
    let _ = experiment(dir.path(), 2025);
    let config = dir.path().join("config.toml");
    let run = dir.path().join("run");
    let homie = |args: &[&str], index: Option<&str>| {
        let mut command = Command::new(env!("CARGO_BIN_EXE_homie"));
        command.args(args);
        for name in homie::experiment::shard::INDEX_VARIABLES {
            command.env_remove(name);
        }
        if let Some(index) = index {
            command.env("SLURM_ARRAY_TASK_ID", index);
        }
        command.output().expect("homie runs")
    };
    let (config, out) = (config.display().to_string(), run.display().to_string());
    let args = [
        "run", &config, "--quiet", "--out", &out, "--shard", "auto/2",
    ];
    let none = homie(&args, None);
    assert_eq!(none.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&none.stderr).contains("SLURM_ARRAY_TASK_ID"));
    let past = homie(&args, Some("2"));
    assert_eq!(past.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&past.stderr).contains("--array=0-1"));
    let second = homie(&args, Some("1"));
    assert!(second.status.success(), "{second:?}");
    assert!(run.join("shards/2-of-2/journals/t002-1.jsonl").is_file());
    assert!(!run.join("shards/2-of-2/journals/t001-1.jsonl").exists());

    let status = homie(&["status", &out, "--json"], None);
    assert!(status.status.success(), "{status:?}");
    let status: serde_json::Value = serde_json::from_slice(&status.stdout).expect("json");
    assert_eq!(status["trials"], 7);
    assert_eq!(status["done"], 3);
    assert_eq!(status["tasks"][0]["missing"], serde_json::json!([1]));
    assert_eq!(
        status["shards"][0]["shard"],
        serde_json::json!({"index": 2, "count": 2})
    );

    let nothing = homie(&["status", &dir.path().display().to_string()], None);
    assert_eq!(nothing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&nothing.stderr).contains("no run here"));

    // A shard's own directory counts its own trials.
    let shard_dir = run.join("shards/2-of-2").display().to_string();
    let own = homie(&["status", &shard_dir, "--json"], None);
    let own: serde_json::Value = serde_json::from_slice(&own.stdout).expect("json");
    assert_eq!(
        (own["trials"].clone(), own["done"].clone()),
        (3.into(), 3.into())
    );

    let merged = homie(&["merge", &out], None);
    assert_eq!(merged.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&merged.stderr);
    assert!(
        stderr.contains("4 of 7 trials are missing: t001 trial 1, t003 trial 1"),
        "{stderr}"
    );
}
