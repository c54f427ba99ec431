//! On / in goals: bringing one of the objects to the place, and emptying the hand when the
//! goal at hand needs it free.

use super::explore::Purpose;
use super::{Context, Decision, Step, describe};
use crate::symbolic::belief::norm;
use homie_plugin_api::{Action, Goal, GoalKind, OpenState, Subtask};

/// The place of an on / in goal as the belief knows it.
struct Place {
    /// Its name as observed.
    name: String,
    /// Going there.
    go: Subtask,
    /// Whether it has been seen.
    known: bool,
    /// Whether it is a container that is closed (for an `in` goal).
    closed: bool,
}

impl Context<'_> {
    /// On / in: bring one of the objects to the place.
    pub(super) fn deliver(&self, i: usize, goal: &Goal) -> Step {
        let b = self.belief;
        let what = describe(goal);
        let place = match self.goal_place(goal, &what) {
            Ok(place) => place,
            Err(stuck) => return stuck,
        };
        // The object is in hand: take it to the place.
        if let Some(held) = b.held.clone()
            && goal.objects.iter().any(|o| norm(o) == norm(&held))
            && !self.locked(i, &held)
            && !b.banned(&Subtask::put(held.clone(), place.name.clone()))
        {
            return self.carry(goal, &what, &held, place);
        }
        let Place {
            name: place,
            go: go_place,
            known: known_place,
            closed: closed_place,
        } = place;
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

    /// The place of on / in goal `goal` (`what` in words) as the belief knows it, or why it
    /// cannot be used.
    fn goal_place(&self, goal: &Goal, what: &str) -> Result<Place, Step> {
        let b = self.belief;
        let Some(place_name) = goal.place.as_deref() else {
            return Err(Step::Stuck(format!("{what} names no place")));
        };
        if b.is_unavailable(place_name) {
            return Err(Step::Stuck(format!("{place_name} does not exist")));
        }
        let place = b.display(place_name);
        let go_place = Subtask::new(Action::GoTo, place.clone());
        if !b.is_at(&place) && b.banned(&go_place) {
            return Err(Step::Stuck(format!("I cannot reach {place}")));
        }
        let closed_place = goal.kind == GoalKind::In
            && b.get(&place)
                .is_some_and(|k| k.state == Some(OpenState::Closed));
        let known_place = b.get(&place).is_some();
        Ok(Place {
            name: place,
            go: go_place,
            known: known_place,
            closed: closed_place,
        })
    }

    /// With the object `held` in hand: take it to the place (looking for it first, freeing the
    /// hand to open it when it is closed).
    fn carry(&self, goal: &Goal, what: &str, held: &str, place: Place) -> Step {
        let b = self.belief;
        let Place {
            name: place,
            go: go_place,
            known: known_place,
            closed: closed_place,
        } = place;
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
        Step::Do(Decision::new(
            Subtask::put(held, place.clone()),
            format!("{what}: I hold the {held} and stand at the {place}, so I put it there."),
        ))
    }

    /// Empties the hand: a goal object on the nearest known surface, anything else back where
    /// it was picked from (else the nearest surface); never on `avoid`.
    pub(super) fn free_hand(&self, avoid: Option<&str>, why: &str) -> Step {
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
