//! The symbolic planner with the built-in skills on the bundled apartment: it solves the tasks
//! it should, every trial ends with its own End, runs are reproducible, and failed skills are
//! re-planned.

use homie::journal::{self, JournalLine};
use homie::trial::{TrialOutput, TrialSettings, TrialSpec, run_trial};
use homie_metrics::TrialScore;
use homie_planners::SymbolicPlanner;
use homie_plugin_api::{
    Action, PluginError, RobotSpec, Skill, SkillCommand, SkillInfo, SkillObservation, SkillRequest,
    SkillStatus,
};
use homie_tests::{
    builtin_skills, bundled_task, bundled_tasks, experiment_config, rounds, run_experiment,
    skills_with,
};
use std::sync::Arc;

/// Tasks whose goals the symbolic planner reaches along an annotated keypath (SR 1).
const SOLVED: &[&str] = &["t001", "t002", "t003", "t004", "t007", "t008", "t010"];

fn trial(task: &str, seed: u64, skills: &mut homie::plugins::SkillSet) -> TrialOutput {
    let spec = TrialSpec {
        task: bundled_task(task),
        trial: 0,
        seed,
        robot: RobotSpec::default(),
        settings: TrialSettings::default(),
    };
    run_trial(&spec, &mut SymbolicPlanner::new(), skills)
}

#[test]
fn symbolic_planner_solves_bundled_tasks_in_an_experiment() {
    let dir = tempfile::tempdir().expect("tempdir");
    let experiment =
        experiment_config(dir.path(), "symbolic", SOLVED, 2, "").expect("config loads");
    let summary = run_experiment(&experiment, dir.path());
    assert_eq!(summary.trials.len(), SOLVED.len() * 2);
    for report in &summary.trials {
        let record = &report.record;
        let name = format!("{} #{}", record.task_id, record.trial + 1);
        assert!(record.ended_by_planner, "{name} did not end by End");
        assert_eq!(record.goal_satisfied, Some(true), "{name}: goals not met");
        assert!(TrialScore::of(record).success, "{name}: TP < 1");
        assert!(record.aborted.is_none(), "{name}: {:?}", record.aborted);
    }
    assert_eq!(summary.metrics.overall.sr.map(|e| e.value), Some(1.0));
    assert_eq!(summary.metrics.goal_satisfied, Some(1.0));
}

#[test]
fn every_bundled_trial_finishes() {
    let mut skills = builtin_skills();
    let max_rounds = TrialSettings::default().max_rounds;
    for task in bundled_tasks() {
        let output = trial(&task.id, 11, &mut skills);
        let record = &output.record;
        let subtasks: Vec<Option<String>> = rounds(&output)
            .iter()
            .map(|r| r.parsed.as_ref().map(|p| p.inner_text()))
            .collect();
        assert!(
            record.aborted.is_none(),
            "{}: {:?}",
            task.id,
            record.aborted
        );
        assert!(record.rounds_used <= max_rounds, "{}", task.id);
        assert!(
            output
                .journal
                .iter()
                .any(|l| matches!(l, JournalLine::End { .. })),
            "{}: the journal has no end line",
            task.id
        );
        if SOLVED.contains(&task.id.as_str()) {
            assert!(
                record.ended_by_planner && record.rounds_used < max_rounds,
                "{} did not end by its own End: {subtasks:#?}",
                task.id
            );
            assert_eq!(record.goal_satisfied, Some(true), "{}", task.id);
        }
    }
}

#[test]
fn the_planner_gets_goals_and_rooms_but_no_keypaths() {
    let output = trial("t003", 5, &mut builtin_skills());
    let start = match output.journal.first() {
        Some(JournalLine::Start { planner, .. }) => planner.clone(),
        other => panic!("unexpected first line {other:?}"),
    };
    assert!(start.goal_informed && !start.privileged);
    assert_eq!(output.record.goal_satisfied, Some(true));
}

#[test]
fn symbolic_runs_are_reproducible() {
    let first =
        journal::to_bytes(&trial("t010", 42, &mut builtin_skills()).journal).expect("encodes");
    let second =
        journal::to_bytes(&trial("t010", 42, &mut builtin_skills()).journal).expect("encodes");
    assert!(!first.is_empty());
    assert_eq!(first, second);
}

/// The built-in pick, failing its first `failures` attempts.
struct FlakyPick {
    inner: Box<dyn Skill>,
    failures: u32,
    failing: bool,
}

impl Skill for FlakyPick {
    fn info(&self) -> SkillInfo {
        self.inner.info()
    }
    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
        self.failing = self.failures > 0;
        self.failures = self.failures.saturating_sub(1);
        self.inner.begin(request)
    }
    fn step(&mut self, observation: &SkillObservation) -> Result<SkillCommand, PluginError> {
        if self.failing {
            return Ok(SkillCommand {
                status: SkillStatus::Failed("flaky gripper".to_string()),
                ..SkillCommand::idle()
            });
        }
        self.inner.step(observation)
    }
}

#[test]
fn a_pick_that_fails_is_retried_and_the_task_still_succeeds() {
    let inner = homie_skills::builtin_skill("pick").expect("built-in pick");
    let flaky = FlakyPick {
        inner,
        failures: 3,
        failing: false,
    };
    let mut skills = skills_with(Action::Pick, Box::new(flaky));
    let output = trial("t001", 3, &mut skills);
    let picks: Vec<bool> = rounds(&output)
        .iter()
        .filter(|r| {
            r.parsed
                .as_ref()
                .and_then(|p| p.action)
                .is_some_and(|a| a == Action::Pick)
        })
        .map(|r| r.success)
        .collect();
    assert_eq!(picks, [false, true], "{:#?}", rounds(&output));
    assert_eq!(output.record.goal_satisfied, Some(true));
    assert!(output.record.ended_by_planner);
}

#[test]
fn every_name_the_planner_writes_was_observed_or_given() {
    // A room, a goal's name or a name in an earlier (or this round's) observation: the planner
    // knows nothing of the scene beyond that.
    for id in ["t006", "t010"] {
        names_were_observed_or_given(id);
    }
}

fn names_were_observed_or_given(id: &str) {
    let output = trial(id, 8, &mut builtin_skills());
    let task: Arc<homie::task::Task> = bundled_task(id);
    let rooms: Vec<String> = task.scene.rooms.iter().map(|r| r.name.clone()).collect();
    let mut seen: Vec<String> = Vec::new();
    for round in rounds(&output) {
        if let Some(ask) = round.asks.first() {
            seen.push(ask.prompt.clone());
        }
        let Some(parsed) = &round.parsed else {
            continue;
        };
        for name in &parsed.args {
            let known = rooms.contains(name)
                || task
                    .goals
                    .iter()
                    .any(|g| g.objects.contains(name) || g.place.as_deref() == Some(name.as_str()))
                || seen.iter().any(|prompt| {
                    prompt
                        .lines()
                        .find(|l| l.starts_with("Observation:"))
                        .is_some_and(|l| l.contains(name.as_str()))
                });
            assert!(known, "{id}: `{name}` was never observed");
        }
    }
    assert_eq!(output.record.goal_satisfied, Some(true));
}
