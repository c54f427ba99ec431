//! One bundled task trial (t003: fridge, milk, kitchen table) with the oracle planner and the
//! built-in skills. Also prints the share of the trial spent inside physics stepping.

use criterion::{Criterion, criterion_group, criterion_main};
use homie::plugins::SkillSet;
use homie::task;
use homie::trial::{TrialSettings, TrialSpec, run_trial};
use homie_planners::OraclePlanner;
use homie_plugin_api::{Action, RobotSpec};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

fn spec() -> TrialSpec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/tasks/apartment.toml");
    let tasks = task::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let task = tasks
        .into_iter()
        .find(|t| t.id == "t003")
        .unwrap_or_else(|| panic!("task t003 is bundled"));
    TrialSpec {
        task: Arc::new(task),
        trial: 0,
        seed: 7,
        robot: RobotSpec::default(),
        settings: TrialSettings::default(),
    }
}

fn skills() -> SkillSet {
    let bindings = BTreeMap::from([
        (Action::GoTo, "navigate".to_string()),
        (Action::Pick, "pick".to_string()),
        (Action::Put, "put".to_string()),
        (Action::Open, "open".to_string()),
        (Action::Close, "close".to_string()),
    ]);
    SkillSet::builtin(&bindings).unwrap_or_else(|e| panic!("{e}"))
}

fn bench_trial(c: &mut Criterion) {
    let spec = spec();
    let mut skills = skills();
    let started = Instant::now();
    let output = run_trial(&spec, &mut OraclePlanner::new(), &mut skills);
    let total = started.elapsed().as_secs_f64();
    let physics = output.physics_nanos as f64 * 1e-9;
    eprintln!(
        "t003 trial: {:.3} s, {} physics steps, physics share {:.1} %",
        total,
        output.physics_steps,
        100.0 * physics / total
    );
    let mut group = c.benchmark_group("trial");
    group.sample_size(10);
    group.bench_function("t03_oracle_builtin", |b| {
        b.iter(|| run_trial(&spec, &mut OraclePlanner::new(), &mut skills))
    });
    group.finish();
}

criterion_group!(benches, bench_trial);
criterion_main!(benches);
