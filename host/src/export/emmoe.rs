//! A run in the original EMMOE-100 layout (EMMOE.md §4), so `homie emmoe score` and the authors'
//! notebooks score a homie run:
//!
//! ```text
//! <out>/exp/<planner>/<id>/<trial>/conversation.json   one string per parsed round
//! <out>/data/<split>/<id>/keypath.json                  the task's keypaths
//! <out>/data/<split>/<id>/info.txt                      its text and expert demonstration
//! <out>/name_dict.txt                                   every name, standing for itself
//! <out>/tasks.json                                      [{"id": numeric id, "task": homie id}]
//! ```
//!
//! EMMOE's tasks are numbered: a task id `t<digits>` (or digits) keeps its number when every
//! task's does and they are distinct; otherwise the tasks are numbered 1, 2, … in id order.
//! A round is saved as the original saved it, only when its answer parsed:
//! `"USER:\n" + round instruction + "ASSISTANT:\n" + answer + "\n"`. The expert demonstration
//! is the task's first keypath (homie's default expert); a task whose journals give another
//! expert length has no `info.txt` written, and is counted as skipped.
//!
//! The export is written into `<out>.partial/` and renamed into place when whole.

use super::records::{Conversation, KeypathFile, TaskNumber};
use super::writer::failed;
use super::{ExportError, ExportReport};
use crate::experiment::manifest::Manifest;
use crate::experiment::merge::MergeError;
use crate::experiment::records::{journal_lines, journal_paths, run_setup};
use crate::journal::{self, JournalLine};
use crate::safe_name;
use homie_metrics::TrialRecord;
use homie_plugin_api::{Action, Subtask};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Why a task has no `info.txt`.
pub(crate) const OTHER_EXPERT: &str =
    "a task whose expert demonstration is not its first keypath (the journals do not hold it)";

/// Why a round is not saved (the original saved parsed rounds only).
pub(crate) const UNPARSED: &str = "a round whose answer did not parse";

/// Writes `text` to `path`, creating its folder.
fn write(path: &Path, text: &str) -> Result<(), ExportError> {
    if let Some(folder) = path.parent() {
        std::fs::create_dir_all(folder).map_err(failed(folder))?;
    }
    Ok(std::fs::write(path, text).map_err(failed(path))?)
}

/// The number of a task id `t<digits>` or `<digits>`.
fn number_of(id: &str) -> Option<u32> {
    let digits = id.strip_prefix('t').unwrap_or(id);
    (!digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()))
        .then(|| digits.parse().ok())
        .flatten()
}

/// EMMOE's numeric id of each task id (see the module documentation).
pub(crate) fn numeric_ids<'a>(ids: impl IntoIterator<Item = &'a str>) -> BTreeMap<String, u32> {
    let ids: BTreeSet<&str> = ids.into_iter().collect();
    let numbers: BTreeSet<u32> = ids.iter().filter_map(|id| number_of(id)).collect();
    let own = numbers.len() == ids.len() && !numbers.contains(&0);
    ids.iter()
        .zip(1u32..)
        .map(|(id, index)| {
            let number = if own { number_of(id) } else { None };
            (id.to_string(), number.unwrap_or(index))
        })
        .collect()
}

/// The saved rounds of a journal, as the original's `conversation.json` strings.
fn conversation(lines: &[JournalLine], skipped: &mut BTreeMap<String, usize>) -> Vec<String> {
    journal::rounds(lines)
        .filter_map(|round| {
            let answer = round
                .parsed
                .as_ref()
                .and(round.asks.last())
                .and_then(|ask| Some((ask.prompt.as_str(), ask.response.as_deref()?)));
            if answer.is_none() {
                *skipped.entry(UNPARSED.to_string()).or_insert(0) += 1;
            }
            let (prompt, response) = answer?;
            let newline = if prompt.ends_with('\n') { "" } else { "\n" };
            Some(format!("USER:\n{prompt}{newline}ASSISTANT:\n{response}\n"))
        })
        .collect()
}

/// The skill bound to each action in the run's `config.toml` (`[skills]`).
fn skill_bindings(config: &str) -> BTreeMap<Action, String> {
    let table: toml::Table = config.parse().unwrap_or_default();
    let skills = table.get("skills").and_then(toml::Value::as_table);
    Action::ALL
        .iter()
        .filter_map(|&action| {
            let key = match action {
                Action::GoTo => "go_to",
                Action::Pick => "pick",
                Action::Put => "put",
                Action::Open => "open",
                Action::Close => "close",
                Action::End => return None,
            };
            let name = skills?.get(key)?.as_str()?;
            Some((action, name.to_string()))
        })
        .collect()
}

/// The `info.txt` of a task: its instruction and `expert` as the demonstration, each step with
/// the model bound to its action and the object held when it is issued.
fn info_text(instruction: &str, expert: &[Subtask], models: &BTreeMap<Action, String>) -> String {
    let mut text = format!("Task: {instruction}\n");
    let mut held: Option<&str> = None;
    for (k, step) in expert.iter().enumerate() {
        let number = k + 1;
        if step.action == Action::End {
            text.push_str(&format!("\nSubtask{number}: [End]\n"));
            continue;
        }
        let model = models
            .get(&step.action)
            .map_or(String::new(), |m| format!(" ({m})"));
        text.push_str(&format!(
            "\nSubtask{number}: {step}{model}\nAnalysis: None\nFeedback: None\nInventory: {}\n",
            held.unwrap_or("None")
        ));
        match step.action {
            Action::Pick => held = step.target.as_deref(),
            Action::Put => held = None,
            _ => {}
        }
    }
    text
}

/// Every name a record's keypaths and steps use.
fn names_of(record: &TrialRecord, names: &mut BTreeSet<String>) {
    let keypath_names = record
        .keypaths
        .iter()
        .flatten()
        .flat_map(|node| [&node.target, &node.place]);
    let step_names = record.steps.iter().flat_map(|s| [&s.target, &s.place]);
    names.extend(keypath_names.chain(step_names).flatten().cloned());
}

/// The run's manifest (its planner's name checked for use in a path) and configuration.
fn setup(run: &Path) -> Result<(Manifest, String), ExportError> {
    let (manifest, config) = run_setup(run)?;
    if !safe_name::is_safe(&manifest.planner) {
        let message = format!("the planner's name {}", safe_name::RULE);
        let path = run.join("manifest.json");
        return Err(MergeError::Unreadable { path, message }.into());
    }
    Ok((manifest, config))
}

/// Writes the task files of `record` (its first trial seen) under `data`.
fn write_task(
    data: &Path,
    number: u32,
    instruction: &str,
    record: &TrialRecord,
    models: &BTreeMap<Action, String>,
    skipped: &mut BTreeMap<String, usize>,
) -> Result<(), ExportError> {
    let folder = data.join(&record.split).join(number.to_string());
    let keypaths = KeypathFile(
        record
            .keypaths
            .iter()
            .map(|path| path.iter().map(Subtask::to_string).collect())
            .collect(),
    );
    let text = serde_json::to_string_pretty(&keypaths).unwrap_or_default() + "\n";
    write(&folder.join("keypath.json"), &text)?;
    match record.keypaths.first() {
        Some(expert) if expert.len() == record.expert_length => write(
            &folder.join("info.txt"),
            &info_text(instruction, expert, models),
        ),
        _ => {
            *skipped.entry(OTHER_EXPERT.to_string()).or_insert(0) += 1;
            Ok(())
        }
    }
}

/// Exports `run` in EMMOE's layout into the folder `out` (which must not exist, or be empty).
pub fn export(run: &Path, out: &Path) -> Result<ExportReport, ExportError> {
    let (manifest, config) = setup(run)?;
    let paths = journal_paths(run)?;
    let occupied = std::fs::read_dir(out).is_ok_and(|mut entries| entries.next().is_some());
    if occupied || out.is_file() {
        return Err(ExportError::Occupied(out.to_path_buf()));
    }
    let mut name = out.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    let staging = out.with_file_name(name);
    if staging.exists() {
        std::fs::remove_dir_all(&staging).map_err(failed(&staging))?;
    }
    let ids = numeric_ids(manifest.tasks.iter().map(|t| t.id.as_str()));
    let models = skill_bindings(&config);
    let exp = staging.join("exp").join(&manifest.planner);
    let (mut skipped, mut names, mut written) = (BTreeMap::new(), BTreeSet::new(), BTreeSet::new());
    for path in &paths {
        let lines = journal_lines(path)?;
        let unreadable = |message: &str| MergeError::Unreadable {
            path: path.clone(),
            message: message.to_string(),
        };
        let ends = journal::ends(&lines).map_err(unreadable)?;
        let (instruction, record) = (ends.instruction, ends.record);
        let number = *ids
            .get(&record.task_id)
            .ok_or_else(|| unreadable("a task the manifest does not list"))?;
        if !crate::task::SPLITS.contains(&record.split.as_str()) {
            return Err(unreadable("a split other than train and test").into());
        }
        let rounds = Conversation(conversation(&lines, &mut skipped));
        let text = serde_json::to_string_pretty(&rounds).unwrap_or_default() + "\n";
        let trial = (record.trial + 1).to_string();
        write(
            &exp.join(number.to_string())
                .join(trial)
                .join("conversation.json"),
            &text,
        )?;
        if written.insert(number) {
            let data = staging.join("data");
            write_task(&data, number, instruction, record, &models, &mut skipped)?;
        }
        names_of(record, &mut names);
    }
    // Groups of three lines, the blank one between groups only (a blank last line would read
    // as a group without aliases).
    let groups: Vec<String> = names.iter().map(|n| format!("{n}:\n{n}\n")).collect();
    let dict = groups.join("\n");
    write(&staging.join("name_dict.txt"), &dict)?;
    let mut table: Vec<TaskNumber> = ids
        .iter()
        .map(|(task, &id)| TaskNumber {
            id,
            task: task.clone(),
        })
        .collect();
    table.sort_by_key(|entry| entry.id);
    let text = serde_json::to_string_pretty(&table).unwrap_or_default() + "\n";
    write(&staging.join("tasks.json"), &text)?;
    if out.exists() {
        std::fs::remove_dir(out).map_err(failed(out))?;
    }
    std::fs::rename(&staging, out).map_err(failed(out))?;
    Ok(ExportReport {
        out: out.to_path_buf(),
        records: paths.len(),
        trials: paths.len(),
        skipped,
        also: vec![
            out.join("data"),
            out.join("name_dict.txt"),
            out.join("tasks.json"),
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn task_numbers_are_kept_when_every_id_has_a_distinct_one() {
        let ids = numeric_ids(["t001", "t012", "t100"]);
        assert_eq!(ids["t012"], 12);
        let ids = numeric_ids(["t001", "kitchen", "t007"]);
        let numbers = (ids["kitchen"], ids["t001"], ids["t007"]);
        assert_eq!(numbers, (1, 2, 3), "numbered in id order");
        assert_eq!(numeric_ids(["t1", "t01"]).len(), 2);
        assert_eq!(
            numeric_ids(["t1", "t01"])["t1"],
            2,
            "the same number twice: renumbered"
        );
    }

    #[test]
    fn the_demonstration_names_each_step_its_model_and_what_is_held() {
        let expert = [
            Subtask::new(Action::GoTo, "apple"),
            Subtask::new(Action::Pick, "apple"),
            Subtask::put("apple", "table"),
            Subtask::end(),
        ];
        let models = skill_bindings("[skills]\ngo_to = \"navigate\"\npick = \"pick\"\n");
        let text = info_text("Bring the apple.", &expert, &models);
        assert!(
            text.starts_with("Task: Bring the apple.\n\nSubtask1: [Go to, apple] (navigate)\n")
        );
        assert!(text.contains(
            "Subtask3: [Put, apple, table]\nAnalysis: None\nFeedback: None\nInventory: apple\n"
        ));
        assert!(text.ends_with("\nSubtask4: [End]\n"), "{text}");
    }
}
