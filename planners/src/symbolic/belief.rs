//! The symbolic planner's world model: what it has seen, where things rest, which containers are
//! open, what it holds, where it stands and how each subtask has fared so far.
//!
//! The belief is built only from what a non-privileged planner receives: the observations, the
//! inventory, the execution history and the feedback sentences. Objects keep the state and
//! support they had when last seen; the planner's own successful subtasks update the belief
//! before the next observation confirms (or corrects) them.

use super::feedback::Feedback;
use homie_plugin_api::{
    Action, Goal, GoalKind, HistoryEntry, Observation, OpenState, Relation, Subtask, Support,
};
use std::collections::{BTreeMap, BTreeSet};

/// How near (m) an object seen on or in the furniture the robot went to must be to be picked
/// without going to the object itself.
pub const NEAR_SUPPORT: f64 = 1.3;

/// Within this distance (m) an object is taken to be in the room the robot stands in.
pub const SAME_ROOM: f64 = 3.0;

/// The canonical form of a name for comparisons: trimmed, lower-case, spaces and `-` as `_`.
pub fn norm(name: &str) -> String {
    name.trim()
        .chars()
        .map(|c| match c {
            ' ' | '-' => '_',
            c => c.to_ascii_lowercase(),
        })
        .collect()
}

/// What the planner knows about one object (furniture included) it has seen.
#[derive(Debug, Clone, PartialEq)]
pub struct Known {
    /// The scene name, as the observation wrote it.
    pub name: String,
    /// Its category.
    pub category: String,
    /// Open or closed, for openable objects (as last seen).
    pub state: Option<OpenState>,
    /// What it rests on or in (as last seen, or as the planner's own Put left it).
    pub support: Option<Support>,
    /// Its distance in the current observation; `None` when it is not visible now.
    pub distance: Option<f64>,
    /// Its distance when last seen.
    pub last_distance: f64,
    /// The room the robot stood in when it saw it nearest, if within [`SAME_ROOM`] (its likely
    /// room: in an open plan the robot sees into other rooms, but rarely from close by).
    pub room: Option<String>,
    /// The smallest distance it was seen at.
    pub nearest: f64,
    /// When it was first seen (0, 1, …), to break ties deterministically.
    pub first_seen: usize,
}

impl Known {
    fn unseen(name: &str, first_seen: usize) -> Known {
        Known {
            name: name.trim().to_string(),
            category: norm(name),
            state: None,
            support: None,
            distance: None,
            last_distance: f64::INFINITY,
            room: None,
            nearest: f64::INFINITY,
            first_seen,
        }
    }

    /// Its distance now, or when last seen.
    pub fn any_distance(&self) -> f64 {
        self.distance.unwrap_or(self.last_distance)
    }
}

/// A subtask's identity for the retry counters: the action and its normalized arguments.
pub type Key = (Action, String, String);

/// The counter key of `subtask`.
pub fn key(subtask: &Subtask) -> Key {
    (
        subtask.action,
        subtask.target.as_deref().map(norm).unwrap_or_default(),
        subtask.place.as_deref().map(norm).unwrap_or_default(),
    )
}

/// Everything the planner believes about the current trial.
#[derive(Debug, Clone, Default)]
pub struct Belief {
    /// The home's rooms, as given at the start of the trial.
    pub rooms: Vec<String>,
    /// Every object seen so far, by normalized name.
    pub objects: BTreeMap<String, Known>,
    /// The room the robot stands in now.
    pub room: Option<String>,
    /// Rooms (normalized) the robot has stood in.
    pub stood_in: BTreeSet<String>,
    /// Rooms (normalized) the robot went to with a successful `Go to`.
    pub visited: BTreeSet<String>,
    /// Openable objects (normalized) the robot has looked into: it stood at them while open and
    /// saw something inside, or went to them again after they were open.
    pub looked_into: BTreeSet<String>,
    /// Openable objects (normalized) the robot went to while they were open.
    pub revisited: BTreeSet<String>,
    /// Openable objects (normalized) the robot opened, latest last.
    pub opened: Vec<String>,
    /// Whether the last subtask was a `Go to` that the skill could not complete.
    pub stuck: bool,
    /// The held object, as the inventory names it.
    pub held: Option<String>,
    /// Where each picked object (normalized) rested before it was picked.
    pub picked_from: BTreeMap<String, Support>,
    /// The target (normalized) of the last successful `Go to`, while the robot is still there.
    pub at: Option<String>,
    /// Names (normalized) that turned out not to exist or not to be usable.
    pub unavailable: BTreeSet<String>,
    /// Subtasks never to be tried again (the host said the target cannot do it).
    pub forbidden: BTreeSet<Key>,
    /// Failed executions per subtask.
    pub fails: BTreeMap<Key, u32>,
    /// Successful executions per subtask.
    pub successes: BTreeMap<Key, u32>,
    /// How a Put on each goal place (normalized) rests the object, from the goals.
    pub put_relations: BTreeMap<String, Relation>,
    /// How many subtasks each key may succeed before it counts as a loop.
    pub success_limit: u32,
    /// History entries already taken into account.
    pub processed: usize,
    /// The feedback on the last round, parsed.
    pub last_feedback: Option<Feedback>,
}

impl Belief {
    /// A fresh belief for a trial in a home with `rooms` and the task's `goals`.
    pub fn new(rooms: &[String], goals: &[Goal]) -> Belief {
        let put_relations = goals
            .iter()
            .filter_map(|g| {
                let relation = match g.kind {
                    GoalKind::On => Relation::On,
                    GoalKind::In => Relation::In,
                    _ => return None,
                };
                Some((norm(g.place.as_deref()?), relation))
            })
            .collect();
        Belief {
            rooms: rooms.to_vec(),
            put_relations,
            success_limit: 2 + goals.len() as u32,
            ..Belief::default()
        }
    }

    /// What is known of `name`, if it has been seen.
    pub fn get(&self, name: &str) -> Option<&Known> {
        self.objects.get(&norm(name))
    }

    /// The name to write for `name`: the scene name as seen, else `name` itself.
    pub fn display(&self, name: &str) -> String {
        self.get(name)
            .map_or_else(|| name.trim().to_string(), |k| k.name.clone())
    }

    /// Whether `name` is one of the home's rooms.
    pub fn is_room(&self, name: &str) -> bool {
        let n = norm(name);
        self.rooms.iter().any(|r| norm(r) == n)
    }

    /// Whether the robot holds `name`.
    pub fn holds(&self, name: &str) -> bool {
        self.held.as_deref().is_some_and(|h| norm(h) == norm(name))
    }

    /// Whether the robot stands at `name` (its last successful `Go to`).
    pub fn is_at(&self, name: &str) -> bool {
        self.at.as_deref() == Some(norm(name).as_str())
    }

    /// Whether `name` is known to be unavailable.
    pub fn is_unavailable(&self, name: &str) -> bool {
        self.unavailable.contains(&norm(name))
    }

    /// The closed openable container `name` rests in, if any.
    pub fn closed_container(&self, name: &str) -> Option<&Known> {
        let support = self.get(name)?.support.as_ref()?;
        if support.relation != Relation::In {
            return None;
        }
        self.get(&support.place)
            .filter(|c| c.state == Some(OpenState::Closed))
    }

    /// The openable container (door or drawer furniture) `name` rests in, if any.
    pub fn openable_container(&self, name: &str) -> Option<&Known> {
        let support = self.get(name)?.support.as_ref()?;
        if support.relation != Relation::In {
            return None;
        }
        self.get(&support.place).filter(|c| c.state.is_some())
    }

    /// Whether the robot is near enough to `name` to pick it: it went to it, or it went to the
    /// openable container `name` is in and sees `name` within [`NEAR_SUPPORT`] (as EMMOE's
    /// keypaths pick things out of a fridge or a drawer right after opening it).
    pub fn near(&self, name: &str) -> bool {
        if self.is_at(name) {
            return true;
        }
        self.openable_container(name)
            .is_some_and(|c| self.is_at(&c.name))
            && self
                .get(name)
                .and_then(|k| k.distance)
                .is_some_and(|d| d <= NEAR_SUPPORT)
    }

    /// How often `subtask` failed.
    pub fn failures(&self, subtask: &Subtask) -> u32 {
        self.fails.get(&key(subtask)).copied().unwrap_or(0)
    }

    /// Whether `subtask` is not to be tried again: the host ruled it out, it failed too often
    /// (twice for Go to and Put, three times for the others, which are re-approached before
    /// the third try), or it succeeded so often that trying it again would be a loop.
    pub fn banned(&self, subtask: &Subtask) -> bool {
        let k = key(subtask);
        if self.forbidden.contains(&k) {
            return true;
        }
        let fail_limit = match subtask.action {
            Action::GoTo | Action::Put => 2,
            _ => 3,
        };
        let success_limit = match subtask.action {
            Action::GoTo => 2 * self.success_limit,
            _ => self.success_limit,
        };
        self.fails.get(&k).copied().unwrap_or(0) >= fail_limit
            || self.successes.get(&k).copied().unwrap_or(0) >= success_limit
    }

    fn entry(&mut self, name: &str) -> &mut Known {
        let n = norm(name);
        let first_seen = self.objects.len();
        self.objects
            .entry(n)
            .or_insert_with(|| Known::unseen(name, first_seen))
    }

    /// Takes the history entries not yet seen into account; `feedback` (the host's sentence on
    /// the last round) applies to the last entry.
    pub fn record(&mut self, history: &[HistoryEntry], feedback: Option<&str>) {
        let start = self.processed.min(history.len());
        let last = history.len().saturating_sub(1);
        for (index, entry) in history.iter().enumerate().skip(start) {
            let said = if index == last { feedback } else { None };
            self.record_one(entry, said);
        }
        self.processed = history.len();
    }

    fn record_one(&mut self, entry: &HistoryEntry, feedback: Option<&str>) {
        let parsed = entry
            .subtask
            .clone()
            .or_else(|| Subtask::parse_bracket(&format!("[{}]", entry.text)).ok());
        self.last_feedback = feedback.map(Feedback::parse);
        let Some(subtask) = parsed else {
            return;
        };
        let k = key(&subtask);
        let target = subtask.target.clone().unwrap_or_default();
        self.stuck = !entry.success
            && subtask.action == Action::GoTo
            && matches!(
                self.last_feedback,
                Some(Feedback::TimeOut | Feedback::TooDifficult)
            );
        if entry.success {
            *self.successes.entry(k).or_insert(0) += 1;
            self.succeeded(&subtask, &target);
            return;
        }
        let fails = {
            let count = self.fails.entry(k.clone()).or_insert(0);
            *count += 1;
            *count
        };
        let Some(feedback) = self.last_feedback.clone() else {
            if subtask.action == Action::GoTo {
                self.at = None;
            }
            return;
        };
        match feedback {
            Feedback::HandFull
            | Feedback::HandEmpty
            | Feedback::NotInActionList
            | Feedback::Other => {}
            Feedback::Closed(container) => {
                let c = norm(&container);
                self.looked_into.remove(&c);
                self.entry(&container).state = Some(OpenState::Closed);
                if subtask.action == Action::Pick && norm(&target) != c {
                    self.entry(&target).support = Some(Support {
                        relation: Relation::In,
                        place: container.trim().to_string(),
                    });
                }
            }
            Feedback::CannotAct => {
                self.forbidden.insert(k);
                if subtask.action == Action::Pick {
                    self.unavailable.insert(norm(&target));
                }
            }
            Feedback::DoesNotExist(name) => {
                self.forbidden.insert(k);
                self.unavailable.insert(norm(&name));
            }
            Feedback::FarAway | Feedback::TooClose => self.at = None,
            Feedback::TimeOut | Feedback::TooDifficult => {
                // Go to left the robot somewhere on the way; a manipulation that failed twice
                // is re-approached before its last try.
                if subtask.action == Action::GoTo || fails >= 2 {
                    self.at = None;
                }
            }
            Feedback::ObjectMissing => {
                self.objects.remove(&norm(&target));
                self.held = None;
            }
        }
    }

    fn succeeded(&mut self, subtask: &Subtask, target: &str) {
        let t = norm(target);
        match subtask.action {
            Action::GoTo => {
                if self.is_room(target) {
                    self.visited.insert(t.clone());
                }
                if self
                    .get(target)
                    .is_some_and(|k| k.state == Some(OpenState::Open))
                {
                    self.revisited.insert(t.clone());
                }
                self.at = Some(t);
            }
            Action::Open => {
                self.entry(target).state = Some(OpenState::Open);
                self.opened.retain(|o| *o != t);
                self.opened.push(t);
            }
            Action::Close => {
                self.entry(target).state = Some(OpenState::Closed);
                self.opened.retain(|o| *o != t);
            }
            Action::Pick => {
                let object = self.entry(target);
                let support = object.support.take();
                object.distance = None;
                if let Some(support) = support {
                    self.picked_from.insert(t, support);
                }
                self.held = Some(target.trim().to_string());
            }
            Action::Put => {
                let place = subtask.place.clone().unwrap_or_default();
                let relation = self.put_relations.get(&norm(&place)).copied().unwrap_or(
                    if self.get(&place).is_some_and(|p| p.state.is_some()) {
                        Relation::In
                    } else {
                        Relation::On
                    },
                );
                self.entry(target).support = Some(Support {
                    relation,
                    place: self.display(&place),
                });
                self.held = None;
            }
            Action::End => {}
        }
    }

    /// Takes the current observation and inventory into account: every visible object's state,
    /// support and distance, the room, and the held object.
    pub fn observe(&mut self, observation: &Observation, inventory: &[String]) {
        self.room = observation.room.clone();
        if let Some(room) = &observation.room {
            self.stood_in.insert(norm(room));
        }
        for known in self.objects.values_mut() {
            known.distance = None;
        }
        for view in &observation.views {
            for seen in &view.objects {
                let room = observation.room.clone();
                let known = self.entry(&seen.name);
                known.name = seen.name.clone();
                known.category = seen.category.clone();
                known.state = seen.state;
                known.support = seen.support.clone();
                known.distance = Some(seen.distance);
                known.last_distance = seen.distance;
                if seen.distance < known.nearest && seen.distance <= SAME_ROOM {
                    known.nearest = seen.distance;
                    known.room = room;
                }
            }
        }
        // What the robot went to is in the room it stands in.
        if let Some(at) = self.at.clone()
            && let Some(known) = self.objects.get_mut(&at)
        {
            known.nearest = 0.0;
            known.room = observation.room.clone();
        }
        self.held = inventory.first().map(|h| h.trim().to_string());
        if let Some(held) = self.held.clone() {
            let known = self.entry(&held);
            known.support = None;
            known.distance = None;
        }
        // Standing at an open container is looking into it, when something inside shows (the
        // view into a container can be blocked from where it was opened) or on a second visit.
        if let Some(at) = self.at.clone()
            && self
                .objects
                .get(&at)
                .is_some_and(|k| k.state == Some(OpenState::Open) && k.distance.is_some())
        {
            let inside = self.objects.values().any(|k| {
                k.distance.is_some()
                    && k.support
                        .as_ref()
                        .is_some_and(|s| s.relation == Relation::In && norm(&s.place) == at)
            });
            if inside || self.revisited.contains(&at) {
                self.looked_into.insert(at);
            }
        }
        // Standing at furniture that does not open is looking at (and into) it.
        if let Some(at) = self.at.clone()
            && self
                .objects
                .get(&at)
                .is_some_and(|k| k.state.is_none() && k.distance.is_some())
        {
            self.looked_into.insert(at);
        }
    }

    /// Whether `name` is known to hold things inside: something was seen in it, or a goal puts
    /// something in it.
    pub fn is_container(&self, name: &str) -> bool {
        let n = norm(name);
        self.put_relations.get(&n) == Some(&Relation::In)
            || self.objects.values().any(|k| {
                k.support
                    .as_ref()
                    .is_some_and(|s| s.relation == Relation::In && norm(&s.place) == n)
            })
            || self
                .picked_from
                .values()
                .any(|s| s.relation == Relation::In && norm(&s.place) == n)
    }

    /// Whether the robot ever went to `name` successfully.
    pub fn went_to(&self, name: &str) -> bool {
        self.successes
            .contains_key(&(Action::GoTo, norm(name), String::new()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use homie_plugin_api::{SeenObject, View, ViewDirection};

    pub(crate) fn seen(
        name: &str,
        state: Option<OpenState>,
        support: Option<(Relation, &str)>,
        distance: f64,
    ) -> SeenObject {
        SeenObject {
            name: name.to_string(),
            category: name.to_string(),
            state,
            support: support.map(|(relation, place)| Support {
                relation,
                place: place.to_string(),
            }),
            distance,
        }
    }

    fn observation(room: &str, objects: Vec<SeenObject>) -> Observation {
        Observation {
            room: Some(room.to_string()),
            views: vec![View {
                direction: ViewDirection::Front,
                objects,
            }],
            inventory: vec![],
        }
    }

    fn entry(round: u32, text: &str, success: bool) -> HistoryEntry {
        HistoryEntry {
            round,
            text: text.to_string(),
            subtask: Subtask::parse_bracket(&format!("[{text}]")).ok(),
            success,
        }
    }

    fn belief() -> Belief {
        Belief::new(&["kitchen".to_string(), "living room".to_string()], &[])
    }

    #[test]
    fn names_normalize() {
        assert_eq!(norm(" Living Room "), "living_room");
        assert_eq!(norm("top-drawer"), "top_drawer");
    }

    #[test]
    fn observations_update_what_is_seen_and_keep_what_is_not() {
        let mut b = belief();
        b.observe(
            &observation(
                "kitchen",
                vec![
                    seen("fridge", Some(OpenState::Closed), None, 2.5),
                    seen("apple", None, Some((Relation::On, "counter")), 1.0),
                ],
            ),
            &[],
        );
        assert!(b.stood_in.contains("kitchen"));
        assert_eq!(
            b.get("fridge").and_then(|k| k.state),
            Some(OpenState::Closed)
        );
        assert_eq!(b.get("Apple").and_then(|k| k.distance), Some(1.0));
        // Out of sight: remembered, but not visible now.
        b.observe(&observation("living room", vec![]), &[]);
        let apple = b.get("apple").expect("remembered");
        assert_eq!(apple.distance, None);
        assert_eq!(apple.last_distance, 1.0);
        assert_eq!(
            apple.support.as_ref().map(|s| s.place.as_str()),
            Some("counter")
        );
        assert_eq!(b.room.as_deref(), Some("living room"));
        // Held objects rest nowhere.
        b.observe(&observation("kitchen", vec![]), &["apple".to_string()]);
        assert!(b.holds("apple"));
        assert_eq!(b.get("apple").and_then(|k| k.support.clone()), None);
    }

    #[test]
    fn own_successes_update_the_belief() {
        let mut b = Belief::new(
            &["kitchen".to_string()],
            &[Goal {
                kind: GoalKind::In,
                objects: vec!["apple".into()],
                place: Some("sink".into()),
            }],
        );
        b.observe(
            &observation(
                "kitchen",
                vec![
                    seen("apple", None, Some((Relation::On, "counter")), 1.0),
                    seen("fridge", Some(OpenState::Closed), None, 2.0),
                ],
            ),
            &[],
        );
        let mut history = vec![entry(1, "Go to, kitchen", true)];
        b.record(&history, None);
        assert!(b.visited.contains("kitchen"));
        assert!(b.is_at("kitchen"));
        history.push(entry(2, "Go to, apple", true));
        history.push(entry(3, "Pick, apple", true));
        b.record(&history, None);
        assert!(b.holds("apple"));
        assert_eq!(
            b.picked_from.get("apple").map(|s| s.place.as_str()),
            Some("counter")
        );
        history.push(entry(4, "Put, apple, sink", true));
        history.push(entry(5, "Open, fridge", true));
        b.record(&history, None);
        assert_eq!(b.held, None);
        assert_eq!(
            b.get("apple").and_then(|k| k.support.clone()),
            Some(Support {
                relation: Relation::In,
                place: "sink".into()
            })
        );
        assert_eq!(b.get("fridge").and_then(|k| k.state), Some(OpenState::Open));
        // Recording the same history again changes nothing.
        let before = b.successes.clone();
        b.record(&history, None);
        assert_eq!(b.successes, before);
    }

    #[test]
    fn feedback_updates_the_belief() {
        let mut b = belief();
        b.observe(
            &observation(
                "kitchen",
                vec![seen("drawer", Some(OpenState::Open), None, 1.0)],
            ),
            &[],
        );
        let mut history = vec![entry(1, "Go to, drawer", true)];
        b.record(&history, None);
        assert!(b.is_at("drawer"));
        history.push(entry(2, "Pick, spoon", false));
        b.record(
            &history,
            Some("Unable to pick, the drawer is closed, you should open it first"),
        );
        assert_eq!(
            b.get("drawer").and_then(|k| k.state),
            Some(OpenState::Closed)
        );
        assert_eq!(
            b.closed_container("spoon").map(|k| k.name.as_str()),
            Some("drawer")
        );
        history.push(entry(3, "Open, drawer", false));
        b.record(&history, Some("Unable to open, the target is far away"));
        assert_eq!(b.at, None);
        history.push(entry(4, "Pick, unicorn", false));
        b.record(
            &history,
            Some("unicorn does not exist! Please choose another object"),
        );
        assert!(b.is_unavailable("unicorn"));
        assert!(b.banned(&Subtask::new(Action::Pick, "unicorn")));
        history.push(entry(5, "Open, sofa", false));
        b.record(
            &history,
            Some("Can not open sofa! Please choose another object"),
        );
        assert!(b.banned(&Subtask::new(Action::Open, "sofa")));
        history.push(entry(6, "Put, spoon, sink", false));
        b.record(&history, Some("Unable to put, and the object is missing"));
        assert!(b.get("spoon").is_none(), "the spoon must be found again");
    }

    #[test]
    fn retries_are_bounded() {
        let mut b = belief();
        let pick = Subtask::new(Action::Pick, "apple");
        let mut history = vec![entry(1, "Go to, apple", true)];
        b.record(&history, None);
        history.push(entry(2, "Pick, apple", false));
        b.record(&history, Some("Unable to pick, time out"));
        assert!(b.is_at("apple"), "a first failure is retried as is");
        assert!(!b.banned(&pick));
        history.push(entry(3, "Pick, apple", false));
        b.record(
            &history,
            Some("Unable to pick, the subtask is too difficult to perform"),
        );
        assert_eq!(b.at, None, "a second failure is re-approached");
        assert!(!b.banned(&pick));
        history.push(entry(4, "Pick, apple", false));
        b.record(&history, Some("Unable to pick, time out"));
        assert!(b.banned(&pick));
        let go = Subtask::new(Action::GoTo, "sofa");
        for round in 5..7 {
            history.push(entry(round, "Go to, sofa", false));
            b.record(&history, Some("Unable to go to, time out"));
        }
        assert!(b.banned(&go));
        // Successes are bounded too.
        let open = Subtask::new(Action::Open, "fridge");
        for round in 7..7 + b.success_limit {
            assert!(!b.banned(&open));
            history.push(entry(round, "Open, fridge", true));
            b.record(&history, None);
        }
        assert!(b.banned(&open));
    }

    #[test]
    fn an_opened_container_counts_as_looked_into_once_something_inside_shows_or_on_a_revisit() {
        let mut b = belief();
        let open_drawer = |inside: bool| {
            let mut objects = vec![seen("drawer", Some(OpenState::Open), None, 0.8)];
            if inside {
                objects.push(seen("spoon", None, Some((Relation::In, "drawer")), 0.9));
            }
            observation("kitchen", objects)
        };
        b.observe(
            &observation(
                "kitchen",
                vec![seen("drawer", Some(OpenState::Closed), None, 2.0)],
            ),
            &[],
        );
        let mut history = vec![
            entry(1, "Go to, drawer", true),
            entry(2, "Open, drawer", true),
        ];
        b.record(&history, None);
        b.observe(&open_drawer(false), &[]);
        assert!(!b.looked_into.contains("drawer"), "nothing inside showed");
        history.push(entry(3, "Go to, drawer", true));
        b.record(&history, None);
        b.observe(&open_drawer(false), &[]);
        assert!(b.looked_into.contains("drawer"), "looked twice");

        let mut b = belief();
        b.record(&history[..2], None);
        b.observe(&open_drawer(true), &[]);
        assert!(b.looked_into.contains("drawer"));
    }

    #[test]
    fn near_means_at_the_object_or_close_to_it_at_its_support() {
        let mut b = belief();
        b.observe(
            &observation(
                "kitchen",
                vec![
                    seen("fridge", Some(OpenState::Open), None, 0.9),
                    seen("milk", None, Some((Relation::In, "fridge")), 1.0),
                    seen("juice", None, Some((Relation::In, "fridge")), 1.6),
                ],
            ),
            &[],
        );
        assert!(!b.near("milk"));
        b.record(&[entry(1, "Go to, fridge", true)], None);
        b.observe(
            &observation(
                "kitchen",
                vec![
                    seen("fridge", Some(OpenState::Open), None, 0.9),
                    seen("milk", None, Some((Relation::In, "fridge")), 1.0),
                    seen("juice", None, Some((Relation::In, "fridge")), 1.6),
                ],
            ),
            &[],
        );
        assert!(b.near("fridge"));
        assert!(b.near("milk"));
        assert!(!b.near("juice"));
        assert!(
            b.looked_into.contains("fridge"),
            "stood at it and saw inside"
        );
    }
}
