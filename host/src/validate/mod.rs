//! `homie validate`: checks scenes, task files, suites and experiment configurations before a
//! long run. Every name must resolve (the loaders check that), every keypath and expert path
//! must be executable under EMMOE's rules from the scene's initial state and reach the task's
//! goal conditions ([`plan`]), the expert path must complete a keypath, the horizon attribute
//! must agree with the expert's length, and a suite's split and attribute counts must match its
//! declaration. With `--solve`, the oracle planner with the built-in skills runs every task
//! ([`solve`]).
//!
//! A suite declaration (`scenes/suite.toml`):
//!
//! ```toml
//! [suite]
//! name = "homie-100"
//! tasks = ["tasks"]          # task files or directories, relative to this file
//! tasks_total = 100
//! splits = { train = 90, test = 10 }
//! attributes = { short-horizon = 16, long-horizon = 84, open-ended = 9, logical = 49, human-style = 70 }
//! ```

pub mod plan;
pub mod solve;

use crate::source::{Source, SourceError};
use crate::task::{self, Task};
use homie_metrics::Step;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Expert paths of at least this many subtasks (End included) are long-horizon (EMMOE).
pub const LONG_HORIZON: usize = 10;

/// One problem found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Finding {
    /// The file.
    pub file: PathBuf,
    /// 1-based line (0: the file as a whole).
    pub line: usize,
    /// The task concerned, if any.
    pub task: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file.display())?;
        if self.line > 0 {
            write!(f, ":{}", self.line)?;
        }
        if let Some(task) = &self.task {
            write!(f, ": task `{task}`")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl From<SourceError> for Finding {
    fn from(error: SourceError) -> Self {
        Finding {
            file: error.file.clone(),
            line: error.line,
            task: None,
            message: if error.field.is_empty() {
                error.message
            } else {
                format!("field `{}`: {}", error.field, error.message)
            },
        }
    }
}

/// What `validate` found.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// Files checked, with what they were taken for.
    pub checked: Vec<(PathBuf, &'static str)>,
    /// Tasks checked.
    pub tasks: usize,
    /// Every problem.
    pub findings: Vec<Finding>,
    /// The tasks of every suite, task file or configuration checked (for `--solve`).
    pub loaded: Vec<std::sync::Arc<Task>>,
}

impl Report {
    /// Whether nothing is wrong.
    pub fn passed(&self) -> bool {
        self.findings.is_empty()
    }

    /// A readable summary.
    pub fn render(&self) -> String {
        let mut out = String::new();
        for (path, kind) in &self.checked {
            out.push_str(&format!("checked {kind} {}\n", path.display()));
        }
        for finding in &self.findings {
            out.push_str(&format!("error: {finding}\n"));
        }
        out.push_str(&format!(
            "{} tasks, {} problems\n",
            self.tasks,
            self.findings.len()
        ));
        out
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SuiteFile {
    suite: SuiteSection,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SuiteSection {
    name: String,
    tasks: Vec<String>,
    tasks_total: toml::Spanned<usize>,
    splits: toml::Spanned<BTreeMap<String, usize>>,
    attributes: toml::Spanned<BTreeMap<String, usize>>,
}

/// What a file is, judged from its top-level keys.
fn kind_of(text: &str) -> &'static str {
    // Read leniently: a file with an error in it is still recognised by its tables, so its
    // errors are reported by the check of its own kind.
    let (document, _errors) = toml::de::DeTable::parse_recoverable(text);
    let table = document.get_ref();
    if table.contains_key("suite") {
        "suite"
    } else if table.contains_key("experiment") {
        "config"
    } else if table.contains_key("task") || (table.contains_key("scene") && table.len() <= 2) {
        "tasks"
    } else {
        "scene"
    }
}

/// Checks every path: a suite declaration, an experiment configuration, a task file, a scene,
/// or a directory of task files.
pub fn validate(paths: &[PathBuf]) -> Report {
    let mut report = Report::default();
    for path in paths {
        if path.is_dir() {
            report.checked.push((path.clone(), "task directory"));
            match task::load_all(std::slice::from_ref(path)) {
                Ok(tasks) => check_tasks(&mut report, tasks),
                Err(error) => report.findings.push(error.into()),
            }
            continue;
        }
        let source = match Source::read(path) {
            Ok(source) => source,
            Err(error) => {
                report.findings.push(error.into());
                continue;
            }
        };
        let kind = kind_of(&source.text);
        match kind {
            "suite" => check_suite(&mut report, &source),
            "config" => match crate::experiment::Experiment::load(path) {
                Ok(experiment) => check_tasks(
                    &mut report,
                    experiment.tasks.iter().map(|t| (**t).clone()).collect(),
                ),
                Err(crate::experiment::ExperimentError::Source(error)) => {
                    report.findings.push(error.into())
                }
                Err(error) => report.findings.push(Finding {
                    file: path.clone(),
                    line: 0,
                    task: None,
                    message: error.to_string(),
                }),
            },
            "tasks" => match task::load(path) {
                Ok(tasks) => check_tasks(&mut report, tasks),
                Err(error) => report.findings.push(error.into()),
            },
            _ => {
                if let Err(error) = crate::scene::load(path) {
                    report.findings.push(error.into());
                }
            }
        }
        report.checked.push((path.clone(), kind));
    }
    report
}

fn check_suite(report: &mut Report, source: &Source) {
    let file: SuiteFile = match source.parse() {
        Ok(file) => file,
        Err(error) => {
            report.findings.push(error.into());
            return;
        }
    };
    let suite = file.suite;
    let base = source.file.parent().unwrap_or_else(|| Path::new("."));
    let paths: Vec<PathBuf> = suite.tasks.iter().map(|t| base.join(t)).collect();
    let tasks = match task::load_all(&paths) {
        Ok(tasks) => tasks,
        Err(error) => {
            report.findings.push(error.into());
            return;
        }
    };
    if tasks.len() != *suite.tasks_total.get_ref() {
        report.findings.push(Finding::from(source.error(
            &suite.tasks_total,
            "suite.tasks_total",
            format!(
                "suite `{}` declares {} tasks, its task files hold {}",
                suite.name,
                suite.tasks_total.get_ref(),
                tasks.len()
            ),
        )));
    }
    let count = |pick: &dyn Fn(&Task) -> Vec<String>| {
        let mut counts: BTreeMap<String, usize> = BTreeMap::new();
        for task in &tasks {
            for key in pick(task) {
                *counts.entry(key).or_default() += 1;
            }
        }
        counts
    };
    for (field, declared, found) in [
        (
            "suite.splits",
            &suite.splits,
            count(&|t: &Task| vec![t.split.clone()]),
        ),
        (
            "suite.attributes",
            &suite.attributes,
            count(&|t: &Task| t.attributes.clone()),
        ),
    ] {
        let keys: std::collections::BTreeSet<&String> =
            declared.get_ref().keys().chain(found.keys()).collect();
        for key in keys {
            let want = declared.get_ref().get(key).copied().unwrap_or(0);
            let have = found.get(key).copied().unwrap_or(0);
            if want != have {
                report.findings.push(Finding::from(source.error(
                    declared,
                    field,
                    format!("`{key}`: declared {want}, the tasks have {have}"),
                )));
            }
        }
    }
    check_tasks(report, tasks);
}

/// The line of `id = "<id>"` in a task file (0 when not found).
fn task_line(file: &Path, id: &str) -> usize {
    let needle = format!("\"{id}\"");
    std::fs::read_to_string(file)
        .ok()
        .and_then(|text| {
            text.lines()
                .position(|line| line.trim_start().starts_with("id") && line.contains(&needle))
        })
        .map_or(0, |index| index + 1)
}

fn check_tasks(report: &mut Report, tasks: Vec<Task>) {
    for task in tasks {
        let finding = |message: String| Finding {
            file: task.file.clone(),
            line: task_line(&task.file, &task.id),
            task: Some(task.id.clone()),
            message,
        };
        let mut problems = Vec::new();
        for (index, keypath) in task.keypaths.iter().enumerate() {
            if let Err(why) = plan::check_path(&task.scene, keypath, &task.goals) {
                problems.push(format!("keypath {}: {why}", index + 1));
            }
        }
        if let Err(why) = plan::check_path(&task.scene, &task.expert, &task.goals) {
            problems.push(format!("expert path: {why}"));
        }
        let steps: Vec<Step> = task
            .expert
            .iter()
            .map(|s| Step::from_subtask(s, true))
            .collect();
        if !homie_metrics::trial::is_success(&task.keypaths, &steps) {
            problems.push("the expert path does not complete any keypath".to_string());
        }
        let short = task.attributes.iter().any(|a| a == "short-horizon");
        let long = task.attributes.iter().any(|a| a == "long-horizon");
        let expert_long = task.expert.len() >= LONG_HORIZON;
        if short == long {
            problems.push("needs exactly one of short-horizon and long-horizon".to_string());
        } else if long != expert_long {
            problems.push(format!(
                "is {} but its expert path has {} subtasks (long-horizon means at least {LONG_HORIZON})",
                if long { "long-horizon" } else { "short-horizon" },
                task.expert.len()
            ));
        }
        if task.attributes.iter().any(|a| a == "open-ended") && task.keypaths.len() < 2 {
            problems
                .push("is open-ended but has only one keypath (one per valid outcome)".to_string());
        }
        if task.goals.is_empty() {
            problems.push("has no goal conditions".to_string());
        }
        report.findings.extend(problems.into_iter().map(finding));
        report.tasks += 1;
        report.loaded.push(std::sync::Arc::new(task));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bundled(path: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(path)
    }

    #[test]
    fn the_bundled_suite_config_and_scenes_are_valid() {
        let report = validate(&[
            bundled("scenes/suite.toml"),
            bundled("config.toml"),
            bundled("scenes/apartment.toml"),
        ]);
        assert!(report.passed(), "{}", report.render());
        assert_eq!(report.checked.len(), 3);
        assert_eq!(report.tasks, 200, "the suite's and the config's tasks");
    }

    #[test]
    fn a_miscounted_suite_and_a_broken_task_are_reported_with_file_and_line() {
        let dir = tempfile::tempdir().expect("tempdir");
        let tasks = std::fs::read_to_string(bundled("scenes/tasks/apartment.toml"))
            .expect("tasks")
            .replace(
                "../apartment.toml",
                &bundled("scenes/apartment.toml").display().to_string(),
            )
            // t003 without opening the fridge.
            .replace(
                "\"[Go to, fridge]\", \"[Open, fridge]\", \"[Pick, milk]\"",
                "\"[Go to, fridge]\", \"[Pick, milk]\"",
            );
        std::fs::write(dir.path().join("tasks.toml"), tasks).expect("write");
        let suite = dir.path().join("suite.toml");
        std::fs::write(
            &suite,
            "[suite]\nname = \"s\"\ntasks = [\"tasks.toml\"]\ntasks_total = 99\n\
             splits = { train = 25 }\nattributes = { logical = 1 }\n",
        )
        .expect("write");
        let report = validate(&[suite]);
        let text = report.render();
        assert!(
            text.contains("suite.toml:4: field `suite.tasks_total`"),
            "{text}"
        );
        assert!(text.contains("`logical`: declared 1"), "{text}");
        assert!(
            text.contains(
                "task `t003`: keypath 1: step 2 [Pick, milk]: `milk` is inside the closed `fridge`"
            ),
            "{text}"
        );
        assert!(text.contains("tasks.toml:"), "{text}");
    }
}
