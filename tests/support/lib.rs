//! What the integration tests (`tests/all`) share: the plugins they load ([`artifacts`],
//! [`guests`]), a local model server ([`llm_server`]), bundled tasks, skill sets, and trials
//! driven by a scripted planner.

pub mod artifacts;
pub mod browser;
pub mod guests;
pub mod llm_server;
pub mod schema;

use homie::journal::{JournalLine, RoundRecord};
use homie::plugins::SkillSet;
use homie::task::{self, Task};
use homie::trial::{TrialOutput, TrialSettings, TrialSpec, run_trial};
use homie_planners::ScriptedPlanner;
use homie_plugin_api::{Action, RobotSpec, Skill};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The bundled apartment tasks.
pub fn bundled_tasks() -> Vec<Arc<Task>> {
    task::load(&root().join("scenes/tasks/apartment.toml"))
        .expect("bundled tasks are valid")
        .into_iter()
        .map(Arc::new)
        .collect()
}

/// One bundled task by id.
pub fn bundled_task(id: &str) -> Arc<Task> {
    bundled_tasks()
        .into_iter()
        .find(|t| t.id == id)
        .expect("task exists")
}

/// The default bindings: each action to its built-in skill.
pub fn default_bindings() -> BTreeMap<Action, String> {
    BTreeMap::from([
        (Action::GoTo, "navigate".to_string()),
        (Action::Pick, "pick".to_string()),
        (Action::Put, "put".to_string()),
        (Action::Open, "open".to_string()),
        (Action::Close, "close".to_string()),
    ])
}

/// The built-in skills bound as by default.
pub fn builtin_skills() -> SkillSet {
    SkillSet::builtin(&default_bindings()).expect("built-in skills load")
}

/// The built-in skills with `replacement` bound to `action` instead.
pub fn skills_with(action: Action, replacement: Box<dyn Skill>) -> SkillSet {
    let name = replacement.info().name;
    let mut skills: Vec<Box<dyn Skill>> = homie_skills::builtin_skills()
        .into_iter()
        .filter(|s| !s.info().actions.contains(&action))
        .collect();
    skills.push(replacement);
    let mut bindings = default_bindings();
    bindings.insert(action, name);
    SkillSet::new(skills, &bindings).expect("skill set")
}

/// Settings without start jitter, for exact scripted scenarios.
pub fn exact_settings() -> TrialSettings {
    TrialSettings {
        start_jitter: 0.0,
        start_yaw_jitter: 0.0,
        ..TrialSettings::default()
    }
}

/// A scripted answer for a subtask written in bracket notation.
pub fn answer(subtask: &str) -> String {
    format!(
        "Analysis: scripted.\nSubtask: {subtask}\nModel: {}",
        model_for(subtask)
    )
}

fn model_for(subtask: &str) -> &'static str {
    let lower = subtask.to_lowercase();
    if lower.contains("go to") {
        "navigate"
    } else if lower.contains("pick") {
        "pick"
    } else if lower.contains("put") {
        "put"
    } else if lower.contains("open") {
        "open"
    } else if lower.contains("close") {
        "close"
    } else {
        "navigate"
    }
}

/// Runs one trial of `task` with a scripted planner answering `answers` in order.
pub fn run_scripted(
    task: &Arc<Task>,
    answers: Vec<String>,
    skills: &mut SkillSet,
    settings: TrialSettings,
) -> TrialOutput {
    let mut planner = ScriptedPlanner::new(answers);
    let spec = TrialSpec {
        task: Arc::clone(task),
        trial: 0,
        seed: 1,
        robot: RobotSpec::default(),
        settings,
    };
    run_trial(&spec, &mut planner, skills)
}

/// The round records of a journal.
pub fn rounds(output: &TrialOutput) -> Vec<&RoundRecord> {
    output
        .journal
        .iter()
        .filter_map(|line| match line {
            JournalLine::Round(r) => Some(r.as_ref()),
            _ => None,
        })
        .collect()
}

/// The id of the entity named `name`.
pub fn entity(world: &homie::world::World, name: &str) -> homie::world::EntityId {
    world
        .entities()
        .iter()
        .find(|e| e.name == name)
        .map(|e| e.id)
        .unwrap_or_else(|| panic!("no entity {name}"))
}

/// Executes one subtask directly (no pre-checks), as the pipeline's executor would.
pub fn execute_direct(
    world: &mut homie::world::World,
    skills: &mut SkillSet,
    subtask: homie_plugin_api::Subtask,
) -> homie::journal::Execution {
    use homie::pipeline::checks::Grounded;
    use homie::pipeline::execute::{ExecutionLimits, execute};
    let target = subtask.target.as_deref().map(|n| entity(world, n));
    let place = subtask.place.as_deref().map(|n| entity(world, n));
    let action = subtask.action;
    let grounded = Grounded {
        subtask,
        target,
        place,
        model: None,
    };
    let skill = skills
        .for_action(action, None)
        .expect("a skill for the action");
    execute(
        world,
        skill.skill.as_mut(),
        &skill.info.name,
        &grounded,
        &ExecutionLimits::default(),
        Default::default(),
        5,
    )
}

/// Writes `config.toml` in `dir` running the bundled tasks `only` (ids), `trials` each, with the
/// given planner and extra TOML (plugin tables, skill bindings), and loads it.
pub fn experiment_config(
    dir: &Path,
    planner: &str,
    only: &[&str],
    trials: u32,
    extra: &str,
) -> Result<homie::experiment::Experiment, homie::experiment::ExperimentError> {
    let only: Vec<String> = only.iter().map(|t| format!("\"{t}\"")).collect();
    let text = format!(
        "[experiment]\nname = \"e\"\ntasks = [\"{tasks}\"]\ntrials = {trials}\nonly = [{only}]\n\n[planner]\nname = \"{planner}\"\n\n{extra}\n",
        tasks = root().join("scenes/tasks").display(),
        only = only.join(", "),
    );
    let path = dir.join("config.toml");
    std::fs::write(&path, text).expect("write config");
    homie::experiment::Experiment::load(&path)
}

/// Runs an experiment into `dir/run`.
pub fn run_experiment(
    experiment: &homie::experiment::Experiment,
    dir: &Path,
) -> homie::experiment::RunSummary {
    experiment
        .run(&dir.join("run"), &mut homie::experiment::Silent)
        .expect("run completes")
}

/// Asserts that every trial of a run succeeded (naming the first that did not) and SR is 1.
pub fn assert_all_succeed(summary: &homie::experiment::RunSummary) {
    for trial in &summary.trials {
        assert!(
            homie_metrics::TrialScore::of(&trial.record).success,
            "{} failed: {:?}",
            trial.record.task_id,
            trial.record
        );
    }
    assert_eq!(summary.metrics.overall.sr.map(|e| e.value), Some(1.0));
}

/// Every file of a run directory (relative path → bytes), but those no two runs share: the lock,
/// `timings.json`, and the shards under `shards/`.
pub fn run_files(root: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut found = BTreeMap::new();
    let mut folders = vec![root.to_path_buf()];
    while let Some(folder) = folders.pop() {
        for entry in std::fs::read_dir(&folder).expect("lists the run directory") {
            let path = entry.expect("entry").path();
            let name = path.file_name().unwrap_or_default().to_string_lossy();
            if path.is_dir() && name != "shards" {
                folders.push(path);
            } else if path.is_file() && name != ".lock" && name != "timings.json" {
                let relative = path.strip_prefix(root).expect("inside").to_path_buf();
                found.insert(relative, std::fs::read(&path).expect("reads"));
            }
        }
    }
    found
}

/// Asserts that two run directories hold the same files with the same bytes ([`run_files`]).
pub fn assert_same_run_files(actual: &Path, expected: &Path) {
    let (actual, expected) = (run_files(actual), run_files(expected));
    assert_eq!(
        actual.keys().collect::<Vec<_>>(),
        expected.keys().collect::<Vec<_>>()
    );
    for (path, bytes) in &expected {
        assert!(
            actual.get(path) == Some(bytes),
            "{} differs",
            path.display()
        );
    }
}
