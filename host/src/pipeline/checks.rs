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

/// Runs the pre-execution checks on a parsed answer, in EMMOE's order: the format (F1), the
/// one hand (L1, L2), closed containers (L3), affordances (L4), grounding (F2), distance (D1, D2).
pub fn precheck(
    world: &World,
    parsed: &ParsedResponse,
    models: &[ModelInfo],
    limits: DistanceLimits,
) -> Result<Grounded, Rejection> {
    let (subtask, model) = check_format(parsed, models)?;
    if subtask.action == Action::End {
        return Ok(Grounded {
            subtask,
            target: None,
            place: None,
            model,
        });
    }
    let named = Named::resolve(world, &subtask);
    named.check_hand()?;
    named.check_closed()?;
    named.check_affordances()?;
    let (target, place) = named.check_grounding()?;
    named.check_distance(target, place, limits)?;
    Ok(Grounded {
        subtask,
        target: Some(target),
        place,
        model,
    })
}

/// F1: the action (and the model, when one is named) must be offered, and the subtask well
/// formed; returns it with the offered model's name.
fn check_format(
    parsed: &ParsedResponse,
    models: &[ModelInfo],
) -> Result<(Subtask, Option<String>), Rejection> {
    let format_error = || reject(ErrorCode::F1, &parsed.action_lower(), "");
    parsed.action.ok_or_else(format_error)?;
    let model = match &parsed.model {
        Some(line) => Some(
            match_model(line, models)
                .ok_or_else(format_error)?
                .name
                .clone(),
        ),
        None => None,
    };
    let subtask = parsed.subtask().ok_or_else(format_error)?;
    Ok((subtask, model))
}

/// A subtask's names as written and what they resolve to, with the world they are checked in.
struct Named<'a> {
    world: &'a World,
    action: Action,
    verb: &'static str,
    target_name: String,
    place_name: String,
    target: Option<EntityId>,
    place: Option<EntityId>,
    held: Option<EntityId>,
}

impl<'a> Named<'a> {
    fn resolve(world: &'a World, subtask: &Subtask) -> Named<'a> {
        let target_name = subtask.target.clone().unwrap_or_default();
        let place_name = subtask.place.clone().unwrap_or_default();
        Named {
            world,
            action: subtask.action,
            verb: subtask.action.lower(),
            target: resolve(world, &target_name),
            place: subtask.place.as_ref().and_then(|p| resolve(world, p)),
            held: world.held(),
            target_name,
            place_name,
        }
    }

    fn reject(&self, code: ErrorCode, name: &str) -> Rejection {
        reject(code, self.verb, name)
    }

    /// L1, L2: one hand.
    fn check_hand(&self) -> Result<(), Rejection> {
        let picks_or_operates = matches!(self.action, Action::Pick | Action::Open | Action::Close);
        if self.held.is_some() && picks_or_operates {
            return Err(self.reject(ErrorCode::L1, &self.target_name));
        }
        if self.held.is_none() && self.action == Action::Put {
            return Err(self.reject(ErrorCode::L2, &self.target_name));
        }
        Ok(())
    }

    /// L3: no put into, and no pick from, a closed container.
    fn check_closed(&self) -> Result<(), Rejection> {
        let world = self.world;
        let closed = |p: EntityId| {
            let a = world.entity(p).affordances;
            a.container && a.openable && world.is_open(p) == Some(false)
        };
        if self.action == Action::Put && self.place.is_some_and(closed) {
            return Err(self.reject(ErrorCode::L3, &self.place_name));
        }
        if self.action == Action::Pick
            && let Some(container) = self.target.and_then(|t| closed_container(world, t))
        {
            return Err(self.reject(ErrorCode::L3, &world.entity(container).name));
        }
        Ok(())
    }

    /// L4: the target must afford the action (and a put's place must take objects).
    fn check_affordances(&self) -> Result<(), Rejection> {
        let world = self.world;
        let affords = |id: EntityId| world.entity(id).affordances;
        let refused = match self.action {
            Action::Open | Action::Close => self.target.is_some_and(|t| !affords(t).openable),
            Action::Pick => self.target.is_some_and(|t| !affords(t).graspable),
            Action::Put => {
                if self.target.is_some() && self.target != self.held {
                    return Err(self.reject(ErrorCode::L4, &self.target_name));
                }
                let takes_nothing = |p: EntityId| {
                    let a = affords(p);
                    !(a.receptacle || a.container) || world.entity(p).kind == TargetKind::Room
                };
                if self.place.is_some_and(takes_nothing) {
                    return Err(self.reject(ErrorCode::L4, &self.place_name));
                }
                false
            }
            Action::GoTo | Action::End => false,
        };
        if refused {
            return Err(self.reject(ErrorCode::L4, &self.target_name));
        }
        Ok(())
    }

    /// F2: the target (and a put's place) must name something in the scene.
    fn check_grounding(&self) -> Result<(EntityId, Option<EntityId>), Rejection> {
        let Some(target) = self.target else {
            return Err(self.reject(ErrorCode::F2, &self.target_name));
        };
        if self.action == Action::Put && self.place.is_none() {
            return Err(self.reject(ErrorCode::F2, &self.place_name));
        }
        Ok((target, self.place))
    }

    /// D1, D2: what the hand must reach (a put's place, else the target) must be neither too
    /// far from the base nor too near.
    fn check_distance(
        &self,
        target: EntityId,
        place: Option<EntityId>,
        limits: DistanceLimits,
    ) -> Result<(), Rejection> {
        if self.action == Action::GoTo {
            return Ok(());
        }
        let reach = if self.action == Action::Put {
            place.unwrap_or(target)
        } else {
            target
        };
        let distance = self.world.base_distance(reach);
        if distance > limits.far {
            return Err(self.reject(ErrorCode::D1, &self.target_name));
        }
        if distance < limits.near {
            return Err(self.reject(ErrorCode::D2, &self.target_name));
        }
        Ok(())
    }
}
