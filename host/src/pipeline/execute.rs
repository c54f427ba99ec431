//! Executing a grounded subtask: skill attempts stepped tick by tick on the world, the arm reset
//! after each, and the host's own verdict on the physical result.

use super::checks::Grounded;
use super::feedback::sentence;
use super::sense::Sensing;
use super::timeouts::{CallFault, call_skill, stop_unresponsive};
use super::verify::{Baseline, SuccessCriteria, verify};
use crate::journal::{AttemptEnd, AttemptLog, Execution, bounded};
use crate::plugins::guarded;
use crate::world::{CommandReport, EntityId, World};
use homie_metrics::ErrorCode;
use homie_plugin_api::{
    Action, ArmCommand, CONTROL_HZ, GripperCommand, Skill, SkillCommand, SkillRequest, SkillStatus,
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
    /// EMMOE's limits: 3 attempts (1 for put), 60 s per navigation and 30 s per manipulation
    /// attempt, 4 s to return the arm to rest, half a second of settling after a put.
    fn default() -> Self {
        ExecutionLimits {
            attempts: 3,
            put_attempts: 1,
            navigation_ticks: 60 * CONTROL_HZ,
            manipulation_ticks: 30 * CONTROL_HZ,
            reset_ticks: 4 * CONTROL_HZ,
            settle_ticks: CONTROL_HZ / 2,
        }
    }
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
    let setup = ExecutionSetup {
        skill_name,
        limits,
        criteria,
        seed,
    };
    execute_watched(world, skill, grounded, &setup, &mut |_, _| {})
}

/// How a subtask is executed: the skill's name in the records, the limits, the success criteria
/// and the seed its requests derive theirs from.
#[derive(Debug, Clone, Copy)]
pub struct ExecutionSetup<'a> {
    /// The skill's name in the attempt logs.
    pub skill_name: &'a str,
    /// Attempts and tick budgets.
    pub limits: &'a ExecutionLimits,
    /// The physical success conditions.
    pub criteria: SuccessCriteria,
    /// The seed of the skill requests.
    pub seed: u64,
}

/// [`execute`], calling `watch` after every control tick a skill commands, with the world and
/// what the host had to correct in the command (the skill benchmark counts collisions, limit
/// violations and drops this way).
pub fn execute_watched(
    world: &mut World,
    skill: &mut dyn Skill,
    grounded: &Grounded,
    setup: &ExecutionSetup<'_>,
    watch: &mut dyn FnMut(&World, &CommandReport),
) -> Execution {
    let ExecutionSetup {
        skill_name,
        limits,
        criteria,
        seed,
    } = *setup;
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
    let sensing = guarded(|| skill.info()).and_then(|info| Sensing::for_skill(world, &info));
    let job = Job {
        skill_name,
        action,
        target,
        place: grounded.place,
        limits,
        criteria,
        seed,
        sensing,
        deadline: guarded(|| skill.deadline()).ok().flatten(),
    };
    let max_attempts = job.max_attempts();
    let mut execution = Execution {
        attempts: Vec::new(),
        success: false,
        error: None,
        feedback: None,
    };
    for attempt in 1..=max_attempts {
        let log = run_attempt(world, skill, &job, attempt, watch);
        let success = log.success;
        execution.attempts.push(log);
        if success {
            execution.success = true;
            return execution;
        }
        if attempt < max_attempts && stop_unresponsive(&mut execution) {
            execution.error = Some(ErrorCode::E);
            execution.feedback = Some(sentence(ErrorCode::E, verb, ""));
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

/// The subtask under execution, as each of its attempts needs it.
struct Job<'a> {
    skill_name: &'a str,
    action: Action,
    target: EntityId,
    place: Option<EntityId>,
    limits: &'a ExecutionLimits,
    criteria: SuccessCriteria,
    seed: u64,
    /// How the skill senses, or why it cannot run (its info failed or asked too much).
    sensing: Result<Sensing, String>,
    /// The deadline of one call of the skill, when its transport has one.
    deadline: Option<std::time::Duration>,
}

impl Job<'_> {
    /// Attempts allowed: put's own number, the common one for every other action; at least 1.
    fn max_attempts(&self) -> u32 {
        if self.action == Action::Put {
            self.limits.put_attempts
        } else {
            self.limits.attempts
        }
        .max(1)
    }

    /// Control ticks one attempt may run.
    fn budget(&self) -> u32 {
        if self.action == Action::GoTo {
            self.limits.navigation_ticks
        } else {
            self.limits.manipulation_ticks
        }
    }

    /// The request that begins attempt `attempt`, as `sensing` lets the skill know it.
    fn request(&self, world: &World, attempt: u32, sensing: &Sensing) -> SkillRequest {
        let mut request = SkillRequest {
            action: self.action,
            target: world.told_target_info(self.target, false),
            place: self.place.map(|p| world.told_target_info(p, true)),
            robot: world.robot().spec.clone(),
            map: world.occupancy_grid(),
            budget_ticks: self.budget(),
            attempt,
            seed: self.seed ^ u64::from(attempt).wrapping_mul(0x9E37_79B9_7F4A_7C15),
            grasp: world.settings().grasp,
            observation: Default::default(),
            camera: None,
        };
        sensing.restrict_request(&mut request);
        if self.action == Action::GoTo && !sensing.perceives() {
            let base = world.robot().pose;
            request.target.viewpoints = homie_skills::viewpoints::viewpoints(
                &request.map,
                &request.target,
                &request.robot,
                [base[0], base[1]],
            );
        }
        request
    }
}

/// One attempt: the skill begun, stepped until it ends or its budget runs out, ended; the arm
/// returned to rest (and a put left to settle); then the host's verdict.
fn run_attempt(
    world: &mut World,
    skill: &mut dyn Skill,
    job: &Job<'_>,
    attempt: u32,
    watch: &mut dyn FnMut(&World, &CommandReport),
) -> AttemptLog {
    let baseline = Baseline::of(world, job.target);
    let path_before = world.robot().path_length;
    world.begin_attempt();
    let mut log = AttemptLog::new(attempt, job.skill_name);
    let begun = match job.sensing.clone() {
        Ok(sensing) => {
            log.observation = sensing.mode;
            let request = job.request(world, attempt, &sensing);
            call_skill(job.deadline, || skill.begin(&request)).map(|()| sensing)
        }
        Err(reason) => Err(CallFault {
            reason,
            timed_out: false,
        }),
    };
    match begun {
        Ok(sensing) => drive(world, skill, job, &sensing, &mut log, watch),
        Err(fault) => fault.record(&mut log),
    }
    if let Err(panic) = guarded(|| skill.end()) {
        log.reason
            .get_or_insert_with(|| bounded::noted(panic, bounded::MAX_REASON_BYTES));
    }
    world.end_attempt();
    log.reset_ticks = reset_arm(world, job.limits.reset_ticks);
    if job.action == Action::Put {
        for _ in 0..job.limits.settle_ticks {
            world.control_step(&SkillCommand::idle());
        }
    }
    log.base_path = world.robot().path_length - path_before;
    let verdict = verify(
        world,
        job.action,
        job.target,
        job.place,
        baseline,
        job.criteria,
    );
    match verdict {
        // A skill that failed as a plugin (an error, a panic, a crash, a time-out) fails its
        // attempt, whatever state the world was left in.
        Ok(()) => log.success = !log.end.is_fault(),
        Err(reason) => {
            if log.end == AttemptEnd::Done || log.reason.is_none() {
                log.reason = Some(reason);
            }
            log.refusal = world.attempt_refusal();
        }
    }
    log
}

/// Steps a begun skill tick by tick until it reports done or failed, fails as a plugin, or its
/// budget runs out; records how it ended in `log`.
fn drive(
    world: &mut World,
    skill: &mut dyn Skill,
    job: &Job<'_>,
    sensing: &Sensing,
    log: &mut AttemptLog,
    watch: &mut dyn FnMut(&World, &CommandReport),
) {
    let budget = job.budget();
    for tick in 0..budget {
        let observation = sensing.observe(world, tick, job.target, job.place);
        if let Some(field) = observation.first_non_finite() {
            // Never sent: the world blew up, and no skill can act on it.
            log.end = AttemptEnd::Failed;
            log.reason = Some(format!(
                "the observation's `{field}` is not finite; not sent"
            ));
            return;
        }
        let command = match call_skill(job.deadline, || skill.step(&observation)) {
            Ok(command) => command,
            Err(fault) => {
                fault.record(log);
                return;
            }
        };
        let report = world.control_step(&command);
        if report.any() {
            log.clamped_ticks += 1;
        }
        watch(world, &report);
        log.ticks = tick + 1;
        match command.status {
            SkillStatus::Running => {}
            SkillStatus::Done => {
                log.end = AttemptEnd::Done;
                return;
            }
            SkillStatus::Failed(reason) => {
                log.end = AttemptEnd::Failed;
                log.reason = Some(bounded::noted(reason, bounded::MAX_REASON_BYTES));
                return;
            }
        }
    }
    log.reason = Some(format!("no result within {budget} ticks"));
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
