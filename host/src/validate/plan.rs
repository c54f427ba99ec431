//! Symbolic execution of a subtask list on a scene's initial state: the one-hand, go-before-touch
//! and open-before-reach rules of EMMOE's pipeline, applied without physics. It tells whether an
//! annotated path is executable and whether it reaches the task's goal conditions.

use crate::scene::Scene;
use crate::task::{Goal, GoalKind};
use homie_plugin_api::{Action, Subtask};
use std::collections::{BTreeMap, BTreeSet};

/// Where an object is.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Place {
    /// On (or, when `inside`, in) a piece of furniture.
    At { furniture: String, inside: bool },
    /// In the hand.
    Held,
}

/// The symbolic state: object places, open furniture, the hand, where the robot stands.
#[derive(Debug, Clone)]
pub struct State<'a> {
    scene: &'a Scene,
    places: BTreeMap<String, Place>,
    open: BTreeSet<String>,
    held: Option<String>,
    near: Option<String>,
}

impl<'a> State<'a> {
    /// The scene's initial state: every object on its surface, every joint closed, hand empty.
    pub fn initial(scene: &'a Scene) -> State<'a> {
        let places = scene
            .objects
            .iter()
            .filter_map(|object| {
                let furniture = scene.furniture.get(object.furniture)?;
                let inside = furniture
                    .surfaces
                    .get(object.surface)
                    .is_some_and(|s| s.inside);
                Some((
                    object.name.clone(),
                    Place::At {
                        furniture: furniture.name.clone(),
                        inside,
                    },
                ))
            })
            .collect();
        State {
            scene,
            places,
            open: BTreeSet::new(),
            held: None,
            near: None,
        }
    }

    fn furniture(&self, name: &str) -> Option<&crate::scene::model::Furniture> {
        self.scene.furniture.iter().find(|f| f.name == name)
    }

    fn is_object(&self, name: &str) -> bool {
        self.scene.objects.iter().any(|o| o.name == name)
    }

    fn exists(&self, name: &str) -> bool {
        self.is_object(name)
            || self.furniture(name).is_some()
            || self.scene.rooms.iter().any(|r| r.name == name)
    }

    /// The closed openable furniture `object` is inside, if any.
    fn closed_container_of(&self, object: &str) -> Option<String> {
        match self.places.get(object) {
            Some(Place::At {
                furniture,
                inside: true,
            }) if self
                .furniture(furniture)
                .is_some_and(|f| f.affordances.openable)
                && !self.open.contains(furniture) =>
            {
                Some(furniture.clone())
            }
            _ => None,
        }
    }

    /// Whether the robot stands at `target` (or at the furniture an object rests on or in).
    fn is_near(&self, target: &str) -> bool {
        let Some(near) = &self.near else {
            return false;
        };
        near == target
            || matches!(self.places.get(target), Some(Place::At { furniture, .. }) if furniture == near)
    }

    /// Applies one subtask, or says why it could not be executed.
    pub fn apply(&mut self, subtask: &Subtask) -> Result<(), String> {
        let target = subtask.target.as_deref().unwrap_or_default();
        if subtask.action != Action::End && !self.exists(target) {
            return Err(format!("`{target}` is not in the scene"));
        }
        let reach = |state: &State, what: &str| {
            if state.is_near(what) {
                Ok(())
            } else {
                Err(format!(
                    "the robot has not gone to `{what}` (it stands at {})",
                    state
                        .near
                        .as_deref()
                        .map_or("its start".to_string(), |n| format!("`{n}`"))
                ))
            }
        };
        match subtask.action {
            Action::GoTo => {
                self.near = Some(target.to_string());
            }
            Action::Pick => {
                if let Some(held) = &self.held {
                    return Err(format!("the hand already holds `{held}`"));
                }
                let graspable = self
                    .scene
                    .objects
                    .iter()
                    .any(|o| o.name == target && o.affordances.graspable);
                if !graspable {
                    return Err(format!("`{target}` cannot be picked"));
                }
                if let Some(container) = self.closed_container_of(target) {
                    return Err(format!("`{target}` is inside the closed `{container}`"));
                }
                reach(self, target)?;
                self.places.insert(target.to_string(), Place::Held);
                self.held = Some(target.to_string());
            }
            Action::Put => {
                let place = subtask.place.as_deref().unwrap_or_default();
                if self.held.as_deref() != Some(target) {
                    return Err(format!("`{target}` is not held"));
                }
                let Some(furniture) = self.furniture(place) else {
                    return Err(format!("`{place}` is not furniture things can be put on"));
                };
                if !(furniture.affordances.receptacle || furniture.affordances.container) {
                    return Err(format!("`{place}` cannot receive objects"));
                }
                let inside = furniture.affordances.container;
                if furniture.affordances.openable && !self.open.contains(place) {
                    return Err(format!("`{place}` is closed"));
                }
                reach(self, place)?;
                self.places.insert(
                    target.to_string(),
                    Place::At {
                        furniture: place.to_string(),
                        inside,
                    },
                );
                self.held = None;
            }
            Action::Open | Action::Close => {
                if let Some(held) = &self.held {
                    return Err(format!("the hand holds `{held}`"));
                }
                if !self
                    .furniture(target)
                    .is_some_and(|f| f.affordances.openable)
                {
                    return Err(format!("`{target}` cannot be opened or closed"));
                }
                reach(self, target)?;
                if subtask.action == Action::Open {
                    self.open.insert(target.to_string());
                } else {
                    self.open.remove(target);
                }
            }
            Action::End => {}
        }
        Ok(())
    }

    /// Whether a goal condition holds in this state.
    pub fn holds(&self, goal: &Goal) -> bool {
        let place = goal.place.as_deref().unwrap_or_default();
        match goal.kind {
            GoalKind::On | GoalKind::In => goal.objects.iter().any(|object| {
                matches!(self.places.get(object), Some(Place::At { furniture, inside })
                    if furniture == place && *inside == (goal.kind == GoalKind::In))
            }),
            GoalKind::Held => goal
                .objects
                .iter()
                .any(|o| self.held.as_deref() == Some(o.as_str())),
            GoalKind::Open => goal.objects.iter().all(|o| self.open.contains(o)),
            GoalKind::Closed => goal.objects.iter().all(|o| !self.open.contains(o)),
        }
    }
}

/// Executes `path` from the scene's initial state: the first subtask that cannot be executed
/// (its index and why), or the goals that do not hold at the end (their indices).
pub fn check_path(scene: &Scene, path: &[Subtask], goals: &[Goal]) -> Result<(), String> {
    let mut state = State::initial(scene);
    for (index, subtask) in path.iter().enumerate() {
        state
            .apply(subtask)
            .map_err(|why| format!("step {} {subtask}: {why}", index + 1))?;
    }
    let failing: Vec<String> = goals
        .iter()
        .enumerate()
        .filter(|(_, goal)| !state.holds(goal))
        .map(|(index, goal)| {
            format!(
                "goal {} ({:?} {}{}) does not hold at the end",
                index + 1,
                goal.kind,
                goal.objects.join("|"),
                goal.place
                    .as_deref()
                    .map(|p| format!(" {p}"))
                    .unwrap_or_default()
            )
        })
        .collect();
    if failing.is_empty() {
        Ok(())
    } else {
        Err(failing.join("; "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn task(id: &str) -> crate::task::Task {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/tasks/apartment.toml");
        crate::task::load(&path)
            .expect("bundled tasks")
            .into_iter()
            .find(|t| t.id == id)
            .expect("task")
    }

    #[test]
    fn the_bundled_expert_paths_execute_and_reach_their_goals() {
        for id in ["t001", "t003", "t004", "t005"] {
            let task = task(id);
            check_path(&task.scene, &task.expert, &task.goals)
                .unwrap_or_else(|e| panic!("{id}: {e}"));
        }
    }

    #[test]
    fn broken_paths_are_explained() {
        let task = task("t003"); // milk from the fridge to the kitchen table
        let cut = |skip: usize| -> Vec<Subtask> {
            task.expert
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != skip)
                .map(|(_, s)| s.clone())
                .collect()
        };
        let error = check_path(&task.scene, &cut(1), &task.goals).expect_err("fridge closed");
        assert!(error.contains("inside the closed `fridge`"), "{error}");
        let error = check_path(&task.scene, &cut(0), &task.goals).expect_err("not there");
        assert!(error.contains("has not gone to"), "{error}");
        let error = check_path(&task.scene, &cut(4), &task.goals).expect_err("never put");
        assert!(error.contains("does not hold at the end"), "{error}");
    }
}
