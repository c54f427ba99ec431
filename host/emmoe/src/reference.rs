//! The authors' notebooks, reproduced: see the module documentation of
//! [`score`](mod@super::score) for every rule and quirk.

use super::conversation::{ReferenceStep, read_conversation, reference_history};
use super::info::reference_expert_length;
use super::keypath::{KeyNode, read_keypaths_lenient};
use super::names::NameDict;
use super::score::{
    ScoreMode, ScoreReport, SplitScore, TrialFile, check_data, discover, read_names, task_folder,
};
use super::{EmmoeError, Problem, Split, read_text};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A task's data as the notebooks read it.
#[derive(Debug, Clone)]
struct TaskData {
    keypath_file: PathBuf,
    keypaths: Vec<Vec<KeyNode>>,
    /// Lines of `info.txt` containing `Subtask`; 0 when it cannot be read.
    expert_lines: usize,
}

/// One trial, scored the notebooks' way.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Trial {
    pub split: Split,
    pub tp: f64,
    pub success: bool,
    /// `End` occurs in the last saved round.
    pub ended: bool,
    /// The PLWSR term: L_expert / max(L_agent, L_expert) for a success, else 0.
    pub plw: f64,
    pub replans: usize,
}

/// Reports each missing alias once per file.
struct Missing<'a> {
    problems: &'a mut Vec<Problem>,
    seen: BTreeSet<(PathBuf, String)>,
}

impl Missing<'_> {
    fn report(&mut self, file: &Path, line: usize, field: &str, name: &str) {
        if self.seen.insert((file.to_path_buf(), name.to_string())) {
            self.problems.push(Problem::new(
                file,
                line,
                field,
                format!(
                    "`{name}` is not in the alias file (the original raises KeyError here); \
                     treated as no match"
                ),
            ));
        }
    }
}

/// Scores the runs the notebooks' way.
pub(crate) fn score(exp: &Path, data: &Path, names: &Path) -> Result<ScoreReport, EmmoeError> {
    let dict = read_names(names)?;
    check_data(data)?;
    let mut problems = dict.problems.clone();
    let mut skipped = 0;
    let trials = discover(exp, true, &mut problems, &mut skipped)?;
    let mut tasks: BTreeMap<String, Option<TaskData>> = BTreeMap::new();
    let mut scored = Vec::new();
    let mut seen = BTreeSet::new();
    for trial in trials {
        let task = tasks
            .entry(trial.task.clone())
            .or_insert_with(|| load_task(data, &trial, &mut problems));
        let Some(task) = task.as_ref() else {
            problems.push(Problem::new(
                &trial.path,
                0,
                "",
                "the task's keypath.json cannot be read (the original crashes); trial not scored",
            ));
            skipped += 1;
            continue;
        };
        let mut missing = Missing {
            problems: &mut problems,
            seen: std::mem::take(&mut seen),
        };
        let result = score_trial(&trial, task, &dict, &mut missing);
        seen = missing.seen;
        match result {
            Ok(t) => scored.push(t),
            Err(problem) => {
                problems.push(problem);
                skipped += 1;
            }
        }
    }
    let group = |split: Option<Split>| {
        aggregate(scored.iter().filter(|t| split.is_none_or(|s| t.split == s)))
    };
    Ok(ScoreReport {
        mode: ScoreMode::ReferenceCompatible,
        overall: group(None),
        train: group(Some(Split::Train)),
        test: group(Some(Split::Test)),
        skipped,
        problems,
    })
}

/// `data/<train|test by id>/<task>/keypath.json` and `info.txt`.
fn load_task(data: &Path, trial: &TrialFile, problems: &mut Vec<Problem>) -> Option<TaskData> {
    let split = Split::of_id(trial.id);
    let Some(folder) = task_folder(data, split, &trial.task, trial.id) else {
        problems.push(Problem::new(
            data.join(split.as_str()),
            0,
            "",
            format!(
                "no folder for task {} (the notebooks look in {}/ by id); its trials are not scored",
                trial.task,
                split.as_str()
            ),
        ));
        return None;
    };
    let keypath_file = folder.join("keypath.json");
    let keypaths = match read_text(&keypath_file) {
        Ok(text) => match read_keypaths_lenient(&keypath_file, &text) {
            Ok(k) => k.paths,
            Err(problem) => {
                problems.push(problem);
                return None;
            }
        },
        Err(message) => {
            problems.push(Problem::new(
                &keypath_file,
                0,
                "",
                format!("cannot read: {message}"),
            ));
            return None;
        }
    };
    let info_file = folder.join("info.txt");
    let expert_lines = match read_text(&info_file) {
        Ok(text) => reference_expert_length(&text),
        Err(message) => {
            problems.push(Problem::new(
                &info_file,
                0,
                "",
                format!("cannot read: {message}; L_expert counts as 0 (the original crashes on a success)"),
            ));
            0
        }
    };
    Some(TaskData {
        keypath_file,
        keypaths,
        expert_lines,
    })
}

/// One trial: TP, success, End, PLWSR term and re-plans.
fn score_trial(
    trial: &TrialFile,
    task: &TaskData,
    dict: &NameDict,
    missing: &mut Missing<'_>,
) -> Result<Trial, Problem> {
    let file = &trial.path;
    let text =
        read_text(file).map_err(|m| Problem::new(file, 0, "", format!("cannot read: {m}")))?;
    let rounds = read_conversation(file, &text).map_err(|p| Problem {
        message: format!("{}; trial not scored", p.message),
        ..p
    })?;
    let Some(last) = rounds.last() else {
        return Err(Problem::new(
            file,
            1,
            "conversation",
            "no saved rounds: the notebooks fail on `conv[-1]` (IndexError); trial not scored",
        ));
    };
    let Some(history_line) = last.text.split('\n').nth(3) else {
        return Err(Problem::new(
            file,
            last.line,
            "Historical Execution",
            format!(
                "round {}: fewer than 4 lines, so the notebooks fail on `split('\\n')[3]` \
                 (IndexError); trial not scored",
                last.number
            ),
        ));
    };
    let history = reference_history(history_line);
    let ended = last.text.contains("End");
    let mut steps = history.clone();
    if ended {
        steps.push(ReferenceStep {
            action: "End".into(),
            target: "None".into(),
            place: "None".into(),
            success: true,
        });
    }
    let mut tp = 0.0f64;
    let mut success = false;
    for keypath in &task.keypaths {
        let matched = matched_nodes(
            &steps,
            keypath,
            dict,
            missing,
            file,
            last.line,
            &task.keypath_file,
        );
        if !keypath.is_empty() {
            tp = tp.max(matched as f64 / keypath.len() as f64);
            success |= matched == keypath.len();
        }
    }
    // srr.ipynb: a placeholder closes histories without End; every failed element but the
    // last is a re-plan.
    let counted = if ended {
        history.len()
    } else {
        history.len() + 1
    };
    let replans = history
        .iter()
        .take(counted.saturating_sub(1))
        .filter(|s| !s.success)
        .count();
    let rounds_used = rounds.len();
    let plw = if success {
        let longest = rounds_used.max(task.expert_lines);
        if longest == 0 {
            0.0
        } else {
            task.expert_lines as f64 / longest as f64
        }
    } else {
        0.0
    };
    Ok(Trial {
        split: Split::of_id(trial.id),
        tp,
        success,
        ended,
        plw,
        replans,
    })
}

/// `match(list1, list2)`: greedy in-order matching of `keypath` along `steps`.
fn matched_nodes(
    steps: &[ReferenceStep],
    keypath: &[KeyNode],
    dict: &NameDict,
    missing: &mut Missing<'_>,
    conversation: &Path,
    line: usize,
    keypath_file: &Path,
) -> usize {
    let mut matched = 0;
    for step in steps {
        let Some(node) = keypath.get(matched) else {
            break;
        };
        if match_action(step, node, dict, missing, conversation, line, keypath_file) {
            matched += 1;
        }
    }
    matched
}

/// `match_action(action, keypoint, mapping_dict)`, with a `KeyError` or `IndexError` reported
/// and treated as no match.
fn match_action(
    step: &ReferenceStep,
    node: &KeyNode,
    dict: &NameDict,
    missing: &mut Missing<'_>,
    conversation: &Path,
    line: usize,
    keypath_file: &Path,
) -> bool {
    if !step.success {
        return false;
    }
    let mut key: Vec<String> = node
        .raw
        .trim_matches('[')
        .trim_matches(']')
        .split(',')
        .map(|e| e.trim_matches(super::conversation::py_space).to_string())
        .collect();
    if key.len() == 2 {
        key.push("None".to_string());
    }
    let Some(action) = key.first() else {
        return false;
    };
    if step.action != *action {
        return false;
    }
    if action == "End" {
        return true;
    }
    let Some(key_target) = key.get(1) else {
        missing.report(
            keypath_file,
            node.line,
            "keypath",
            &format!(
                "{} (a node without a target: IndexError in the original)",
                node.raw
            ),
        );
        return false;
    };
    let step_field = "Historical Execution";
    let obj1 = dict.reference_get(&step.target);
    if obj1.is_none() {
        missing.report(conversation, line, step_field, &step.target);
    }
    let obj2 = dict.reference_get(key_target);
    if obj2.is_none() {
        missing.report(keypath_file, node.line, "keypath", key_target);
    }
    let (Some(obj1), Some(obj2)) = (obj1, obj2) else {
        return false;
    };
    if obj1 != obj2 {
        return false;
    }
    let key_place = key.get(2).map_or("None", String::as_str);
    let place = |name: &str, file: &Path, l: usize, field: &str, missing: &mut Missing<'_>| {
        if name == "None" {
            return Some("None".to_string());
        }
        let value = dict.reference_get(name).map(str::to_string);
        if value.is_none() {
            missing.report(file, l, field, name);
        }
        value
    };
    let obj11 = place(&step.place, conversation, line, step_field, missing);
    let obj22 = place(key_place, keypath_file, node.line, "keypath", missing);
    matches!((obj11, obj22), (Some(a), Some(b)) if a == b)
}

/// SR, PLWSR, TP, SRR and SER of a group of trials.
fn aggregate<'a>(trials: impl Iterator<Item = &'a Trial>) -> SplitScore {
    let mut score = SplitScore::empty();
    let (mut tp, mut plw) = (0.0, 0.0);
    let (mut replans, mut success_replans, mut ended_successes) = (0usize, 0usize, 0usize);
    for t in trials {
        score.trials += 1;
        tp += t.tp;
        plw += t.plw;
        replans += t.replans;
        if t.success {
            score.successes += 1;
            success_replans += t.replans;
        }
        if t.ended {
            score.ended += 1;
            ended_successes += usize::from(t.success);
        }
    }
    let ratio = |n: f64, d: usize| (d > 0).then(|| n / d as f64);
    score.sr = ratio(score.successes as f64, score.trials);
    score.tp = ratio(tp, score.trials);
    score.plwsr = ratio(plw, score.trials);
    score.srr = ratio(success_replans as f64, replans);
    score.ser = ratio(ended_successes as f64, score.ended);
    score
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dict() -> NameDict {
        NameDict::parse(
            Path::new("name_dict.txt"),
            "fridge:\nfridge/refrigerator\n\n007_tuna_fish_can:\ncan/short_can\n\n010_potted_meat_can:\ncan/green_can\n\nfrl_apartment_sofa:\nsofa\n\nfrl_apartment_tv_screen:\nTV/tv\n",
        )
    }

    fn node(raw: &str) -> KeyNode {
        KeyNode {
            raw: raw.to_string(),
            line: 1,
        }
    }

    fn step(action: &str, target: &str, place: &str, success: bool) -> ReferenceStep {
        ReferenceStep {
            action: action.into(),
            target: target.into(),
            place: place.into(),
            success,
        }
    }

    fn matches(s: &ReferenceStep, raw: &str) -> (bool, usize) {
        let mut problems = Vec::new();
        let mut missing = Missing {
            problems: &mut problems,
            seen: BTreeSet::new(),
        };
        let m = match_action(
            s,
            &node(raw),
            &dict(),
            &mut missing,
            Path::new("c.json"),
            2,
            Path::new("k.json"),
        );
        (m, problems.len())
    }

    #[test]
    fn match_action_reproduces_the_notebook() {
        assert_eq!(
            matches(&step("Go to", "fridge", "None", true), "[Go to, fridge]"),
            (true, 0)
        );
        assert_eq!(
            matches(&step("Go to", "fridge", "None", false), "[Go to, fridge]"),
            (false, 0)
        );
        assert_eq!(
            matches(&step("go to", "fridge", "None", true), "[Go to, fridge]"),
            (false, 0)
        );
        assert_eq!(
            matches(
                &step("Go to", "refrigerator", "None", true),
                "[Go to, fridge]"
            ),
            (true, 0)
        );
        // `can` maps to the later entry.
        assert_eq!(
            matches(&step("Pick", "can", "None", true), "[Pick, short_can]"),
            (false, 0)
        );
        assert_eq!(
            matches(&step("Pick", "can", "None", true), "[Pick, green_can]"),
            (true, 0)
        );
        // The keypath's names are not lower-cased.
        assert_eq!(
            matches(&step("Go to", "tv", "None", true), "[Go to, TV]"),
            (true, 0)
        );
        assert_eq!(
            matches(&step("Go to", "fridge", "None", true), "[Go to, Fridge]"),
            (false, 1)
        );
        // Missing names are reported, not fatal.
        assert_eq!(
            matches(&step("Go to", "couch", "None", true), "[Go to, sofa]"),
            (false, 1)
        );
        // Places are looked up only when the targets agree.
        assert_eq!(
            matches(&step("Put", "can", "sofa", true), "[Put, green_can, sofa]"),
            (true, 0)
        );
        assert_eq!(
            matches(&step("Put", "can", "couch", true), "[Put, green_can, sofa]"),
            (false, 1)
        );
        assert_eq!(
            matches(&step("Put", "can", "None", true), "[Put, green_can, sofa]"),
            (false, 0)
        );
        assert_eq!(
            matches(&step("End", "None", "None", true), "[End]"),
            (true, 0)
        );
        assert_eq!(
            matches(&step("Pick", "can", "None", true), "[Pick]"),
            (false, 1)
        );
    }

    #[test]
    fn aggregate_handles_empty_groups() {
        assert_eq!(aggregate([].iter()), SplitScore::empty());
        let trials = [
            Trial {
                split: Split::Train,
                tp: 1.0,
                success: true,
                ended: true,
                plw: 0.5,
                replans: 1,
            },
            Trial {
                split: Split::Train,
                tp: 0.5,
                success: false,
                ended: false,
                plw: 0.0,
                replans: 3,
            },
        ];
        let s = aggregate(trials.iter());
        assert_eq!((s.trials, s.successes, s.ended), (2, 1, 1));
        assert_eq!(s.sr, Some(0.5));
        assert_eq!(s.tp, Some(0.75));
        assert_eq!(s.plwsr, Some(0.25));
        assert_eq!(s.srr, Some(0.25));
        assert_eq!(s.ser, Some(1.0));
    }
}
