//! Progress on the terminal: a bar while trials run and a line per finished trial.

use homie::experiment::{RunObserver, TrialReport};
use homie_metrics::TrialScore;
use indicatif::{ProgressBar, ProgressState, ProgressStyle};
use std::io::Write;

/// Progress on the terminal: a bar (when drawn) and one line per finished trial.
pub(crate) struct Progress {
    bar: ProgressBar,
    /// Print a line per trial (above the bar when one is drawn).
    pub(crate) print_trials: bool,
}

impl Progress {
    /// Progress with a bar when `bar` is set (else a line per trial only).
    pub(crate) fn new(bar: bool) -> Progress {
        let bar = if bar {
            ProgressBar::new(0)
        } else {
            ProgressBar::hidden()
        };
        bar.set_style(
            ProgressStyle::with_template(
                "{bar:30} {pos}/{len} trials, {left} to go{prefix}  {elapsed_precise} (eta {eta})  \
                 {msg}",
            )
            .map(|style| {
                style.with_key(
                    "left",
                    |state: &ProgressState, w: &mut dyn std::fmt::Write| {
                        let left = state.len().unwrap_or(0).saturating_sub(state.pos());
                        let _ = write!(w, "{left}");
                    },
                )
            })
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Progress {
            bar,
            print_trials: true,
        }
    }
}

impl RunObserver for Progress {
    fn started(&mut self, trials: usize, committed: usize) {
        self.bar.set_length(trials as u64);
        if committed > 0 {
            self.bar
                .set_prefix(format!(" ({committed} committed before this run started)"));
            self.bar.set_position(committed as u64);
            self.bar.reset_eta();
        }
    }

    fn trial_finished(&mut self, report: &TrialReport) {
        let record = &report.record;
        self.bar
            .set_message(format!("{} #{}", record.task_id, record.trial + 1));
        if self.print_trials {
            let line = trial_line(report);
            if self.bar.is_hidden() {
                // A closed standard output (`homie run | head`) ends the lines, not the run.
                let mut out = std::io::stdout().lock();
                if writeln!(out, "{line}").and_then(|()| out.flush()).is_err() {
                    self.print_trials = false;
                }
            } else {
                self.bar.println(line);
            }
        }
        self.bar.inc(1);
    }

    fn finished(&mut self) {
        self.bar.finish_and_clear();
    }
}

/// One line per trial.
pub(crate) fn trial_line(report: &TrialReport) -> String {
    let record = &report.record;
    let score = TrialScore::of(record);
    let goal = match record.goal_satisfied {
        Some(true) => "goal met",
        Some(false) => "goal not met",
        None => "no goal",
    };
    let outcome = if let Some(reason) = &record.aborted {
        format!("aborted ({reason})")
    } else if score.success {
        "success".to_string()
    } else {
        "fail".to_string()
    };
    let usage = record.usage.map_or(String::new(), |u| {
        format!(
            "  {} tokens  planner {:.1} s",
            u.prompt_tokens + u.completion_tokens,
            u.latency_ms / 1000.0
        )
    });
    format!(
        "{:<10} trial {}  {:<8} TP {:.2}  rounds {:>2}  {}  {:.1} s{usage}",
        record.task_id,
        record.trial + 1,
        outcome,
        score.task_progress,
        record.rounds_used,
        goal,
        report.seconds
    )
}
