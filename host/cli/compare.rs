//! `homie compare`: pairs the trials of runs of the same tasks and reports, per metric, the
//! difference with its paired bootstrap interval, McNemar's exact test of SR, and the tasks that
//! flip.

use crate::error::CliError;
use homie::experiment::records::committed_records;
use homie_metrics::table::{difference, percent_one_decimal as percent};
use homie_metrics::{Comparison, compare};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// One comparison: a later run against the first.
struct Compared {
    a: PathBuf,
    b: PathBuf,
    comparison: Comparison,
}

/// Compares every run after the first with the first; the report as text or JSON.
pub(crate) fn compare_runs(runs: &[PathBuf], json: bool) -> Result<String, CliError> {
    let (baseline, others) = runs
        .split_first()
        .filter(|(_, others)| !others.is_empty())
        .ok_or_else(|| CliError::Input("compare needs at least two run directories".into()))?;
    let read = |run: &Path| committed_records(run).map_err(|e| CliError::Input(e.to_string()));
    let a = read(baseline)?;
    let mut compared = Vec::with_capacity(others.len());
    for other in others {
        let b = read(other)?;
        let comparison = compare(&a, &b).map_err(|e| {
            CliError::Input(format!(
                "{} against {}: {e}",
                other.display(),
                baseline.display()
            ))
        })?;
        compared.push(Compared {
            a: baseline.clone(),
            b: other.clone(),
            comparison,
        });
    }
    if json {
        let values: Vec<serde_json::Value> = compared
            .iter()
            .map(|c| serde_json::json!({"a": c.a, "b": c.b, "comparison": c.comparison}))
            .collect();
        let text = serde_json::to_string_pretty(&values)
            .map_err(|e| CliError::Run(format!("cannot encode the comparison: {e}")))?;
        return Ok(text + "\n");
    }
    Ok(compared.iter().map(render).collect::<Vec<_>>().join("\n"))
}

/// The text of one comparison.
fn render(compared: &Compared) -> String {
    let c = &compared.comparison;
    let mut out = format!(
        "B = {} against A = {}: {} paired trials of {} tasks\n",
        compared.b.display(),
        compared.a.display(),
        c.trials,
        c.tasks
    );
    let _ = writeln!(
        out,
        "{:<6} {:>6} {:>6}  B − A, points [95 %]",
        "metric", "A %", "B %"
    );
    for metric in &c.metrics {
        let _ = writeln!(
            out,
            "{:<6} {:>6} {:>6}  {}",
            metric.metric,
            percent(metric.a),
            percent(metric.b),
            difference(metric.difference)
        );
    }
    let m = &c.mcnemar;
    let _ = writeln!(
        out,
        "McNemar (exact, SR): {} trials solved by A only, {} by B only, p = {:.3e}",
        m.a_only, m.b_only, m.p_value
    );
    let flips: Vec<String> = c
        .flipped
        .iter()
        .map(|f| {
            format!(
                "{} {}→{}/{}",
                f.task, f.a_successes, f.b_successes, f.trials
            )
        })
        .collect();
    let _ = writeln!(
        out,
        "tasks that flip ({}): {}",
        flips.len(),
        if flips.is_empty() {
            "none".to_string()
        } else {
            flips.join(", ")
        }
    );
    out
}
