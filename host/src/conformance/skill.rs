//! The skill battery.

use super::measure::{Recording, episodes, latency_check};
use super::{Budgets, Check, Report, micro_scene};
use crate::ground::resolve;
use crate::journal::{AttemptEnd, Execution};
use crate::pipeline::checks::Grounded;
use crate::pipeline::execute::{ExecutionLimits, execute};
use crate::plugins::guarded;
use crate::scene::Scene;
use crate::world::{Profile, World};
use homie_plugin_api::{
    API_VERSION, Action, RobotSpec, Skill, SkillInfo, SkillObservation, SkillRequest, Subtask,
};
use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::Arc;

/// A situation on the micro-scene: where the robot starts, what built-in skills do first, the
/// subtask the plugin must then perform (or fail cleanly), and what built-in skills must manage
/// from where the plugin left the robot (the hand-over between skills).
struct Case {
    start: [f64; 3],
    setup: Vec<Subtask>,
    subtask: Subtask,
    after: Vec<Subtask>,
    what: &'static str,
}

impl Case {
    fn new(start: [f64; 3], setup: &[Subtask], subtask: Subtask, what: &'static str) -> Self {
        Case {
            start,
            setup: setup.to_vec(),
            subtask,
            after: Vec::new(),
            what,
        }
    }

    /// The same case, with built-in follow-ups that must succeed after the plugin's subtask.
    fn then(self, after: &[Subtask]) -> Self {
        Case {
            after: after.to_vec(),
            ..self
        }
    }
}

/// An action's cases: the canonical success case (checked for limits and determinism too), the
/// hand-over cases (success cases followed by built-in subtasks; under `emmoe` only, where the
/// built-in skills never fail on their own, and for skills on the privileged observation only,
/// the one that tells viewpoints), and the impossible case the skill must fail cleanly on.
struct ActionCases {
    canonical: Case,
    hand_overs: Vec<Case>,
    fail: Case,
}

/// In front of the table with the block.
const AT_TABLE: [f64; 3] = [3.0, 3.45, FRAC_PI_2];
/// In front of the drawer.
const AT_DRAWER: [f64; 3] = [4.3, 1.4, -FRAC_PI_2];
/// The robot's start in the scene: in the room, between the table and the drawer.
const IN_ROOM: [f64; 3] = [4.0, 2.5, 0.0];

/// Go to's cases: the table; then a room, furniture, a drawer, a door and a container, each
/// followed by what the built-in skills then do there; and a walled-in target.
fn go_to_cases() -> ActionCases {
    let go = |target| Subtask::new(Action::GoTo, target);
    let open_cupboard = Subtask::new(Action::Open, "cupboard");
    ActionCases {
        canonical: Case::new(IN_ROOM, &[], go("table"), "go to the table"),
        hand_overs: vec![
            Case::new(
                IN_ROOM,
                &[],
                go("table"),
                "go to the table, then pick the block",
            )
            .then(&[Subtask::new(Action::Pick, "block")]),
            Case::new(
                IN_ROOM,
                &[],
                go("hall"),
                "go to the hall, through its doorway",
            ),
            Case::new(IN_ROOM, &[], go("drawer"), "go to the drawer, then open it")
                .then(&[Subtask::new(Action::Open, "drawer")]),
            Case::new(
                IN_ROOM,
                &[],
                go("cupboard"),
                "go to the cupboard, then open its door",
            )
            .then(std::slice::from_ref(&open_cupboard)),
            Case::new(
                IN_ROOM,
                &[
                    go("cupboard"),
                    open_cupboard,
                    go("table"),
                    Subtask::new(Action::Pick, "block"),
                ],
                go("cupboard"),
                "go to the open cupboard, then put the block in it",
            )
            .then(&[Subtask::put("block", "cupboard")]),
        ],
        fail: Case::new(IN_ROOM, &[], go("safe"), "a walled-in target"),
    }
}

/// The cases of `action` (none for End).
fn cases(action: Action) -> Option<ActionCases> {
    let one = |canonical, fail| ActionCases {
        canonical,
        hand_overs: Vec::new(),
        fail,
    };
    let pick_block = Subtask::new(Action::Pick, "block");
    let open_drawer = Subtask::new(Action::Open, "drawer");
    Some(match action {
        Action::GoTo => go_to_cases(),
        Action::Pick => one(
            Case::new(
                AT_TABLE,
                &[],
                pick_block.clone(),
                "pick the block from the table",
            ),
            Case::new(
                [2.75, 1.4, PI],
                &[],
                Subtask::new(Action::Pick, "coin"),
                "an object out of reach",
            ),
        ),
        Action::Put => one(
            Case::new(
                AT_TABLE,
                std::slice::from_ref(&pick_block),
                Subtask::put("block", "table"),
                "put the block on the table",
            ),
            Case::new(
                AT_TABLE,
                &[pick_block, Subtask::new(Action::GoTo, "drawer")],
                Subtask::put("block", "drawer"),
                "a closed container",
            ),
        ),
        Action::Open => one(
            Case::new(AT_DRAWER, &[], open_drawer.clone(), "open the drawer"),
            Case::new(
                [4.3, 2.6, -FRAC_PI_2],
                &[],
                open_drawer,
                "a drawer out of reach",
            ),
        ),
        Action::Close => one(
            Case::new(
                AT_DRAWER,
                &[Subtask::new(Action::Open, "drawer")],
                Subtask::new(Action::Close, "drawer"),
                "close the drawer",
            ),
            Case::new(
                AT_DRAWER,
                &[
                    Subtask::new(Action::Open, "drawer"),
                    Subtask::new(Action::GoTo, "table"),
                ],
                Subtask::new(Action::Close, "drawer"),
                "a drawer out of reach",
            ),
        ),
        Action::End => return None,
    })
}

fn limits(budgets: &Budgets) -> ExecutionLimits {
    ExecutionLimits {
        attempts: 1,
        put_attempts: 1,
        navigation_ticks: budgets.ticks * 2,
        manipulation_ticks: budgets.ticks,
        ..ExecutionLimits::default()
    }
}

/// The subtask with its names resolved in `world`.
pub(super) fn grounded(world: &World, subtask: &Subtask) -> Grounded {
    Grounded {
        subtask: subtask.clone(),
        target: subtask.target.as_deref().and_then(|t| resolve(world, t)),
        place: subtask.place.as_deref().and_then(|p| resolve(world, p)),
        model: None,
    }
}

/// Runs `step` with the built-in skill for its action; why it failed, if it did.
pub(super) fn run_builtin(
    world: &mut World,
    step: &Subtask,
    limits: &ExecutionLimits,
) -> Result<(), String> {
    let name = match step.action {
        Action::GoTo => "navigate",
        other => other.lower(),
    };
    let Some(mut builtin) = homie_skills::builtin_skill(name) else {
        return Err(format!("no built-in skill for {step}"));
    };
    let subtask = grounded(world, step);
    let execution = execute(
        world,
        builtin.as_mut(),
        name,
        &subtask,
        limits,
        Default::default(),
        1,
    );
    if execution.success {
        return Ok(());
    }
    let attempt = execution.attempts.last();
    Err(match attempt.and_then(|a| a.reason.as_deref()) {
        Some(reason) => format!("{step} failed: {reason}"),
        None => format!("{step} failed"),
    })
}

/// What a case's run gave: the plugin's execution, its recorded commands and step durations,
/// and, when it succeeded, why a built-in follow-up then failed (if one did).
struct CaseRun {
    execution: Execution,
    commands: Vec<String>,
    durations: Vec<std::time::Duration>,
    hand_over: Result<(), String>,
}

/// Runs a case: the set-up with built-in skills, then the plugin, then (when it succeeded) the
/// built-in follow-ups. Fails with why the set-up failed.
fn run_case(
    scene: &Arc<Scene>,
    case: &Case,
    skill: &mut dyn Skill,
    budgets: &Budgets,
    profile: Profile,
) -> Result<CaseRun, String> {
    let robot = RobotSpec::default();
    let settings = profile.settings();
    let mut world = World::with_settings(Arc::clone(scene), robot, case.start, settings, 7);
    let limits = limits(budgets);
    for step in &case.setup {
        run_builtin(&mut world, step, &limits).map_err(|e| format!("set-up step {e}"))?;
    }
    let mut recording = Recording::new(skill);
    let name = recording.info().name;
    let subtask = grounded(&world, &case.subtask);
    let execution = execute(
        &mut world,
        &mut recording,
        &name,
        &subtask,
        &limits,
        Default::default(),
        7,
    );
    let mut hand_over = Ok(());
    if execution.success {
        for step in &case.after {
            hand_over = run_builtin(&mut world, step, &limits)
                .map_err(|e| format!("then the built-in {e}"));
            if hand_over.is_err() {
                break;
            }
        }
    }
    Ok(CaseRun {
        execution,
        commands: recording.commands,
        durations: recording.durations,
        hand_over,
    })
}

/// Observations no skill should crash on: the strangest the host may send. It never sends a
/// number that is not finite ([`SkillObservation::first_non_finite`]), so these are finite:
/// an empty scan, a scan all at zero or all at its maximum, positions a billion metres out,
/// joints at their extremes. A skill may answer them with an error (the attempt fails); a
/// panic, a crash or a hang fails the check.
fn hostile(observation: &SkillObservation) -> Vec<(&'static str, SkillObservation)> {
    let mut empty = observation.clone();
    empty.lidar.ranges.clear();
    let mut blind = observation.clone();
    let max_range = blind.lidar.max_range;
    blind.lidar.ranges.iter_mut().for_each(|r| *r = max_range);
    let mut extreme = observation.clone();
    extreme.base = [1e12, -1e12, 1e6];
    extreme.target.position = [-1e12, 1e12, 1e9];
    extreme.target.joint_position = Some(-1e9);
    extreme.arm = [1e6, -1e6, 1e6, -1e6, 1e6];
    extreme.lidar.ranges.iter_mut().for_each(|r| *r = 0.0);
    vec![
        ("empty lidar", empty),
        ("lidar at its maximum", blind),
        ("extreme values", extreme),
    ]
}

/// A request and an observation of the micro-scene for `action`'s success case.
fn sample(scene: &Arc<Scene>, action: Action) -> Option<(SkillRequest, SkillObservation)> {
    let cases = cases(action)?;
    let case = &cases.canonical;
    let mut world = World::new(Arc::clone(scene), RobotSpec::default(), case.start);
    let target = case
        .subtask
        .target
        .as_deref()
        .and_then(|t| resolve(&world, t))?;
    let place = case
        .subtask
        .place
        .as_deref()
        .and_then(|p| resolve(&world, p));
    let request = SkillRequest {
        action,
        target: world.target_info(target),
        place: place.map(|p| world.target_info(p)),
        robot: world.robot().spec.clone(),
        map: world.occupancy_grid(),
        budget_ticks: 300,
        attempt: 1,
        seed: 3,
        grasp: homie_plugin_api::GraspModel::Magic,
        observation: Default::default(),
        camera: None,
    };
    Some((request, world.skill_observation(0, target, place)))
}

/// The profiles a skill declares ([`SkillInfo::declared_profiles`]), or which names are unknown.
fn declared_profiles(info: &SkillInfo) -> Result<Vec<Profile>, String> {
    let names = info.declared_profiles();
    let unknown: Vec<&str> = names
        .iter()
        .filter(|n| Profile::named(n).is_none())
        .map(String::as_str)
        .collect();
    if !unknown.is_empty() {
        return Err(format!(
            "unknown profile `{}` (known: {})",
            unknown.join("`, `"),
            Profile::names()
        ));
    }
    let mut profiles: Vec<Profile> = names.iter().filter_map(|n| Profile::named(n)).collect();
    profiles.dedup();
    Ok(profiles)
}

/// The cases of the battery under one profile.
struct Battery<'a> {
    scene: &'a Arc<Scene>,
    budgets: &'a Budgets,
    profile: Profile,
}

impl Battery<'_> {
    /// A check's label: the action, and the profile unless it is `emmoe`.
    fn label(&self, action: Action) -> String {
        match self.profile {
            Profile::Emmoe => action.lower().to_string(),
            other => format!("{} [{}]", action.lower(), other.name()),
        }
    }

    /// The success and the failure case of `action`, with their checks, when the skill
    /// declares the action.
    fn run(
        &self,
        skill: &mut dyn Skill,
        action: Action,
        info: &SkillInfo,
        checks: &mut Vec<Check>,
        durations: &mut Vec<std::time::Duration>,
    ) {
        let label = self.label(action);
        let Some(cases) = cases(action) else {
            return;
        };
        let emmoe = self.profile == Profile::Emmoe;
        let hand_overs = if emmoe && !info.perception {
            &cases.hand_overs[..]
        } else {
            &[]
        };
        if !info.actions.contains(&action) {
            if emmoe {
                for ok in std::iter::once(&cases.canonical).chain(hand_overs) {
                    checks.push(Check::skip(
                        format!("{label}: {}", ok.what),
                        "action not declared",
                    ));
                }
            }
            return;
        }
        self.success_case(skill, &cases.canonical, true, &label, checks, durations);
        for ok in hand_overs {
            self.success_case(skill, ok, false, &label, checks, durations);
        }
        self.failure_case(skill, &cases.fail, &label, checks, durations);
    }

    /// A success case: the skill succeeds and the built-in follow-ups then succeed too; for the
    /// canonical case also within limits and the same way twice.
    fn success_case(
        &self,
        skill: &mut dyn Skill,
        ok: &Case,
        canonical: bool,
        label: &str,
        checks: &mut Vec<Check>,
        durations: &mut Vec<std::time::Duration>,
    ) {
        let (scene, budgets, profile) = (self.scene, self.budgets, self.profile);
        let name = format!("{label}: {}", ok.what);
        let run = match run_case(scene, ok, skill, budgets, profile) {
            Ok(run) => run,
            Err(setup) => {
                checks.push(Check::new(name, false, setup));
                return;
            }
        };
        let attempt = run.execution.attempts.first();
        let ticks = attempt.map_or(0, |a| a.ticks);
        let mut detail = attempt.map_or("no attempt".to_string(), |a| {
            let reason = a.reason.as_ref().map(|r| format!(": {r}"));
            format!("{ticks} ticks, {:?}{}", a.end, reason.unwrap_or_default())
        });
        if let Err(hand_over) = &run.hand_over {
            detail = format!("{detail}; {hand_over}");
        }
        let passed = run.execution.success && run.hand_over.is_ok();
        checks.push(Check::new(name, passed, detail));
        durations.extend(run.durations);
        if !canonical {
            return;
        }
        let clamped = attempt.map_or(0, |a| a.clamped_ticks);
        checks.push(Check::new(
            format!("{label}: commands within limits"),
            clamped == 0,
            format!("{clamped} of {ticks} ticks clamped"),
        ));
        let again = run_case(scene, ok, skill, budgets, profile).map(|r| r.commands);
        checks.push(Check::new(
            format!("{label}: deterministic"),
            again.as_ref() == Ok(&run.commands),
            format!("{} commands replayed", run.commands.len()),
        ));
    }

    /// The failure case: the skill reports failure rather than succeeding or timing out.
    fn failure_case(
        &self,
        skill: &mut dyn Skill,
        fail: &Case,
        label: &str,
        checks: &mut Vec<Check>,
        durations: &mut Vec<std::time::Duration>,
    ) {
        let name = format!("{label}: fails cleanly on {}", fail.what);
        match run_case(self.scene, fail, skill, self.budgets, self.profile) {
            Ok(run) => {
                durations.extend(run.durations);
                let execution = run.execution;
                let end = execution.attempts.first().map(|a| a.end.clone());
                let passed = !execution.success && end == Some(AttemptEnd::Failed);
                let detail = match (&end, execution.success) {
                    (_, true) => "succeeded on an impossible case".to_string(),
                    (Some(AttemptEnd::Failed), _) => "reported failure".to_string(),
                    (Some(AttemptEnd::Timeout), _) => {
                        "ran out of time instead of reporting failure".to_string()
                    }
                    (Some(other), _) => format!("ended {other:?}"),
                    (None, _) => "no attempt".to_string(),
                };
                checks.push(Check::new(name, passed, detail));
            }
            Err(setup) => checks.push(Check::new(name, false, setup)),
        }
    }
}

/// Runs the battery on a skill: its metadata, then every declared action's success and
/// failure case under every profile it declares ([`SkillInfo::declared_profiles`]; `emmoe`
/// first when declared), then hostile observations, memory and latency under `emmoe`.
pub fn check_skill(skill: &mut dyn Skill, budgets: &Budgets) -> Report {
    let info = match guarded(|| skill.info()) {
        Ok(info) => info,
        Err(panic) => {
            return Report::new(
                "?".to_string(),
                "skill",
                vec![Check::new("metadata", false, panic)],
                None,
                None,
            );
        }
    };
    let mut checks = metadata_checks(&info);
    let scene = match micro_scene() {
        Ok(scene) => Arc::new(scene),
        Err(error) => {
            checks.push(Check::new("micro-scene", false, error.to_string()));
            return Report::new(info.name, "skill", checks, None, None);
        }
    };
    let mut durations = Vec::new();
    for profile in profile_check(&info, &mut checks) {
        let battery = Battery {
            scene: &scene,
            budgets,
            profile,
        };
        for action in [
            Action::GoTo,
            Action::Pick,
            Action::Put,
            Action::Open,
            Action::Close,
        ] {
            battery.run(skill, action, &info, &mut checks, &mut durations);
        }
    }
    checks.push(super::hand_over::replace_one_skill(skill, &info));
    let memory = robustness_checks(skill, &scene, &info, budgets, &mut checks);
    let (latency, check) = latency_check("step latency", &durations, budgets);
    checks.extend(check);
    Report::new(info.name, "skill", checks, latency, memory)
}

/// The `metadata` and `api version` checks.
fn metadata_checks(info: &SkillInfo) -> Vec<Check> {
    let actions: Vec<&str> = info.actions.iter().map(|a| a.as_str()).collect();
    vec![
        Check::new(
            "metadata",
            !info.name.trim().is_empty()
                && !info.actions.is_empty()
                && !info.actions.contains(&Action::End),
            format!("name `{}`, actions {}", info.name, actions.join(", ")),
        ),
        Check::new(
            "api version",
            API_VERSION.accepts(info.api_version),
            format!("plugin {} / host {API_VERSION}", info.api_version),
        ),
    ]
}

/// The `profiles` check; the profiles to run the cases under (`emmoe` alone when a declared
/// one is unknown).
fn profile_check(info: &SkillInfo, checks: &mut Vec<Check>) -> Vec<Profile> {
    match declared_profiles(info) {
        Ok(profiles) => {
            let names: Vec<&str> = profiles.iter().map(|p| p.name()).collect();
            checks.push(Check::new("profiles", true, names.join(", ")));
            profiles
        }
        Err(unknown) => {
            checks.push(Check::new("profiles", false, unknown));
            vec![Profile::Emmoe]
        }
    }
}

/// The `hostile observations` and `N episodes` checks, on the first declared action's
/// canonical request; the resident memory growth the episodes measured.
fn robustness_checks(
    skill: &mut dyn Skill,
    scene: &Arc<Scene>,
    info: &SkillInfo,
    budgets: &Budgets,
    checks: &mut Vec<Check>,
) -> Option<i64> {
    let declared = info.actions.iter().copied().find(|a| *a != Action::End);
    let (request, observation) = declared.and_then(|a| sample(scene, a))?;
    let mut crashed = Vec::new();
    for (what, hostile) in hostile(&observation) {
        let outcome = guarded(|| {
            let _ = skill.begin(&request);
            let result = skill.step(&hostile).map(|_| ());
            skill.end();
            result
        });
        if let Err(panic) = outcome {
            crashed.push(format!("{what}: {panic}"));
        }
    }
    checks.push(Check::new(
        "hostile observations",
        crashed.is_empty(),
        if crashed.is_empty() {
            "empty and saturated scans and extreme values handled".to_string()
        } else {
            crashed.join("; ")
        },
    ));
    // A fault: a panic, or an error answered to the valid request or observations (a `failed`
    // status is an answer, not a fault).
    let run_episode = |skill: &mut dyn Skill| {
        guarded(|| {
            let mut answered = skill.begin(&request).is_ok();
            for tick in 0..30 {
                if !answered {
                    break;
                }
                let mut o = observation.clone();
                o.tick = tick;
                answered = skill.step(&o).is_ok();
            }
            skill.end();
            answered
        })
    };
    let (check, growth, _) = episodes(budgets, || {
        run_episode(skill).is_ok_and(|answered| answered)
    });
    checks.push(check);
    growth
}
