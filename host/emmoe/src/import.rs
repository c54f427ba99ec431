//! Importing EMMOE-100 into homie: `data/{train,test}/<id>/{info.txt,keypath.json}` and
//! `name_dict.txt` become
//!
//! - `out/tasks/train.toml` and `out/tasks/test.toml`: homie task files (`scenes/README.md`)
//!   with the instruction, split (ids 1–90 train, the rest test), attributes (from the
//!   authors' lists), keypaths and the expert path (`info.txt`'s subtasks, `[End]` included),
//!   every name replaced by its canonical name from `name_dict.txt`;
//! - `out/aliases.toml`: every canonical name with its aliases, and the aliases shared by
//!   several canonical names.
//!
//! The tasks refer to ReplicaCAD objects, so each task file says `scene = "replicacad.toml"`
//! (relative to the task file) with a comment telling the user to point it at their ReplicaCAD
//! scene. Unknown or malformed entries are
//! reported in [`ImportReport::problems`]; a task is left out only when it has no instruction or
//! no usable keypath, and that is reported too.

use super::info::{parse_info, task_line};
use super::keypath::read_keypaths;
use super::names::{NameDict, Resolution};
use super::score::check_data;
use super::{EmmoeError, Problem, Split, attributes_of, parse_id, read_text, sorted_entries};
use homie_plugin_api::Subtask;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// What an import did.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ImportReport {
    /// Tasks written.
    pub tasks: usize,
    /// Of which train.
    pub train: usize,
    /// Of which test.
    pub test: usize,
    /// Canonical names written to the alias table.
    pub aliases: usize,
    /// Aliases listed under several canonical names.
    pub shared: usize,
    /// The files written.
    pub files: Vec<PathBuf>,
    /// Everything malformed, unknown or left out.
    pub problems: Vec<Problem>,
}

/// One task ready to write.
struct TaskOut {
    split: Split,
    text: String,
}

/// Imports the tasks in `data` (`EMMOE-100/data`) and the aliases in `names`
/// (`name_dict.txt`) into `out` (created if needed): `out/tasks/train.toml`,
/// `out/tasks/test.toml` (each only when it has tasks) and `out/aliases.toml`.
///
/// Errors only when the inputs cannot be read at all or an output cannot be written.
pub fn import(data: &Path, names: &Path, out: &Path) -> Result<ImportReport, EmmoeError> {
    let dict = NameDict::read(names)?;
    check_data(data)?;
    let mut problems = dict.problems.clone();
    let shared = dict.shared();
    for s in &shared {
        problems.push(Problem::new(
            &dict.file,
            s.line,
            "aliases",
            format!(
                "alias `{}` is listed for {}; the original silently uses the last ({}), homie keeps \
                 it for all of them (the nearest instance wins when grounding)",
                s.alias,
                s.canonicals.join(", "),
                s.original.as_deref().unwrap_or("none: the spelling differs")
            ),
        ));
    }

    // Every task folder, by id.
    let mut found: BTreeMap<i64, (String, PathBuf, Split)> = BTreeMap::new();
    for split in [Split::Train, Split::Test] {
        let dir = data.join(split.as_str());
        if !dir.is_dir() {
            problems.push(Problem::new(
                &dir,
                0,
                "",
                "missing; no tasks imported from it",
            ));
            continue;
        }
        let entries = match sorted_entries(&dir) {
            Ok(entries) => entries,
            Err(message) => {
                problems.push(Problem::new(&dir, 0, "", format!("cannot read: {message}")));
                continue;
            }
        };
        for (name, path) in entries {
            let id = parse_id(&name).filter(|_| path.is_dir());
            let Some(id) = id else {
                problems.push(Problem::new(
                    &path,
                    0,
                    "",
                    "not a task folder (a number); ignored",
                ));
                continue;
            };
            if let Some((_, first, _)) = found.get(&id) {
                problems.push(Problem::new(
                    &path,
                    0,
                    "",
                    format!(
                        "task {id} is also in {}; this copy is ignored",
                        first.display()
                    ),
                ));
                continue;
            }
            found.insert(id, (name, path, split));
        }
    }

    let mut written: Vec<TaskOut> = Vec::new();
    for (id, (name, folder, folder_split)) in &found {
        if let Some(task) = import_task(*id, name, folder, *folder_split, &dict, &mut problems) {
            written.push(task);
        }
    }

    let tasks_dir = out.join("tasks");
    create_dir(&tasks_dir)?;
    let mut files = Vec::new();
    let mut counts = [0usize; 2];
    for (k, split) in [Split::Train, Split::Test].into_iter().enumerate() {
        let mine: Vec<&TaskOut> = written.iter().filter(|t| t.split == split).collect();
        if mine.is_empty() {
            continue;
        }
        counts[k] = mine.len();
        let mut text = task_file_header(split, names);
        for task in mine {
            text.push('\n');
            text.push_str(&task.text);
        }
        let path = tasks_dir.join(format!("{}.toml", split.as_str()));
        write_file(&path, &text)?;
        files.push(path);
    }
    let aliases_path = out.join("aliases.toml");
    write_file(&aliases_path, &alias_file(&dict, names))?;
    files.push(aliases_path);

    Ok(ImportReport {
        tasks: written.len(),
        train: counts[0],
        test: counts[1],
        aliases: dict.groups.len(),
        shared: shared.len(),
        files,
        problems,
    })
}

/// Reads one task folder into its TOML text.
fn import_task(
    id: i64,
    name: &str,
    folder: &Path,
    folder_split: Split,
    dict: &NameDict,
    problems: &mut Vec<Problem>,
) -> Option<TaskOut> {
    let split = Split::of_id(id);
    if split != folder_split {
        problems.push(Problem::new(
            folder,
            0,
            "",
            format!(
                "task {id} is in {}/, but ids 1–90 are train and the rest test; imported as {}",
                folder_split.as_str(),
                split.as_str()
            ),
        ));
    }
    if !(1..=100).contains(&id) {
        problems.push(Problem::new(
            folder,
            0,
            "",
            format!("task {id} is outside EMMOE-100's 1–100; no attributes known"),
        ));
    }

    let keypath_file = folder.join("keypath.json");
    let raw = match read_text(&keypath_file) {
        Ok(text) => read_keypaths(&keypath_file, &text),
        Err(message) => Err(Problem::new(
            &keypath_file,
            0,
            "",
            format!("cannot read: {message}"),
        )),
    };
    let raw = match raw {
        Ok(raw) => raw,
        Err(problem) => {
            problems.push(Problem {
                message: format!("{}; task {id} not imported", problem.message),
                ..problem
            });
            return None;
        }
    };
    let keypaths = raw.resolved(problems, "keypath not imported", |subtask, report| {
        canonical(subtask, dict, report)
    });
    if keypaths.is_empty() {
        problems.push(Problem::new(
            &keypath_file,
            0,
            "",
            format!("no usable keypath; task {id} not imported"),
        ));
        return None;
    }

    let info_file = folder.join("info.txt");
    let info_text = match read_text(&info_file) {
        Ok(text) => text,
        Err(message) => {
            problems.push(Problem::new(
                &info_file,
                0,
                "",
                format!("cannot read: {message}; task {id} not imported (no instruction)"),
            ));
            return None;
        }
    };
    let (instruction, expert) = match parse_info(&info_file, &info_text) {
        Ok(info) => {
            let expert: Vec<Subtask> = info
                .steps
                .iter()
                .map(|step| {
                    canonical(&step.subtask, dict, |message| {
                        problems.push(Problem::new(&info_file, step.line, "Subtask", message));
                    })
                })
                .collect();
            (info.task, Some(expert))
        }
        Err(problem) => {
            let instruction = task_line(&info_text).filter(|t| !t.is_empty());
            let what = if instruction.is_some() {
                "the expert path is left out (homie uses the first keypath)"
            } else {
                "no instruction either; task not imported"
            };
            problems.push(Problem {
                message: format!("{}; {what}", problem.message),
                ..problem
            });
            (instruction?, None)
        }
    };

    let mut text = String::new();
    let _ = writeln!(
        text,
        "# EMMOE-100 task {id}, from {}/{name}.",
        folder_split.as_str()
    );
    let _ = writeln!(text, "[[task]]");
    let _ = writeln!(text, "id = {}", toml_str(&id.to_string()));
    let _ = writeln!(text, "instruction = {}", toml_str(&instruction));
    let _ = writeln!(text, "split = {}", toml_str(split.as_str()));
    let _ = writeln!(text, "attributes = {}", toml_list(&attributes_of(id)));
    let _ = writeln!(text, "keypaths = [");
    for path in &keypaths {
        let _ = writeln!(text, "    {},", toml_list(&brackets(path)));
    }
    let _ = writeln!(text, "]");
    if let Some(expert) = expert {
        let _ = writeln!(text, "expert = {}", toml_list(&brackets(&expert)));
    }
    Some(TaskOut { split, text })
}

/// `subtask` with each name replaced by its canonical name (an unknown name kept as written);
/// `note` hears what is worth reporting.
fn canonical(subtask: &Subtask, dict: &NameDict, mut note: impl FnMut(String)) -> Subtask {
    let none = BTreeSet::new();
    let mut resolve = |name: &Option<String>| {
        name.as_ref().map(|n| {
            let resolution = dict.resolve(n, &none);
            if let Some(message) = resolution.note(n) {
                note(message);
            }
            match resolution {
                Resolution::Unknown(_) => n.clone(),
                known => known.name().to_string(),
            }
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

/// Bracket notation of each subtask.
fn brackets(path: &[Subtask]) -> Vec<String> {
    path.iter().map(Subtask::to_string).collect()
}

/// The opening comment and `scene` line of a task file.
fn task_file_header(split: Split, names: &Path) -> String {
    let mut text = String::new();
    let _ = writeln!(
        text,
        "# EMMOE-100 {} tasks, imported from the original benchmark files by homie.",
        split.as_str()
    );
    let _ = writeln!(
        text,
        "# Names are the canonical names of {} (see ../aliases.toml).",
        names.display()
    );
    text.push_str(
        "#\n\
         # The tasks refer to ReplicaCAD objects, which no bundled scene contains: set `scene` to the\n\
         # ReplicaCAD apartment scene you built for homie (objects named as here, with the aliases of\n\
         # ../aliases.toml), relative to this file. If you keep it next to this file as\n\
         # replicacad.toml, list these task files (not their folder) in the experiment's `tasks`:\n\
         # every .toml file of a listed folder is read as a task file.\n\
         scene = \"replicacad.toml\"\n",
    );
    text
}

/// The alias table.
fn alias_file(dict: &NameDict, names: &Path) -> String {
    let mut text = String::new();
    let _ = writeln!(
        text,
        "# Aliases imported from {} by homie: every canonical name (a ReplicaCAD object,",
        names.display()
    );
    text.push_str(
        "# piece of furniture or place) with the other names planners may use for it. Copy them into\n\
         # the `aliases` lists of your ReplicaCAD scene file.\n\
         #\n\
         # [[shared]] lists aliases given to several canonical names. The original silently maps such\n\
         # an alias to the last one listed (`original`); homie's grounding picks the nearest instance.\n",
    );
    for group in &dict.groups {
        let _ = writeln!(text, "\n[[alias]]");
        let _ = writeln!(text, "name = {}", toml_str(&group.canonical));
        let _ = writeln!(text, "aliases = {}", toml_list(&group.aliases));
    }
    for shared in dict.shared() {
        let _ = writeln!(text, "\n[[shared]]");
        let _ = writeln!(text, "alias = {}", toml_str(&shared.alias));
        let _ = writeln!(text, "names = {}", toml_list(&shared.canonicals));
        if let Some(original) = &shared.original {
            let _ = writeln!(text, "original = {}", toml_str(original));
        }
    }
    text
}

/// A TOML basic string.
fn toml_str(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", u32::from(c));
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A TOML array of strings on one line.
fn toml_list<S: AsRef<str>>(items: &[S]) -> String {
    let items: Vec<String> = items.iter().map(|s| toml_str(s.as_ref())).collect();
    format!("[{}]", items.join(", "))
}

fn create_dir(dir: &Path) -> Result<(), EmmoeError> {
    std::fs::create_dir_all(dir).map_err(|e| EmmoeError::Write {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })
}

fn write_file(path: &Path, text: &str) -> Result<(), EmmoeError> {
    std::fs::write(path, text).map_err(|e| EmmoeError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// Renders `report` as text: the counts, the files written, then the problems, one per line.
pub fn render_import(report: &ImportReport) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "imported {} tasks ({} train, {} test) and {} canonical names ({} shared aliases)",
        report.tasks, report.train, report.test, report.aliases, report.shared
    );
    for file in &report.files {
        let _ = writeln!(out, "  wrote {}", file.display());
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
    fn toml_strings_round_trip() {
        for s in [
            "plain",
            "quote \" and \\ back",
            "tab\tnew\nline\r",
            "bell\u{7}del\u{7f}",
            "ünï",
        ] {
            let doc = format!("v = {}\n", toml_str(s));
            let parsed: toml::Table = toml::from_str(&doc).expect("valid toml");
            assert_eq!(parsed["v"].as_str(), Some(s), "{doc}");
        }
        let doc = format!("v = {}\n", toml_list(&["a", "b\""]));
        let parsed: toml::Table = toml::from_str(&doc).expect("valid toml");
        assert_eq!(parsed["v"].as_array().map(Vec::len), Some(2));
    }
}
