//! Fetching: the next subtask toward holding one of a goal's objects (the one at hand first,
//! then visible, in this room, nearest), through its closed container, and where to go to reach
//! it.

use super::explore::Purpose;
use super::{Context, Decision, Step, describe};
use crate::symbolic::belief::{Known, norm};
use homie_plugin_api::{Action, Goal, Subtask};

impl Context<'_> {
    /// With an empty hand, the next subtask toward holding one of `objects` (for goal `i`);
    /// when none has been seen, exploration if `search`.
    pub(super) fn fetch(
        &self,
        i: usize,
        goal: &Goal,
        objects: &[String],
        place: Option<&str>,
        search: bool,
    ) -> Step {
        let what = describe(goal);
        let (unseen, usable) = self.candidates(i, objects, place);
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
        self.take(&what, &object.name)
    }

    /// The objects of `objects` not seen yet, and the seen ones that can be fetched for goal
    /// `i` (to `place`), best first: the one the robot is at, then visible ones, then those in
    /// this room, nearest first.
    fn candidates(
        &self,
        i: usize,
        objects: &[String],
        place: Option<&str>,
    ) -> (Vec<String>, Vec<(usize, &Known)>) {
        let b = self.belief;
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
        (unseen, usable)
    }

    /// The next subtask toward holding the seen object `name` (for `what`): opening its closed
    /// container, picking it, or going where it can be picked.
    fn take(&self, what: &str, name: &str) -> Step {
        let b = self.belief;
        let name = name.to_string();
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
}
