//! The perception observation end to end: trials in the planner loop whose Go to finds its
//! target with the camera, the lidar and the detector (the built-in `explore` skill, and a
//! Python process skill that receives the images) and whose Pick finds it with the camera (the
//! built-in `look_pick`), reproducible to the byte.

use homie::experiment::{Experiment, Silent};
use homie::world::Profile;
use homie_plugin_api::Action;
use serde_json::Value;
use std::path::Path;

/// The task the trials run: its first subtask is a Go to an object in another room.
const TASK: &str = "t001";

/// Runs the bundled configuration's `TASK` once under the perception profile, each action of
/// `skills` bound to its skill (built in, or the process plugin of that name in `plugins`),
/// into `dir`; returns the journal's records.
fn perception_trial(dir: &Path, skills: &[(Action, &str)], plugins: &str) -> Vec<Value> {
    let root = homie_tests::root();
    let text = std::fs::read_to_string(root.join("config.toml")).expect("bundled config");
    let text = text.replace(
        "tasks = [\"scenes/tasks\"]",
        &format!(
            "tasks = [{:?}]",
            root.join("scenes/tasks").display().to_string()
        ),
    );
    std::fs::create_dir_all(dir).expect("creates");
    let config = dir.join("config.toml");
    std::fs::write(&config, format!("{text}\n{plugins}")).expect("writes");
    let mut experiment = Experiment::load(&config).expect("config");
    experiment.tasks.retain(|task| task.id == TASK);
    experiment.config = experiment
        .config
        .with_trials(1)
        .with_profile(Profile::Perception);
    for &(action, skill) in skills {
        experiment.config = experiment
            .config
            .with_skill(action, skill)
            .expect("a known skill");
    }
    experiment
        .run(&dir.join("run"), &mut Silent)
        .expect("the trial runs");
    let journal = std::fs::read_to_string(dir.join(format!("run/journals/{TASK}-1.jsonl")))
        .expect("a journal");
    journal
        .lines()
        .map(|line| serde_json::from_str(line).expect("a record"))
        .collect()
}

/// Every attempt the journal records, with its subtask's action.
fn attempts(records: &[Value]) -> Vec<(String, Value)> {
    let mut out = Vec::new();
    for record in records {
        let Some(execution) = record.get("execution").filter(|e| !e.is_null()) else {
            continue;
        };
        let action = record
            .pointer("/parsed/action")
            .and_then(Value::as_str)
            .unwrap_or_default()
            .to_string();
        for attempt in execution["attempts"].as_array().into_iter().flatten() {
            out.push((action.clone(), attempt.clone()));
        }
    }
    out
}

/// Checks that every attempt of each action of `perceiving` (its name as the journal writes it)
/// ran on the skill whose info names it as paired there, under perception, that there was at
/// least one, and that everything else (the privileged built-ins) ran on privileged state, and
/// that the trial ended.
fn check_observations(records: &[Value], perceiving: &[(&str, &str)]) {
    let attempts = attempts(records);
    for &(name, skill) in perceiving {
        let of_action: Vec<&Value> = attempts
            .iter()
            .filter(|(action, _)| action == name)
            .map(|(_, a)| a)
            .collect();
        assert!(!of_action.is_empty(), "no {name}: {records:?}");
        for attempt in &of_action {
            assert_eq!(attempt["skill"], skill, "{attempt}");
            assert_eq!(attempt["observation"], "perception", "{attempt}");
            assert!(attempt["ticks"].as_u64().expect("ticks") > 0, "{attempt}");
        }
    }
    let privileged = |action: &String| perceiving.iter().all(|(name, _)| name != action);
    for (action, attempt) in attempts.iter().filter(|(action, _)| privileged(action)) {
        assert!(attempt.get("observation").is_none(), "{action}: {attempt}");
    }
    assert!(
        records.iter().any(|r| r["kind"] == "end"),
        "the trial ended: {:?}",
        records.last()
    );
}

#[test]
fn a_perception_trial_runs_with_the_explore_and_look_pick_skills_and_repeats_to_the_byte() {
    let dir = tempfile::tempdir().expect("tempdir");
    let skills = [(Action::GoTo, "explore"), (Action::Pick, "look_pick")];
    let records = perception_trial(&dir.path().join("a"), &skills, "");
    check_observations(&records, &[("Go to", "explore"), ("Pick", "look_pick")]);
    let again = perception_trial(&dir.path().join("b"), &skills, "");
    assert_eq!(records, again, "the same seed gives the same journal");
}

#[test]
fn a_python_skill_receives_the_camera_and_finds_its_target_by_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script = homie_tests::root().join("plugin-api/python/examples/perception_go_to_skill.py");
    let plugin = format!(
        "[plugins.py-look]\nkind = \"process\"\ncommand = \"python3\"\nargs = [{:?}]\n",
        script.display().to_string()
    );
    let records = perception_trial(dir.path(), &[(Action::GoTo, "py-look")], &plugin);
    check_observations(&records, &[("Go to", "perception-go-to")]);
    // The skill knows nothing but what it sees: a Go to it reports done is one it found.
    let found = attempts(&records)
        .into_iter()
        .any(|(action, attempt)| action == "Go to" && attempt["end"] == "done");
    assert!(found, "no Go to found its target: {:?}", attempts(&records));
}
