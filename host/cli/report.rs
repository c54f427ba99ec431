//! `homie report`: one self-contained HTML file from run directories' committed journals.

use crate::error::CliError;
use homie::report::{DEFAULT_REPORT_NAME, ReportError, write_report};
use std::path::{Path, PathBuf};

/// Writes the report of `runs` to `out` (default: `report.html` in the first run); the
/// summary to print.
pub(crate) fn report_runs(runs: &[PathBuf], out: Option<&Path>) -> Result<String, CliError> {
    let out = match (out, runs.first()) {
        (Some(out), _) => out.to_path_buf(),
        (None, Some(first)) => first.join(DEFAULT_REPORT_NAME),
        (None, None) => return Err(CliError::Input("report needs a run directory".into())),
    };
    let summary = write_report(runs, &out).map_err(|e| match e {
        ReportError::Write(_) | ReportError::Template(_) | ReportError::Chart(_) => {
            CliError::Run(e.to_string())
        }
        _ => CliError::Input(e.to_string()),
    })?;
    Ok(format!(
        "report of {} run{} ({} trials, {} KiB) written to {}\n",
        summary.runs,
        if summary.runs == 1 { "" } else { "s" },
        summary.trials,
        summary.bytes.div_ceil(1024),
        summary.out.display()
    ))
}
