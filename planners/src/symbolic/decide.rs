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

use super::belief::{Belief, Known, norm};
use homie_plugin_api::{Action, Goal, GoalKind, OpenState, Relation, Subtask};

/// What an exploration looks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    /// A small object, which may be inside a container.
    Object,
    /// Furniture (a place or something to open or close), which stands in some room.
    Furniture,
}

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
        let mut order: Vec<usize> = Vec::new();
        if let Some(held) = &b.held {
            order.extend(pending.iter().copied().filter(|&i| {
                relation_of(self.goals[i].kind).is_some()
                    && self.goals[i].objects.iter().any(|o| norm(o) == norm(held))
            }));
        }
        let mut closed_later = Vec::new();
        let mut held_later = Vec::new();
        for &i in &pending {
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

    /// On / in: bring one of the objects to the place.
    fn deliver(&self, i: usize, goal: &Goal) -> Step {
        let b = self.belief;
        let what = describe(goal);
        let Some(place_name) = goal.place.as_deref() else {
            return Step::Stuck(format!("{what} names no place"));
        };
        if b.is_unavailable(place_name) {
            return Step::Stuck(format!("{place_name} does not exist"));
        }
        let place = b.display(place_name);
        let go_place = Subtask::new(Action::GoTo, place.clone());
        if !b.is_at(&place) && b.banned(&go_place) {
            return Step::Stuck(format!("I cannot reach {place}"));
        }
        let closed_place = goal.kind == GoalKind::In
            && b.get(&place)
                .is_some_and(|k| k.state == Some(OpenState::Closed));
        let known_place = b.get(&place).is_some();

        // The object is in hand: take it to the place.
        if let Some(held) = b.held.clone()
            && goal.objects.iter().any(|o| norm(o) == norm(&held))
            && !self.locked(i, &held)
            && !b.banned(&Subtask::put(held.clone(), place.clone()))
        {
            if !known_place {
                return match self.explore(&place, Purpose::Furniture, true, Some(goal)) {
                    Some(d) => Step::Do(d),
                    None if self
                        .explore(&place, Purpose::Furniture, false, Some(goal))
                        .is_some() =>
                    {
                        self.free_hand(None, &format!("{what}: I must search containers"))
                    }
                    None => Step::Stuck(format!("I have not found {place}")),
                };
            }
            if closed_place {
                return self.free_hand(
                    Some(&place),
                    &format!("{what}: {place} is closed and opening it needs a free hand"),
                );
            }
            if !b.is_at(&place) {
                return Step::Do(Decision::new(
                    go_place,
                    format!("{what}: I hold the {held}, so I go to the {place}."),
                ));
            }
            return Step::Do(Decision::new(
                Subtask::put(held.clone(), place.clone()),
                format!("{what}: I hold the {held} and stand at the {place}, so I put it there."),
            ));
        }
        if b.held.is_some() {
            return self.free_hand(None, &what);
        }
        if !known_place
            && goal.kind == GoalKind::On
            && self
                .explore(&place, Purpose::Furniture, true, Some(goal))
                .is_some()
        {
            // A surface is put on with the object in hand: fetch a seen object first and look
            // for the place while carrying it.
            if let fetched @ Step::Do(_) = self.fetch(i, goal, &goal.objects, Some(&place), false) {
                return fetched;
            }
        }
        if !known_place {
            return match self.explore(&place, Purpose::Furniture, false, Some(goal)) {
                Some(d) => Step::Do(d),
                None => Step::Stuck(format!("I have not found {place}")),
            };
        }
        if closed_place {
            let open = Subtask::new(Action::Open, place.clone());
            if b.banned(&open) {
                return Step::Stuck(format!("I cannot open {place}"));
            }
            if !b.is_at(&place) {
                return Step::Do(Decision::new(
                    go_place,
                    format!("{what}: the {place} is closed; I go to it to open it first."),
                ));
            }
            return Step::Do(Decision::new(
                open,
                format!("{what}: the {place} is closed, so I open it before fetching the object."),
            ));
        }
        self.fetch(i, goal, &goal.objects, Some(&place), true)
    }

    /// With an empty hand, the next subtask toward holding one of `objects` (for goal `i`);
    /// when none has been seen, exploration if `search`.
    fn fetch(
        &self,
        i: usize,
        goal: &Goal,
        objects: &[String],
        place: Option<&str>,
        search: bool,
    ) -> Step {
        let b = self.belief;
        let what = describe(goal);
        let mut unseen = Vec::new();
        let mut usable = Vec::new();
        for (index, object) in objects.iter().enumerate() {
            if b.is_unavailable(object)
                || self.locked(i, object)
                || b.banned(&Subtask::new(Action::Pick, b.display(object)))
                || place.is_some_and(|p| b.banned(&Subtask::put(b.display(object), p)))
            {
                continue;
            }
            let Some(known) = b.get(object) else {
                unseen.push(object.clone());
                continue;
            };
            if let Some(container) = b.closed_container(object) {
                let c = container.name.clone();
                if b.banned(&Subtask::new(Action::Open, c.clone()))
                    || (!b.is_at(&c) && b.banned(&Subtask::new(Action::GoTo, c)))
                {
                    continue;
                }
            } else if self.approach(object).is_none() && !b.near(object) {
                continue;
            }
            usable.push((index, known));
        }
        usable.sort_by(|(ia, a), (ib, b2)| {
            let key = |k: &Known| {
                (
                    !b.is_at(&k.name),
                    k.distance.is_none(),
                    k.room.is_none() || k.room != b.room,
                )
            };
            key(a)
                .cmp(&key(b2))
                .then(a.any_distance().total_cmp(&b2.any_distance()))
                .then(ia.cmp(ib))
        });
        let Some((_, object)) = usable.first() else {
            if unseen.is_empty() || !search {
                return Step::Stuck(format!("{what}: no object is left to try"));
            }
            let looking = unseen.join(" or ");
            return match self.explore(&looking, Purpose::Object, false, Some(goal)) {
                Some(d) => Step::Do(d),
                None => Step::Stuck(format!("{what}: I have not found {looking}")),
            };
        };
        let name = object.name.clone();
        if let Some(container) = b.closed_container(&name) {
            let c = container.name.clone();
            if b.is_at(&c) {
                return Step::Do(Decision::new(
                    Subtask::new(Action::Open, c.clone()),
                    format!("{what}: the {name} is inside the closed {c}, so I open it."),
                ));
            }
            return Step::Do(Decision::new(
                Subtask::new(Action::GoTo, c.clone()),
                format!("{what}: the {name} is inside the closed {c}; I go to the {c} first."),
            ));
        }
        if b.near(&name) {
            return Step::Do(Decision::new(
                Subtask::new(Action::Pick, name.clone()),
                format!("{what}: the {name} is within reach and my hand is empty, so I pick it."),
            ));
        }
        match self.approach(&name) {
            Some(target) if b.is_at(&target) => Step::Do(Decision::new(
                Subtask::new(Action::Pick, name.clone()),
                format!("{what}: I stand at the {target}, so I pick the {name} from here."),
            )),
            Some(target) => Step::Do(Decision::new(
                Subtask::new(Action::GoTo, target.clone()),
                if norm(&target) == norm(&name) {
                    format!("{what}: I can see the {name}; I go to it to pick it.")
                } else if b.openable_container(&name).is_some() {
                    format!(
                        "{what}: the {name} is in the {target}; I go to the {target} to take it out."
                    )
                } else {
                    format!(
                        "{what}: going to the {name} failed; I go to the {target} it rests on instead."
                    )
                },
            )),
            None => Step::Stuck(format!("{what}: I cannot reach the {name}")),
        }
    }

    /// Where to go to reach `object`: the openable container it is in (until a pick from there
    /// failed), else the object itself, else (when going there failed) what it rests on.
    fn approach(&self, object: &str) -> Option<String> {
        let b = self.belief;
        let name = b.display(object);
        let reachable =
            |t: &String| b.is_at(t) || !b.banned(&Subtask::new(Action::GoTo, t.clone()));
        if let Some(container) = b.openable_container(object)
            && b.failures(&Subtask::new(Action::Pick, name.clone())) == 0
            && reachable(&container.name)
        {
            return Some(container.name.clone());
        }
        if !b.banned(&Subtask::new(Action::GoTo, name.clone())) {
            return Some(name);
        }
        let support = b.get(object)?.support.as_ref()?.place.clone();
        let support = b.display(&support);
        reachable(&support).then_some(support)
    }

    /// Open / closed: each furniture in turn.
    fn operate(&self, goal: &Goal) -> Step {
        let b = self.belief;
        let what = describe(goal);
        let (action, wanted, verb) = if goal.kind == GoalKind::Open {
            (Action::Open, OpenState::Open, "open")
        } else {
            (Action::Close, OpenState::Closed, "close")
        };
        for object in &goal.objects {
            let Some(known) = b.get(object) else {
                if b.is_unavailable(object) {
                    return Step::Stuck(format!("{object} does not exist"));
                }
                let hand_full = b.held.is_some();
                return match self.explore(object, Purpose::Furniture, hand_full, Some(goal)) {
                    Some(d) => Step::Do(d),
                    None if hand_full
                        && self
                            .explore(object, Purpose::Furniture, false, Some(goal))
                            .is_some() =>
                    {
                        self.free_hand(None, &what)
                    }
                    None => Step::Stuck(format!("I have not found {object}")),
                };
            };
            if known.state == Some(wanted) {
                continue;
            }
            let name = known.name.clone();
            let subtask = Subtask::new(action, name.clone());
            if known.state.is_none() || b.banned(&subtask) || b.is_unavailable(&name) {
                return Step::Stuck(format!("I cannot {verb} the {name}"));
            }
            if b.held.is_some() {
                return self.free_hand(None, &what);
            }
            if b.is_at(&name) {
                return Step::Do(Decision::new(
                    subtask,
                    format!("{what}: I stand at the {name}, so I {verb} it."),
                ));
            }
            let go = Subtask::new(Action::GoTo, name.clone());
            if b.banned(&go) {
                return Step::Stuck(format!("I cannot reach the {name}"));
            }
            return Step::Do(Decision::new(
                go,
                format!("{what}: I go to the {name} to {verb} it."),
            ));
        }
        Step::Stuck(format!("{what} should already hold"))
    }

    /// How strongly the instruction names `name`: the number of its words when every one of
    /// them occurs in the instruction (`top_drawer` in "the top drawer"), else 0.
    fn mentioned(&self, name: &str) -> usize {
        let words: Vec<String> = instruction_words(name)
            .split_whitespace()
            .map(str::to_string)
            .collect();
        if !words.is_empty() && words.iter().all(|w| self.words.contains(&format!(" {w} "))) {
            words.len()
        } else {
            0
        }
    }

    /// Whether a goal names `name` (as an object or a place).
    fn goal_named(&self, name: &str) -> bool {
        let n = norm(name);
        self.goals.iter().any(|g| {
            g.objects.iter().any(|o| norm(o) == n)
                || g.place.as_deref().is_some_and(|p| norm(p) == n)
        })
    }

    /// How many objects of the goals were found in `room` (where they rested when picked, else
    /// where they are seen): related things tend to be kept together.
    fn goal_objects_in(&self, room: Option<&str>) -> usize {
        let Some(room) = room else {
            return 0;
        };
        let b = self.belief;
        let mut names: Vec<String> = self
            .goals
            .iter()
            .filter(|g| relation_of(g.kind).is_some() || g.kind == GoalKind::Held)
            .flat_map(|g| g.objects.iter().map(|o| norm(o)))
            .collect();
        names.sort();
        names.dedup();
        names
            .iter()
            .filter_map(|o| match b.picked_from.get(o) {
                Some(support) => b.get(&support.place),
                None => b.objects.get(o).filter(|_| !b.holds(o)),
            })
            .filter(|k| k.room.as_deref().is_some_and(|r| norm(r) == norm(room)))
            .count()
    }

    /// The next exploration subtask when looking for `looking` (for the analysis), or `None`
    /// when there is nothing left to explore. With a full hand containers are not opened; a
    /// container or room whose opening or going to failed once is not explored again.
    ///
    /// For an object, in order: a container just opened (and named by a goal or the
    /// instruction) whose inside did not show is looked at again; closed containers a goal
    /// names; closed containers the instruction names (most words first); rooms not entered yet
    /// that the instruction names; closed containers in rooms where objects of the goals were
    /// found (most such objects first); other rooms not entered yet; other containers; rooms
    /// only passed through. Containers of one kind go nearest first.
    ///
    /// For furniture: rooms not entered yet (those the instruction names first), rooms only
    /// passed through, and only then containers.
    fn explore(
        &self,
        looking: &str,
        purpose: Purpose,
        hand_full: bool,
        goal: Option<&Goal>,
    ) -> Option<Decision> {
        let b = self.belief;
        let mut containers: Vec<&Known> = b
            .objects
            .values()
            .filter(|k| k.state.is_some() || (k.support.is_none() && b.is_container(&k.name)))
            .filter(|k| !b.looked_into.contains(&norm(&k.name)) && !b.holds(&k.name))
            .filter(|k| !b.is_unavailable(&k.name))
            .filter(|k| {
                let closed = k.state == Some(OpenState::Closed);
                let open = Subtask::new(Action::Open, k.name.clone());
                let go = Subtask::new(Action::GoTo, k.name.clone());
                !(closed && (hand_full || b.banned(&open) || b.failures(&open) > 0))
                    && (b.is_at(&k.name) || (!b.banned(&go) && b.failures(&go) == 0))
            })
            .collect();
        containers.sort_by(|a, c| {
            a.distance
                .is_none()
                .cmp(&c.distance.is_none())
                .then(a.any_distance().total_cmp(&c.any_distance()))
                .then(a.first_seen.cmp(&c.first_seen))
        });
        let container_step = |k: &Known, why: &str| {
            let name = k.name.clone();
            if k.state == Some(OpenState::Closed) && b.is_at(&name) {
                Decision::new(
                    Subtask::new(Action::Open, name.clone()),
                    format!("I have not found {looking}; I open the {name} to look inside{why}."),
                )
            } else {
                Decision::new(
                    Subtask::new(Action::GoTo, name.clone()),
                    format!(
                        "I have not found {looking}; it may be inside the {name}{why}, so I go there."
                    ),
                )
            }
        };
        let room_step = |r: &String, why: &str| {
            Decision::new(
                Subtask::new(Action::GoTo, r.clone()),
                format!("I have not found {looking}; I go to the {r}{why} to look around."),
            )
        };
        // Where this goal puts things is no place to look for them.
        let own_place = goal.and_then(|g| g.place.as_deref()).map(norm);
        let goal_named =
            |k: &Known| self.goal_named(&k.name) && own_place.as_deref() != Some(&norm(&k.name));
        let prioritized = |k: &Known| goal_named(k) || self.mentioned(&k.name) > 0;
        let rooms: Vec<&String> = b
            .rooms
            .iter()
            .filter(|r| !b.visited.contains(&norm(r)))
            .filter(|r| {
                let go = Subtask::new(Action::GoTo, r.to_string());
                !b.banned(&go) && b.failures(&go) == 0
            })
            .collect();
        let new_rooms: Vec<&String> = rooms
            .iter()
            .copied()
            .filter(|r| !b.stood_in.contains(&norm(r)))
            .collect();
        let mut old_rooms: Vec<&String> = rooms
            .iter()
            .copied()
            .filter(|r| b.stood_in.contains(&norm(r)))
            .collect();
        old_rooms.sort_by_key(|r| std::cmp::Reverse(self.mentioned(r)));
        let mentioned_room = new_rooms.iter().find(|r| self.mentioned(r) > 0);

        if purpose == Purpose::Furniture {
            if let Some(r) = mentioned_room {
                return Some(room_step(r, ", which the instruction names,"));
            }
            if let Some(r) = new_rooms.first().or(old_rooms.first()) {
                return Some(room_step(r, ""));
            }
            return containers.first().map(|k| container_step(k, ""));
        }

        if let Some(k) = containers
            .iter()
            .find(|k| k.state == Some(OpenState::Open) && b.is_at(&k.name) && prioritized(k))
        {
            return Some(Decision::new(
                Subtask::new(Action::GoTo, k.name.clone()),
                format!(
                    "I have not found {looking}; I cannot see inside the open {} from here, so I go to it again.",
                    k.name
                ),
            ));
        }
        let closed: Vec<&Known> = containers
            .iter()
            .copied()
            .filter(|k| k.state == Some(OpenState::Closed))
            .collect();
        if let Some(k) = closed.iter().find(|k| goal_named(k)) {
            return Some(container_step(k, ", which the task names"));
        }
        if let Some(k) = containers
            .iter()
            .find(|k| k.state.is_none() && goal_named(k))
        {
            return Some(container_step(k, ", which the task names"));
        }
        let best = closed
            .iter()
            .map(|k| self.mentioned(&k.name))
            .max()
            .unwrap_or(0);
        if best > 0
            && let Some(k) = closed.iter().find(|k| self.mentioned(&k.name) == best)
        {
            return Some(container_step(k, ", which the instruction names"));
        }
        if let Some(r) = mentioned_room {
            return Some(room_step(r, ", which the instruction names,"));
        }
        let best = closed
            .iter()
            .map(|k| self.goal_objects_in(k.room.as_deref()))
            .max()
            .unwrap_or(0);
        if best > 0
            && let Some(k) = closed
                .iter()
                .find(|k| self.goal_objects_in(k.room.as_deref()) == best)
        {
            return Some(container_step(k, ", near other things the task needs"));
        }
        if let Some(r) = new_rooms.first() {
            return Some(room_step(r, ""));
        }
        // Containers opened here already showed their inside when opened.
        if let Some(k) = containers
            .iter()
            .find(|k| !(k.state == Some(OpenState::Open) && b.opened.contains(&norm(&k.name))))
        {
            return Some(container_step(k, ""));
        }
        if let Some(r) = old_rooms.first() {
            return Some(room_step(r, ""));
        }
        // Last, furniture not visited yet: deep baskets and basins only show their inside
        // from close by.
        let mut furniture: Vec<&Known> = b
            .objects
            .values()
            .filter(|k| k.support.is_none() && k.state.is_none() && !b.holds(&k.name))
            .filter(|k| !self.goal_object(&k.name) && !b.went_to(&k.name))
            .filter(|k| {
                let go = Subtask::new(Action::GoTo, k.name.clone());
                !b.is_unavailable(&k.name) && !b.banned(&go) && b.failures(&go) == 0
            })
            .collect();
        furniture.sort_by(|a, c| {
            a.distance
                .is_none()
                .cmp(&c.distance.is_none())
                .then(a.any_distance().total_cmp(&c.any_distance()))
                .then(a.first_seen.cmp(&c.first_seen))
        });
        furniture.first().map(|k| {
            Decision::new(
                Subtask::new(Action::GoTo, k.name.clone()),
                format!(
                    "I have not found {looking} anywhere else; I go to the {} to look at it from close by.",
                    k.name
                ),
            )
        })
    }

    /// Whether `name` is one of the objects a goal moves or holds.
    fn goal_object(&self, name: &str) -> bool {
        let n = norm(name);
        self.goals
            .iter()
            .filter(|g| relation_of(g.kind).is_some() || g.kind == GoalKind::Held)
            .any(|g| g.objects.iter().any(|o| norm(o) == n))
    }

    /// Empties the hand: a goal object on the nearest known surface, anything else back where
    /// it was picked from (else the nearest surface); never on `avoid`.
    fn free_hand(&self, avoid: Option<&str>, why: &str) -> Step {
        let b = self.belief;
        let Some(held) = b.held.clone() else {
            return Step::Stuck(format!("{why}: nothing to put down"));
        };
        let goal_object = self
            .goals
            .iter()
            .any(|g| g.objects.iter().any(|o| norm(o) == norm(&held)));
        let origin = b.picked_from.get(&norm(&held)).map(|s| norm(&s.place));
        let mut places: Vec<String> = b
            .objects
            .values()
            .filter_map(|k| k.support.as_ref().map(|s| s.place.clone()))
            .chain(origin.clone())
            .chain(self.goals.iter().filter_map(|g| g.place.clone()))
            .map(|p| norm(&p))
            .collect();
        places.sort();
        places.dedup();
        // (normalized, name, visible now, distance)
        let mut usable: Vec<(String, String, bool, f64)> = places
            .into_iter()
            .filter(|p| avoid.is_none_or(|a| norm(a) != *p) && *p != norm(&held))
            .filter(|p| !b.is_unavailable(p) && !b.is_room(p))
            .map(|p| match b.objects.get(&p) {
                Some(k) => (
                    p,
                    k.name.clone(),
                    k.state,
                    k.distance.is_some(),
                    k.any_distance(),
                ),
                None => {
                    let name = b.display(&p);
                    (p, name, None, false, f64::INFINITY)
                }
            })
            .filter(|(_, _, state, _, _)| *state != Some(OpenState::Closed))
            .map(|(p, name, _, visible, distance)| (p, name, visible, distance))
            .filter(|(_, name, _, _)| {
                !b.banned(&Subtask::put(held.clone(), name.clone()))
                    && (b.is_at(name) || !b.banned(&Subtask::new(Action::GoTo, name.clone())))
            })
            .collect();
        let rank = |p: &String, name: &String, visible: bool| -> (bool, bool, bool) {
            let back = origin.as_deref() == Some(p.as_str());
            let here = b.is_at(name);
            if goal_object {
                (!here, !visible, !back)
            } else {
                (!back, !here, !visible)
            }
        };
        usable.sort_by(|(pa, na, va, da), (pb, nb, vb, db)| {
            rank(pa, na, *va)
                .cmp(&rank(pb, nb, *vb))
                .then(da.total_cmp(db))
                .then(pa.cmp(pb))
        });
        let Some((_, name, _, _)) = usable.first() else {
            return Step::Stuck(format!("{why}: I find nowhere to put the {held}"));
        };
        let name = name.clone();
        if b.is_at(&name) {
            Step::Do(Decision::new(
                Subtask::put(held.clone(), name.clone()),
                format!("{why}. My hand must be free, so I put the {held} on the {name} here."),
            ))
        } else {
            Step::Do(Decision::new(
                Subtask::new(Action::GoTo, name.clone()),
                format!("{why}. My hand must be free; I take the {held} to the {name}."),
            ))
        }
    }
}
