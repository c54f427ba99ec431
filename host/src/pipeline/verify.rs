//! Post-execution checks: the host judges every outcome from the physical world itself, never
//! from the skill's word.

use crate::world::{EntityId, World};
use homie_plugin_api::{Action, TargetKind};
use serde::{Deserialize, Serialize};

/// Thresholds of the physical success conditions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SuccessCriteria {
    /// Go to: largest horizontal distance from the base centre to the target's footprint, m.
    pub goto_distance: f64,
    /// Go to: largest bearing of the target centre off the base heading, rad.
    pub goto_bearing: f64,
    /// Pick: the object's bottom must have risen at least this much, m.
    pub lift: f64,
    /// Put: the object must be slower than this, m/s.
    pub rest_speed: f64,
}

impl Default for SuccessCriteria {
    fn default() -> Self {
        SuccessCriteria {
            goto_distance: 1.0,
            goto_bearing: 0.6,
            lift: 0.03,
            rest_speed: 0.1,
        }
    }
}

/// State recorded before an attempt, for conditions relative to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Baseline {
    /// Height of the target's bottom before the attempt.
    pub target_bottom: f64,
}

impl Baseline {
    /// Records the baseline for a target.
    pub fn of(world: &World, target: EntityId) -> Baseline {
        let b = world.entity_box(target);
        Baseline {
            target_bottom: b.center[2] - b.half[2],
        }
    }
}

/// Whether the subtask's physical goal holds; otherwise why not.
pub fn verify(
    world: &World,
    action: Action,
    target: EntityId,
    place: Option<EntityId>,
    baseline: Baseline,
    criteria: SuccessCriteria,
) -> Result<(), String> {
    let entity = world.entity(target);
    match action {
        Action::GoTo if entity.kind == TargetKind::Room => match world.base_room() {
            Some(room) if room == target => Ok(()),
            _ => Err(format!("the base is not in {}", entity.name)),
        },
        Action::GoTo => {
            let distance = world.base_distance(target);
            let bearing = world.bearing(target);
            if distance > criteria.goto_distance {
                Err(format!(
                    "the base stopped {distance:.2} m from {}",
                    entity.name
                ))
            } else if bearing.abs() > criteria.goto_bearing {
                Err(format!(
                    "the base does not face {} (bearing {bearing:.2} rad)",
                    entity.name
                ))
            } else {
                Ok(())
            }
        }
        Action::Pick => {
            if world.held() != Some(target) {
                return Err(format!("{} is not in the gripper", entity.name));
            }
            let b = world.entity_box(target);
            let rise = b.center[2] - b.half[2] - baseline.target_bottom;
            if rise < criteria.lift {
                Err(format!("{} was not lifted ({rise:.3} m)", entity.name))
            } else {
                Ok(())
            }
        }
        Action::Put => {
            if world.held() == Some(target) {
                return Err(format!("{} is still in the gripper", entity.name));
            }
            let Some(place) = place else {
                return Err("no place given".to_string());
            };
            match world.support_of(target) {
                Some((support, _, _)) if support == place => {
                    if world.speed(target) > criteria.rest_speed {
                        Err(format!("{} is still moving", entity.name))
                    } else {
                        Ok(())
                    }
                }
                _ => Err(format!(
                    "{} is not on or in {}",
                    entity.name,
                    world.entity(place).name
                )),
            }
        }
        Action::Open => match (world.is_open(target), world.joint_position(target)) {
            (Some(true), _) => Ok(()),
            (_, Some(q)) => Err(format!("{} is only opened to {q:.2}", entity.name)),
            _ => Err(format!("{} cannot be opened", entity.name)),
        },
        Action::Close => match (world.is_closed(target), world.joint_position(target)) {
            (Some(true), _) => Ok(()),
            (_, Some(q)) => Err(format!("{} is still open at {q:.2}", entity.name)),
            _ => Err(format!("{} cannot be closed", entity.name)),
        },
        Action::End => Ok(()),
    }
}
