//! `homie export`: training data from a run's committed journals.

use crate::error::CliError;
use homie::export::{ExportError, Format, Style, export};
use std::fmt::Write;
use std::path::Path;

/// Exports `run` as `format` (in `style`, or the format's default) to `out`; the summary to
/// print.
pub(crate) fn export_run(
    format: &str,
    run: &Path,
    out: &Path,
    style: Option<&str>,
) -> Result<String, CliError> {
    let input = |e: &dyn std::fmt::Display| CliError::Input(e.to_string());
    let format: Format = format.parse().map_err(|e| input(&e))?;
    let style: Style = match style {
        Some(name) => name.parse().map_err(|e| input(&e))?,
        None => format.default_style(),
    };
    let report = export(run, format, style, out).map_err(|e| match e {
        ExportError::Write(_) => CliError::Run(e.to_string()),
        _ => input(&e),
    })?;
    let mut text = format!(
        "{} records from {} trials written to {}\n",
        report.records,
        report.trials,
        report.out.display()
    );
    for path in &report.also {
        let _ = writeln!(text, "also written: {}", path.display());
    }
    for (reason, count) in &report.skipped {
        let _ = writeln!(text, "skipped {count}: {reason}");
    }
    Ok(text)
}
