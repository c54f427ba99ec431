//! One trial of the EMMOE loop: observe, ask the planner, parse, pre-check, execute, verify,
//! feed back; every round appended to the trial's journal.

use crate::goals::{GoalResult, evaluate};
use crate::ground::{normalize, resolve};
use crate::observe::{inventory, observe};
use crate::pipeline::checks::{DistanceLimits, Grounded, Rejection, precheck};
use crate::pipeline::execute::{Execution, ExecutionLimits, execute};
use crate::pipeline::feedback::sentence;
use crate::pipeline::verify::SuccessCriteria;
use crate::plugins::{SkillSet, guarded};
use crate::render::{Marker, Picture};
use crate::task::Task;
use crate::world::{World, grid};
use homie_metrics::{AttemptRecord, ErrorCode, ErrorEvent, Step, TrialRecord};
use homie_plugin_api::text::{ParsedResponse, parse_response, render_instruction, system_prompt};
use homie_plugin_api::{
    Action, HistoryEntry, PlanRequest, Planner, PlannerInfo, Prompt, RobotSpec, TrialStart, Usage,
    ViewDirection, ViewImage,
};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Settings of the loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialSettings {
    /// Most rounds per trial.
    pub max_rounds: u32,
    /// Most unparseable answers in one round before the trial is ended.
    pub max_format_failures: u32,
    /// Largest random offset of the robot's start position from the scene's, m.
    pub start_jitter: f64,
    /// Largest random offset of the robot's start heading, rad.
    pub start_yaw_jitter: f64,
    /// Distance check limits.
    pub distance: DistanceLimits,
    /// Execution limits.
    pub execution: ExecutionLimits,
    /// Physical success criteria.
    pub criteria: SuccessCriteria,
    /// Which pictures the trial renders.
    #[serde(default)]
    pub images: ImageSettings,
}

/// Which pictures a trial renders.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ImageSettings {
    /// Render the four first-person views every round, send them to the planner
    /// ([`PlanRequest::images`]) and keep them with the trial.
    pub views: bool,
    /// Side of each (square) view, pixels.
    pub size: u32,
    /// Draw a top-down picture of the trial: rooms, furniture, the base's path and the subtasks.
    pub top_down: bool,
}

impl Default for ImageSettings {
    fn default() -> Self {
        ImageSettings {
            views: false,
            size: 224,
            top_down: true,
        }
    }
}

impl Default for TrialSettings {
    fn default() -> Self {
        TrialSettings {
            max_rounds: 20,
            max_format_failures: 5,
            start_jitter: 0.2,
            start_yaw_jitter: 0.3,
            distance: DistanceLimits::default(),
            execution: ExecutionLimits::default(),
            criteria: SuccessCriteria::default(),
            images: ImageSettings::default(),
        }
    }
}

/// Why a trial ended.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "reason", content = "detail")]
pub enum EndReason {
    /// The planner's own End.
    PlannerEnd,
    /// The round cap was reached.
    RoundCap,
    /// Too many unparseable answers in one round (forced End).
    FormatFailures,
    /// The planner failed (error or panic); the trial is aborted.
    PlannerFault(String),
}

/// One ask of a round (several when answers cannot be parsed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ask {
    /// The round instruction sent.
    pub prompt: String,
    /// The planner's answer.
    pub response: Option<String>,
    /// Why it could not be parsed.
    pub parse_error: Option<String>,
    /// What the answer cost, when the planner reports usage.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub usage: Option<Usage>,
}

/// The grounding of a subtask, by scene names.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct GroundingRecord {
    /// Scene name of the target.
    pub target: Option<String>,
    /// Scene name of the place.
    pub place: Option<String>,
    /// The model used.
    pub model: Option<String>,
}

/// One round of a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoundRecord {
    /// Round number, from 1 (unparsed asks belong to the round they were asked for).
    pub round: u32,
    /// The asks of this round.
    pub asks: Vec<Ask>,
    /// The parsed answer, when one parsed.
    pub parsed: Option<ParsedResponse>,
    /// The grounding, when the pre-checks passed.
    pub grounding: Option<GroundingRecord>,
    /// The pre-check that failed.
    pub rejection: Option<Rejection>,
    /// The execution, when the subtask ran.
    pub execution: Option<Execution>,
    /// Whether the round succeeded.
    pub success: bool,
    /// Feedback given for the next round.
    pub feedback: Option<String>,
    /// Inventory after the round.
    pub inventory: Vec<String>,
    /// Base pose after the round.
    pub base: [f64; 3],
    /// Control ticks the round's skills ran (arm resets included).
    pub ticks: u32,
    /// Base path length during the round, m.
    pub base_path: f64,
}

/// A line of a trial journal (JSON lines: one `start`, one `round` per round, one `end`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum JournalLine {
    /// The trial's setup.
    Start {
        /// Task id.
        task: String,
        /// Trial index.
        trial: u32,
        /// The trial's seed.
        seed: u64,
        /// Scene name.
        scene: String,
        /// Instruction.
        instruction: String,
        /// The planner.
        planner: PlannerInfo,
        /// The robot's start pose.
        start: [f64; 3],
        /// The system prompt.
        system_prompt: String,
    },
    /// A round.
    Round(Box<RoundRecord>),
    /// The trial's end.
    End {
        /// Why it ended.
        end: EndReason,
        /// Goal conditions on the final world.
        goals: Vec<GoalResult>,
        /// The record scored by the metrics.
        record: Box<TrialRecord>,
    },
}

/// A picture a trial drew, to be saved with it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrialPicture {
    /// File name (`round-01-front.png`, `top-down.png`).
    pub name: String,
    /// The PNG file.
    pub png: Vec<u8>,
}

/// A finished trial.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialOutput {
    /// The journal.
    pub journal: Vec<JournalLine>,
    /// The pictures it drew ([`ImageSettings`]), in order.
    pub pictures: Vec<TrialPicture>,
    /// The record for scoring.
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

/// The parse error recorded for an answer the planner reports as cut off.
const TRUNCATED: &str = "the answer was cut off at the model's token limit";

fn round4(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

/// The robot's start: the scene's start pose moved by a seeded random offset, kept only where the
/// base fits.
fn start_pose(spec: &TrialSpec) -> [f64; 3] {
    let scene = &spec.task.scene;
    let nominal = scene.robot_start;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(spec.seed);
    let grid = grid::static_grid(scene, spec.robot.base_height + grid::HEIGHT_MARGIN);
    let radius = spec.robot.base_radius + 0.05;
    let fits = |p: [f64; 3]| {
        let steps = (radius / grid.resolution).ceil() as i64;
        let (cx, cy) = grid.cell_of([p[0], p[1]]);
        (-steps..=steps).all(|dy| {
            (-steps..=steps).all(|dx| {
                let c = grid.center_of(cx + dx, cy + dy);
                (c[0] - p[0]).hypot(c[1] - p[1]) > radius || !grid.is_occupied(cx + dx, cy + dy)
            })
        })
    };
    for _ in 0..16 {
        let j = spec.settings.start_jitter;
        let y = spec.settings.start_yaw_jitter;
        let candidate = [
            nominal[0] + rng.random_range(-j..=j),
            nominal[1] + rng.random_range(-j..=j),
            nominal[2] + rng.random_range(-y..=y),
        ];
        if j == 0.0 && y == 0.0 {
            break;
        }
        if fits(candidate) {
            return candidate.map(round4);
        }
    }
    nominal
}

/// The scene name a written name stands for, or its normalized text when it names nothing.
fn canonical(world: &World, name: &Option<String>) -> Option<String> {
    name.as_ref().map(|n| match resolve(world, n) {
        Some(id) => world.entity(id).name.clone(),
        None => normalize(n),
    })
}

/// Runs one trial.
pub fn run_trial(
    spec: &TrialSpec,
    planner: &mut dyn Planner,
    skills: &mut SkillSet,
) -> TrialOutput {
    let task = &spec.task;
    let settings = &spec.settings;
    let start = start_pose(spec);
    let mut world = World::new(Arc::clone(&task.scene), spec.robot.clone(), start);
    let models = skills.models();
    let system = system_prompt(&models);
    let info = guarded(|| planner.info()).unwrap_or_else(|panic| PlannerInfo {
        name: format!("unknown ({panic})"),
        version: String::new(),
        api_version: homie_plugin_api::API_VERSION,
        privileged: false,
        goal_informed: false,
    });
    let mut journal = vec![JournalLine::Start {
        task: task.id.clone(),
        trial: spec.trial,
        seed: spec.seed,
        scene: task.scene.name.clone(),
        instruction: task.instruction.clone(),
        planner: info.clone(),
        start,
        system_prompt: system.clone(),
    }];
    let mut record = TrialRecord {
        task_id: task.id.clone(),
        trial: spec.trial,
        split: task.split.clone(),
        attributes: task.attributes.clone(),
        keypaths: task.keypaths.clone(),
        expert_length: task.expert.len(),
        steps: Vec::new(),
        rounds_used: 0,
        ended_by_planner: false,
        goal_satisfied: None,
        errors: Vec::new(),
        attempts: Vec::new(),
        aborted: None,
        usage: None,
    };
    let trial_start = TrialStart {
        task_id: task.id.clone(),
        instruction: task.instruction.clone(),
        trial: spec.trial,
        seed: spec.seed,
        models: models.clone(),
        keypaths: if info.privileged {
            task.keypaths.clone()
        } else {
            Vec::new()
        },
        rooms: task
            .scene
            .rooms
            .iter()
            .map(|room| room.name.clone())
            .collect(),
        goals: if info.goal_informed {
            task.goals.clone()
        } else {
            Vec::new()
        },
    };
    let mut end = match guarded(|| planner.begin_trial(&trial_start)) {
        Ok(Ok(())) => None,
        Ok(Err(e)) => Some(EndReason::PlannerFault(e.to_string())),
        Err(panic) => Some(EndReason::PlannerFault(panic)),
    };
    let mut history: Vec<HistoryEntry> = Vec::new();
    let mut feedback: Option<String> = None;
    let mut pictures: Vec<TrialPicture> = Vec::new();
    let mut markers: Vec<Marker> = Vec::new();

    while end.is_none() {
        if record.rounds_used >= settings.max_rounds {
            end = Some(EndReason::RoundCap);
            break;
        }
        let round = record.rounds_used + 1;
        let ticks_before = world.stats().control_ticks;
        let path_before = world.robot().path_length;
        let observation = observe(&world);
        let images = if settings.images.views {
            view_images(&world, settings.images.size, round, &mut pictures)
        } else {
            Vec::new()
        };
        let mut asks = Vec::new();
        let mut parsed: Option<ParsedResponse> = None;
        let mut ask_feedback = feedback.clone();
        for reask in 0..settings.max_format_failures {
            let held = inventory(&world);
            let user = render_instruction(
                &task.instruction,
                &held,
                &history,
                ask_feedback.as_deref(),
                &observation,
            );
            let request = PlanRequest {
                round,
                reask,
                task: task.instruction.clone(),
                inventory: held,
                history: history.clone(),
                feedback: ask_feedback.clone(),
                observation: observation.clone(),
                models: models.clone(),
                prompt: Prompt {
                    system: system.clone(),
                    user: user.clone(),
                },
                images: images.clone(),
            };
            let answer = match guarded(|| planner.plan(&request)) {
                Ok(Ok(answer)) => answer,
                Ok(Err(e)) => {
                    end = Some(EndReason::PlannerFault(e.to_string()));
                    asks.push(Ask {
                        prompt: user,
                        response: None,
                        parse_error: None,
                        usage: None,
                    });
                    break;
                }
                Err(panic) => {
                    end = Some(EndReason::PlannerFault(panic));
                    asks.push(Ask {
                        prompt: user,
                        response: None,
                        parse_error: None,
                        usage: None,
                    });
                    break;
                }
            };
            if let Some(usage) = answer.usage {
                let total = record.usage.unwrap_or_default().plus(usage);
                record.usage = Some(total);
            }
            let outcome = if answer.truncated {
                Err((None, TRUNCATED.to_string()))
            } else {
                parse_response(&answer.text).map_err(|e| (e.action_hint.clone(), e.to_string()))
            };
            match outcome {
                Ok(p) => {
                    asks.push(Ask {
                        prompt: user,
                        response: Some(answer.text),
                        parse_error: None,
                        usage: answer.usage,
                    });
                    parsed = Some(p);
                    break;
                }
                Err((hint, error)) => {
                    let hint = hint.unwrap_or_else(|| "none".to_string());
                    record.errors.push(ErrorEvent {
                        round,
                        code: ErrorCode::F1,
                    });
                    ask_feedback = Some(sentence(ErrorCode::F1, &hint, ""));
                    asks.push(Ask {
                        prompt: user,
                        response: Some(answer.text),
                        parse_error: Some(error),
                        usage: answer.usage,
                    });
                }
            }
        }
        let Some(parsed) = parsed else {
            end.get_or_insert(EndReason::FormatFailures);
            journal.push(JournalLine::Round(Box::new(RoundRecord {
                round,
                asks,
                parsed: None,
                grounding: None,
                rejection: None,
                execution: None,
                success: false,
                feedback: ask_feedback,
                inventory: inventory(&world),
                base: world.robot().pose.map(round4),
                ticks: 0,
                base_path: 0.0,
            })));
            break;
        };
        record.rounds_used = round;
        let mut round_record = RoundRecord {
            round,
            asks,
            parsed: Some(parsed.clone()),
            grounding: None,
            rejection: None,
            execution: None,
            success: false,
            feedback: None,
            inventory: Vec::new(),
            base: [0.0; 3],
            ticks: 0,
            base_path: 0.0,
        };
        let subtask = parsed.subtask();
        let outcome = precheck(&world, &parsed, &models, settings.distance);
        match outcome {
            Err(rejection) => {
                record.errors.push(ErrorEvent {
                    round,
                    code: rejection.code,
                });
                round_record.feedback = Some(rejection.feedback.clone());
                round_record.rejection = Some(rejection);
            }
            Ok(grounded) if grounded.subtask.action == Action::End => {
                round_record.success = true;
                end = Some(EndReason::PlannerEnd);
                record.ended_by_planner = true;
                round_record.grounding = Some(grounding_record(&world, &grounded));
            }
            Ok(grounded) => {
                round_record.grounding = Some(grounding_record(&world, &grounded));
                let action = grounded.subtask.action;
                match skills.for_action(action, grounded.model.as_deref()) {
                    Some(skill) => {
                        let seed = spec.seed ^ u64::from(round).wrapping_mul(0xA24B_AED4_963E_E407);
                        let execution = execute(
                            &mut world,
                            skill.skill.as_mut(),
                            &skill.info.name,
                            &grounded,
                            &settings.execution,
                            settings.criteria,
                            seed,
                        );
                        for attempt in &execution.attempts {
                            record.attempts.push(AttemptRecord {
                                action,
                                success: attempt.success,
                            });
                        }
                        if let Some(code) = execution.error {
                            record.errors.push(ErrorEvent { round, code });
                        }
                        round_record.success = execution.success;
                        round_record.feedback = execution.feedback.clone();
                        round_record.execution = Some(execution);
                    }
                    None => {
                        record.errors.push(ErrorEvent {
                            round,
                            code: ErrorCode::F1,
                        });
                        round_record.feedback = Some(sentence(ErrorCode::F1, action.lower(), ""));
                    }
                }
            }
        }
        if subtask.as_ref().is_some_and(|s| s.action != Action::End) {
            let pose = world.robot().pose;
            markers.push(Marker {
                position: [pose[0], pose[1]],
                number: round,
                success: round_record.success,
            });
        }
        if let Some(subtask) = &subtask {
            record.steps.push(Step {
                action: subtask.action,
                target: canonical(&world, &subtask.target),
                place: canonical(&world, &subtask.place),
                success: round_record.success,
            });
        }
        history.push(HistoryEntry {
            round,
            text: parsed.inner_text(),
            subtask,
            success: round_record.success,
        });
        feedback = round_record.feedback.clone();
        round_record.inventory = inventory(&world);
        round_record.base = world.robot().pose.map(round4);
        round_record.ticks = (world.stats().control_ticks - ticks_before) as u32;
        round_record.base_path = round4(world.robot().path_length - path_before);
        journal.push(JournalLine::Round(Box::new(round_record)));
    }

    let end = end.unwrap_or(EndReason::RoundCap);
    if let EndReason::PlannerFault(reason) = &end {
        record.aborted = Some(reason.clone());
    }
    let goals = evaluate(&world, &task.goals);
    record.goal_satisfied = (!goals.is_empty()).then(|| goals.iter().all(|g| g.satisfied));
    journal.push(JournalLine::End {
        end,
        goals,
        record: Box::new(record.clone()),
    });
    if settings.images.top_down {
        let picture = crate::render::top_down(&world, &markers);
        pictures.extend(encoded("top-down.png".to_string(), &picture));
    }
    let stats = world.stats();
    TrialOutput {
        journal,
        pictures,
        record,
        physics_steps: stats.physics_steps,
        physics_nanos: stats.physics_nanos,
    }
}

/// A picture as PNG, or nothing (with a warning) when it cannot be encoded.
fn encoded(name: String, picture: &Picture) -> Option<TrialPicture> {
    match picture.to_png() {
        Ok(png) => Some(TrialPicture { name, png }),
        Err(e) => {
            tracing::warn!("cannot encode {name}: {e}");
            None
        }
    }
}

/// Renders the four head-camera views of this round: kept as pictures, and returned for the
/// planner's request.
fn view_images(
    world: &World,
    size: u32,
    round: u32,
    pictures: &mut Vec<TrialPicture>,
) -> Vec<ViewImage> {
    use base64::Engine;
    let views = crate::render::first_person_views(world, size);
    ViewDirection::ALL
        .iter()
        .zip(views.iter())
        .filter_map(|(direction, view)| {
            let name = format!("round-{round:02}-{}.png", direction.as_str());
            let picture = encoded(name, view)?;
            let image = ViewImage {
                direction: *direction,
                width: view.width,
                height: view.height,
                png_base64: base64::engine::general_purpose::STANDARD.encode(&picture.png),
            };
            pictures.push(picture);
            Some(image)
        })
        .collect()
}

fn grounding_record(world: &World, grounded: &Grounded) -> GroundingRecord {
    GroundingRecord {
        target: grounded.target.map(|t| world.entity(t).name.clone()),
        place: grounded.place.map(|p| world.entity(p).name.clone()),
        model: grounded.model.clone(),
    }
}
