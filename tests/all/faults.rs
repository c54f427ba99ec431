//! Faulty plugins are contained: a panicking or failing skill fails its subtask with a recorded
//! reason, a panicking or failing planner ends its trial as aborted, and the loop goes on.

use homie::journal::{AttemptEnd, EndReason, JournalLine};
use homie::trial::{TrialSpec, run_trial};
use homie_metrics::score;
use homie_plugin_api::{
    API_VERSION, Action, PlanRequest, PlanResponse, Planner, PlannerInfo, PluginError, RobotSpec,
    Skill, SkillCommand, SkillInfo, SkillObservation, SkillRequest, TrialStart,
};
use homie_tests::{
    answer, builtin_skills, bundled_task, exact_settings, rounds, run_scripted, skills_with,
};

/// A navigation skill that panics on its third tick.
struct PanickingNavigate;

impl Skill for PanickingNavigate {
    fn info(&self) -> SkillInfo {
        SkillInfo::new("navigate", "0", vec![Action::GoTo])
    }
    fn begin(&mut self, _: &SkillRequest) -> Result<(), PluginError> {
        Ok(())
    }
    fn step(&mut self, observation: &SkillObservation) -> Result<SkillCommand, PluginError> {
        if observation.tick == 2 {
            panic!("navigation exploded");
        }
        Ok(SkillCommand {
            base: [0.5, 0.0],
            ..SkillCommand::idle()
        })
    }
}

#[test]
fn a_panicking_skill_fails_its_subtask_and_the_trial_goes_on() {
    let mut skills = skills_with(Action::GoTo, Box::new(PanickingNavigate));
    let answers = vec![
        answer("[Go to, sofa]"),
        answer("[Pick, remote]"),
        answer("[End]"),
    ];
    let output = run_scripted(
        &bundled_task("t001"),
        answers,
        &mut skills,
        exact_settings(),
    );
    let all = rounds(&output);
    let attempts = &all[0].execution.as_ref().expect("executed").attempts;
    assert_eq!(attempts.len(), 3);
    for attempt in attempts {
        assert_eq!(attempt.end, AttemptEnd::PluginError);
        assert_eq!(
            attempt.reason.as_deref(),
            Some("plugin panicked: navigation exploded")
        );
        assert_eq!(attempt.ticks, 2);
    }
    assert_eq!(all.len(), 3, "the trial continued after the fault");
    assert!(output.record.ended_by_planner);
}

/// A planner that answers once, then panics or fails.
struct FaultyPlanner {
    calls: u32,
    panic: bool,
}

impl Planner for FaultyPlanner {
    fn info(&self) -> PlannerInfo {
        PlannerInfo {
            name: "faulty".to_string(),
            version: "0".to_string(),
            api_version: API_VERSION,
            privileged: false,
            goal_informed: false,
        }
    }
    fn begin_trial(&mut self, _: &TrialStart) -> Result<(), PluginError> {
        self.calls = 0;
        Ok(())
    }
    fn plan(&mut self, _: &PlanRequest) -> Result<PlanResponse, PluginError> {
        self.calls += 1;
        match (self.calls, self.panic) {
            (1, _) => Ok(PlanResponse::text(answer("[Go to, sofa]"))),
            (_, true) => panic!("planner exploded"),
            (_, false) => Err(PluginError::Internal("server unreachable".to_string())),
        }
    }
}

#[test]
fn a_faulty_planner_aborts_only_its_trial() {
    let mut skills = builtin_skills();
    let mut records = Vec::new();
    for (trial, panic) in [(0, true), (1, false)] {
        let spec = TrialSpec {
            task: bundled_task("t002"),
            trial,
            seed: 9,
            robot: RobotSpec::default(),
            settings: exact_settings(),
        };
        let output = run_trial(&spec, &mut FaultyPlanner { calls: 0, panic }, &mut skills);
        let expected = if panic {
            "plugin panicked: planner exploded"
        } else {
            "plugin failure: server unreachable"
        };
        assert_eq!(output.record.aborted.as_deref(), Some(expected));
        match output.journal.last() {
            Some(JournalLine::End {
                end: EndReason::PlannerFault(reason),
                ..
            }) => assert_eq!(reason, expected),
            other => panic!("unexpected end: {other:?}"),
        }
        assert_eq!(output.record.rounds_used, 1, "the first round ran");
        records.push(output.record);
    }
    let report = score(&records);
    assert_eq!(report.overall.aborted, 2);
    assert_eq!(report.overall.sr.map(|e| e.value), Some(0.0));
}

/// The built-in navigation, which fails as a plugin at the tick it would report done: the
/// robot is where it should be, but the skill faulted.
struct LateFaultNavigate(Box<dyn Skill>);

impl Skill for LateFaultNavigate {
    fn info(&self) -> SkillInfo {
        self.0.info()
    }
    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
        self.0.begin(request)
    }
    fn step(&mut self, observation: &SkillObservation) -> Result<SkillCommand, PluginError> {
        let command = self.0.step(observation)?;
        if command.status == homie_plugin_api::SkillStatus::Done {
            return Err(PluginError::Internal("late fault".to_string()));
        }
        Ok(command)
    }
}

#[test]
fn an_attempt_whose_skill_faulted_fails_whatever_the_world_shows() {
    let navigate = homie_skills::builtin_skill("navigate").expect("built in");
    let mut skills = skills_with(Action::GoTo, Box::new(LateFaultNavigate(navigate)));
    let answers = vec![answer("[Go to, sofa]"), answer("[End]")];
    let output = run_scripted(
        &bundled_task("t001"),
        answers,
        &mut skills,
        exact_settings(),
    );
    let execution = rounds(&output)[0].execution.clone().expect("executed");
    for attempt in &execution.attempts {
        assert_eq!(attempt.end, AttemptEnd::PluginError);
        assert_eq!(
            attempt.reason.as_deref(),
            Some("plugin failure: late fault")
        );
        assert!(
            !attempt.success,
            "a faulted attempt is no success: {attempt:?}"
        );
    }
    assert!(!execution.success);
}
