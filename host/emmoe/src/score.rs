//! Scoring runs of the original system: `exp/<model>/<task id>/<trial>/conversation.json`
//! against `EMMOE-100/data` and `name_dict.txt`.
//!
//! # The two readings
//!
//! **Reference-compatible** ([`ScoreMode::ReferenceCompatible`]) reproduces the authors'
//! notebooks (`count_TP.ipynb`, `plw_sr.ipynb`, `ser.ipynb`, `srr.ipynb`) exactly:
//! - the trajectory is the `Historical Execution:` line (the 4th line) of the last saved round,
//!   parsed by [`reference_history`](super::reference_history): action case kept, target and
//!   place lower-cased; the last round's own subtask is never scored;
//! - a successful End step is appended when the text `End` occurs anywhere in the last saved
//!   round (the task text, the analysis, a feedback sentence …); a lower-case `[end]` is no End;
//! - a step matches a keypath node when it succeeded, the actions are equal *case-sensitively*,
//!   and target and place map to the same value in the original's dictionary
//!   ([`NameDict::reference_get`]: verbatim keys, a later alias overriding an earlier one; the
//!   keypath's names are not lower-cased). A name missing from the dictionary crashes the
//!   original; here it is reported and the node does not match;
//! - SR, TP: TP = max over keypaths of greedily matched nodes / length, SR = share with TP = 1;
//! - PLWSR: L_agent = saved rounds, L_expert = lines of `info.txt` containing `Subtask`;
//! - SER: successes / trials whose last round contains `End`;
//! - SRR: in each trial's parsed history (a placeholder appended when the last round has no
//!   `End`), every failed element except the last counts as a re-plan — so a failure right
//!   before End is not one, while the last history step of a trial without End is; numerator
//!   (successful trials) and denominator (all trials) pooled;
//! - ids 1–90 are train, everything else test; trials are the folders `1`, `2`, `3`.
//!
//! **Corrected** ([`ScoreMode::Corrected`]) builds one `homie_metrics::TrialRecord` per trial
//! ([`records`](super::records)) and scores them with `homie_metrics::score`, so the definitions
//! are those of `docs/emmoe.md` §3. It differs from the reference reading in exactly these ways:
//! - steps 1 … n-1 come from the last round's history, parsed strictly
//!   ([`parse_history`](super::parse_history)); actions are read case-insensitively (`go to`,
//!   `GO TO` are Go to) and names resolved through the checked alias table after normalisation
//!   ([`NameDict::resolve`]: `Fridge`, `kitchen counter` resolve; an alias shared by several
//!   objects counts as the one the task's keypaths use; an unknown name is compared as written
//!   and reported);
//! - the last round's own subtask (its planner output) is step n: `[End]` in any letter case is a
//!   successful End (only then did the planner end the trial); any other subtask was executed
//!   but its outcome was never saved, so it is a failed step — it can match nothing, yet the
//!   re-plan after a failed step n-1 still counts;
//! - re-plans are the rounds that follow a failed round, End rounds included (a failure right
//!   before End counts);
//! - L_expert is the number of `Subtask<k>:` blocks of `info.txt` (End included), the first
//!   keypath's length when `info.txt` is unusable; L_agent is the number of saved rounds;
//! - a trial whose conversation is an empty list (round 1 never parsed) is a failed trial with no
//!   steps rather than a crash;
//! - the split is the `data/` folder the task is found in; every numeric trial folder counts.
//!
//! In both modes a malformed file is reported with file and line and its trial is skipped
//! (counted in [`ScoreReport::skipped`]); scoring never stops for it.

use super::names::NameDict;
use super::reference;
use super::{EmmoeError, Problem, Split};
use serde::Serialize;
use std::fmt::{self, Write};
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// Which reading of the original's runs to score.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ScoreMode {
    /// `docs/emmoe.md` §3 as homie scores its own runs (the default).
    Corrected,
    /// The authors' notebooks, quirks included, to reproduce published numbers.
    ReferenceCompatible,
}

impl ScoreMode {
    /// `corrected` or `reference-compatible`.
    pub fn as_str(self) -> &'static str {
        match self {
            ScoreMode::Corrected => "corrected",
            ScoreMode::ReferenceCompatible => "reference-compatible",
        }
    }
}

impl fmt::Display for ScoreMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Text that names no [`ScoreMode`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{0}` is not a scoring mode (expected `corrected` or `reference-compatible`)")]
pub struct UnknownScoreMode(pub String);

impl FromStr for ScoreMode {
    type Err = UnknownScoreMode;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        match text.trim().to_ascii_lowercase().as_str() {
            "corrected" => Ok(ScoreMode::Corrected),
            "reference-compatible" | "reference" => Ok(ScoreMode::ReferenceCompatible),
            _ => Err(UnknownScoreMode(text.to_string())),
        }
    }
}

/// The five metrics of one group of trials. Ratios are fractions in 0–1; `None` (JSON `null`)
/// when undefined (0/0).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SplitScore {
    /// Trials scored.
    pub trials: usize,
    /// Trials with TP = 1.
    pub successes: usize,
    /// Trials that ended with the planner's End (reference: whose last round contains `End`).
    pub ended: usize,
    /// Success rate.
    pub sr: Option<f64>,
    /// Path-length weighted success rate.
    pub plwsr: Option<f64>,
    /// Mean task progress.
    pub tp: Option<f64>,
    /// Success re-plan rate, pooled.
    pub srr: Option<f64>,
    /// Success end rate.
    pub ser: Option<f64>,
}

impl SplitScore {
    /// The score of no trials: every ratio undefined.
    pub fn empty() -> SplitScore {
        SplitScore {
            trials: 0,
            successes: 0,
            ended: 0,
            sr: None,
            plwsr: None,
            tp: None,
            srr: None,
            ser: None,
        }
    }

    pub(crate) fn of_summary(summary: &homie_metrics::Summary) -> SplitScore {
        SplitScore {
            trials: summary.trials,
            successes: summary.successes,
            ended: summary.ended_by_planner,
            sr: summary.sr.map(|e| e.value),
            plwsr: summary.plwsr.map(|e| e.value),
            tp: summary.tp.map(|e| e.value),
            srr: summary.srr.map(|e| e.value),
            ser: summary.ser.map(|e| e.value),
        }
    }
}

/// The scores of one model's runs. Serializes to one object: `mode`, the overall `trials`,
/// `successes`, `ended`, `sr`, `plwsr`, `tp`, `srr`, `ser`, objects `train` and `test` with the
/// same fields, `skipped` and `problems`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScoreReport {
    /// The reading used.
    pub mode: ScoreMode,
    /// All trials.
    #[serde(flatten)]
    pub overall: SplitScore,
    /// Trials of train tasks.
    pub train: SplitScore,
    /// Trials of test tasks.
    pub test: SplitScore,
    /// Trial folders found but not scored (see `problems`).
    pub skipped: usize,
    /// Everything malformed, missing or unknown, in discovery order.
    pub problems: Vec<Problem>,
}

/// Scores the runs in `exp` (one model's folder, `exp/<model>`, holding `<task id>/<trial>/
/// conversation.json`) against the tasks in `data` (`EMMOE-100/data`, holding `train/` and
/// `test/`) and the aliases in `names` (`name_dict.txt`).
///
/// Errors only when `exp`, `data` or `names` cannot be read at all; everything else is a
/// [`Problem`] in the report.
pub fn score(
    exp: &Path,
    data: &Path,
    names: &Path,
    mode: ScoreMode,
) -> Result<ScoreReport, EmmoeError> {
    match mode {
        ScoreMode::Corrected => {
            let runs = super::records(exp, data, names)?;
            let metrics = homie_metrics::score(&runs.records);
            let split = |name: &str| {
                metrics
                    .by_split
                    .get(name)
                    .map_or_else(SplitScore::empty, SplitScore::of_summary)
            };
            Ok(ScoreReport {
                mode,
                overall: SplitScore::of_summary(&metrics.overall),
                train: split("train"),
                test: split("test"),
                skipped: runs.skipped,
                problems: runs.problems,
            })
        }
        ScoreMode::ReferenceCompatible => reference::score(exp, data, names),
    }
}

/// One trial folder found under `exp`.
#[derive(Debug, Clone)]
pub(crate) struct TrialFile {
    /// The task folder's name, verbatim.
    pub task: String,
    /// The task id it parses to.
    pub id: i64,
    /// The trial number.
    pub trial: i64,
    /// `…/conversation.json`.
    pub path: PathBuf,
}

/// The trials under `exp`, sorted by task id and trial. `reference` limits trials to the folders
/// `1`–`3`, as the notebooks do. Folders that cannot be used are reported; `skipped` counts the
/// trial folders among them.
pub(crate) fn discover(
    exp: &Path,
    reference: bool,
    problems: &mut Vec<Problem>,
    skipped: &mut usize,
) -> Result<Vec<TrialFile>, EmmoeError> {
    let tasks = super::sorted_entries(exp).map_err(|message| EmmoeError::Read {
        path: exp.to_path_buf(),
        message,
    })?;
    let mut out = Vec::new();
    for (name, path) in tasks {
        if !path.is_dir() {
            problems.push(Problem::new(&path, 0, "", "not a task folder; ignored"));
            continue;
        }
        let Some(id) = super::parse_id(&name) else {
            problems.push(Problem::new(
                &path,
                0,
                "",
                "the task folder's name is not a task id; ignored",
            ));
            continue;
        };
        if !(1..=100).contains(&id) {
            problems.push(Problem::new(
                &path,
                0,
                "",
                format!(
                    "task id {id} is outside EMMOE-100's 1–100; scored as a {} task",
                    Split::of_id(id).as_str()
                ),
            ));
        }
        let trials = match super::sorted_entries(&path) {
            Ok(trials) => trials,
            Err(message) => {
                problems.push(Problem::new(
                    &path,
                    0,
                    "",
                    format!("cannot read the task folder: {message}"),
                ));
                continue;
            }
        };
        for (trial_name, trial_path) in trials {
            let trial = super::parse_id(&trial_name).filter(|t| *t >= 1);
            let Some(trial) = trial.filter(|_| trial_path.is_dir()) else {
                problems.push(Problem::new(
                    &trial_path,
                    0,
                    "",
                    "not a trial folder (a positive number); ignored",
                ));
                continue;
            };
            if reference && !(1..=3).contains(&trial) {
                problems.push(Problem::new(
                    &trial_path,
                    0,
                    "",
                    "the reference notebooks read trials 1–3 only; ignored",
                ));
                continue;
            }
            let conversation = trial_path.join("conversation.json");
            if !conversation.is_file() {
                problems.push(Problem::new(
                    &conversation,
                    0,
                    "",
                    "missing; trial not scored",
                ));
                *skipped += 1;
                continue;
            }
            out.push(TrialFile {
                task: name.clone(),
                id,
                trial,
                path: conversation,
            });
        }
    }
    Ok(out)
}

/// Checks that `data` holds a `train` or `test` folder.
pub(crate) fn check_data(data: &Path) -> Result<(), EmmoeError> {
    std::fs::read_dir(data).map_err(|e| EmmoeError::Read {
        path: data.to_path_buf(),
        message: e.to_string(),
    })?;
    if data.join("train").is_dir() || data.join("test").is_dir() {
        Ok(())
    } else {
        Err(EmmoeError::NoData {
            path: data.to_path_buf(),
        })
    }
}

/// The folder of task `name` (id `id`) in `split` under `data`: the name as written, else the
/// id in decimal (the notebooks use both spellings).
pub(crate) fn task_folder(data: &Path, split: Split, name: &str, id: i64) -> Option<PathBuf> {
    let base = data.join(split.as_str());
    [base.join(name), base.join(id.to_string())]
        .into_iter()
        .find(|p| p.is_dir())
}

/// Reads `names`, fatal only when it cannot be read.
pub(crate) fn read_names(names: &Path) -> Result<NameDict, EmmoeError> {
    NameDict::read(names)
}

/// A ratio as a percentage with two decimals, or `—`.
fn percent(value: Option<f64>) -> String {
    value.map_or_else(|| "—".to_string(), |v| format!("{:.2}", v * 100.0))
}

/// Renders `report` as a fixed-width table (percentages with two decimals, `—` when undefined)
/// followed by the problems, one per line.
pub fn render_table(report: &ScoreReport) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "EMMOE scores ({}): {} trials scored, {} skipped",
        report.mode, report.overall.trials, report.skipped
    );
    let _ = writeln!(
        out,
        "{:<8} {:>6} {:>7} {:>7} {:>7} {:>7} {:>7}",
        "group", "trials", "SR %", "PLWSR %", "TP %", "SRR %", "SER %"
    );
    for (label, s) in [
        ("overall", &report.overall),
        ("train", &report.train),
        ("test", &report.test),
    ] {
        let _ = writeln!(
            out,
            "{:<8} {:>6} {:>7} {:>7} {:>7} {:>7} {:>7}",
            label,
            s.trials,
            percent(s.sr),
            percent(s.plwsr),
            percent(s.tp),
            percent(s.srr),
            percent(s.ser),
        );
    }
    if !report.problems.is_empty() {
        let _ = writeln!(out, "\nproblems ({}):", report.problems.len());
        for problem in &report.problems {
            let _ = writeln!(out, "  {problem}");
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_parse_and_serialize() {
        assert_eq!("corrected".parse(), Ok(ScoreMode::Corrected));
        assert_eq!(
            "Reference-Compatible".parse(),
            Ok(ScoreMode::ReferenceCompatible)
        );
        assert!("exact".parse::<ScoreMode>().is_err());
        let json = serde_json::to_string(&ScoreMode::ReferenceCompatible).expect("json");
        assert_eq!(json, "\"reference-compatible\"");
    }

    #[test]
    fn report_serializes_flat_with_nulls() {
        let report = ScoreReport {
            mode: ScoreMode::Corrected,
            overall: SplitScore::empty(),
            train: SplitScore::empty(),
            test: SplitScore {
                trials: 2,
                successes: 1,
                ended: 1,
                sr: Some(0.5),
                plwsr: Some(0.25),
                tp: Some(0.75),
                srr: None,
                ser: Some(1.0),
            },
            skipped: 1,
            problems: vec![Problem::new("a.json", 3, "conversation", "bad")],
        };
        let json = serde_json::to_value(&report).expect("json");
        assert_eq!(json["mode"], "corrected");
        assert!(json["sr"].is_null());
        assert_eq!(json["trials"], 0);
        assert_eq!(json["test"]["sr"], 0.5);
        assert!(json["test"]["srr"].is_null());
        assert_eq!(json["problems"][0]["line"], 3);
        assert_eq!(json["problems"][0]["file"], "a.json");
        let table = render_table(&report);
        assert!(
            table.contains("test          2   50.00   25.00   75.00       —  100.00"),
            "{table}"
        );
        assert!(
            table.contains("a.json:3: field `conversation`: bad"),
            "{table}"
        );
    }
}
