//! Pre-execution checks, in EMMOE's order: format (F1), logic (L1–L4, derived from affordances),
//! grounding (F2) and distance (D1–D2). Each failure becomes an error code and its sentence.

use super::feedback::sentence;
use crate::ground::{normalize, resolve};
use crate::journal::{GroundingRecord, Rejection};
use crate::world::{EntityId, World};
use homie_metrics::ErrorCode;
use homie_plugin_api::text::ParsedResponse;
use homie_plugin_api::{Action, ModelInfo, Subtask, TargetKind};
use serde::{Deserialize, Serialize};

/// Distance limits of the distance checks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DistanceLimits {
    /// D1: farther than this (base centre to target footprint) is too far, m.
    pub far: f64,
    /// D2: nearer than this is too close, m.
    pub near: f64,
}

impl Default for DistanceLimits {
    fn default() -> Self {
        DistanceLimits {
            far: 2.0,
            near: 0.1,
        }
    }
}

/// A subtask that passed every pre-check, grounded in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct Grounded {
    /// The subtask as written.
    pub subtask: Subtask,
    /// The target entity (the object, for Put).
    pub target: Option<EntityId>,
    /// The place entity (Put).
    pub place: Option<EntityId>,
    /// The offered model named on the `Model:` line, if any.
    pub model: Option<String>,
}

fn reject(code: ErrorCode, action: &str, target: &str) -> Rejection {
    Rejection {
        code,
        feedback: sentence(code, action, target),
    }
}

/// The offered model a `Model:` line names: equal after normalization, or the line starts with
/// the model's name (`navigate (for navigation)`).
pub fn match_model<'a>(line: &str, models: &'a [ModelInfo]) -> Option<&'a ModelInfo> {
    let wanted = normalize(line);
    models.iter().find(|m| {
        let name = normalize(&m.name);
        wanted == name || wanted.starts_with(&format!("{name}_"))
    })
}

/// The closed, openable container an object rests in, if any.
fn closed_container(world: &World, object: EntityId) -> Option<EntityId> {
    let (furniture, _, relation) = world.support_of(object)?;
    let entity = world.entity(furniture);
    (relation == homie_plugin_api::Relation::In
        && entity.affordances.openable
        && world.is_open(furniture) == Some(false))
    .then_some(furniture)
}

/// The scene names a grounded subtask acts on.
pub fn grounding_record(world: &World, grounded: &Grounded) -> GroundingRecord {
    GroundingRecord {
        target: grounded.target.map(|t| world.entity(t).name.clone()),
        place: grounded.place.map(|p| world.entity(p).name.clone()),
        model: grounded.model.clone(),
    }
}

/// What the names of a rejected answer resolve to (`None` for a name that resolves to nothing),
/// or `None` when the answer is no well-formed subtask.
pub fn resolved_names(
    world: &World,
    parsed: &ParsedResponse,
    models: &[ModelInfo],
) -> Option<GroundingRecord> {
    let subtask = parsed.subtask()?;
    let name = |written: &Option<String>| {
        let id = resolve(world, written.as_deref()?)?;
        Some(world.entity(id).name.clone())
    };
    Some(GroundingRecord {
        target: name(&subtask.target),
        place: name(&subtask.place),
        model: parsed
            .model
            .as_deref()
            .and_then(|line| match_model(line, models))
            .map(|model| model.name.clone()),
    })
}

/// Runs the pre-execution checks on a parsed answer.
pub fn precheck(
    world: &World,
    parsed: &ParsedResponse,
    models: &[ModelInfo],
    limits: DistanceLimits,
) -> Result<Grounded, Rejection> {
    let action_text = parsed.action_lower();
    // F1: the action (and the model, when given) must be offered.
    let Some(action) = parsed.action else {
        return Err(reject(ErrorCode::F1, &action_text, ""));
    };
    let model = match &parsed.model {
        Some(line) => Some(
            match_model(line, models)
                .ok_or_else(|| reject(ErrorCode::F1, &action_text, ""))?
                .name
                .clone(),
        ),
        None => None,
    };
    let Some(subtask) = parsed.subtask() else {
        return Err(reject(ErrorCode::F1, &action_text, ""));
    };
    let verb = action.lower();
    if action == Action::End {
        return Ok(Grounded {
            subtask,
            target: None,
            place: None,
            model,
        });
    }
    let target_name = subtask.target.clone().unwrap_or_default();
    let place_name = subtask.place.clone().unwrap_or_default();
    let target = resolve(world, &target_name);
    let place = subtask.place.as_ref().and_then(|p| resolve(world, p));
    let held = world.held();

    // L1 / L2: one hand.
    if held.is_some() && matches!(action, Action::Pick | Action::Open | Action::Close) {
        return Err(reject(ErrorCode::L1, verb, &target_name));
    }
    if held.is_none() && action == Action::Put {
        return Err(reject(ErrorCode::L2, verb, &target_name));
    }
    // L3: closed containers.
    let closed = |p: EntityId| {
        let a = world.entity(p).affordances;
        a.container && a.openable && world.is_open(p) == Some(false)
    };
    if action == Action::Put && place.is_some_and(closed) {
        return Err(reject(ErrorCode::L3, verb, &place_name));
    }
    if action == Action::Pick
        && let Some(container) = target.and_then(|t| closed_container(world, t))
    {
        return Err(reject(ErrorCode::L3, verb, &world.entity(container).name));
    }
    // L4: affordances.
    let affords = |id: EntityId| world.entity(id).affordances;
    match action {
        Action::Open | Action::Close => {
            if target.is_some_and(|t| !affords(t).openable) {
                return Err(reject(ErrorCode::L4, verb, &target_name));
            }
        }
        Action::Pick => {
            if target.is_some_and(|t| !affords(t).graspable) {
                return Err(reject(ErrorCode::L4, verb, &target_name));
            }
        }
        Action::Put => {
            if target.is_some() && target != held {
                return Err(reject(ErrorCode::L4, verb, &target_name));
            }
            if place.is_some_and(|p| {
                let a = affords(p);
                !(a.receptacle || a.container) || world.entity(p).kind == TargetKind::Room
            }) {
                return Err(reject(ErrorCode::L4, verb, &place_name));
            }
        }
        Action::GoTo | Action::End => {}
    }
    // F2: grounding.
    let Some(target) = target else {
        return Err(reject(ErrorCode::F2, verb, &target_name));
    };
    if action == Action::Put && place.is_none() {
        return Err(reject(ErrorCode::F2, verb, &place_name));
    }
    // D1 / D2: distance from the base to what the hand must reach.
    if action != Action::GoTo {
        let reach = if action == Action::Put {
            place.unwrap_or(target)
        } else {
            target
        };
        let distance = world.base_distance(reach);
        if distance > limits.far {
            return Err(reject(ErrorCode::D1, verb, &target_name));
        }
        if distance < limits.near {
            return Err(reject(ErrorCode::D2, verb, &target_name));
        }
    }
    Ok(Grounded {
        subtask,
        target: Some(target),
        place,
        model,
    })
}
