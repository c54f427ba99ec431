//! `homie validate --solve`: the oracle planner with the built-in skills runs every task, so a
//! task the skills cannot finish is found before a long run.

use crate::experiment::{Experiment, ExperimentError, RunObserver, config};
use crate::source::Source;
use crate::task::Task;
use homie_metrics::TrialScore;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// Trials per task, as in EMMOE.
pub const TRIALS: u32 = 3;
/// A task counts as solvable when the oracle finishes it in at least this many trials.
pub const NEEDED: u32 = 2;

/// The oracle's result on one task.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Solved {
    /// Task id.
    pub task: String,
    /// Successful trials.
    pub successes: u32,
    /// Trials run.
    pub trials: u32,
}

/// Runs the oracle on `tasks` (all cores, [`TRIALS`] trials each, seed `seed`), writing the run
/// into `directory` and telling `observer` how it goes; returns every task's tally, in task order.
pub fn solve(
    tasks: Vec<Arc<Task>>,
    seed: u64,
    directory: &Path,
    observer: &mut dyn RunObserver,
) -> Result<Vec<Solved>, ExperimentError> {
    let text = format!(
        "[experiment]\nname = \"validate\"\ntasks = []\ntrials = {TRIALS}\nseed = {seed}\n\n\
         [planner]\nname = \"oracle\"\n"
    );
    let config = config::from_source(
        &Source::inline("validate --solve", &text),
        Path::new("validate.toml"),
    )?;
    let experiment = Experiment {
        config,
        tasks,
        response_cache: true,
        // A scratch run: whatever an earlier check left there is replaced.
        start: crate::experiment::StartMode::Overwrite,
        shard: None,
    };
    let summary = experiment.run(directory, observer)?;
    let mut tally: BTreeMap<&str, (u32, u32)> = BTreeMap::new();
    for record in &summary.records {
        let entry = tally.entry(record.task_id.as_str()).or_default();
        entry.1 += 1;
        if TrialScore::of(record).success {
            entry.0 += 1;
        }
    }
    Ok(experiment
        .tasks
        .iter()
        .map(|task| {
            let (successes, trials) = tally.get(task.id.as_str()).copied().unwrap_or((0, 0));
            Solved {
                task: task.id.clone(),
                successes,
                trials,
            }
        })
        .collect())
}
