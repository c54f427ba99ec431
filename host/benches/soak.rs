//! The soak benchmark: 1000 trials of the bundled suite (100 tasks, 10 trials each, two
//! workers) with the process's resident memory sampled after every trial. It reports how the
//! memory grows per trial over the run (a least-squares slope over trials 100 to 1000, after the
//! warm-up) and fails when that passes [`MAX_GROWTH_BYTES_PER_TRIAL`]: a run keeps nothing of a
//! finished trial but its figures (its journal is on disk, its record read back at the end).
//!
//! `cargo bench -p homie --bench soak` (a few minutes; not a criterion benchmark, since it
//! measures memory, not time).

use homie::experiment::{Experiment, TrialReport};
use std::path::Path;

/// The growth per trial allowed, bytes.
const MAX_GROWTH_BYTES_PER_TRIAL: f64 = 512.0;
/// Trials before the slope is measured (allocator and caches warming up).
const WARM_UP: usize = 100;

/// The process's resident memory, bytes (0 where `/proc` is missing).
fn resident_bytes() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|status| {
            let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
            line.split_whitespace().nth(1)?.parse::<f64>().ok()
        })
        .map_or(0.0, |kib| kib * 1024.0)
}

/// The least-squares slope of `ys` over their indices.
fn slope(ys: &[f64]) -> f64 {
    let n = ys.len() as f64;
    let mean_x = (n - 1.0) / 2.0;
    let mean_y = ys.iter().sum::<f64>() / n;
    let (mut num, mut den) = (0.0, 0.0);
    for (i, y) in ys.iter().enumerate() {
        let dx = i as f64 - mean_x;
        num += dx * (y - mean_y);
        den += dx * dx;
    }
    if den == 0.0 { 0.0 } else { num / den }
}

fn main() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let tasks = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/tasks");
    let text = format!(
        "[experiment]\nname = \"soak\"\ntasks = [{:?}]\ntrials = 10\nseed = 11\nworkers = 2\n\n\
         [planner]\nname = \"oracle\"\n\n[images]\ntop_down = false\n",
        tasks.display().to_string()
    );
    let path = dir.path().join("config.toml");
    std::fs::write(&path, text).unwrap_or_else(|e| panic!("{e}"));
    let experiment = Experiment::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut samples = Vec::new();
    let summary = {
        let mut observer = |_: &TrialReport| samples.push(resident_bytes());
        experiment
            .run(&dir.path().join("run"), &mut observer)
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let measured = samples.get(WARM_UP..).unwrap_or_default();
    let growth = slope(measured);
    let first = samples.first().copied().unwrap_or_default();
    let last = samples.last().copied().unwrap_or_default();
    println!(
        "soak: {} trials in {:.0} s; resident memory {:.1} MiB after the first trial, {:.1} MiB \
         after the last; growth {growth:.0} bytes per trial over trials {WARM_UP}..{} (bound \
         {MAX_GROWTH_BYTES_PER_TRIAL:.0})",
        samples.len(),
        summary.seconds,
        first / 1048576.0,
        last / 1048576.0,
        samples.len()
    );
    if growth > MAX_GROWTH_BYTES_PER_TRIAL {
        eprintln!("soak: memory grows by more than {MAX_GROWTH_BYTES_PER_TRIAL} bytes per trial");
        std::process::exit(1);
    }
}
