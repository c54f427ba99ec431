//! The run directory's durability costs: committing one trial (its pictures and journal, each
//! written to a temporary file, synced and renamed into place), resuming a finished run (its
//! journals read back, checked against the fingerprint and scored) against running it, and
//! merging 10 000 committed trials from four shards.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use homie::experiment::manifest::{Manifest, ManifestTask};
use homie::experiment::{Experiment, RunDirectory, Shard, Silent, merge};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Trials the merge benchmark merges.
const MERGED: u32 = 10_000;
/// Shards they come in.
const SHARDS: u32 = 4;

/// The bundled suite's first ten tasks, three trials each, on two workers.
fn experiment(dir: &Path) -> Experiment {
    let tasks = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/tasks");
    let only: Vec<String> = (1..=10).map(|k| format!("\"t{k:03}\"")).collect();
    let text = format!(
        "[experiment]\nname = \"bench\"\ntasks = [\"{}\"]\nonly = [{}]\ntrials = 3\nworkers = 2\n\n\
         [planner]\nname = \"oracle\"\n",
        tasks.display(),
        only.join(", ")
    );
    let path = dir.join("config.toml");
    std::fs::write(&path, text).unwrap_or_else(|e| panic!("{e}"));
    Experiment::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn bench_rundir(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let experiment = experiment(dir.path());
    let run = dir.path().join("run");
    let started = Instant::now();
    experiment
        .run(&run, &mut Silent)
        .unwrap_or_else(|e| panic!("{e}"));
    let full = started.elapsed().as_secs_f64();
    let started = Instant::now();
    experiment
        .run(&run, &mut Silent)
        .unwrap_or_else(|e| panic!("{e}"));
    let resume = started.elapsed().as_secs_f64();
    eprintln!(
        "30 trials: run {full:.3} s, resume of the finished run {resume:.4} s ({:.2} % of the run)",
        100.0 * resume / full
    );

    let spec = experiment.trial_specs().remove(0);
    let mut skills =
        homie::experiment::load_skills(&experiment.config).unwrap_or_else(|e| panic!("{e}"));
    let mut planner =
        homie::experiment::load_planner(&experiment.config, None).unwrap_or_else(|e| panic!("{e}"));
    let output = homie::trial::run_trial(&spec, planner.as_mut(), &mut skills);
    let target =
        RunDirectory::create(&dir.path().join("commits")).unwrap_or_else(|e| panic!("{e}"));
    let mut group = c.benchmark_group("rundir");
    group.bench_function("commit_trial", |b| {
        let mut trial = 0u32;
        b.iter(|| {
            trial = trial.wrapping_add(1);
            target
                .commit_trial(&spec.task.id, trial, &output)
                .unwrap_or_else(|e| panic!("{e}"))
        })
    });
    group.sample_size(20);
    group.bench_function("resume_finished_30_trials", |b| {
        b.iter(|| {
            experiment
                .run(&run, &mut Silent)
                .unwrap_or_else(|e| panic!("{e}"))
        })
    });
    group.finish();
}

/// Four shard directories holding `MERGED` trials between them: the committed trial of `run`
/// (its journal and pictures, hard linked) under 2500 task names, four trials each.
fn shards_of(run: &Path, root: &Path) -> Vec<PathBuf> {
    let fail = |e: &dyn std::fmt::Display| -> ! { panic!("{e}") };
    let text = std::fs::read_to_string(run.join("manifest.json")).unwrap_or_else(|e| fail(&e));
    let mut manifest: Manifest = serde_json::from_str(&text).unwrap_or_else(|e| fail(&e));
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap_or_else(|e| fail(&e));
    let trials = SHARDS;
    manifest.trials_per_task = trials;
    manifest.tasks = (0..MERGED / trials)
        .map(|k| ManifestTask {
            id: format!("s{k:05}"),
            scene: "apartment".into(),
            file: "synthetic".into(),
            seeds: vec![0; trials as usize],
        })
        .collect();
    let source = RunDirectory::at(run);
    let (journal, pictures) = (
        source.journal_path("t001", 0),
        source.images_path("t001", 0),
    );
    (1..=SHARDS)
        .map(|index| {
            let dir = root.join(format!("shards/{index}-of-{SHARDS}"));
            let shard = RunDirectory::create(&dir).unwrap_or_else(|e| fail(&e));
            manifest.shard = Some(Shard {
                index,
                count: SHARDS,
            });
            shard
                .write_json("manifest.json", &manifest)
                .unwrap_or_else(|e| fail(&e));
            shard.write_config(&config).unwrap_or_else(|e| fail(&e));
            for task in &manifest.tasks {
                // Trial `index - 1` of every task: the interleaved slice of shard `index`.
                shard
                    .link_trial(&task.id, index - 1, &journal, &pictures)
                    .unwrap_or_else(|e| fail(&e));
            }
            dir
        })
        .collect()
}

/// A merged directory, removed when dropped (after the measurement), so that every merge meets
/// the same file system.
struct Removed(PathBuf);

impl Drop for Removed {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn bench_merge(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let mut experiment = experiment(dir.path());
    experiment.tasks.truncate(1);
    experiment.config = experiment.config.with_trials(1);
    let run = dir.path().join("one");
    experiment
        .run(&run, &mut Silent)
        .unwrap_or_else(|e| panic!("{e}"));
    let shards = shards_of(&run, &dir.path().join("sharded"));
    let mut group = c.benchmark_group("rundir");
    group.sample_size(10);
    let mut count = 0;
    group.bench_function("merge_10000_trials", |b| {
        b.iter_batched(
            || {
                count += 1;
                dir.path().join(format!("merged-{count}"))
            },
            |out| {
                merge::merge(&shards, &out, false).unwrap_or_else(|e| panic!("{e}"));
                Removed(out)
            },
            BatchSize::PerIteration,
        )
    });
    group.finish();
}

criterion_group!(benches, bench_rundir, bench_merge);
criterion_main!(benches);
