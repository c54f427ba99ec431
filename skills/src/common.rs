//! Plumbing shared by the skills: skill descriptions, input validation and small controllers.

use crate::geom::all_finite;
use homie_plugin_api::{
    Action, PluginError, SkillCommand, SkillInfo, SkillObservation, SkillRequest, SkillStatus,
    TargetInfo,
};

/// The description of a built-in skill: one that works with the privileged observation under
/// both grasps, with noise or without (`emmoe` and `realistic`).
pub(crate) fn info(name: &str, actions: Vec<Action>) -> SkillInfo {
    SkillInfo {
        profiles: vec!["emmoe".to_string(), "realistic".to_string()],
        ..SkillInfo::new(name, env!("CARGO_PKG_VERSION"), actions)
    }
}

/// Why an observation cannot be used, if it cannot.
pub(crate) fn check_observation(obs: &SkillObservation) -> Result<(), String> {
    let ok = all_finite(&obs.base)
        && all_finite(&obs.arm)
        && all_finite(&obs.grasp_point)
        && all_finite(&obs.target.position)
        && obs.target.yaw.is_finite()
        && obs.target.joint_position.is_none_or(f64::is_finite)
        && obs.target.handle.is_none_or(|h| all_finite(&h))
        && obs
            .place
            .as_ref()
            .is_none_or(|p| all_finite(&p.position) && p.joint_position.is_none_or(f64::is_finite));
    if ok {
        Ok(())
    } else {
        Err("invalid observation: non-finite values".to_string())
    }
}

/// Checks that a request asks for `action` (the skill is called `name` in the message) and is
/// usable.
pub(crate) fn accept(
    request: &SkillRequest,
    action: Action,
    name: &str,
) -> Result<(), PluginError> {
    if request.action != action {
        return Err(PluginError::InvalidRequest(format!(
            "{name} cannot {}",
            request.action.lower()
        )));
    }
    check_request(request).map_err(PluginError::InvalidRequest)
}

/// Why a target description cannot be used, if it cannot.
pub(crate) fn check_target(t: &TargetInfo) -> Result<(), String> {
    let mut values = vec![t.yaw];
    values.extend_from_slice(&t.position);
    values.extend_from_slice(&t.half_extents);
    if let Some(j) = &t.joint {
        values.extend_from_slice(&j.anchor);
        values.extend_from_slice(&j.axis);
        values.extend_from_slice(&j.handle);
        values.extend_from_slice(&[
            j.position,
            j.lower,
            j.upper,
            j.open_threshold,
            j.closed_threshold,
        ]);
    }
    for s in t.surfaces.iter().chain(t.support.iter()) {
        values.extend_from_slice(&s.center);
        values.extend_from_slice(&s.half_size);
        values.extend_from_slice(&[s.yaw, s.clearance]);
        for o in &s.occupied {
            values.extend_from_slice(o);
        }
    }
    if all_finite(&values) && t.half_extents.iter().all(|h| *h >= 0.0) {
        Ok(())
    } else {
        Err(format!(
            "target `{}` has non-finite or negative geometry",
            t.name
        ))
    }
}

/// Why the robot description cannot be used, if it cannot.
pub(crate) fn check_request(r: &SkillRequest) -> Result<(), String> {
    let robot = &r.robot;
    let mut values = vec![
        robot.base_radius,
        robot.max_linear_velocity,
        robot.max_angular_velocity,
        robot.grasp_radius,
    ];
    values.extend_from_slice(&robot.arm.shoulder);
    values.extend_from_slice(&robot.arm.links);
    values.extend_from_slice(&robot.arm.rest);
    for l in &robot.arm.limits {
        values.extend_from_slice(&[l.lower, l.upper, l.max_velocity]);
    }
    if !all_finite(&values) || robot.base_radius <= 0.0 || robot.arm.links.iter().any(|l| *l <= 0.0)
    {
        return Err("robot description has non-finite or non-positive values".into());
    }
    check_target(&r.target)?;
    if let Some(p) = &r.place {
        check_target(p)?;
    }
    Ok(())
}

/// Turning-rate command towards a heading error `err`, with a minimum magnitude so the base
/// does not creep.
pub(crate) fn turn_rate(err: f64, max: f64) -> f64 {
    let w = (2.5 * err).clamp(-max, max);
    if w.abs() < 0.15 && err.abs() > 1e-3 {
        0.15f64.copysign(err)
    } else {
        w
    }
}

/// One attempt's state machine with its final status latched: once a tick reports done or
/// failed, every later tick repeats that status without running the machine again.
#[derive(Debug)]
pub(crate) struct Attempt<S> {
    state: S,
    finished: Option<SkillStatus>,
}

impl<S> Attempt<S> {
    /// A fresh attempt.
    pub(crate) fn new(state: S) -> Self {
        Attempt {
            state,
            finished: None,
        }
    }
}

/// Steps an attempt begun with [`Attempt::new`]: rejects a step before `begin`, fails on a
/// non-finite observation, and latches the final status.
pub(crate) fn step_attempt<S>(
    attempt: &mut Option<Attempt<S>>,
    obs: &SkillObservation,
    tick: impl FnOnce(&mut S, &SkillObservation) -> SkillCommand,
) -> Result<SkillCommand, PluginError> {
    let attempt = attempt
        .as_mut()
        .ok_or_else(|| PluginError::InvalidRequest("step before begin".into()))?;
    if let Some(status) = &attempt.finished {
        return Ok(SkillCommand {
            status: status.clone(),
            ..SkillCommand::idle()
        });
    }
    let command = match check_observation(obs) {
        Ok(()) => tick(&mut attempt.state, obs),
        Err(e) => SkillCommand::failed(e),
    };
    if command.status != SkillStatus::Running {
        attempt.finished = Some(command.status.clone());
    }
    Ok(command)
}
