//! The `replace one skill` check: a short slice of the bundled suite, its keypaths replayed
//! with the plugin performing the actions it declares and the built-in skills the rest, so that
//! every hand-over between the plugin and a built-in skill is exercised as in a trial.
//!
//! The built-in skills alone solve every task of the slice (a test below says so), so a
//! built-in subtask that fails once the plugin has acted is a hand-over failure: a convention
//! the plugin leaves unstated (where Go to leaves the base for the built-in Open, or for the
//! Pick two subtasks later behind an opened fridge door; how Pick leaves the object for the
//! built-in Put). Those fail the check; the plugin's own failures are reported beside them,
//! since how often a skill succeeds is the skill benchmark's question, not conformance's.

use super::Check;
use super::skill::{grounded, run_builtin};
use crate::goals;
use crate::pipeline::execute::{ExecutionLimits, execute};
use crate::scene::Scene;
use crate::source::{Source, SourceError};
use crate::task::{Task, parse_with_scene};
use crate::world::World;
use homie_plugin_api::{Action, RobotSpec, Skill, SkillInfo, Subtask};
use std::sync::Arc;

/// The bundled apartment and its tasks, compiled in so the check runs anywhere.
const APARTMENT: &str = include_str!("../../../scenes/apartment.toml");
const APARTMENT_TASKS: &str = include_str!("../../../scenes/tasks/apartment.toml");

/// The slice: tasks of the apartment that together use every action on a door, drawers, a
/// fridge's inside, tables and a sink.
pub(super) const SLICE: [&str; 3] = ["t010", "t011", "t017"];

/// The slice's tasks.
pub(super) fn slice() -> Result<Vec<Task>, SourceError> {
    let scene = crate::scene::parse(&Source::inline("scenes/apartment.toml", APARTMENT))?;
    let scene: Arc<Scene> = Arc::new(scene);
    let source = Source::inline("scenes/tasks/apartment.toml", APARTMENT_TASKS);
    let mut tasks = parse_with_scene(&source, &scene)?;
    tasks.retain(|t| SLICE.contains(&t.id.as_str()));
    Ok(tasks)
}

/// How one task's replay went.
#[derive(Debug, Default)]
struct Replay {
    /// Every subtask and the goals succeeded.
    solved: bool,
    /// The plugin's subtasks run, and those that succeeded.
    plugin_subtasks: u32,
    plugin_successes: u32,
    /// A built-in subtask that failed after a subtask of the plugin had succeeded.
    hand_over: Option<String>,
    /// Where the replay stopped otherwise, if it did.
    stopped: Option<String>,
}

/// Replays `task`'s first keypath from the scene's start: the plugin's actions by `skill`, the
/// others by the built-in skills, stopping at the first failure.
fn replay(task: &Task, skill: &mut dyn Skill, info: &SkillInfo) -> Replay {
    let robot = RobotSpec::default();
    let mut world = World::new(Arc::clone(&task.scene), robot, task.scene.robot_start);
    let limits = ExecutionLimits::default();
    let mut replay = Replay::default();
    let mut last_plugin: Option<&Subtask> = None;
    let path = task.keypaths.first().map(Vec::as_slice).unwrap_or_default();
    for step in path.iter().filter(|s| s.action != Action::End) {
        if info.actions.contains(&step.action) {
            replay.plugin_subtasks += 1;
            let subtask = grounded(&world, step);
            let execution = execute(
                &mut world,
                skill,
                &info.name,
                &subtask,
                &limits,
                Default::default(),
                11,
            );
            if !execution.success {
                let reason = execution.attempts.last().and_then(|a| a.reason.clone());
                replay.stopped = Some(format!(
                    "{}: the plugin's {step} failed{}",
                    task.id,
                    reason.map(|r| format!(": {r}")).unwrap_or_default()
                ));
                return replay;
            }
            replay.plugin_successes += 1;
            last_plugin = Some(step);
        } else if let Err(failure) = run_builtin(&mut world, step, &limits) {
            let note = format!("{}: the built-in {failure}", task.id);
            match last_plugin {
                Some(previous) => {
                    replay.hand_over = Some(format!("{note}, after the plugin's {previous}"));
                }
                None => replay.stopped = Some(note),
            }
            return replay;
        }
    }
    replay.solved = goals::evaluate(&world, &task.goals)
        .iter()
        .all(|g| g.satisfied);
    if !replay.solved {
        replay.stopped = Some(format!(
            "{}: every subtask succeeded, a goal does not hold",
            task.id
        ));
    }
    replay
}

/// The `replace one skill` check of a skill with `info` (skipped for a skill that declares no
/// action the slice uses, and for one that takes the perception observation: under it no
/// viewpoints are told, so no hand-over convention can be kept).
pub(super) fn replace_one_skill(skill: &mut dyn Skill, info: &SkillInfo) -> Check {
    const NAME: &str = "replace one skill";
    if info.perception {
        return Check::skip(
            NAME,
            "the skill takes the perception observation, which tells no viewpoints",
        );
    }
    let tasks = match slice() {
        Ok(tasks) => tasks,
        Err(error) => return Check::new(NAME, false, format!("the suite slice: {error}")),
    };
    let mut replays = Vec::new();
    for task in &tasks {
        replays.push(replay(task, skill, info));
    }
    let plugin_subtasks: u32 = replays.iter().map(|r| r.plugin_subtasks).sum();
    if plugin_subtasks == 0 {
        return Check::skip(NAME, "no declared action in the suite slice");
    }
    let solved = replays.iter().filter(|r| r.solved).count();
    let successes: u32 = replays.iter().map(|r| r.plugin_successes).sum();
    let hand_overs: Vec<&str> = replays
        .iter()
        .filter_map(|r| r.hand_over.as_deref())
        .collect();
    let mut detail = format!(
        "{solved} of {} tasks ({}) solved with the built-in skills for the other actions; \
         the plugin's subtasks: {successes} of {plugin_subtasks} succeeded",
        tasks.len(),
        SLICE.join(", ")
    );
    for note in replays
        .iter()
        .filter_map(|r| r.hand_over.as_ref().or(r.stopped.as_ref()))
    {
        detail.push_str("; ");
        detail.push_str(note);
    }
    Check::new(NAME, hand_overs.is_empty(), detail)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slice_uses_every_action_and_the_built_in_skills_solve_it() {
        let tasks = slice().expect("the slice loads");
        assert_eq!(tasks.len(), SLICE.len());
        let subtasks: Vec<&Subtask> = tasks
            .iter()
            .flat_map(|t| &t.keypaths[0])
            .filter(|s| s.action != Action::End)
            .collect();
        assert_eq!(subtasks.len(), 34);
        for action in Action::ALL.into_iter().filter(|&a| a != Action::End) {
            assert!(subtasks.iter().any(|s| s.action == action), "{action:?}");
        }
        for name in ["navigate", "pick", "put", "open", "close"] {
            let mut skill = homie_skills::builtin_skill(name).expect("a built-in");
            let info = skill.info();
            let check = replace_one_skill(skill.as_mut(), &info);
            assert_eq!(
                check.verdict,
                super::super::Verdict::Pass,
                "{name}: {}",
                check.detail
            );
            assert!(
                check.detail.starts_with("3 of 3 tasks"),
                "{name}: {}",
                check.detail
            );
        }
    }
}
