//! What the report template shows, built from the runs' records: each run's metric tables and
//! charts, the per-task table across the runs, and the comparisons of every later run with the
//! first. Numbers are formatted here, as in the printed table, so the page and the terminal agree.

use super::charts::{self, Bar};
use super::run::{RunData, TrialFacts};
use super::{ReportError, run_letter};
use crate::experiment::manifest::Manifest;
use homie_metrics::{MetricsReport, TrialRecord, TrialScore, compare, score, table};
use homie_plugin_api::Action;
use serde::Serialize;
use std::collections::BTreeMap;

/// One row of the metric table.
#[derive(Debug, Serialize)]
pub(crate) struct SummaryRow {
    group: String,
    trials: usize,
    sr: String,
    plwsr: String,
    tp: String,
    srr: String,
    ser: String,
}

/// One row of the skill table.
#[derive(Debug, Serialize)]
pub(crate) struct SkillRow {
    name: &'static str,
    attempts: usize,
    successes: usize,
    sr: String,
}

/// One row of the error table.
#[derive(Debug, Serialize)]
pub(crate) struct ErrorRow {
    code: String,
    successful: String,
    successful_per_step: String,
    failed: String,
    failed_per_step: String,
}

/// A run's metrics as the template shows them.
#[derive(Debug, Serialize)]
pub(crate) struct MetricsView {
    summaries: Vec<SummaryRow>,
    goal_satisfied: Option<String>,
    pass_k: Vec<String>,
    skills: Vec<SkillRow>,
    errors: Vec<ErrorRow>,
    steps: [usize; 2],
    timeouts: [usize; 2],
    usage: Option<String>,
}

impl MetricsView {
    fn of(report: &MetricsReport) -> MetricsView {
        let summaries = table::summary_groups(report)
            .into_iter()
            .map(|(group, s)| SummaryRow {
                group,
                trials: s.trials,
                sr: table::estimate(s.sr),
                plwsr: table::estimate(s.plwsr),
                tp: table::estimate(s.tp),
                srr: table::estimate(s.srr),
                ser: table::estimate(s.ser),
            })
            .collect();
        let skills = Action::ALL
            .iter()
            .filter_map(|action| {
                let stat = report.skills.get(action.as_str())?;
                Some(SkillRow {
                    name: action.as_str(),
                    attempts: stat.attempts,
                    successes: stat.successes,
                    sr: table::estimate(stat.sr),
                })
            })
            .collect();
        let errors = table::error_rows(report)
            .into_iter()
            .map(
                |[
                    code,
                    successful,
                    successful_per_step,
                    failed,
                    failed_per_step,
                ]| ErrorRow {
                    code,
                    successful,
                    successful_per_step,
                    failed,
                    failed_per_step,
                },
            )
            .collect();
        let (in_successful, in_failed) = table::timeouts(report);
        let usage = report.usage.as_ref().map(|u| {
            format!(
                "planner usage over {} trials: {} requests, {} prompt + {} answer tokens; {:.0} ms per request",
                u.trials, u.requests, u.prompt_tokens, u.completion_tokens, u.latency_ms_per_request
            )
        });
        MetricsView {
            summaries,
            goal_satisfied: report.goal_satisfied.map(table::one_decimal),
            pass_k: table::pass_k_cells(report),
            skills,
            errors,
            steps: [report.errors.successful.steps, report.errors.failed.steps],
            timeouts: [in_successful, in_failed],
            usage,
        }
    }
}

/// One run as the template shows it.
#[derive(Debug, Serialize)]
pub(crate) struct RunView<'a> {
    letter: String,
    name: &'a str,
    path: String,
    manifest: &'a Manifest,
    config: &'a str,
    trials: usize,
    metrics: MetricsView,
    charts: Vec<String>,
}

impl<'a> RunView<'a> {
    /// The view of `run`, the `index`-th of the report.
    pub(crate) fn of(run: &'a RunData, index: usize) -> Result<RunView<'a>, ReportError> {
        let report = score(&run.records);
        Ok(RunView {
            letter: run_letter(index),
            name: &run.manifest.experiment,
            path: run.path.display().to_string(),
            manifest: &run.manifest,
            config: &run.config,
            trials: run.records.len(),
            charts: charts_of(&report, &run.records)?,
            metrics: MetricsView::of(&report),
        })
    }
}

/// The bars of `groups`' SR.
fn sr_bars<'a>(groups: impl Iterator<Item = (&'a String, &'a homie_metrics::Summary)>) -> Vec<Bar> {
    groups
        .map(|(name, s)| Bar {
            label: name.clone(),
            value: s.sr,
        })
        .collect()
}

/// A run's charts: SR by attribute and by split, skill SR by action, and histograms of the
/// rounds used and of task progress.
fn charts_of(report: &MetricsReport, records: &[TrialRecord]) -> Result<Vec<String>, ReportError> {
    let skills: Vec<Bar> = Action::ALL
        .iter()
        .filter_map(|action| {
            let stat = report.skills.get(action.as_str())?;
            Some(Bar {
                label: action.as_str().to_string(),
                value: stat.sr,
            })
        })
        .collect();
    let rounds: Vec<usize> = records.iter().map(|r| r.rounds_used as usize).collect();
    let most_rounds = rounds.iter().copied().max().unwrap_or(1).max(1);
    let progress: Vec<usize> = records
        .iter()
        .map(|r| (TrialScore::of(r).task_progress * 10.0).floor() as usize)
        .collect();
    Ok(vec![
        charts::interval_bars(
            "SR by attribute, % [95 %]",
            &sr_bars(report.by_attribute.iter()),
        )?,
        charts::interval_bars("SR by split, % [95 %]", &sr_bars(report.by_split.iter()))?,
        charts::interval_bars("Skill SR by action, % [95 %]", &skills)?,
        charts::histogram(
            "Rounds used per trial",
            "rounds",
            &rounds,
            most_rounds,
            &|i| i.to_string(),
        )?,
        charts::histogram(
            "Task progress per trial",
            "TP, % (bins of 10)",
            &progress,
            10,
            &|i| (i * 10).to_string(),
        )?,
    ])
}

/// One trial's outcome in the task table.
#[derive(Debug, Serialize)]
struct Outcome<'a> {
    key: &'a str,
    success: bool,
    top_down: Option<&'a str>,
}

/// One run's cell group of a task's row.
#[derive(Debug, Serialize)]
pub(crate) struct TaskCell<'a> {
    successes: usize,
    trials: usize,
    outcomes: Vec<Outcome<'a>>,
    tp: String,
    tp_sort: f64,
    rounds: String,
    rounds_sort: f64,
    first_error: String,
}

/// One row of the task table.
#[derive(Debug, Serialize)]
pub(crate) struct TaskRow<'a> {
    id: &'a str,
    scene: &'a str,
    split: &'a str,
    attributes: String,
    instruction: &'a str,
    failed: bool,
    runs: Vec<Option<TaskCell<'a>>>,
}

/// The trials of one task in one run, in trial order.
type TaskTrials<'a> = Vec<(&'a TrialRecord, &'a TrialFacts)>;

/// The cell group of one run's trials of a task.
fn task_cell<'a>(trials: &TaskTrials<'a>) -> TaskCell<'a> {
    let scores: Vec<TrialScore> = trials.iter().map(|(r, _)| TrialScore::of(r)).collect();
    let n = trials.len().max(1) as f64;
    let tp = scores.iter().map(|s| s.task_progress).sum::<f64>() / n;
    let rounds: Vec<String> = trials
        .iter()
        .map(|(r, _)| r.rounds_used.to_string())
        .collect();
    let mean_rounds = trials
        .iter()
        .map(|(r, _)| f64::from(r.rounds_used))
        .sum::<f64>()
        / n;
    let first_error = trials.iter().find_map(|(r, _)| {
        let trial = r.trial + 1;
        r.errors
            .first()
            .map(|e| format!("{} in round {} of trial {trial}", e.code.as_str(), e.round))
            .or_else(|| {
                r.aborted
                    .as_ref()
                    .map(|_| format!("aborted in trial {trial}"))
            })
    });
    TaskCell {
        successes: scores.iter().filter(|s| s.success).count(),
        trials: trials.len(),
        outcomes: trials
            .iter()
            .zip(&scores)
            .map(|((_, facts), score)| Outcome {
                key: &facts.key,
                success: score.success,
                top_down: facts.top_down.as_deref(),
            })
            .collect(),
        tp: table::one_decimal(tp),
        tp_sort: tp,
        rounds: rounds.join(", "),
        rounds_sort: mean_rounds,
        first_error: first_error.unwrap_or_else(|| table::UNDEFINED.to_string()),
    }
}

/// The task table: one row per task of any run (in id order), one cell group per run.
pub(crate) fn task_rows(runs: &[RunData]) -> Vec<TaskRow<'_>> {
    let mut by_task: BTreeMap<&str, Vec<TaskTrials<'_>>> = BTreeMap::new();
    for (index, run) in runs.iter().enumerate() {
        for (record, facts) in run.records.iter().zip(&run.trials) {
            let cells = by_task
                .entry(&record.task_id)
                .or_insert_with(|| vec![Vec::new(); runs.len()]);
            cells[index].push((record, facts));
        }
    }
    by_task
        .into_iter()
        .filter_map(|(id, mut cells)| {
            for trials in &mut cells {
                trials.sort_by_key(|(record, _)| record.trial);
            }
            let (record, facts) = cells.iter().find_map(|c| c.first()).copied()?;
            let runs: Vec<Option<TaskCell<'_>>> = cells
                .iter()
                .map(|trials| (!trials.is_empty()).then(|| task_cell(trials)))
                .collect();
            let failed = runs
                .iter()
                .flatten()
                .any(|cell| cell.successes < cell.trials);
            Some(TaskRow {
                id,
                scene: &facts.scene,
                split: &record.split,
                attributes: record.attributes.join(", "),
                instruction: &facts.instruction,
                failed,
                runs,
            })
        })
        .collect()
}

/// One flipped task of a comparison.
#[derive(Debug, Serialize)]
struct FlipView {
    task: String,
    a: usize,
    b: usize,
    trials: usize,
}

/// One metric's row of a comparison.
#[derive(Debug, Serialize)]
struct DifferenceRow {
    metric: String,
    a: String,
    b: String,
    difference: String,
}

/// A later run compared with the first, or why they cannot be.
#[derive(Debug, Default, Serialize)]
pub(crate) struct ComparisonView {
    a: String,
    b: String,
    error: Option<String>,
    trials: usize,
    tasks: usize,
    metrics: Vec<DifferenceRow>,
    a_only: usize,
    b_only: usize,
    p_value: String,
    flips: Vec<FlipView>,
}

/// Every run after the first compared with the first (none for one run).
pub(crate) fn comparisons(runs: &[RunData]) -> Vec<ComparisonView> {
    let Some((first, others)) = runs.split_first() else {
        return Vec::new();
    };
    others
        .iter()
        .enumerate()
        .map(|(i, other)| {
            let (a, b) = (run_letter(0), run_letter(i + 1));
            match compare(&first.records, &other.records) {
                Err(e) => ComparisonView {
                    a,
                    b,
                    error: Some(e.to_string()),
                    ..ComparisonView::default()
                },
                Ok(c) => ComparisonView {
                    a,
                    b,
                    error: None,
                    trials: c.trials,
                    tasks: c.tasks,
                    metrics: c
                        .metrics
                        .iter()
                        .map(|m| DifferenceRow {
                            metric: m.metric.clone(),
                            a: table::percent_one_decimal(m.a),
                            b: table::percent_one_decimal(m.b),
                            difference: table::difference(m.difference),
                        })
                        .collect(),
                    a_only: c.mcnemar.a_only,
                    b_only: c.mcnemar.b_only,
                    p_value: format!("{:.3e}", c.mcnemar.p_value),
                    flips: c
                        .flipped
                        .iter()
                        .map(|f| FlipView {
                            task: f.task.clone(),
                            a: f.a_successes,
                            b: f.b_successes,
                            trials: f.trials,
                        })
                        .collect(),
                },
            }
        })
        .collect()
}
