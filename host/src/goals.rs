//! Evaluating a task's goal conditions on the final world state.

use crate::ground::resolve;
use crate::task::{Goal, GoalKind};
use crate::world::World;
use homie_plugin_api::Relation;
use serde::{Deserialize, Serialize};

/// One goal condition and whether it holds.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct GoalResult {
    /// The condition.
    pub goal: Goal,
    /// Whether it holds.
    pub satisfied: bool,
}

/// Whether a single condition holds in `world`.
pub fn holds(world: &World, goal: &Goal) -> bool {
    let ids: Vec<_> = goal
        .objects
        .iter()
        .filter_map(|o| resolve(world, o))
        .collect();
    if ids.len() != goal.objects.len() {
        return false;
    }
    match goal.kind {
        GoalKind::On | GoalKind::In => {
            let wanted = if goal.kind == GoalKind::On {
                Relation::On
            } else {
                Relation::In
            };
            let Some(place) = goal.place.as_ref().and_then(|p| resolve(world, p)) else {
                return false;
            };
            ids.iter().any(|&o| {
                world
                    .support_of(o)
                    .is_some_and(|(s, _, r)| s == place && r == wanted)
            })
        }
        GoalKind::Held => ids.iter().any(|&o| world.held() == Some(o)),
        GoalKind::Open => ids.iter().all(|&o| world.is_open(o) == Some(true)),
        GoalKind::Closed => ids.iter().all(|&o| world.is_closed(o) == Some(true)),
    }
}

/// Every condition with its verdict.
pub fn evaluate(world: &World, goals: &[Goal]) -> Vec<GoalResult> {
    goals
        .iter()
        .map(|goal| GoalResult {
            goal: goal.clone(),
            satisfied: holds(world, goal),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::tests::apartment;
    use homie_plugin_api::RobotSpec;

    fn goal(kind: GoalKind, objects: &[&str], place: Option<&str>) -> Goal {
        Goal {
            kind,
            objects: objects.iter().map(|s| s.to_string()).collect(),
            place: place.map(str::to_string),
        }
    }

    #[test]
    fn conditions_are_read_from_the_initial_world() {
        let world = World::new(apartment(), RobotSpec::default(), [6.5, 2.0, 0.0]);
        assert!(holds(
            &world,
            &goal(GoalKind::On, &["apple"], Some("counter"))
        ));
        assert!(!holds(
            &world,
            &goal(GoalKind::In, &["apple"], Some("counter"))
        ));
        assert!(
            holds(
                &world,
                &goal(GoalKind::In, &["banana", "milk"], Some("fridge"))
            ),
            "any of the objects"
        );
        assert!(!holds(
            &world,
            &goal(GoalKind::On, &["apple"], Some("sofa"))
        ));
        assert!(holds(
            &world,
            &goal(GoalKind::Closed, &["fridge", "top_drawer"], None)
        ));
        assert!(!holds(&world, &goal(GoalKind::Open, &["fridge"], None)));
        assert!(!holds(&world, &goal(GoalKind::Held, &["apple"], None)));
        let results = evaluate(&world, &[goal(GoalKind::Open, &["fridge"], None)]);
        assert!(!results[0].satisfied);
    }
}
