//! A fixed-width text rendering of a [`MetricsReport`].

use crate::{ErrorCode, ErrorGroup, Estimate, MetricsReport, Summary, UsageSummary};
use homie_plugin_api::Action;
use std::fmt::Write;

/// Shown for an undefined value.
pub const UNDEFINED: &str = "—";

/// A ratio as a percentage with two decimals, or [`UNDEFINED`].
pub fn percent(value: Option<f64>) -> String {
    value.map_or_else(|| UNDEFINED.to_string(), |v| format!("{:.2}", v * 100.0))
}

/// A ratio as a percentage with one decimal.
pub fn one_decimal(value: f64) -> String {
    format!("{:.1}", value * 100.0)
}

/// A ratio as a percentage with one decimal, or [`UNDEFINED`].
pub fn percent_one_decimal(value: Option<f64>) -> String {
    value.map_or_else(|| UNDEFINED.to_string(), one_decimal)
}

/// An estimate as a percentage with one decimal and its interval (`83.3 [78.7, 87.1]`), or
/// [`UNDEFINED`].
pub fn estimate(value: Option<Estimate>) -> String {
    value.map_or_else(
        || UNDEFINED.to_string(),
        |e| {
            format!(
                "{} [{}, {}]",
                one_decimal(e.value),
                one_decimal(e.low),
                one_decimal(e.high)
            )
        },
    )
}

/// A difference of two ratios in signed percentage points with its interval
/// (`-17.0 [-24.3, -10.0]`), or [`UNDEFINED`].
pub fn difference(value: Option<Estimate>) -> String {
    value.map_or_else(
        || UNDEFINED.to_string(),
        |d| {
            format!(
                "{:+.1} [{:+.1}, {:+.1}]",
                d.value * 100.0,
                d.low * 100.0,
                d.high * 100.0
            )
        },
    )
}

/// pass^k for every k as `k=1 83.3` (percent, one decimal).
pub fn pass_k_cells(report: &MetricsReport) -> Vec<String> {
    report
        .pass_k
        .iter()
        .map(|p| format!("k={} {}", p.k, percent_one_decimal(p.value)))
        .collect()
}

/// Renders `report` as three plain-text tables: the headline metrics (overall, per split, per
/// attribute; percentages with one decimal and their 95 % intervals, `—` when undefined), then
/// pass^k, the skill success rates (with their intervals), and
/// the error counts of successful and failed trials in the paper's buckets; then, for
/// model-backed planners, requests, tokens, latency and cost.
pub fn render_table(report: &MetricsReport) -> String {
    let mut out = String::new();
    render_summaries(&mut out, report);
    out.push('\n');
    render_skills(&mut out, report);
    out.push('\n');
    render_errors(&mut out, report);
    if let Some(usage) = &report.usage {
        out.push('\n');
        render_usage(&mut out, usage);
    }
    out
}

fn render_usage(out: &mut String, usage: &UsageSummary) {
    let _ = writeln!(
        out,
        "planner usage over {} trials: {} requests, {} prompt + {} answer tokens",
        usage.trials, usage.requests, usage.prompt_tokens, usage.completion_tokens
    );
    let _ = writeln!(
        out,
        "per trial: {:.0} tokens, {:.0} ms; per request: {:.0} ms",
        usage.tokens_per_trial, usage.latency_ms_per_trial, usage.latency_ms_per_request
    );
    if let Some(cost) = usage.cost {
        let _ = writeln!(out, "cost: {cost:.4}");
    }
}

/// Writes `rows` (the first is the header) as columns one space apart, each as wide as its widest
/// cell: the first left-aligned, the others right-aligned.
fn write_columns(out: &mut String, rows: &[Vec<String>]) {
    let columns = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> = (0..columns)
        .map(|c| {
            let cells = rows.iter().filter_map(|row| row.get(c));
            cells.map(|cell| cell.chars().count()).max().unwrap_or(0)
        })
        .collect();
    for row in rows {
        let mut line = String::new();
        for (c, (cell, &width)) in row.iter().zip(&widths).enumerate() {
            let _ = match c {
                0 => write!(line, "{cell:<width$}"),
                _ => write!(line, " {cell:>width$}"),
            };
        }
        let _ = writeln!(out, "{}", line.trim_end());
    }
}

/// The summary groups of `report` with their labels, in the table's order: `overall`, then
/// `split <name>` for each split, then `attribute <name>` for each attribute.
pub fn summary_groups(report: &MetricsReport) -> Vec<(String, &Summary)> {
    let mut groups: Vec<(String, &Summary)> = vec![("overall".to_string(), &report.overall)];
    groups.extend(
        report
            .by_split
            .iter()
            .map(|(name, s)| (format!("split {name}"), s)),
    );
    groups.extend(
        report
            .by_attribute
            .iter()
            .map(|(name, s)| (format!("attribute {name}"), s)),
    );
    groups
}

fn render_summaries(out: &mut String, report: &MetricsReport) {
    let groups = summary_groups(report);
    let header = [
        "group", "trials", "SR %", "PLWSR %", "TP %", "SRR %", "SER %",
    ];
    let mut rows = vec![header.map(str::to_string).to_vec()];
    rows.extend(groups.into_iter().map(|(label, s)| {
        vec![
            label,
            s.trials.to_string(),
            estimate(s.sr),
            estimate(s.plwsr),
            estimate(s.tp),
            estimate(s.srr),
            estimate(s.ser),
        ]
    }));
    write_columns(out, &rows);
    if let Some(goal) = report.goal_satisfied {
        let _ = writeln!(out, "goal satisfied: {}%", percent(Some(goal)));
    }
    render_pass_k(out, report);
}

/// One line: `pass^k %` for every k (the share of tasks whose k trials all succeed).
fn render_pass_k(out: &mut String, report: &MetricsReport) {
    if report.pass_k.is_empty() {
        return;
    }
    let values = pass_k_cells(report);
    let _ = writeln!(out, "pass^k %: {}", values.join(", "));
}

fn render_skills(out: &mut String, report: &MetricsReport) {
    let header = ["skill", "attempts", "successes", "SR %"];
    let mut rows = vec![header.map(str::to_string).to_vec()];
    let known = Action::ALL.iter().map(|a| a.as_str());
    for name in known {
        if let Some(stat) = report.skills.get(name) {
            rows.push(vec![
                name.to_string(),
                stat.attempts.to_string(),
                stat.successes.to_string(),
                estimate(stat.sr),
            ]);
        }
    }
    write_columns(out, &rows);
}

/// The error table of `report`: for each of EMMOE's buckets, then `total`, the code, the count
/// and the rate per step in successful trials, and the same in failed trials.
pub fn error_rows(report: &MetricsReport) -> Vec<[String; 5]> {
    let (s, f) = (&report.errors.successful, &report.errors.failed);
    let count = |g: &ErrorGroup, code: ErrorCode| g.by_bucket.get(&code).copied().unwrap_or(0);
    let rate = |g: &ErrorGroup, code: ErrorCode| {
        percent(g.by_bucket_per_step.get(&code).copied().flatten())
    };
    let mut rows: Vec<[String; 5]> = ErrorCode::BUCKETS
        .iter()
        .map(|&code| {
            [
                code.as_str().to_string(),
                count(s, code).to_string(),
                rate(s, code),
                count(f, code).to_string(),
                rate(f, code),
            ]
        })
        .collect();
    rows.push([
        "total".to_string(),
        s.total.to_string(),
        percent(s.per_step),
        f.total.to_string(),
        percent(f.per_step),
    ]);
    rows
}

/// The time-outs (E, counted in E2) in successful and in failed trials.
pub fn timeouts(report: &MetricsReport) -> (usize, usize) {
    let count = |g: &ErrorGroup| g.by_code.get(&ErrorCode::E).copied().unwrap_or(0);
    (
        count(&report.errors.successful),
        count(&report.errors.failed),
    )
}

fn render_errors(out: &mut String, report: &MetricsReport) {
    let (s, f) = (&report.errors.successful, &report.errors.failed);
    let _ = writeln!(
        out,
        "{:<6} {:>10} {:>10} {:>10} {:>10}",
        "error", "successful", "per step %", "failed", "per step %"
    );
    for [code, s_count, s_rate, f_count, f_rate] in error_rows(report) {
        let _ = writeln!(
            out,
            "{code:<6} {s_count:>10} {s_rate:>10} {f_count:>10} {f_rate:>10}"
        );
    }
    let steps = format!("{:<6} {:>10} {:>10} {:>10}", "steps", s.steps, "", f.steps);
    let _ = writeln!(out, "{}", steps.trim_end());
    let (in_successful, in_failed) = timeouts(report);
    let _ = writeln!(
        out,
        "E2 includes E (time-outs): {in_successful} in successful trials, {in_failed} in failed trials"
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::{fail, go, ok, pick, record};
    use crate::{AttemptRecord, ErrorEvent, Step, score};
    use homie_plugin_api::Subtask;

    fn report() -> MetricsReport {
        let keypaths = vec![vec![go("fridge"), pick("apple"), Subtask::end()]];
        let mut good = record(
            "1",
            "train",
            &["logical"],
            keypaths.clone(),
            vec![
                ok(go("fridge")),
                fail(pick("apple")),
                ok(pick("apple")),
                Step::end(true),
            ],
        );
        good.errors = vec![ErrorEvent {
            round: 2,
            code: ErrorCode::E,
        }];
        good.attempts = vec![
            AttemptRecord {
                action: Action::GoTo,
                success: true,
            },
            AttemptRecord {
                action: Action::Pick,
                success: false,
            },
            AttemptRecord {
                action: Action::Pick,
                success: true,
            },
        ];
        let mut bad = record(
            "95",
            "test",
            &[],
            keypaths,
            vec![fail(go("sofa")), ok(go("fridge"))],
        );
        bad.errors = vec![ErrorEvent {
            round: 1,
            code: ErrorCode::F2,
        }];
        score(&[good, bad])
    }

    #[test]
    fn headline_table_has_intervals_in_aligned_columns() {
        let text = render_table(&report());
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[..6],
            [
                "group             trials                SR %           PLWSR %                 TP %                SRR %               SER %",
                "overall                2    50.0 [9.5, 90.5]  37.5 [0.0, 75.0]   66.7 [33.3, 100.0]    50.0 [0.0, 100.0] 100.0 [20.7, 100.0]",
                "split test             1     0.0 [0.0, 79.3]    0.0 [0.0, 0.0]    33.3 [33.3, 33.3]       0.0 [0.0, 0.0]                   —",
                "split train            1 100.0 [20.7, 100.0] 75.0 [75.0, 75.0] 100.0 [100.0, 100.0] 100.0 [100.0, 100.0] 100.0 [20.7, 100.0]",
                "attribute logical      1 100.0 [20.7, 100.0] 75.0 [75.0, 75.0] 100.0 [100.0, 100.0] 100.0 [100.0, 100.0] 100.0 [20.7, 100.0]",
                "pass^k %: k=1 50.0",
            ]
        );
    }

    #[test]
    fn skill_and_error_tables() {
        let text = render_table(&report());
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[6], "");
        assert_eq!(
            lines[7..13],
            [
                "skill attempts successes                SR %",
                "Go to        1         1 100.0 [20.7, 100.0]",
                "Pick         2         1    50.0 [9.5, 90.5]",
                "Put          0         0                   —",
                "Open         0         0                   —",
                "Close        0         0                   —",
            ]
        );
        assert_eq!(lines[13], "");
        assert_eq!(
            lines[14],
            "error  successful per step %     failed per step %"
        );
        assert_eq!(
            lines[15],
            "F1              0       0.00          0       0.00"
        );
        assert_eq!(
            lines[16],
            "F2              0       0.00          1      50.00"
        );
        assert_eq!(
            lines[24],
            "E2              1      25.00          0       0.00"
        );
        assert_eq!(
            lines[25],
            "total           1      25.00          1      50.00"
        );
        assert_eq!(lines[26], "steps           4                     2");
        assert_eq!(
            lines[27],
            "E2 includes E (time-outs): 1 in successful trials, 0 in failed trials"
        );
        assert_eq!(lines.len(), 28);
    }

    #[test]
    fn goal_line_appears_only_when_reported() {
        let mut rep = report();
        assert!(!render_table(&rep).contains("goal satisfied"));
        rep.goal_satisfied = Some(0.25);
        assert!(render_table(&rep).contains("goal satisfied: 25.00%\n"));
    }

    #[test]
    fn usage_block_appears_only_for_model_backed_planners() {
        let mut rep = report();
        assert!(!render_table(&rep).contains("planner usage"));
        rep.usage = Some(UsageSummary {
            trials: 2,
            requests: 5,
            prompt_tokens: 4000,
            completion_tokens: 300,
            tokens_per_trial: 2150.0,
            latency_ms_per_trial: 1200.0,
            latency_ms_per_request: 480.0,
            cost: Some(0.0123),
        });
        let text = render_table(&rep);
        let tail: Vec<&str> = text.lines().rev().take(3).collect();
        assert_eq!(
            tail,
            [
                "cost: 0.0123",
                "per trial: 2150 tokens, 1200 ms; per request: 480 ms",
                "planner usage over 2 trials: 5 requests, 4000 prompt + 300 answer tokens",
            ]
        );
    }

    #[test]
    fn empty_report_renders_dashes() {
        let text = render_table(&score(&[]));
        let overall = text.lines().nth(1).expect("overall row");
        assert_eq!(overall, "overall      0    —       —    —     —     —");
        assert!(!text.contains("pass^k"));
    }
}
