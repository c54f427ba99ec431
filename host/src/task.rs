//! Task files: instruction, scene, split, attributes, keypaths in EMMOE bracket notation, an
//! optional expert path, and goal conditions on the final world state.
//!
//! ```toml
//! scene = "../apartment.toml"          # relative to this file
//!
//! [[task]]
//! id = "t001"
//! instruction = "Bring the apple to the coffee table."
//! split = "train"
//! attributes = ["short-horizon"]
//! keypaths = [["[Go to, apple]", "[Pick, apple]", "[Go to, coffee_table]",
//!              "[Put, apple, coffee_table]", "[End]"]]
//! [[task.goal]]
//! kind = "on"
//! objects = ["apple"]
//! place = "coffee_table"
//! ```

use crate::ground::Names;
use crate::scene::{self, Scene};
use crate::source::{Source, SourceError};
use homie_plugin_api::{Action, Subtask};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use toml::Spanned;

/// Attribute names a task may carry (EMMOE's five).
pub use homie_metrics::ATTRIBUTES;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskFile {
    scene: Spanned<String>,
    #[serde(default, rename = "task")]
    tasks: Vec<TaskEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskEntry {
    id: Spanned<String>,
    instruction: Spanned<String>,
    #[serde(default = "default_split")]
    split: Spanned<String>,
    #[serde(default)]
    attributes: Vec<String>,
    keypaths: Spanned<Vec<Vec<String>>>,
    expert: Option<Spanned<Vec<String>>>,
    #[serde(default, rename = "goal")]
    goals: Vec<GoalEntry>,
}

fn default_split() -> Spanned<String> {
    Spanned::new(0..0, "train".to_string())
}

/// The splits a task may belong to (EMMOE's).
pub const SPLITS: [&str; 2] = ["train", "test"];

/// The longest instruction, bytes (EMMOE's longest is under 200).
pub const MAX_INSTRUCTION_BYTES: usize = 2000;

/// The instruction of `entry`: 1 to [`MAX_INSTRUCTION_BYTES`] bytes of text with no control
/// characters (a newline in it would break the prompt's layout).
fn instruction(source: &Source, entry: &TaskEntry) -> Result<String, SourceError> {
    let text = entry.instruction.get_ref();
    let problem = if text.trim().is_empty() {
        Some("must not be empty".to_string())
    } else if text.len() > MAX_INSTRUCTION_BYTES {
        Some(format!("must be at most {MAX_INSTRUCTION_BYTES} bytes"))
    } else if text.chars().any(char::is_control) {
        Some("must be one line of text, without control characters".to_string())
    } else {
        None
    };
    match problem {
        Some(message) => Err(source.error(&entry.instruction, "task.instruction", message)),
        None => Ok(text.clone()),
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GoalEntry {
    kind: Spanned<String>,
    #[serde(default)]
    objects: Vec<String>,
    place: Option<String>,
}

pub use homie_plugin_api::{Goal, GoalKind};

/// A validated task.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// Identifier, unique in the suite.
    pub id: String,
    /// The instruction given to the robot.
    pub instruction: String,
    /// `train` or `test`.
    pub split: String,
    /// Attributes (see [`ATTRIBUTES`]).
    pub attributes: Vec<String>,
    /// Keypaths with every name replaced by its scene name.
    pub keypaths: Vec<Vec<Subtask>>,
    /// The expert demonstration (defaults to the first keypath); its length is L_expert.
    pub expert: Vec<Subtask>,
    /// Goal conditions on the final world state.
    pub goals: Vec<Goal>,
    /// The scene.
    pub scene: Arc<Scene>,
    /// The file the task came from.
    pub file: PathBuf,
}

/// Reads and validates a task file (and the scene it names).
pub fn load(path: &Path) -> Result<Vec<Task>, SourceError> {
    load_unique(path, &mut BTreeMap::new())
}

/// Reads and validates a task file whose ids must not be among `seen` (id → the file that
/// defines it), adding its own.
fn load_unique(
    path: &Path,
    seen: &mut BTreeMap<String, PathBuf>,
) -> Result<Vec<Task>, SourceError> {
    let source = Source::read(path)?;
    let file: TaskFile = source.parse()?;
    let scene_path = path
        .parent()
        .unwrap_or_else(|| Path::new("."))
        .join(file.scene.get_ref());
    let scene = Arc::new(scene::load(&scene_path).map_err(|e| {
        if e.line == 0 {
            source.error(&file.scene, "scene", e.message)
        } else {
            e
        }
    })?);
    tasks_of(&source, &file, &scene, seen)
}

/// Parses and validates the task file `source` against `scene`, whatever scene its `scene`
/// field names (for task files compiled into the program, like conformance's suite slice).
pub fn parse_with_scene(source: &Source, scene: &Arc<Scene>) -> Result<Vec<Task>, SourceError> {
    let file: TaskFile = source.parse()?;
    tasks_of(source, &file, scene, &mut BTreeMap::new())
}

/// The validated tasks of a parsed task file on its scene.
fn tasks_of(
    source: &Source,
    file: &TaskFile,
    scene: &Arc<Scene>,
    seen: &mut BTreeMap<String, PathBuf>,
) -> Result<Vec<Task>, SourceError> {
    let path = source.file.as_path();
    let names = Names::of_scene(scene);
    file.tasks
        .iter()
        .map(|entry| {
            let task = task(source, entry, scene, &names, path)?;
            if let Some(other) = seen.insert(task.id.clone(), path.to_path_buf()) {
                let message = if other == path {
                    format!("task id `{}` is used twice", task.id)
                } else {
                    format!(
                        "task id `{}` is also defined in {}",
                        task.id,
                        other.display()
                    )
                };
                return Err(source.error(&entry.id, "task.id", message));
            }
            Ok(task)
        })
        .collect()
}

/// Loads every task file in `paths` (files, or directories whose `*.toml` files are read in name
/// order), checking that ids are unique across them.
pub fn load_all(paths: &[PathBuf]) -> Result<Vec<Task>, SourceError> {
    let mut tasks: Vec<Task> = Vec::new();
    let mut seen = BTreeMap::new();
    for path in paths {
        let files = if path.is_dir() {
            let mut files: Vec<PathBuf> = std::fs::read_dir(path)
                .map_err(|e| SourceError {
                    file: path.clone(),
                    line: 0,
                    column: 0,
                    field: String::new(),
                    message: format!("cannot read directory: {e}"),
                })?
                .filter_map(|entry| entry.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect();
            files.sort();
            files
        } else {
            vec![path.clone()]
        };
        for file in files {
            tasks.extend(load_unique(&file, &mut seen)?);
        }
    }
    Ok(tasks)
}

fn subtasks(
    source: &Source,
    list: &Spanned<Vec<String>>,
    field: &str,
    names: &Names,
) -> Result<Vec<Subtask>, SourceError> {
    let mut path = Vec::new();
    for text in list.get_ref() {
        let subtask = Subtask::parse_bracket(text)
            .map_err(|e| source.error(list, field, format!("`{text}`: {e}")))?;
        let canonical = |name: &Option<String>| -> Result<Option<String>, SourceError> {
            name.as_ref()
                .map(|n| {
                    names.unique(n).map(str::to_string).ok_or_else(|| {
                        source.error(
                            list,
                            field,
                            format!("`{text}`: `{n}` does not name exactly one thing in the scene"),
                        )
                    })
                })
                .transpose()
        };
        path.push(Subtask {
            action: subtask.action,
            target: canonical(&subtask.target)?,
            place: canonical(&subtask.place)?,
        });
    }
    if path.last().map(|s| s.action) != Some(Action::End) {
        return Err(source.error(list, field, "a keypath must end with [End]"));
    }
    if path.iter().filter(|s| s.action == Action::End).count() != 1 {
        return Err(source.error(list, field, "[End] may only appear once, at the end"));
    }
    Ok(path)
}

fn task(
    source: &Source,
    entry: &TaskEntry,
    scene: &Arc<Scene>,
    names: &Names,
    path: &Path,
) -> Result<Task, SourceError> {
    let id = entry.id.get_ref().clone();
    if !crate::safe_name::is_safe(&id) {
        return Err(source.error(
            &entry.id,
            "task.id",
            format!("a task id {}", crate::safe_name::RULE),
        ));
    }
    let instruction = instruction(source, entry)?;
    if !SPLITS.contains(&entry.split.get_ref().as_str()) {
        return Err(source.error(&entry.split, "task.split", "must be `train` or `test`"));
    }
    for attribute in &entry.attributes {
        if !ATTRIBUTES.contains(&attribute.as_str()) {
            return Err(source.error(
                &entry.id,
                "task.attributes",
                format!(
                    "unknown attribute `{attribute}` (expected one of {})",
                    ATTRIBUTES.join(", ")
                ),
            ));
        }
    }
    if entry.keypaths.get_ref().is_empty() {
        return Err(source.error(
            &entry.keypaths,
            "task.keypaths",
            format!("task `{id}` needs at least one keypath"),
        ));
    }
    let keypaths = entry
        .keypaths
        .get_ref()
        .iter()
        .map(|k| {
            subtasks(
                source,
                &Spanned::new(entry.keypaths.span(), k.clone()),
                "task.keypaths",
                names,
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    let expert = match &entry.expert {
        Some(list) => subtasks(source, list, "task.expert", names)?,
        None => keypaths[0].clone(),
    };
    let mut goals = Vec::new();
    for goal in &entry.goals {
        let kind = match goal.kind.get_ref().as_str() {
            "on" => GoalKind::On,
            "in" => GoalKind::In,
            "held" => GoalKind::Held,
            "open" => GoalKind::Open,
            "closed" => GoalKind::Closed,
            other => {
                return Err(source.error(
                    &goal.kind,
                    "task.goal.kind",
                    format!("`{other}` is not a goal kind (expected on, in, held, open or closed)"),
                ));
            }
        };
        let resolve = |n: &String| {
            names.unique(n).map(str::to_string).ok_or_else(|| {
                source.error(
                    &goal.kind,
                    "task.goal.objects",
                    format!("`{n}` does not name exactly one thing in the scene"),
                )
            })
        };
        let objects = goal
            .objects
            .iter()
            .map(resolve)
            .collect::<Result<Vec<_>, _>>()?;
        if objects.is_empty() {
            return Err(source.error(
                &goal.kind,
                "task.goal.objects",
                "a goal needs at least one object",
            ));
        }
        let place = goal.place.as_ref().map(resolve).transpose()?;
        if matches!(kind, GoalKind::On | GoalKind::In) != place.is_some() {
            return Err(source.error(
                &goal.kind,
                "task.goal.place",
                "`on` and `in` goals need a place; other kinds take none",
            ));
        }
        goals.push(Goal {
            kind,
            objects,
            place,
        });
    }
    Ok(Task {
        id,
        instruction,
        split: entry.split.get_ref().clone(),
        attributes: entry.attributes.clone(),
        keypaths,
        expert,
        goals,
        scene: Arc::clone(scene),
        file: path.to_path_buf(),
    })
}
