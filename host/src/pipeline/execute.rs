//! Executing a grounded subtask: skill attempts stepped tick by tick on the world, the arm reset
//! after each, and the host's own verdict on the physical result.

use super::checks::Grounded;
use super::feedback::sentence;
use super::verify::{Baseline, SuccessCriteria, verify};
use crate::plugins::guarded;
use crate::world::{EntityId, World};
use homie_metrics::ErrorCode;
use homie_plugin_api::{
    Action, ArmCommand, GripperCommand, Skill, SkillCommand, SkillRequest, SkillStatus,
};
use serde::{Deserialize, Serialize};

/// Limits of execution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExecutionLimits {
    /// Attempts for go to, pick, open and close.
    pub attempts: u32,
    /// Attempts for put.
    pub put_attempts: u32,
    /// Control ticks allowed for one navigation attempt.
    pub navigation_ticks: u32,
    /// Control ticks allowed for one manipulation attempt.
    pub manipulation_ticks: u32,
    /// Control ticks allowed for returning the arm to rest.
    pub reset_ticks: u32,
    /// Control ticks the world runs after a put before the result is judged.
    pub settle_ticks: u32,
}

impl Default for ExecutionLimits {
    fn default() -> Self {
        ExecutionLimits {
            attempts: 3,
            put_attempts: 1,
            navigation_ticks: 60 * 30,
            manipulation_ticks: 30 * 30,
            reset_ticks: 4 * 30,
            settle_ticks: 15,
        }
    }
}

/// How one attempt ended, by the skill's account.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttemptEnd {
    /// The skill reported done.
    Done,
    /// The skill reported failure.
    Failed,
    /// The time budget ran out.
    Timeout,
    /// The skill returned an error or panicked.
    PluginError,
}

/// The record of one execution attempt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AttemptLog {
    /// Attempt number, from 1.
    pub attempt: u32,
    /// The skill that ran.
    pub skill: String,
    /// Control ticks the skill ran.
    pub ticks: u32,
    /// How it ended.
    pub end: AttemptEnd,
    /// The skill's or the host's reason, when it did not succeed.
    pub reason: Option<String>,
    /// The host's verdict.
    pub success: bool,
    /// Ticks whose command had to be clamped.
    pub clamped_ticks: u32,
    /// Control ticks spent returning the arm to rest.
    pub reset_ticks: u32,
    /// Base path length during the attempt, m.
    pub base_path: f64,
}

/// The result of executing a subtask.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Execution {
    /// Every attempt.
    pub attempts: Vec<AttemptLog>,
    /// Whether the subtask succeeded.
    pub success: bool,
    /// The error of a failed subtask: E1 after three failed attempts, E when a single-attempt
    /// action (put) failed, E2 when a put lost the object. Retries are visible in `attempts`.
    pub error: Option<ErrorCode>,
    /// Feedback for the planner (`None` on success).
    pub feedback: Option<String>,
}

/// Runs one subtask with up to the allowed attempts of `skill` (named `skill_name` in the
/// records).
pub fn execute(
    world: &mut World,
    skill: &mut dyn Skill,
    skill_name: &str,
    grounded: &Grounded,
    limits: &ExecutionLimits,
    criteria: SuccessCriteria,
    seed: u64,
) -> Execution {
    let action = grounded.subtask.action;
    let verb = action.lower();
    let Some(target) = grounded.target else {
        // Pre-checks guarantee a target; keep a clear outcome if that ever changes.
        return Execution {
            attempts: Vec::new(),
            success: false,
            error: Some(ErrorCode::E),
            feedback: Some(sentence(ErrorCode::E, verb, "")),
        };
    };
    let max_attempts = if action == Action::Put {
        limits.put_attempts
    } else {
        limits.attempts
    }
    .max(1);
    let mut execution = Execution {
        attempts: Vec::new(),
        success: false,
        error: None,
        feedback: None,
    };
    for attempt in 1..=max_attempts {
        let log = run_attempt(
            world,
            skill,
            skill_name,
            action,
            target,
            grounded.place,
            attempt,
            limits,
            criteria,
            seed,
        );
        let success = log.success;
        execution.attempts.push(log);
        if success {
            execution.success = true;
            return execution;
        }
        let missing = action == Action::Put && world.held() != Some(target);
        if missing {
            // The object left the hand without reaching the place: no retry can help.
            execution.error = Some(ErrorCode::E2);
            execution.feedback = Some(sentence(ErrorCode::E2, verb, ""));
            return execution;
        }
        if attempt == max_attempts {
            let code = if max_attempts >= 3 {
                ErrorCode::E1
            } else {
                ErrorCode::E
            };
            execution.error = Some(code);
            execution.feedback = Some(sentence(code, verb, ""));
        }
    }
    execution
}

#[allow(clippy::too_many_arguments)]
fn run_attempt(
    world: &mut World,
    skill: &mut dyn Skill,
    skill_name: &str,
    action: Action,
    target: EntityId,
    place: Option<EntityId>,
    attempt: u32,
    limits: &ExecutionLimits,
    criteria: SuccessCriteria,
    seed: u64,
) -> AttemptLog {
    let budget = if action == Action::GoTo {
        limits.navigation_ticks
    } else {
        limits.manipulation_ticks
    };
    let baseline = Baseline::of(world, target);
    let path_before = world.robot().path_length;
    let request = SkillRequest {
        action,
        target: world.target_info(target),
        place: place.map(|p| world.target_info(p)),
        robot: world.robot().spec.clone(),
        map: world.occupancy_grid(),
        budget_ticks: budget,
        attempt,
        seed: seed ^ u64::from(attempt).wrapping_mul(0x9E37_79B9_7F4A_7C15),
    };
    let mut log = AttemptLog {
        attempt,
        skill: skill_name.to_string(),
        ticks: 0,
        end: AttemptEnd::Timeout,
        reason: None,
        success: false,
        clamped_ticks: 0,
        reset_ticks: 0,
        base_path: 0.0,
    };
    match guarded(|| skill.begin(&request)) {
        Ok(Ok(())) => {
            for tick in 0..budget {
                let observation = world.skill_observation(tick, target, place);
                let command = match guarded(|| skill.step(&observation)) {
                    Ok(Ok(command)) => command,
                    Ok(Err(error)) => {
                        log.end = AttemptEnd::PluginError;
                        log.reason = Some(error.to_string());
                        break;
                    }
                    Err(panic) => {
                        log.end = AttemptEnd::PluginError;
                        log.reason = Some(panic);
                        break;
                    }
                };
                if world.control_step(&command).any() {
                    log.clamped_ticks += 1;
                }
                log.ticks = tick + 1;
                match command.status {
                    SkillStatus::Running => {}
                    SkillStatus::Done => {
                        log.end = AttemptEnd::Done;
                        break;
                    }
                    SkillStatus::Failed(reason) => {
                        log.end = AttemptEnd::Failed;
                        log.reason = Some(reason);
                        break;
                    }
                }
            }
            if log.end == AttemptEnd::Timeout {
                log.reason = Some(format!("no result within {budget} ticks"));
            }
        }
        Ok(Err(error)) => {
            log.end = AttemptEnd::PluginError;
            log.reason = Some(error.to_string());
        }
        Err(panic) => {
            log.end = AttemptEnd::PluginError;
            log.reason = Some(panic);
        }
    }
    if let Err(panic) = guarded(|| skill.end()) {
        log.reason.get_or_insert(panic);
    }
    log.reset_ticks = reset_arm(world, limits.reset_ticks);
    if action == Action::Put {
        for _ in 0..limits.settle_ticks {
            world.control_step(&SkillCommand::idle());
        }
    }
    log.base_path = world.robot().path_length - path_before;
    match verify(world, action, target, place, baseline, criteria) {
        Ok(()) => log.success = true,
        Err(reason) => {
            if log.end == AttemptEnd::Done || log.reason.is_none() {
                log.reason = Some(reason);
            }
        }
    }
    log
}

/// Returns the arm to rest (releasing a grasped handle first), physically, joint by joint at
/// their speed limits. Returns the ticks used.
pub fn reset_arm(world: &mut World, max_ticks: u32) -> u32 {
    let rest = world.robot().spec.arm.rest;
    let keep_object = world.held().is_some();
    let gripper = if keep_object {
        GripperCommand::Keep
    } else {
        GripperCommand::Open
    };
    let command = SkillCommand {
        base: [0.0, 0.0],
        arm: ArmCommand::Position(rest),
        gripper,
        status: SkillStatus::Running,
    };
    let mut ticks = 0;
    while ticks < max_ticks && !world.robot().arm_at_rest(1e-3) {
        world.control_step(&command);
        ticks += 1;
    }
    if !keep_object && world.robot().gripper_closed {
        world.control_step(&SkillCommand {
            gripper: GripperCommand::Open,
            ..SkillCommand::idle()
        });
        ticks += 1;
    }
    ticks
}
