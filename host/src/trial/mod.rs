//! One trial of the EMMOE loop, as a small state machine: [`Trial::new`] sets the world up and
//! records the start, [`Trial::begin`] tells the planner, then each [`Trial::round`] runs the
//! pipeline's stages in order (ask → check → act → close the round) until the trial ends, and
//! [`Trial::finish`] judges the goals and derives the scored record from the journal.

mod pictures;
mod settings;
mod start;

pub use pictures::TrialPicture;
pub use settings::{ImageSettings, TrialSettings};

use crate::goals::evaluate;
use crate::journal::round4;
use crate::journal::{
    self, Ask, EndReason, Execution, GroundingRecord, JournalLine, Rejection, RoundRecord, bounded,
};
use crate::observe::{inventory, observe};
use crate::pipeline::ask::{Asked, Question, ask};
use crate::pipeline::checks::{Grounded, grounding_record, precheck, resolved_names};
use crate::pipeline::contained;
use crate::pipeline::execute::execute;
use crate::pipeline::feedback::sentence;
use crate::pipeline::timeouts::{MAX_UNRESPONSIVE_SUBTASKS, skipped_unresponsive, timed_out};
use crate::plugins::{SkillSet, guarded};
use crate::render::Marker;
use crate::task::Task;
use crate::world::World;
use homie_metrics::{ErrorCode, TrialRecord};
use homie_plugin_api::text::{ParsedResponse, system_prompt};
use homie_plugin_api::{
    Action, HistoryEntry, ModelInfo, Planner, PlannerInfo, RobotSpec, TrialStart,
};
use start::start_pose;
use std::collections::BTreeMap;
use std::sync::Arc;

/// A finished trial.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialOutput {
    /// The journal.
    pub journal: Vec<JournalLine>,
    /// The pictures it drew ([`ImageSettings`]), in order.
    pub pictures: Vec<TrialPicture>,
    /// The record for scoring, derived from the journal (the one its end line carries).
    pub record: TrialRecord,
    /// Physics steps run (for throughput reports; not in the journal).
    pub physics_steps: u64,
    /// Nanoseconds inside physics stepping (not in the journal).
    pub physics_nanos: u64,
}

/// Everything a trial needs besides its plugins.
#[derive(Debug, Clone)]
pub struct TrialSpec {
    /// The task.
    pub task: Arc<Task>,
    /// Trial index within the task.
    pub trial: u32,
    /// Seed of the trial.
    pub seed: u64,
    /// The robot.
    pub robot: RobotSpec,
    /// Loop settings.
    pub settings: TrialSettings,
}

/// Runs one trial from start to end.
pub fn run_trial(
    spec: &TrialSpec,
    planner: &mut dyn Planner,
    skills: &mut SkillSet,
) -> TrialOutput {
    let mut trial = Trial::new(spec, planner, skills);
    let end = match trial.begin() {
        Err(end) => end,
        Ok(()) => loop {
            if let Some(end) = trial.round() {
                break end;
            }
        },
    };
    trial.finish(end)
}

/// A trial in progress: its world, its plugins and its journal so far.
pub struct Trial<'a> {
    spec: &'a TrialSpec,
    planner: &'a mut dyn Planner,
    skills: &'a mut SkillSet,
    world: World,
    models: Vec<ModelInfo>,
    system: String,
    info: PlannerInfo,
    journal: Vec<JournalLine>,
    history: Vec<HistoryEntry>,
    feedback: Option<String>,
    rounds_used: u32,
    pictures: Vec<TrialPicture>,
    markers: Vec<Marker>,
    /// Per skill, the subtasks of this trial in which it timed out.
    unresponsive: BTreeMap<String, u32>,
}

/// What the check and act stages decided about a parsed subtask.
#[derive(Debug, Default)]
struct Verdict {
    grounding: Option<GroundingRecord>,
    rejection: Option<Rejection>,
    execution: Option<Execution>,
    success: bool,
    feedback: Option<String>,
    end: Option<EndReason>,
}

impl Verdict {
    /// A subtask refused before execution.
    fn rejected(rejection: Rejection, grounding: Option<GroundingRecord>) -> Verdict {
        Verdict {
            grounding,
            feedback: Some(rejection.feedback.clone()),
            rejection: Some(rejection),
            ..Verdict::default()
        }
    }
}

/// A rejected subtask: the failed check, and what its names resolved to.
type Rejected = (Rejection, Option<GroundingRecord>);

/// The counters a round's record is measured from.
#[derive(Debug, Clone, Copy)]
struct RoundStart {
    ticks: u64,
    path: f64,
}

impl<'a> Trial<'a> {
    /// Sets a trial up: the robot at its (jittered) start in a fresh world, the system prompt
    /// for the offered skills, and the journal's start line.
    pub fn new(
        spec: &'a TrialSpec,
        planner: &'a mut dyn Planner,
        skills: &'a mut SkillSet,
    ) -> Trial<'a> {
        let task = &spec.task;
        let start = start_pose(spec);
        let world = World::with_settings(
            Arc::clone(&task.scene),
            spec.robot.clone(),
            start,
            spec.settings.world,
            spec.seed,
        );
        let models = skills.models();
        let system = system_prompt(&models);
        let mut info = guarded(|| planner.info()).unwrap_or_else(|panic| PlannerInfo {
            name: format!("unknown ({panic})"),
            version: String::new(),
            api_version: homie_plugin_api::API_VERSION,
            privileged: false,
            goal_informed: false,
        });
        for text in [&mut info.name, &mut info.version] {
            *text = bounded::noted(std::mem::take(text), bounded::MAX_NAME_BYTES);
        }
        let journal = vec![JournalLine::Start {
            task: task.id.clone(),
            trial: spec.trial,
            seed: spec.seed,
            scene: task.scene.name.clone(),
            instruction: task.instruction.clone(),
            planner: info.clone(),
            start,
            system_prompt: system.clone(),
        }];
        Trial {
            spec,
            planner,
            skills,
            world,
            models,
            system,
            info,
            journal,
            history: Vec::new(),
            feedback: None,
            rounds_used: 0,
            pictures: Vec::new(),
            markers: Vec::new(),
            unresponsive: BTreeMap::new(),
        }
    }

    /// Tells the planner the trial begins (with the keypaths only for a privileged planner and
    /// the goals only for a goal-informed one); a planner that fails here ends the trial.
    pub fn begin(&mut self) -> Result<(), EndReason> {
        let task = &self.spec.task;
        let start = TrialStart {
            task_id: task.id.clone(),
            instruction: task.instruction.clone(),
            trial: self.spec.trial,
            seed: self.spec.seed,
            models: self.models.clone(),
            keypaths: if self.info.privileged {
                task.keypaths.clone()
            } else {
                Vec::new()
            },
            rooms: task.scene.rooms.iter().map(|r| r.name.clone()).collect(),
            goals: if self.info.goal_informed {
                task.goals.clone()
            } else {
                Vec::new()
            },
        };
        contained(|| self.planner.begin_trial(&start)).map_err(EndReason::PlannerFault)
    }

    /// Plays one round; returns why the trial ends when it does.
    pub fn round(&mut self) -> Option<EndReason> {
        if self.rounds_used >= self.spec.settings.max_rounds {
            return Some(EndReason::RoundCap);
        }
        let round = self.rounds_used + 1;
        let before = RoundStart {
            ticks: self.world.stats().control_ticks,
            path: self.world.robot().path_length,
        };
        let Asked {
            asks,
            feedback,
            answer,
        } = self.ask(round);
        let parsed = match answer {
            Ok(parsed) => parsed,
            Err(end) => {
                self.record_unparsed(round, asks, feedback);
                return Some(end);
            }
        };
        self.rounds_used = round;
        let verdict = match self.check(&parsed) {
            Ok(grounded) => self.act(round, grounded),
            Err((rejection, names)) => Verdict::rejected(rejection, names),
        };
        self.close_round(round, before, asks, parsed, verdict)
    }

    /// Ends the trial: the goal conditions judged on the final world, the record derived from
    /// the journal and written in its end line, the top-down picture drawn.
    pub fn finish(mut self, end: EndReason) -> TrialOutput {
        let task = &self.spec.task;
        let goals = evaluate(&self.world, &task.goals);
        let record = journal::record::derive(
            task,
            self.spec.trial,
            journal::rounds(&self.journal),
            &end,
            &goals,
        );
        self.journal.push(JournalLine::End {
            end,
            goals,
            record: Box::new(record.clone()),
        });
        if self.spec.settings.images.top_down {
            self.pictures
                .extend(pictures::top_down(&self.world, &self.markers));
        }
        let stats = self.world.stats();
        TrialOutput {
            journal: self.journal,
            pictures: self.pictures,
            record,
            physics_steps: stats.physics_steps,
            physics_nanos: stats.physics_nanos,
        }
    }

    /// Stage 1: what the robot observes (and, with views on, sees) is put to the planner until
    /// an answer parses.
    fn ask(&mut self, round: u32) -> Asked {
        let settings = &self.spec.settings;
        let observation = observe(&self.world);
        let images = if settings.images.views {
            pictures::view_images(&self.world, settings.images.size, round, &mut self.pictures)
        } else {
            Vec::new()
        };
        let held = inventory(&self.world);
        let question = Question {
            round,
            instruction: &self.spec.task.instruction,
            inventory: &held,
            history: &self.history,
            feedback: self.feedback.as_deref(),
            observation: &observation,
            models: &self.models,
            system: &self.system,
            images: &images,
            max_format_failures: settings.max_format_failures,
        };
        ask(&mut *self.planner, &question)
    }

    /// Stage 2: the pre-execution checks; a rejection keeps what the names resolved to.
    fn check(&self, parsed: &ParsedResponse) -> Result<Grounded, Rejected> {
        let settings = &self.spec.settings;
        precheck(&self.world, parsed, &self.models, settings.distance).map_err(|rejection| {
            let names = resolved_names(&self.world, parsed, &self.models);
            (rejection, names)
        })
    }

    /// Stage 3: End ends the trial; any other subtask runs on the skill the planner named (or
    /// the one bound to its action). An action no skill implements is refused as F1.
    fn act(&mut self, round: u32, grounded: Grounded) -> Verdict {
        let grounding = Some(grounding_record(&self.world, &grounded));
        let action = grounded.subtask.action;
        if action == Action::End {
            return Verdict {
                grounding,
                success: true,
                end: Some(EndReason::PlannerEnd),
                ..Verdict::default()
            };
        }
        let Some(skill) = self.skills.for_action(action, grounded.model.as_deref()) else {
            let rejection = Rejection {
                code: ErrorCode::F1,
                feedback: sentence(ErrorCode::F1, action.lower(), ""),
            };
            return Verdict::rejected(rejection, grounding);
        };
        let settings = &self.spec.settings;
        let seed = self.spec.seed ^ u64::from(round).wrapping_mul(0xA24B_AED4_963E_E407);
        let timeouts = self
            .unresponsive
            .entry(skill.info.name.clone())
            .or_default();
        let skipped = *timeouts >= MAX_UNRESPONSIVE_SUBTASKS;
        let execution = if skipped {
            skipped_unresponsive(action, &skill.info.name, *timeouts)
        } else {
            execute(
                &mut self.world,
                skill.skill.as_mut(),
                &skill.info.name,
                &grounded,
                &settings.execution,
                settings.criteria,
                seed,
            )
        };
        if !skipped && timed_out(&execution) {
            *timeouts += 1;
        }
        Verdict {
            grounding,
            success: execution.success,
            feedback: execution.feedback.clone(),
            execution: Some(execution),
            ..Verdict::default()
        }
    }

    /// Stage 4: the round goes into the history, its feedback to the next round, its marker on
    /// the top-down picture and its record into the journal.
    fn close_round(
        &mut self,
        round: u32,
        before: RoundStart,
        asks: Vec<Ask>,
        parsed: ParsedResponse,
        verdict: Verdict,
    ) -> Option<EndReason> {
        let subtask = parsed.subtask();
        if subtask.as_ref().is_some_and(|s| s.action != Action::End) {
            let pose = self.world.robot().pose;
            self.markers.push(Marker {
                position: [pose[0], pose[1]],
                number: round,
                success: verdict.success,
            });
        }
        self.history.push(HistoryEntry {
            round,
            text: parsed.inner_text(),
            subtask,
            success: verdict.success,
        });
        self.feedback = verdict.feedback.clone();
        let record = RoundRecord {
            round,
            asks,
            parsed: Some(parsed),
            grounding: verdict.grounding,
            rejection: verdict.rejection,
            execution: verdict.execution,
            success: verdict.success,
            feedback: verdict.feedback,
            inventory: inventory(&self.world),
            base: self.world.robot().pose.map(round4),
            ticks: (self.world.stats().control_ticks - before.ticks) as u32,
            base_path: round4(self.world.robot().path_length - before.path),
        };
        self.journal.push(JournalLine::Round(Box::new(record)));
        verdict.end
    }

    /// A round in which no answer parsed (the trial ends with it).
    fn record_unparsed(&mut self, round: u32, asks: Vec<Ask>, feedback: Option<String>) {
        self.journal.push(JournalLine::Round(Box::new(RoundRecord {
            round,
            asks,
            parsed: None,
            grounding: None,
            rejection: None,
            execution: None,
            success: false,
            feedback,
            inventory: inventory(&self.world),
            base: self.world.robot().pose.map(round4),
            ticks: 0,
            base_path: 0.0,
        })));
    }
}
