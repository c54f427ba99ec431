//! Scheduling jobs (trials, skill-benchmark episodes) over workers: each worker owns its plugins
//! and takes the next job not yet taken, so a job's outcome depends only on its spec, whatever the
//! number of workers. Each finished job is committed by the worker that ran it; the calling
//! thread hears of it in the order jobs finish.

use super::ExperimentError;
use crate::plugins::SkillSet;
use crate::trial::{TrialOutput, TrialSpec, run_trial};
use homie_plugin_api::Planner;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Instant;

/// The plugins one trial worker drives.
pub(super) struct Worker {
    /// Its planner.
    pub(super) planner: Box<dyn Planner>,
    /// Its skills.
    pub(super) skills: SkillSet,
}

/// A job as it finished: its index among the specs, its output and its wall-clock seconds.
pub(crate) struct Finished<O> {
    /// Index of its spec.
    pub(crate) index: usize,
    /// What it produced.
    pub(crate) output: O,
    /// Wall-clock seconds it took.
    pub(crate) seconds: f64,
}

/// Runs every trial spec on `workers` (see [`run_jobs`]).
pub(super) fn run_all<C, F>(
    specs: &[TrialSpec],
    workers: Vec<Worker>,
    commit: C,
    finished: F,
) -> Result<(), ExperimentError>
where
    C: Fn(&TrialSpec, &TrialOutput) -> Result<(), ExperimentError> + Sync,
    F: FnMut(Finished<TrialOutput>),
{
    let run = |worker: &mut Worker, spec: &TrialSpec| {
        let output = run_trial(spec, worker.planner.as_mut(), &mut worker.skills);
        tracing::info!(task = %spec.task.id, trial = spec.trial + 1, "trial finished");
        output
    };
    run_jobs(specs, workers, run, commit, finished)
}

/// Runs every job on `workers` with `run`; each finished job is passed to `commit` on its
/// worker's thread, then to `finished` on the calling thread. Stops at the first error of
/// `commit` (the jobs already running still finish) and returns it.
pub(crate) fn run_jobs<J, W, O, R, C, F>(
    jobs: &[J],
    workers: Vec<W>,
    run: R,
    commit: C,
    mut finished: F,
) -> Result<(), ExperimentError>
where
    J: Sync,
    W: Send,
    O: Send,
    R: Fn(&mut W, &J) -> O + Sync,
    C: Fn(&J, &O) -> Result<(), ExperimentError> + Sync,
    F: FnMut(Finished<O>),
{
    let next = AtomicUsize::new(0);
    let (sender, receiver) = mpsc::channel::<Finished<O>>();
    std::thread::scope(|scope| {
        let handles: Vec<_> = workers
            .into_iter()
            .map(|worker| {
                let sender = sender.clone();
                let (next, run, commit) = (&next, &run, &commit);
                scope.spawn(move || work(worker, jobs, next, run, commit, &sender))
            })
            .collect();
        drop(sender);
        for job in receiver {
            finished(job);
        }
        let mut outcome = Ok(());
        for handle in handles {
            let result = handle.join().unwrap_or_else(|_| {
                Err(ExperimentError::Worker(
                    "a worker panicked outside any plugin call".to_string(),
                ))
            });
            outcome = outcome.and(result);
        }
        outcome
    })
}

/// One worker's loop: take the next job, run it, commit it, report it.
fn work<J, W, O, R, C>(
    mut worker: W,
    jobs: &[J],
    next: &AtomicUsize,
    run: &R,
    commit: &C,
    sender: &mpsc::Sender<Finished<O>>,
) -> Result<(), ExperimentError>
where
    R: Fn(&mut W, &J) -> O,
    C: Fn(&J, &O) -> Result<(), ExperimentError>,
{
    loop {
        let index = next.fetch_add(1, Ordering::Relaxed);
        let Some(job) = jobs.get(index) else {
            return Ok(());
        };
        let started = Instant::now();
        let output = run(&mut worker, job);
        let seconds = started.elapsed().as_secs_f64();
        if let Err(error) = commit(job, &output) {
            // No more jobs for anyone: the run directory cannot take them.
            next.store(jobs.len(), Ordering::Relaxed);
            return Err(error);
        }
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
