//! The corrected reading of the original's runs: one `homie_metrics::TrialRecord` per trial (see
//! the module documentation of [`score`](mod@super::score) for how it differs from the
//! reference reading).

use super::conversation::{
    RawRound, output_subtask, parse_history, parse_round, read_conversation,
};
use super::info::parse_info;
use super::keypath::read_keypaths;
use super::names::{NameDict, Resolution};
use super::score::{TrialFile, check_data, discover, read_names, task_folder};
use super::{EmmoeError, Problem, Split, attributes_of, read_text};
use homie_metrics::{Step, TrialRecord};
use homie_plugin_api::{Action, Subtask, SubtaskParseError};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The trials of one model's runs, read the corrected way.
#[derive(Debug, Clone, PartialEq)]
pub struct Runs {
    /// One record per scored trial, sorted by task id and trial; names canonical.
    pub records: Vec<TrialRecord>,
    /// Trial folders found but not scored.
    pub skipped: usize,
    /// Everything malformed, missing or unknown.
    pub problems: Vec<Problem>,
}

/// A task's data as the corrected reading needs it.
#[derive(Debug, Clone)]
struct TaskData {
    split: Split,
    keypaths: Vec<Vec<Subtask>>,
    /// Canonical names the keypaths use (preferred for shared aliases).
    names: BTreeSet<String>,
    expert_length: usize,
    attributes: Vec<String>,
}

/// Reads the runs in `exp` (one model's folder) against `data` and `names` the corrected way,
/// as `homie_metrics` records ready for `homie_metrics::score` — use this for the full
/// `MetricsReport` (per attribute, …). [`score`](super::score()) uses it for
/// [`ScoreMode::Corrected`](super::ScoreMode::Corrected).
pub fn records(exp: &Path, data: &Path, names: &Path) -> Result<Runs, EmmoeError> {
    let dict = read_names(names)?;
    check_data(data)?;
    let mut problems = dict.problems.clone();
    let mut skipped = 0;
    let trials = discover(exp, false, &mut problems, &mut skipped)?;
    let mut tasks: BTreeMap<String, Option<TaskData>> = BTreeMap::new();
    let mut records = Vec::new();
    for trial in trials {
        let task = tasks
            .entry(trial.task.clone())
            .or_insert_with(|| load_task(data, &trial, &dict, &mut problems));
        let Some(task) = task.as_ref() else {
            problems.push(Problem::new(
                &trial.path,
                0,
                "",
                "the task's keypaths cannot be read; trial not scored",
            ));
            skipped += 1;
            continue;
        };
        match trial_record(&trial, task, &dict, &mut problems) {
            Ok(record) => records.push(record),
            Err(problem) => {
                problems.push(problem);
                skipped += 1;
            }
        }
    }
    Ok(Runs {
        records,
        skipped,
        problems,
    })
}

/// Loads a task's keypaths, L_expert and attributes; `None` (with problems) when it has no
/// usable keypath.
fn load_task(
    data: &Path,
    trial: &TrialFile,
    dict: &NameDict,
    problems: &mut Vec<Problem>,
) -> Option<TaskData> {
    let by_id = Split::of_id(trial.id);
    let other = match by_id {
        Split::Train => Split::Test,
        Split::Test => Split::Train,
    };
    let Some((split, folder)) = [by_id, other]
        .into_iter()
        .find_map(|s| task_folder(data, s, &trial.task, trial.id).map(|f| (s, f)))
    else {
        problems.push(Problem::new(
            data,
            0,
            "",
            format!("no folder for task {} in train/ or test/", trial.task),
        ));
        return None;
    };
    if split != by_id {
        problems.push(Problem::new(
            &folder,
            0,
            "",
            format!(
                "task {} is in {}/, but ids 1–90 are train and the rest test; scored as {}",
                trial.task,
                split.as_str(),
                split.as_str()
            ),
        ));
    }
    let file = folder.join("keypath.json");
    let text = match read_text(&file) {
        Ok(text) => text,
        Err(message) => {
            problems.push(Problem::new(
                &file,
                0,
                "",
                format!("cannot read: {message}"),
            ));
            return None;
        }
    };
    let raw = match read_keypaths(&file, &text) {
        Ok(raw) => raw,
        Err(problem) => {
            problems.push(problem);
            return None;
        }
    };
    let keypaths = raw.resolved(problems, "keypath not used", |subtask, report| {
        canonical_subtask(subtask, dict, &BTreeSet::new(), |name, resolution| {
            if let Some(message) = resolution.note(name) {
                report(message);
            }
        })
    });
    if keypaths.is_empty() {
        return None;
    }
    let names: BTreeSet<String> = keypaths
        .iter()
        .flat_map(|path: &Vec<Subtask>| path.iter())
        .flat_map(|s: &Subtask| [s.target.clone(), s.place.clone()])
        .flatten()
        .collect();
    let info_file = folder.join("info.txt");
    let first_len = keypaths.first().map_or(0, Vec::len);
    let expert_length = match read_text(&info_file) {
        Ok(text) => match parse_info(&info_file, &text) {
            Ok(info) => info.steps.len(),
            Err(problem) => {
                problems.push(Problem {
                    message: format!(
                        "{}; L_expert taken from the first keypath ({first_len})",
                        problem.message
                    ),
                    ..problem
                });
                first_len
            }
        },
        Err(message) => {
            problems.push(Problem::new(
                &info_file,
                0,
                "",
                format!(
                    "cannot read: {message}; L_expert taken from the first keypath ({first_len})"
                ),
            ));
            first_len
        }
    };
    Some(TaskData {
        split,
        keypaths,
        names,
        expert_length,
        attributes: attributes_of(trial.id),
    })
}

/// `subtask` with canonical names; `note` hears every resolution.
pub(crate) fn canonical_subtask(
    subtask: &Subtask,
    dict: &NameDict,
    prefer: &BTreeSet<String>,
    mut note: impl FnMut(&str, &Resolution),
) -> Subtask {
    let mut resolve = |name: &Option<String>| {
        name.as_ref().map(|n| {
            let resolution = dict.resolve(n, prefer);
            note(n, &resolution);
            resolution.name().to_string()
        })
    };
    let target = resolve(&subtask.target);
    let place = resolve(&subtask.place);
    Subtask {
        action: subtask.action,
        target,
        place,
    }
}

/// Builds the record of one trial; an error when its conversation cannot be read.
fn trial_record(
    trial: &TrialFile,
    task: &TaskData,
    dict: &NameDict,
    problems: &mut Vec<Problem>,
) -> Result<TrialRecord, Problem> {
    let file = &trial.path;
    let text =
        read_text(file).map_err(|m| Problem::new(file, 0, "", format!("cannot read: {m}")))?;
    let rounds = read_conversation(file, &text).map_err(|p| Problem {
        message: format!("{}; trial not scored", p.message),
        ..p
    })?;
    let mut steps = Vec::new();
    let mut ended = false;
    if let Some(last_raw) = rounds.last() {
        let not_scored = |p: Problem| Problem {
            message: format!("{}; trial not scored", p.message),
            ..p
        };
        let last = parse_round(file, last_raw).map_err(not_scored)?;
        let entries =
            parse_history(file, last.line, last.number, &last.history).map_err(not_scored)?;
        check_earlier_rounds(file, &rounds, &entries, problems);
        if entries.len() + 1 != rounds.len() {
            problems.push(Problem::new(
                file,
                last.line,
                "Historical Execution",
                format!(
                    "round {}: the history lists {} rounds, but {} rounds precede it; the history is used",
                    last.number,
                    entries.len(),
                    rounds.len() - 1
                ),
            ));
        }
        let mut reader = StepReader {
            file,
            dict,
            prefer: &task.names,
            problems,
            unknown: BTreeSet::new(),
        };
        for entry in &entries {
            steps.push(reader.step(&entry.text, entry.success, last_raw, "Historical Execution"));
        }
        match output_subtask(&last.output) {
            Some(text) if first_action(&text) == Some(Action::End) => {
                steps.push(Step::end(true));
                ended = true;
            }
            Some(text) => steps.push(reader.step(&text, false, last_raw, "ASSISTANT")),
            None => {
                reader.problems.push(Problem::new(
                    file,
                    last_raw.line,
                    "ASSISTANT",
                    format!(
                        "round {}: no `Subtask:` in the planner output; counted as a failed step",
                        last_raw.number
                    ),
                ));
                steps.push(placeholder(&last.output));
            }
        }
    }
    Ok(TrialRecord {
        task_id: trial.task.clone(),
        trial: u32::try_from(trial.trial).unwrap_or(u32::MAX),
        split: task.split.as_str().to_string(),
        attributes: task.attributes.clone(),
        keypaths: task.keypaths.clone(),
        expert_length: task.expert_length,
        steps,
        rounds_used: u32::try_from(rounds.len()).unwrap_or(u32::MAX),
        ended_by_planner: ended,
        goal_satisfied: None,
        errors: Vec::new(),
        attempts: Vec::new(),
        aborted: None,
        usage: None,
    })
}

/// Checks that each earlier round's own subtask is the one the last round's history lists for
/// it; a mismatch (or an earlier round that does not parse) is reported, and the history is used.
fn check_earlier_rounds(
    file: &Path,
    rounds: &[RawRound],
    entries: &[super::HistoryEntry],
    problems: &mut Vec<Problem>,
) {
    let words = |t: &str| inner(t).split_whitespace().collect::<Vec<_>>().join(" ");
    for (raw, entry) in rounds.iter().zip(entries) {
        let round = match parse_round(file, raw) {
            Ok(round) => round,
            Err(problem) => {
                problems.push(Problem {
                    message: format!("{}; the last round's history is used", problem.message),
                    ..problem
                });
                continue;
            }
        };
        let own = output_subtask(&round.output).map(|t| words(&t));
        if own.as_deref() != Some(words(&entry.text).as_str()) {
            problems.push(Problem::new(
                file,
                raw.line,
                "ASSISTANT",
                format!(
                    "round {}: the planner output says `{}`, the last round's history says `{}`; \
                     the history is used",
                    raw.number,
                    own.as_deref().unwrap_or("no subtask"),
                    entry.text
                ),
            ));
        }
    }
}

/// The inside of a subtask text: surrounding brackets removed.
fn inner(text: &str) -> &str {
    text.trim().trim_start_matches('[').trim_end_matches(']')
}

/// The action a subtask text starts with, in any letter case.
fn first_action(text: &str) -> Option<Action> {
    Subtask::split_parts(inner(text))
        .first()
        .and_then(|a| Action::parse(a))
}

/// A failed step standing for a subtask that cannot be read: it never matches a node, and it
/// keeps the re-plan count right. Its action is End with the raw text as target.
fn placeholder(text: &str) -> Step {
    Step {
        action: Action::End,
        target: Some(text.trim().to_string()),
        place: None,
        success: false,
    }
}

/// Reads subtask texts of one trial into steps, reporting what cannot be read.
struct StepReader<'a> {
    file: &'a Path,
    dict: &'a NameDict,
    prefer: &'a BTreeSet<String>,
    problems: &'a mut Vec<Problem>,
    /// Unknown names already reported for this trial.
    unknown: BTreeSet<String>,
}

impl StepReader<'_> {
    fn step(&mut self, text: &str, success: bool, round: &RawRound, field: &str) -> Step {
        let parts = Subtask::split_parts(inner(text));
        let subtask = match Subtask::from_parts(&parts) {
            Ok(subtask) => subtask,
            Err(SubtaskParseError::Arity { action, .. }) => {
                self.problems.push(Problem::new(
                    self.file,
                    round.line,
                    field,
                    format!(
                        "round {}: `{text}` has the wrong number of arguments for {action}; compared as written",
                        round.number
                    ),
                ));
                Subtask {
                    action,
                    target: parts.get(1).cloned(),
                    place: parts.get(2).cloned(),
                }
            }
            Err(e) => {
                self.problems.push(Problem::new(
                    self.file,
                    round.line,
                    field,
                    format!(
                        "round {}: `{text}`: {e}; counted as a failed step",
                        round.number
                    ),
                ));
                return placeholder(text);
            }
        };
        let (file, line, number) = (self.file, round.line, round.number);
        let problems = &mut *self.problems;
        let unknown = &mut self.unknown;
        let canonical = canonical_subtask(&subtask, self.dict, self.prefer, |name, resolution| {
            if let Resolution::Unknown(n) = resolution
                && unknown.insert(n.clone())
            {
                problems.push(Problem::new(
                    file,
                    line,
                    field,
                    format!("round {number}: `{name}` is not in the alias file; compared as `{n}`"),
                ));
            }
        });
        Step::from_subtask(&canonical, success)
    }
}
