//! A small symbolic home for the planner's tests: rooms, furniture, containers and objects,
//! executing subtasks like the host (its checks in EMMOE's order, its feedback sentences), with
//! faults that can be injected.

use homie_plugin_api::{
    Action, Goal, GoalKind, Observation, OpenState, Relation, SeenObject, Subtask, Support, View,
    ViewDirection,
};
use std::collections::BTreeMap;

#[derive(Debug, Clone)]
pub(super) struct Thing {
    pub(super) name: String,
    pub(super) room: String,
    pub(super) openable: bool,
    pub(super) open: bool,
    pub(super) container: bool,
    pub(super) graspable: bool,
    pub(super) support: Option<(Relation, String)>,
}

/// How an injected failure fails.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Fault {
    TimeOut,
    TooDifficult,
    Missing,
}

#[derive(Debug, Clone)]
pub(super) struct Home {
    pub(super) rooms: Vec<String>,
    pub(super) things: Vec<Thing>,
    pub(super) room: String,
    pub(super) at: Option<String>,
    pub(super) held: Option<String>,
    pub(super) faults: BTreeMap<(Action, String), Vec<Fault>>,
    /// Names listed in observations that the host cannot ground (F2).
    pub(super) phantoms: Vec<(String, String)>,
    /// Containers whose inside does not show from where they were opened (until the robot goes
    /// to them again).
    pub(super) blind: Vec<String>,
}

pub(super) fn furniture(name: &str, room: &str) -> Thing {
    Thing {
        name: name.into(),
        room: room.into(),
        openable: false,
        open: false,
        container: false,
        graspable: false,
        support: None,
    }
}

pub(super) fn container(name: &str, room: &str) -> Thing {
    Thing {
        openable: true,
        container: true,
        ..furniture(name, room)
    }
}

pub(super) fn object(name: &str, room: &str, relation: Relation, place: &str) -> Thing {
    Thing {
        graspable: true,
        support: Some((relation, place.into())),
        ..furniture(name, room)
    }
}

/// A kitchen (counter with apple, banana and cereal, a closed fridge with milk and juice, a
/// closed drawer with a spoon, a sink, a table), a living room (sofa, coffee table with a
/// remote, a pillow on the sofa) and a study (a closed cabinet with a book); the robot starts
/// in the living room.
pub(super) fn home() -> Home {
    let k = "kitchen";
    let l = "living_room";
    let s = "study";
    Home {
        rooms: vec![k.into(), l.into(), s.into()],
        things: vec![
            furniture("counter", k),
            container("fridge", k),
            container("drawer", k),
            Thing {
                openable: false,
                ..container("sink", k)
            },
            furniture("kitchen_table", k),
            furniture("sofa", l),
            furniture("coffee_table", l),
            container("cabinet", s),
            object("apple", k, Relation::On, "counter"),
            object("banana", k, Relation::On, "counter"),
            object("cereal", k, Relation::On, "counter"),
            object("milk", k, Relation::In, "fridge"),
            object("juice", k, Relation::In, "fridge"),
            object("spoon", k, Relation::In, "drawer"),
            object("remote", l, Relation::On, "coffee_table"),
            object("pillow", l, Relation::On, "sofa"),
            object("book", s, Relation::In, "cabinet"),
        ],
        room: l.into(),
        at: None,
        held: None,
        faults: BTreeMap::new(),
        phantoms: Vec::new(),
        blind: Vec::new(),
    }
}

impl Home {
    fn thing(&self, name: &str) -> Option<&Thing> {
        self.things.iter().find(|t| t.name == name)
    }

    pub(super) fn thing_mut(&mut self, name: &str) -> Option<&mut Thing> {
        self.things.iter_mut().find(|t| t.name == name)
    }

    fn hidden(&self, t: &Thing) -> bool {
        self.held.as_deref() == Some(t.name.as_str())
            || t.support.as_ref().is_some_and(|(r, p)| {
                *r == Relation::In
                    && (self.thing(p).is_some_and(|c| c.openable && !c.open)
                        || self.blind.contains(p))
            })
    }

    fn distance(&self, name: &str) -> f64 {
        let Some(t) = self.thing(name) else {
            return 3.0;
        };
        if self.at.as_deref() == Some(name) {
            0.6
        } else if t
            .support
            .as_ref()
            .is_some_and(|(_, p)| self.at.as_deref() == Some(p.as_str()))
        {
            0.9
        } else {
            3.0
        }
    }

    pub(super) fn observation(&self) -> Observation {
        let mut objects: Vec<SeenObject> = self
            .things
            .iter()
            .filter(|t| t.room == self.room && !self.hidden(t))
            .map(|t| SeenObject {
                name: t.name.clone(),
                category: t.name.clone(),
                state: t.openable.then_some(if t.open {
                    OpenState::Open
                } else {
                    OpenState::Closed
                }),
                support: t.support.as_ref().map(|(relation, place)| Support {
                    relation: *relation,
                    place: place.clone(),
                }),
                distance: self.distance(&t.name),
            })
            .collect();
        for (name, room) in &self.phantoms {
            if *room == self.room {
                objects.push(SeenObject {
                    name: name.clone(),
                    category: name.clone(),
                    state: None,
                    support: None,
                    distance: 0.2,
                });
            }
        }
        objects.sort_by(|a, b| a.distance.total_cmp(&b.distance).then(a.name.cmp(&b.name)));
        Observation {
            room: Some(self.room.clone()),
            views: vec![View {
                direction: ViewDirection::Front,
                objects,
            }],
            inventory: self.held.clone().into_iter().collect(),
        }
    }

    /// Executes `s` as the host would: checks, then the (possibly failing) execution.
    pub(super) fn execute(&mut self, s: &Subtask) -> Result<(), String> {
        self.check(s)?;
        self.inject_fault(s)?;
        self.perform(s);
        Ok(())
    }

    /// The host's checks before executing `s`, with its feedback sentences.
    fn check(&self, s: &Subtask) -> Result<(), String> {
        let verb = s.action.lower();
        let target = s.target.clone().unwrap_or_default();
        let place = s.place.clone().unwrap_or_default();
        if self.held.is_some() && matches!(s.action, Action::Pick | Action::Open | Action::Close) {
            return Err(format!("Unable to {verb}, the hand is full"));
        }
        if self.held.is_none() && s.action == Action::Put {
            return Err(format!("Unable to {verb}, the hand is empty"));
        }
        let closed = |t: &Thing| t.container && t.openable && !t.open;
        if s.action == Action::Put && self.thing(&place).is_some_and(closed) {
            return Err(format!(
                "Unable to {verb}, the {place} is closed, you should open it first"
            ));
        }
        if s.action == Action::Pick
            && let Some((Relation::In, c)) = self.thing(&target).and_then(|t| t.support.clone())
            && self.thing(&c).is_some_and(closed)
        {
            return Err(format!(
                "Unable to {verb}, the {c} is closed, you should open it first"
            ));
        }
        let is_room = self.rooms.contains(&target);
        if s.action != Action::End && !is_room && self.thing(&target).is_none() {
            return Err(format!(
                "{target} does not exist! Please choose another object"
            ));
        }
        match s.action {
            Action::Open | Action::Close if !self.thing(&target).is_some_and(|t| t.openable) => {
                return Err(format!(
                    "Can not {verb} {target}! Please choose another object"
                ));
            }
            Action::Pick if !self.thing(&target).is_some_and(|t| t.graspable) => {
                return Err(format!(
                    "Can not {verb} {target}! Please choose another object"
                ));
            }
            _ => {}
        }
        if !matches!(s.action, Action::GoTo | Action::End) {
            let reach = if s.action == Action::Put {
                &place
            } else {
                &target
            };
            if self.distance(reach) > 2.0 {
                return Err(format!("Unable to {verb}, the target is far away"));
            }
        }
        Ok(())
    }

    /// Fails `s` when a fault is injected for it.
    fn inject_fault(&mut self, s: &Subtask) -> Result<(), String> {
        let verb = s.action.lower();
        let target = s.target.clone().unwrap_or_default();
        if let Some(faults) = self.faults.get_mut(&(s.action, target.clone()))
            && !faults.is_empty()
        {
            let fault = faults.remove(0);
            return Err(match fault {
                // A failed Go to leaves the robot where it was.
                Fault::TimeOut => format!("Unable to {verb}, time out"),
                Fault::TooDifficult => {
                    format!("Unable to {verb}, the subtask is too difficult to perform")
                }
                Fault::Missing => {
                    self.held = None;
                    if let Some(t) = self.thing_mut(&target) {
                        t.support = None;
                    }
                    format!("Unable to {verb}, and the object is missing")
                }
            });
        }
        Ok(())
    }

    /// The effects of a successful `s`.
    fn perform(&mut self, s: &Subtask) {
        let target = s.target.clone().unwrap_or_default();
        let place = s.place.clone().unwrap_or_default();
        let is_room = self.rooms.contains(&target);
        match s.action {
            Action::GoTo => {
                if self.thing(&target).is_some_and(|t| t.open || !t.openable) {
                    self.blind.retain(|b| *b != target);
                }
                if is_room {
                    self.room = target.clone();
                } else if let Some(t) = self.thing(&target) {
                    self.room = t.room.clone();
                }
                self.at = Some(target);
            }
            Action::Pick => {
                self.held = Some(target.clone());
                if let Some(t) = self.thing_mut(&target) {
                    t.support = None;
                }
            }
            Action::Put => {
                let relation = if self.thing(&place).is_some_and(|p| p.container) {
                    Relation::In
                } else {
                    Relation::On
                };
                let room = self.room.clone();
                if let Some(t) = self.thing_mut(&target) {
                    t.support = Some((relation, place));
                    t.room = room;
                }
                self.held = None;
            }
            Action::Open | Action::Close => {
                let open = s.action == Action::Open;
                if let Some(t) = self.thing_mut(&target) {
                    t.open = open;
                }
            }
            Action::End => {}
        }
    }

    /// Whether `goal` holds.
    pub(super) fn holds(&self, goal: &Goal) -> bool {
        let support = |o: &String| self.thing(o).and_then(|t| t.support.clone());
        match goal.kind {
            GoalKind::On | GoalKind::In => {
                let relation = if goal.kind == GoalKind::On {
                    Relation::On
                } else {
                    Relation::In
                };
                goal.objects.iter().any(|o| {
                    support(o) == goal.place.clone().map(|p| (relation, p))
                        && self.held.as_ref() != Some(o)
                })
            }
            GoalKind::Held => goal.objects.iter().any(|o| self.held.as_ref() == Some(o)),
            GoalKind::Open => goal
                .objects
                .iter()
                .all(|o| self.thing(o).is_some_and(|t| t.open)),
            GoalKind::Closed => goal
                .objects
                .iter()
                .all(|o| self.thing(o).is_some_and(|t| !t.open)),
        }
    }
}

/// Moves `name` into `room`, resting `relation` `place`.
pub(super) fn move_to(h: &mut Home, name: &str, room: &str, relation: Relation, place: &str) {
    let t = h.thing_mut(name).expect("thing");
    t.room = room.into();
    t.support = Some((relation, place.into()));
}
