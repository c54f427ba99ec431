//! Watching a run: the scheduler tells an observer when the run starts, when each trial is
//! committed and when the run ends, so a caller can draw progress or print a line per trial
//! without the library knowing how.

use super::TrialReport;

/// Told about a run's progress, always from the thread that called
/// [`super::Experiment::run`].
pub trait RunObserver {
    /// The run of `trials` trials is about to start, `committed` of them committed by an
    /// earlier run (they are not run again, nor reported).
    fn started(&mut self, trials: usize, committed: usize) {
        let _ = (trials, committed);
    }

    /// A trial finished and is committed.
    fn trial_finished(&mut self, report: &TrialReport) {
        let _ = report;
    }

    /// Every trial finished (or the run failed); nothing more will be reported.
    fn finished(&mut self) {}
}

/// An observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl RunObserver for Silent {}

impl<F: FnMut(&TrialReport)> RunObserver for F {
    fn trial_finished(&mut self, report: &TrialReport) {
        self(report);
    }
}
