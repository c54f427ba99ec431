//! Scoring a run: the whole report (every group's values and intervals, the 2000-resample
//! bootstraps by task, pass^k, skills and errors) for 300 trials (the default run: 100 tasks,
//! 3 trials each) and for 10 000 (3334 tasks), and the paired comparison of two 300-trial runs.

use criterion::{Criterion, criterion_group, criterion_main};
use homie_metrics::{AttemptRecord, Step, TrialRecord, compare, score};
use homie_plugin_api::{Action, Subtask};
use std::hint::black_box;

/// A trial of task `task`: a pick-and-place, solved or not (with a re-plan), by a simple
/// deterministic pattern over the task and trial numbers.
fn record(task: usize, trial: u32) -> TrialRecord {
    let keypath = vec![
        Subtask::new(Action::GoTo, "apple"),
        Subtask::new(Action::Pick, "apple"),
        Subtask::put("apple", "table"),
        Subtask::end(),
    ];
    let solved = (task * 7 + trial as usize * 3) % 10 < 8;
    let mut steps = vec![
        Step::new(Action::GoTo, "apple", true),
        Step::new(Action::Pick, "apple", false),
        Step::new(Action::Pick, "apple", true),
    ];
    steps.push(Step::put("apple", "table", solved));
    steps.push(Step::end(true));
    let attributes = match task % 3 {
        0 => vec!["short-horizon".to_string()],
        1 => vec!["long-horizon".to_string(), "logical".to_string()],
        _ => vec!["human-style".to_string()],
    };
    TrialRecord {
        task_id: format!("t{task:05}"),
        trial,
        split: if task % 10 == 9 { "test" } else { "train" }.to_string(),
        attributes,
        keypaths: vec![keypath],
        expert_length: 4,
        rounds_used: 5,
        ended_by_planner: true,
        goal_satisfied: Some(solved),
        errors: Vec::new(),
        attempts: steps
            .iter()
            .filter(|s| s.action != Action::End)
            .map(|s| AttemptRecord {
                action: s.action,
                success: s.success,
            })
            .collect(),
        steps,
        aborted: None,
        usage: None,
    }
}

fn run(tasks: usize) -> Vec<TrialRecord> {
    (0..tasks)
        .flat_map(|task| (0..3).map(move |trial| record(task, trial)))
        .collect()
}

fn bench_score(c: &mut Criterion) {
    let mut group = c.benchmark_group("score");
    let default = run(100);
    let large = run(3334);
    group.bench_function("300_trials", |b| b.iter(|| score(black_box(&default))));
    group.sample_size(10);
    group.bench_function("10002_trials", |b| b.iter(|| score(black_box(&large))));
    let other: Vec<TrialRecord> = run(100)
        .into_iter()
        .map(|mut r| {
            r.steps.truncate(3);
            r
        })
        .collect();
    group.bench_function("compare_300_trials", |b| {
        b.iter(|| compare(black_box(&default), black_box(&other)))
    });
    group.finish();
}

criterion_group!(benches, bench_score);
criterion_main!(benches);
