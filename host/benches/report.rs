//! The cost of `homie report`: rendering the report of a run of 300 trials (the default run's
//! size) and of 10 000, from their committed journals (read, scored, rendered, compressed).
//! The runs are the committed journals of a real 30-trial run, copied under new task ids.

use criterion::{Criterion, criterion_group, criterion_main};
use homie::experiment::manifest::{Manifest, ManifestTask};
use homie::experiment::{Experiment, RunDirectory, Silent};
use homie::journal::{self, JournalLine};
use std::path::{Path, PathBuf};

/// Fails the benchmark's setup with the error.
fn fail(e: &dyn std::fmt::Display) -> ! {
    panic!("{e}")
}

/// The bundled suite's first ten tasks, three trials each, on two workers.
fn experiment(dir: &Path) -> Experiment {
    let tasks = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/tasks");
    let only: Vec<String> = (1..=10).map(|k| format!("\"t{k:03}\"")).collect();
    let text = format!(
        "[experiment]\nname = \"bench\"\ntasks = [\"{}\"]\nonly = [{}]\ntrials = 3\nworkers = 2\n\n\
         [planner]\nname = \"symbolic\"\n",
        tasks.display(),
        only.join(", ")
    );
    let path = dir.join("config.toml");
    std::fs::write(&path, text).unwrap_or_else(|e| fail(&e));
    Experiment::load(&path).unwrap_or_else(|e| fail(&e))
}

/// `lines` with the task id `task`.
fn renamed(mut lines: Vec<JournalLine>, task: &str) -> Vec<JournalLine> {
    for line in &mut lines {
        match line {
            JournalLine::Start { task: id, .. } => *id = task.to_string(),
            JournalLine::End { record, .. } => record.task_id = task.to_string(),
            JournalLine::Round(_) => {}
        }
    }
    lines
}

/// A run directory at `root` holding `copies` copies of the journals of `run`, each copy's
/// tasks renamed.
fn copied_run(run: &Path, root: &Path, copies: usize) -> PathBuf {
    let text = std::fs::read_to_string(run.join("manifest.json")).unwrap_or_else(|e| fail(&e));
    let mut manifest: Manifest = serde_json::from_str(&text).unwrap_or_else(|e| fail(&e));
    let originals = manifest.tasks.clone();
    let journals: Vec<(String, u32, Vec<JournalLine>)> = originals
        .iter()
        .flat_map(|task| (0..manifest.trials_per_task).map(move |trial| (task.id.clone(), trial)))
        .map(|(task, trial)| {
            let path = RunDirectory::at(run).journal_path(&task, trial);
            let text = std::fs::read_to_string(path).unwrap_or_else(|e| fail(&e));
            let lines = journal::from_text(&text).unwrap_or_else(|e| fail(&e));
            (task, trial, lines)
        })
        .collect();
    let target = RunDirectory::create(root).unwrap_or_else(|e| fail(&e));
    manifest.tasks = (0..copies)
        .flat_map(|copy| {
            originals.iter().map(move |task| ManifestTask {
                id: format!("{}x{copy:04}", task.id),
                ..task.clone()
            })
        })
        .collect();
    for copy in 0..copies {
        for (task, trial, lines) in &journals {
            let id = format!("{task}x{copy:04}");
            let bytes =
                journal::to_bytes(&renamed(lines.clone(), &id)).unwrap_or_else(|e| fail(&e));
            std::fs::write(target.journal_path(&id, *trial), bytes).unwrap_or_else(|e| fail(&e));
        }
    }
    target
        .write_json("manifest.json", &manifest)
        .unwrap_or_else(|e| fail(&e));
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap_or_else(|e| fail(&e));
    target.write_config(&config).unwrap_or_else(|e| fail(&e));
    root.to_path_buf()
}

fn bench_report(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap_or_else(|e| fail(&e));
    let run = dir.path().join("run");
    experiment(dir.path())
        .run(&run, &mut Silent)
        .unwrap_or_else(|e| fail(&e));
    let mut group = c.benchmark_group("report");
    group.sample_size(10);
    for trials in [300, 10_000] {
        let copies = trials / 30;
        let copied = copied_run(&run, &dir.path().join(format!("copies-{trials}")), copies);
        let folder = dir.path().canonicalize().unwrap_or_else(|e| fail(&e));
        let (html, _) = homie::report::render(std::slice::from_ref(&copied), &folder)
            .unwrap_or_else(|e| fail(&e));
        eprintln!(
            "report of {} trials: {} KiB",
            copies * 30,
            html.len() / 1024
        );
        group.bench_function(format!("render_{}_trials", copies * 30), |b| {
            b.iter(|| {
                homie::report::render(std::slice::from_ref(&copied), &folder)
                    .unwrap_or_else(|e| fail(&e))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_report);
criterion_main!(benches);
