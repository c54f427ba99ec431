//! # homie metrics
//!
//! Pure scoring of recorded trials in the style of EMMOE (arXiv 2503.08604, see
//! `docs/emmoe.md` §3): no physics, no I/O, only data in and numbers out.
//!
//! - [`TrialRecord`] is what the host records for one trial; its names are already canonical
//!   (the host resolves aliases before scoring), so they are compared as plain strings.
//! - [`trial`] holds the per-trial pieces: node matching, task progress (TP), success, the PLWSR
//!   term and re-plan counting.
//! - [`score`] aggregates many trials into a [`MetricsReport`]: SR, PLWSR, TP, SRR and SER overall,
//!   per split and per task attribute, skill success rates from exact attempt logs, and error
//!   statistics split by trial success.
//!   Every headline metric is an [`Estimate`]: its value with a 95 % interval, Wilson's for
//!   rates of counts, a percentile [`bootstrap`] by task for means and pooled ratios; the report
//!   also holds per-task success counts and pass^k ([`tasks`]). `docs/metrics.md` gives every
//!   formula.
//! - [`Scorer`] does the same one trial at a time, in memory proportional to the tasks.
//! - [`compare()`] pairs two runs' trials: differences with paired bootstrap intervals, an exact
//!   McNemar test, the tasks that flip.
//! - [`render_table`] prints a report as fixed-width text.
//! - [`Rate`] is a success rate with its 95 % Wilson interval ([`wilson`]).
//!
//! Undefined ratios (0/0) are `None`, serialized as JSON `null`; scoring never yields NaN and
//! never panics.

pub mod bootstrap;
pub mod compare;
pub mod error_code;
pub mod errors;
#[cfg(test)]
mod fixtures;
pub mod interval;
mod ratio;
pub mod record;
pub mod report;
pub mod scorer;
pub mod skills;
pub mod summary;
pub mod table;
pub mod tasks;
pub mod trial;
pub mod usage;

pub use compare::{CompareError, Comparison, Flip, McNemar, MetricDifference, compare};
pub use error_code::{ErrorCode, UnknownErrorCode};
pub use errors::{ErrorGroup, ErrorStats};
pub use interval::{Estimate, IntervalMethod, Rate, wilson};
pub use record::{AttemptRecord, ErrorEvent, Step, TrialRecord};
pub use report::{MetricsReport, score};
pub use scorer::Scorer;
pub use skills::{SkillStat, skill_stats};
pub use summary::Summary;
pub use table::render_table;
pub use tasks::{PassK, TaskOutcomes, pass_k};
pub use trial::{
    TrialScore, is_success, keypath_progress, matched_nodes, node_matches, plwsr_term, replans,
    task_progress,
};
pub use usage::UsageSummary;

/// The attributes a task may carry, EMMOE's five groups (a task has several): SR and the other
/// metrics are reported per attribute.
pub const ATTRIBUTES: [&str; 5] = [
    "short-horizon",
    "long-horizon",
    "open-ended",
    "logical",
    "human-style",
];
