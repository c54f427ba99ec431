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
//! - [`render_table`] prints a report as fixed-width text.
//! - [`Rate`] is a success rate with its 95 % Wilson interval ([`wilson`]).
//!
//! Undefined ratios (0/0) are `None`, serialized as JSON `null`; scoring never yields NaN and
//! never panics.

pub mod error_code;
pub mod errors;
#[cfg(test)]
mod fixtures;
pub mod interval;
mod ratio;
pub mod record;
pub mod report;
pub mod skills;
pub mod summary;
pub mod table;
pub mod trial;
pub mod usage;

pub use error_code::{ErrorCode, UnknownErrorCode};
pub use errors::{ErrorGroup, ErrorStats};
pub use interval::{Rate, wilson};
pub use record::{AttemptRecord, ErrorEvent, Step, TrialRecord};
pub use report::{MetricsReport, score};
pub use skills::{SkillStat, skill_stats};
pub use summary::Summary;
pub use table::render_table;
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
