//! The commands that run experiments: `run`, `play` and `bench`.

use crate::error::CliError;
use crate::progress::{Progress, trial_line};
use homie::experiment::{Experiment, Shard, Silent, StartMode};
use homie_metrics::render_table;
use std::path::{Path, PathBuf};

/// How `homie run` runs, beside its configuration and directory.
pub(crate) struct RunOptions {
    /// What to do with trials committed before.
    pub(crate) start: StartMode,
    /// `--shard K/N`, as written.
    pub(crate) shard: Option<String>,
    /// Exit with status 0 even when plugin faults aborted trials.
    pub(crate) allow_faults: bool,
    /// No progress bar.
    pub(crate) quiet: bool,
    /// Bypass the response cache.
    pub(crate) no_cache: bool,
}

/// `homie run`: the experiment into its run directory, a line per trial, the metrics table;
/// exit status 3 ([`CliError::Faulted`]) when plugin faults aborted trials, unless allowed.
pub(crate) fn run(
    config: &Path,
    out: Option<PathBuf>,
    options: RunOptions,
) -> Result<String, CliError> {
    let mut experiment = Experiment::load(config)?;
    experiment.response_cache = !options.no_cache;
    experiment.start = options.start;
    experiment.shard = options
        .shard
        .as_deref()
        .map(|text| Shard::parse(text, |name| std::env::var(name).ok()))
        .transpose()
        .map_err(|e| CliError::Input(e.to_string()))?;
    let run = out.unwrap_or_else(|| experiment.default_directory());
    let directory = experiment.shard_directory(&run);
    let summary = experiment.run(&directory, &mut Progress::new(!options.quiet))?;
    let report = run_report(&experiment, &summary);
    let aborted = summary.metrics.overall.aborted;
    if aborted > 0 && !options.allow_faults {
        return Err(CliError::Faulted {
            report,
            message: format!(
                "{aborted} of {} trials were aborted by plugin faults (see each journal's end \
                 line; --allow-faults exits 0 all the same)",
                summary.records.len()
            ),
        });
    }
    Ok(report)
}

/// The report `homie run` prints: the metrics table and what the run did.
fn run_report(experiment: &Experiment, summary: &homie::experiment::RunSummary) -> String {
    let steps: u64 = summary.trials.iter().map(|t| t.physics_steps).sum();
    let seconds = summary.seconds.max(1e-9);
    let cache = summary.llm_cache.map_or(String::new(), |c| {
        format!(
            "response cache: {} of {} asks answered from {}\n",
            c.hits,
            c.hits + c.misses,
            experiment.llm_cache_dir().display()
        )
    });
    if summary.trials.is_empty() && summary.resumed > 0 {
        return format!(
            "\n{}\n{cache}run directory: {}  (all {} trials were committed before; nothing to \
             run)\n",
            render_table(&summary.metrics),
            summary.directory.display(),
            summary.resumed
        );
    }
    let resumed = match summary.resumed {
        0 => String::new(),
        n => format!("{n} trials resumed, "),
    };
    format!(
        "\n{}\n{cache}run directory: {}  ({resumed}{} trials in {:.1} s on {} workers: {:.1} \
         trials/s, {:.0} physics steps/s)\n",
        render_table(&summary.metrics),
        summary.directory.display(),
        summary.trials.len(),
        summary.seconds,
        experiment.workers().min(summary.trials.len().max(1)),
        summary.trials.len() as f64 / seconds,
        steps as f64 / seconds
    )
}

/// `homie play`: one trial of one task, the user as the planner.
pub(crate) fn play(
    task: Option<String>,
    config: &Path,
    out: Option<PathBuf>,
) -> Result<String, CliError> {
    let mut experiment = Experiment::load(config)?;
    let chosen = match &task {
        Some(id) => experiment
            .tasks
            .iter()
            .find(|t| &t.id == id)
            .cloned()
            .ok_or_else(|| {
                CliError::Input(format!(
                    "no task `{id}` in the tasks of {}",
                    config.display()
                ))
            })?,
        None => experiment
            .tasks
            .first()
            .cloned()
            .ok_or_else(|| CliError::Input("the configuration has no tasks".to_string()))?,
    };
    experiment.tasks = vec![chosen];
    experiment.config = experiment
        .config
        .with_planner(homie_planners::interactive::NAME, Default::default())
        .with_trials(1)
        .with_workers(1);
    // Each play replaces the last one.
    experiment.start = StartMode::Overwrite;
    let directory = out.unwrap_or_else(|| experiment.config.output().join("play"));
    let summary = experiment.run(&directory, &mut Silent)?;
    let lines: Vec<String> = summary.trials.iter().map(trial_line).collect();
    Ok(format!(
        "\n{}\nrun directory: {}\n",
        lines.join("\n"),
        summary.directory.display()
    ))
}

/// `homie bench`: the experiment `repeat` times, the median wall time and rates.
pub(crate) fn bench(config: &Path, repeat: u32, workers: Option<u32>) -> Result<String, CliError> {
    let mut experiment = Experiment::load(config)?;
    if let Some(workers) = workers {
        // Asked for by name: as many as asked, cores or not.
        experiment.config = experiment
            .config
            .with_workers(workers)
            .with_oversubscribe(true);
    }
    let mut runs = Vec::new();
    for run in 0..repeat.max(1) {
        let directory =
            std::env::temp_dir().join(format!("homie-bench-{}-{run}", std::process::id()));
        let summary = experiment.run(&directory, &mut Silent);
        let _ = std::fs::remove_dir_all(&directory);
        let summary = summary?;
        let steps: u64 = summary.trials.iter().map(|t| t.physics_steps).sum();
        let physics: f64 = summary.trials.iter().map(|t| t.physics_seconds).sum();
        let busy: f64 = summary.trials.iter().map(|t| t.seconds).sum();
        runs.push((
            summary.seconds,
            summary.trials.len(),
            steps,
            physics / busy.max(1e-9),
        ));
    }
    runs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (seconds, trials, steps, physics_share) = runs[runs.len() / 2];
    let seconds_max = runs.last().map_or(seconds, |r| r.0);
    Ok(format!(
        "{trials} trials on {} workers, {} runs\n\
         wall time      median {seconds:.2} s (min {:.2} s, max {seconds_max:.2} s)\n\
         trials/s       {:.1}\n\
         physics steps  {steps} ({:.0} steps/s; physics stepping {:.0} % of trial time)\n",
        experiment.workers().min(trials.max(1)),
        runs.len(),
        runs[0].0,
        trials as f64 / seconds.max(1e-9),
        steps as f64 / seconds.max(1e-9),
        physics_share * 100.0
    ))
}
