//! Goal decomposition and exploration: from the belief and the goals to the next subtask.
//!
//! Goals are worked on in the task's order, except that a goal whose object is in the hand comes
//! first, a `closed` goal waits while another open goal still needs that container, and `held`
//! goals come last (the hand must stay free until then). The first goal that yields a subtask
//! decides the round; a goal with nothing left to try is skipped; when no goal yields one the
//! planner ends.
//!
//! - on / in: with the object in hand, go to the place and put it (freeing the hand first to
//!   open a closed container); with an empty hand, open the place if it is a closed container,
//!   then fetch one of the alternative objects (seen ones only: the one the robot is at first,
//!   then visible, in this room, nearest), opening its closed container first; an object for a
//!   surface not seen yet is fetched first and the surface looked for while carrying it;
//! - open / closed: go to the furniture and open or close it;
//! - held: fetch one of the objects;
//! - anything not seen yet is explored for (see [`Context`]'s `explore`): furniture in rooms,
//!   objects in rooms and containers, those the goals or the instruction name first.
//!
//! Objects inside openable containers are reached by going to the container (and picked right
//! after opening it), everything else by going to the object, as EMMOE's keypaths do. A hand
//! holding something that the goal at hand does not need is emptied first: a goal object goes
//! on the nearest known surface, anything else back where it came from.

use super::belief::{Belief, norm};

mod deliver;
mod explore;
mod fetch;
mod operate;

pub use explore::Purpose;

use homie_plugin_api::{Action, Goal, GoalKind, OpenState, Relation, Subtask};

/// The next subtask and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Decision {
    /// The subtask to issue.
    pub subtask: Subtask,
    /// The reasoning, for the `Analysis:` line.
    pub analysis: String,
}

impl Decision {
    fn new(subtask: Subtask, analysis: impl Into<String>) -> Decision {
        Decision {
            subtask,
            analysis: analysis.into(),
        }
    }
}

/// What one goal asks for now.
enum Step {
    /// This subtask.
    Do(Decision),
    /// Nothing can be done for it (why).
    Stuck(String),
}

/// The situation the decision is made in.
pub struct Context<'a> {
    /// The belief.
    pub belief: &'a Belief,
    /// The task's goals.
    pub goals: &'a [Goal],
    /// The instruction, normalized to ` word word … ` (see [`instruction_words`]).
    pub words: &'a str,
    /// A room the instruction says to go to at the end (see [`final_room`]).
    pub final_room: Option<&'a str>,
}

/// The room of `rooms` the instruction asks the robot to go to or wait in at the end (`… then
/// go to the living room`, `… and wait in the kitchen`), if any: one whose words follow "go
/// to", "come to", "return to", "head to", "go back to", "come back to", "wait in", "wait for
/// me in", "stay in" or "meet me in" (with or without "the").
pub fn final_room<'r>(instruction: &str, rooms: &'r [String]) -> Option<&'r String> {
    let words = instruction_words(instruction);
    rooms.iter().find(|room| {
        let room = instruction_words(room);
        let room = room.trim();
        [
            "go to",
            "come to",
            "return to",
            "head to",
            "go back to",
            "come back to",
            "wait in",
            "wait for me in",
            "stay in",
            "meet me in",
        ]
        .iter()
        .any(|verb| {
            words.contains(&format!(" {verb} the {room} "))
                || words.contains(&format!(" {verb} {room} "))
        })
    })
}

/// The instruction as lower-case words separated by single spaces, with a space at both ends,
/// so that ` phrase ` can be searched for.
pub fn instruction_words(instruction: &str) -> String {
    let mut words = String::from(" ");
    for word in instruction
        .split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
    {
        words.push_str(&word.to_lowercase());
        words.push(' ');
    }
    words
}

/// The goal in words, for the analysis.
pub fn describe(goal: &Goal) -> String {
    let objects = match goal.objects.as_slice() {
        [one] => one.clone(),
        many => format!("one of {}", many.join(", ")),
    };
    let place = goal.place.as_deref().unwrap_or("?");
    match goal.kind {
        GoalKind::On => format!("{objects} on {place}"),
        GoalKind::In => format!("{objects} in {place}"),
        GoalKind::Held => format!("{objects} held"),
        GoalKind::Open => format!("{} open", goal.objects.join(", ")),
        GoalKind::Closed => format!("{} closed", goal.objects.join(", ")),
    }
}

fn relation_of(kind: GoalKind) -> Option<Relation> {
    match kind {
        GoalKind::On => Some(Relation::On),
        GoalKind::In => Some(Relation::In),
        _ => None,
    }
}

/// The objects (normalized) that satisfy on/in goal `goal` in the belief.
fn satisfying(belief: &Belief, goal: &Goal) -> Vec<String> {
    let (Some(relation), Some(place)) = (relation_of(goal.kind), goal.place.as_deref()) else {
        return Vec::new();
    };
    goal.objects
        .iter()
        .filter(|o| !belief.holds(o))
        .filter(|o| {
            belief
                .get(o)
                .and_then(|k| k.support.as_ref())
                .is_some_and(|s| s.relation == relation && norm(&s.place) == norm(place))
        })
        .map(|o| norm(o))
        .collect()
}

/// Whether `goal` holds in the belief.
pub fn satisfied(belief: &Belief, goal: &Goal) -> bool {
    let state = |o: &String| belief.get(o).and_then(|k| k.state);
    match goal.kind {
        GoalKind::On | GoalKind::In => !satisfying(belief, goal).is_empty(),
        GoalKind::Held => goal.objects.iter().any(|o| belief.holds(o)),
        GoalKind::Open => goal
            .objects
            .iter()
            .all(|o| state(o) == Some(OpenState::Open)),
        GoalKind::Closed => goal
            .objects
            .iter()
            .all(|o| state(o) == Some(OpenState::Closed)),
    }
}

impl Context<'_> {
    /// The next subtask toward the goals, or End.
    pub fn decide(&self) -> Decision {
        let b = self.belief;
        let pending: Vec<usize> = (0..self.goals.len())
            .filter(|&i| !satisfied(b, &self.goals[i]))
            .collect();
        if pending.is_empty() {
            if let Some(room) = self.final_room
                && !b.is_at(room)
                && !b.banned(&Subtask::new(Action::GoTo, room.to_string()))
            {
                return Decision::new(
                    Subtask::new(Action::GoTo, room.to_string()),
                    format!(
                        "Every goal holds; the instruction asks me to go to the {room} at the end."
                    ),
                );
            }
            return Decision::new(
                Subtask::end(),
                if self.goals.is_empty() {
                    "The task states no goal conditions, so there is nothing to do.".to_string()
                } else {
                    "Every goal holds as far as I can see, so the task is finished.".to_string()
                },
            );
        }
        if let Some(unblock) = self.unblock() {
            return unblock;
        }
        let order = self.order(&pending);
        let mut stuck = Vec::new();
        for i in order {
            match self.step(i) {
                Step::Do(decision) => return decision,
                Step::Stuck(why) => stuck.push(why),
            }
        }
        Decision::new(
            Subtask::end(),
            format!(
                "Nothing is left to try: {}. I end the task.",
                stuck.join("; ")
            ),
        )
    }

    /// The order to work on the pending goals in: goals whose object is in the hand first, then
    /// the task's order, except that `closed` goals wait while another pending goal needs the
    /// container, and `held` goals come last.
    fn order(&self, pending: &[usize]) -> Vec<usize> {
        let b = self.belief;
        let mut order: Vec<usize> = Vec::new();
        if let Some(held) = &b.held {
            order.extend(pending.iter().copied().filter(|&i| {
                relation_of(self.goals[i].kind).is_some()
                    && self.goals[i].objects.iter().any(|o| norm(o) == norm(held))
            }));
        }
        let mut closed_later = Vec::new();
        let mut held_later = Vec::new();
        for &i in pending {
            let goal = &self.goals[i];
            if order.contains(&i) {
                continue;
            }
            if goal.kind == GoalKind::Held {
                held_later.push(i);
            } else if goal.kind == GoalKind::Closed
                && pending
                    .iter()
                    .any(|&j| j != i && goal.objects.iter().any(|c| self.involves(j, c)))
            {
                closed_later.push(i);
            } else {
                order.push(i);
            }
        }
        order.extend(closed_later);
        order.extend(held_later);
        order
    }

    /// After a `Go to` the skill could not complete, the door or drawer the robot opened last
    /// may be in its way: close it (unless a goal wants it open or the hand is full).
    fn unblock(&self) -> Option<Decision> {
        let b = self.belief;
        if !b.stuck || b.held.is_some() {
            return None;
        }
        let last = b.opened.last()?;
        let known = b.objects.get(last)?;
        let close = Subtask::new(Action::Close, known.name.clone());
        let wanted_open = self
            .goals
            .iter()
            .any(|g| g.kind == GoalKind::Open && g.objects.iter().any(|o| norm(o) == *last));
        (known.state == Some(OpenState::Open)
            && known.distance.is_some_and(|d| d <= 2.0)
            && !wanted_open
            && !b.banned(&close))
        .then(|| {
            Decision::new(
                close,
                format!(
                    "I could not get away from here; the open {} may block the way, so I close it.",
                    known.name
                ),
            )
        })
    }

    /// Whether goal `j` still needs container `c` (its place, or where its objects are).
    fn involves(&self, j: usize, c: &str) -> bool {
        let goal = &self.goals[j];
        let c = norm(c);
        if goal.place.as_deref().is_some_and(|p| norm(p) == c) {
            return true;
        }
        matches!(goal.kind, GoalKind::On | GoalKind::In | GoalKind::Held)
            && goal.objects.iter().any(|o| {
                !self.belief.is_unavailable(o)
                    && self
                        .belief
                        .get(o)
                        .and_then(|k| k.support.as_ref())
                        .is_some_and(|s| s.relation == Relation::In && norm(&s.place) == c)
            })
    }

    /// Objects (normalized) that satisfy a goal other than `i`: not to be moved for goal `i`.
    fn locked(&self, i: usize, object: &str) -> bool {
        let o = norm(object);
        self.goals
            .iter()
            .enumerate()
            .any(|(j, g)| j != i && satisfying(self.belief, g).contains(&o))
    }

    fn step(&self, i: usize) -> Step {
        let goal = &self.goals[i];
        match goal.kind {
            GoalKind::On | GoalKind::In => self.deliver(i, goal),
            GoalKind::Open | GoalKind::Closed => self.operate(goal),
            GoalKind::Held => {
                if self.belief.held.is_some() {
                    return self.free_hand(None, &describe(goal));
                }
                self.fetch(i, goal, &goal.objects, None, true)
            }
        }
    }
}
