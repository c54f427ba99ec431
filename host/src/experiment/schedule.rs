//! Scheduling trials over workers: each worker owns one planner and one skill set and takes the
//! next trial not yet taken, so a trial's outcome depends only on its spec, whatever the number
//! of workers. Each finished trial is committed by the worker that ran it; the calling thread
//! hears of it in the order trials finish.

use super::ExperimentError;
use crate::plugins::SkillSet;
use crate::trial::{TrialOutput, TrialSpec, run_trial};
use homie_plugin_api::Planner;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Instant;

/// The plugins one worker drives.
pub(super) struct Worker {
    /// Its planner.
    pub(super) planner: Box<dyn Planner>,
    /// Its skills.
    pub(super) skills: SkillSet,
}

/// A trial as it finished: its index among the specs, its output and its wall-clock seconds.
pub(super) struct Finished {
    /// Index of its spec.
    pub(super) index: usize,
    /// What it produced.
    pub(super) output: TrialOutput,
    /// Wall-clock seconds it took.
    pub(super) seconds: f64,
}

/// Runs every spec on `workers`; each finished trial is passed to `commit` on its worker's
/// thread, then to `finished` on the calling thread. Stops at the first error of `commit` (the
/// trials already running still finish) and returns it.
pub(super) fn run_all<C, F>(
    specs: &[TrialSpec],
    workers: Vec<Worker>,
    commit: C,
    mut finished: F,
) -> Result<(), ExperimentError>
where
    C: Fn(&TrialSpec, &TrialOutput) -> Result<(), ExperimentError> + Sync,
    F: FnMut(Finished),
{
    let next = AtomicUsize::new(0);
    let (sender, receiver) = mpsc::channel::<Finished>();
    std::thread::scope(|scope| {
        let handles: Vec<_> = workers
            .into_iter()
            .map(|worker| {
                let sender = sender.clone();
                let (next, commit) = (&next, &commit);
                scope.spawn(move || work(worker, specs, next, commit, &sender))
            })
            .collect();
        drop(sender);
        for trial in receiver {
            finished(trial);
        }
        let mut outcome = Ok(());
        for handle in handles {
            let result = handle.join().unwrap_or_else(|_| {
                Err(ExperimentError::Worker(
                    "a trial worker panicked outside any plugin call".to_string(),
                ))
            });
            outcome = outcome.and(result);
        }
        outcome
    })
}

/// One worker's loop: take the next spec, run it, commit it, report it.
fn work<C>(
    mut worker: Worker,
    specs: &[TrialSpec],
    next: &AtomicUsize,
    commit: &C,
    sender: &mpsc::Sender<Finished>,
) -> Result<(), ExperimentError>
where
    C: Fn(&TrialSpec, &TrialOutput) -> Result<(), ExperimentError>,
{
    loop {
        let index = next.fetch_add(1, Ordering::Relaxed);
        let Some(spec) = specs.get(index) else {
            return Ok(());
        };
        let started = Instant::now();
        let output = run_trial(spec, worker.planner.as_mut(), &mut worker.skills);
        let seconds = started.elapsed().as_secs_f64();
        if let Err(error) = commit(spec, &output) {
            // No more trials for anyone: the run directory cannot take them.
            next.store(specs.len(), Ordering::Relaxed);
            return Err(error);
        }
        tracing::info!(task = %spec.task.id, trial = spec.trial + 1, seconds, "trial finished");
        let report = Finished {
            index,
            output,
            seconds,
        };
        if sender.send(report).is_err() {
            return Ok(());
        }
    }
}
