//! How a command fails, and the exit status each failure gives.

use homie::experiment::{ExperimentError, RunDirError};

/// How a command failed: bad input (exit status 2), a failure while running (exit status 1), or
/// a run whose trials plugin faults aborted (exit status 3).
#[derive(Debug, thiserror::Error)]
pub(crate) enum CliError {
    /// A configuration, scene or task file is invalid.
    #[error("{0}")]
    Input(String),
    /// Running failed.
    #[error("{0}")]
    Run(String),
    /// The command ran and its verdict is negative (e.g. a conformance check failed); the text
    /// is the full report.
    #[error("{0}")]
    Failed(String),
    /// The run completed, but some trials were aborted by plugin faults (exit status 3): the
    /// report to print, and what to say about the faults.
    #[error("{message}")]
    Faulted {
        /// The run's report (its metrics table).
        report: String,
        /// How many trials aborted.
        message: String,
    },
}

impl CliError {
    /// The process exit status.
    pub(crate) fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Run(_) | CliError::Failed(_) => 1,
            CliError::Faulted { .. } => 3,
        }
    }
}

impl From<ExperimentError> for CliError {
    fn from(error: ExperimentError) -> Self {
        match error {
            ExperimentError::Source(_)
            | ExperimentError::Plugin(_)
            | ExperimentError::Refused(_)
            | ExperimentError::RunDir(RunDirError::Busy { .. })
            | ExperimentError::Options(_) => CliError::Input(error.to_string()),
            ExperimentError::RunDir(_)
            | ExperimentError::Cache { .. }
            | ExperimentError::Worker(_) => CliError::Run(error.to_string()),
        }
    }
}
