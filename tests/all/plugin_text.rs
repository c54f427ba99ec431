//! Plugin text is bounded in journals: a skill failing with a 10 MB reason, a planner answering
//! 10 MB, failing with a 10 MB error or naming itself with 10 MB leave a journal of bounded size,
//! with every cut recorded.

use homie::journal::bounded::{MAX_ANSWER_BYTES, MAX_NAME_BYTES, MAX_REASON_BYTES};
use homie::journal::{self, JournalLine};
use homie::trial::{TrialSpec, run_trial};
use homie_plugin_api::{
    API_VERSION, Action, PlanRequest, PlanResponse, Planner, PlannerInfo, PluginError, RobotSpec,
    Skill, SkillCommand, SkillInfo, SkillObservation, SkillRequest, SkillStatus, TrialStart,
};
use homie_tests::{answer, bundled_task, exact_settings, rounds, run_scripted, skills_with};

const HUGE: usize = 10 * 1024 * 1024;

/// A Go to skill that fails every attempt with a 10 MB reason.
struct VerboseNavigate;

impl Skill for VerboseNavigate {
    fn info(&self) -> SkillInfo {
        SkillInfo::new("navigate", "0", vec![Action::GoTo])
    }
    fn begin(&mut self, _: &SkillRequest) -> Result<(), PluginError> {
        Ok(())
    }
    fn step(&mut self, _: &SkillObservation) -> Result<SkillCommand, PluginError> {
        Ok(SkillCommand {
            status: SkillStatus::Failed("x".repeat(HUGE)),
            ..SkillCommand::idle()
        })
    }
}

fn journal_bytes(journal: &[JournalLine]) -> usize {
    journal::to_bytes(journal).expect("encodes").len()
}

#[test]
fn a_skill_failing_with_a_huge_reason_leaves_a_bounded_journal() {
    let mut skills = skills_with(Action::GoTo, Box::new(VerboseNavigate));
    let answers = vec![answer("[Go to, sofa]"), answer("[End]")];
    let output = run_scripted(
        &bundled_task("t001"),
        answers,
        &mut skills,
        exact_settings(),
    );
    let attempts = &rounds(&output)[0].execution.as_ref().expect("ran").attempts;
    assert_eq!(attempts.len(), 3);
    for attempt in attempts {
        let reason = attempt.reason.as_deref().expect("a reason");
        assert!(reason.len() <= MAX_REASON_BYTES, "{}", reason.len());
        assert!(reason.ends_with("bytes cut]"), "the cut is recorded");
    }
    assert!(journal_bytes(&output.journal) < 64 * 1024);
}

/// A planner whose every text is huge: its name, its answer, then its error.
struct VerbosePlanner {
    calls: u32,
}

impl Planner for VerbosePlanner {
    fn info(&self) -> PlannerInfo {
        PlannerInfo {
            name: "n".repeat(HUGE),
            version: "v".repeat(HUGE),
            api_version: API_VERSION,
            privileged: false,
            goal_informed: false,
        }
    }
    fn begin_trial(&mut self, _: &TrialStart) -> Result<(), PluginError> {
        Ok(())
    }
    fn plan(&mut self, _: &PlanRequest) -> Result<PlanResponse, PluginError> {
        self.calls += 1;
        match self.calls {
            1 => Ok(PlanResponse::text(format!(
                "{}{}",
                answer("[Go to, sofa]"),
                " padding".repeat(HUGE / 8)
            ))),
            _ => Err(PluginError::Internal("e".repeat(HUGE))),
        }
    }
}

#[test]
fn a_planner_with_huge_texts_leaves_a_bounded_journal() {
    let spec = TrialSpec {
        task: bundled_task("t001"),
        trial: 0,
        seed: 1,
        robot: RobotSpec::default(),
        settings: exact_settings(),
    };
    let output = run_trial(
        &spec,
        &mut VerbosePlanner { calls: 0 },
        &mut homie_tests::builtin_skills(),
    );
    let Some(JournalLine::Start { planner, .. }) = output.journal.first() else {
        panic!("no start line");
    };
    assert!(planner.name.len() <= MAX_NAME_BYTES && planner.version.len() <= MAX_NAME_BYTES);
    let first = &rounds(&output)[0].asks[0];
    let response = first.response.as_deref().expect("an answer");
    assert_eq!(response.len(), MAX_ANSWER_BYTES);
    assert_eq!(
        first.response_cut,
        answer("[Go to, sofa]").len() + HUGE - MAX_ANSWER_BYTES
    );
    assert!(
        rounds(&output)[0].parsed.is_some(),
        "the cut answer still parsed"
    );
    let aborted = output
        .record
        .aborted
        .as_deref()
        .expect("the error aborted the trial");
    assert!(aborted.len() <= MAX_REASON_BYTES && aborted.ends_with("bytes cut]"));
    assert!(journal_bytes(&output.journal) < 256 * 1024);
}
