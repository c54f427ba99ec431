//! Exploration: where to look for what has not been seen yet, furniture in rooms, objects in
//! the containers and rooms the goals or the instruction name first.

use super::{Context, Decision, instruction_words, relation_of};
use crate::symbolic::belief::{Belief, Known, norm};
use homie_plugin_api::{Action, Goal, GoalKind, OpenState, Subtask};

/// What an exploration looks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    /// A small object, which may be inside a container.
    Object,
    /// Furniture (a place or something to open or close), which stands in some room.
    Furniture,
}

/// The rooms left to explore.
struct Rooms<'b> {
    /// Rooms not entered yet, in the given order.
    new: Vec<&'b String>,
    /// Rooms only passed through, those the instruction names most first.
    old: Vec<&'b String>,
    /// The first new room the instruction names.
    mentioned: Option<&'b String>,
}

/// Words the exploration subtasks for what is looked for.
struct Look<'a> {
    belief: &'a Belief,
    /// What is looked for, for the analysis.
    looking: &'a str,
}

impl Look<'_> {
    /// Looking inside container `k` (`why` it, for the analysis): opening it when the robot is
    /// at it and it is closed, else going to it.
    fn container(&self, k: &Known, why: &str) -> Decision {
        let (b, looking) = (self.belief, self.looking);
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
    }

    /// Looking around room `r` (`why` it, for the analysis).
    fn room(&self, r: &str, why: &str) -> Decision {
        let looking = self.looking;
        Decision::new(
            Subtask::new(Action::GoTo, r.to_string()),
            format!("I have not found {looking}; I go to the {r}{why} to look around."),
        )
    }
}

impl Context<'_> {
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
    pub(super) fn explore(
        &self,
        looking: &str,
        purpose: Purpose,
        hand_full: bool,
        goal: Option<&Goal>,
    ) -> Option<Decision> {
        let containers = self.containers_to_search(hand_full);
        let rooms = self.rooms_to_see();
        let look = Look {
            belief: self.belief,
            looking,
        };
        if purpose == Purpose::Furniture {
            if let Some(r) = rooms.mentioned {
                return Some(look.room(r, ", which the instruction names,"));
            }
            if let Some(r) = rooms.new.first().or(rooms.old.first()) {
                return Some(look.room(r, ""));
            }
            return containers.first().map(|k| look.container(k, ""));
        }
        self.explore_for_object(&look, &containers, &rooms, goal)
    }

    /// The containers exploration may look into, nearest first: not looked into yet, not
    /// held, available, and (unless the robot is at them) not failed to go to; closed ones only
    /// with a free hand and when opening them has not failed.
    fn containers_to_search(&self, hand_full: bool) -> Vec<&Known> {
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
        containers
    }

    /// The rooms exploration may go to: those not visited whose going to has not failed.
    fn rooms_to_see(&self) -> Rooms<'_> {
        let b = self.belief;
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
        let mentioned_room = new_rooms.iter().copied().find(|r| self.mentioned(r) > 0);
        Rooms {
            new: new_rooms,
            old: old_rooms,
            mentioned: mentioned_room,
        }
    }

    /// Whether a goal names container `k`, other than the place goal `goal` puts things in
    /// (where this goal puts things is no place to look for them).
    fn goal_names(&self, k: &Known, goal: Option<&Goal>) -> bool {
        let own_place = goal.and_then(|g| g.place.as_deref()).map(norm);
        self.goal_named(&k.name) && own_place.as_deref() != Some(&norm(&k.name))
    }

    /// The exploration step for an object, in the order [`Context::explore`] describes.
    fn explore_for_object(
        &self,
        look: &Look,
        containers: &[&Known],
        rooms: &Rooms,
        goal: Option<&Goal>,
    ) -> Option<Decision> {
        let b = self.belief;
        let looking = look.looking;
        let goal_named = |k: &Known| self.goal_names(k, goal);
        let prioritized = |k: &Known| goal_named(k) || self.mentioned(&k.name) > 0;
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
            return Some(look.container(k, ", which the task names"));
        }
        if let Some(k) = containers
            .iter()
            .find(|k| k.state.is_none() && goal_named(k))
        {
            return Some(look.container(k, ", which the task names"));
        }
        let best = closed
            .iter()
            .map(|k| self.mentioned(&k.name))
            .max()
            .unwrap_or(0);
        if best > 0
            && let Some(k) = closed.iter().find(|k| self.mentioned(&k.name) == best)
        {
            return Some(look.container(k, ", which the instruction names"));
        }
        if let Some(r) = rooms.mentioned {
            return Some(look.room(r, ", which the instruction names,"));
        }
        self.explore_further(look, containers, &closed, rooms)
    }

    /// The exploration step for an object once the containers and rooms the goals and the
    /// instruction name are exhausted.
    fn explore_further(
        &self,
        look: &Look,
        containers: &[&Known],
        closed: &[&Known],
        rooms: &Rooms,
    ) -> Option<Decision> {
        let b = self.belief;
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
            return Some(look.container(k, ", near other things the task needs"));
        }
        if let Some(r) = rooms.new.first() {
            return Some(look.room(r, ""));
        }
        // Containers opened here already showed their inside when opened.
        if let Some(k) = containers
            .iter()
            .find(|k| !(k.state == Some(OpenState::Open) && b.opened.contains(&norm(&k.name))))
        {
            return Some(look.container(k, ""));
        }
        if let Some(r) = rooms.old.first() {
            return Some(look.room(r, ""));
        }
        self.visit_furniture(look.looking)
    }

    /// Last, furniture not visited yet: deep baskets and basins only show their inside from
    /// close by.
    fn visit_furniture(&self, looking: &str) -> Option<Decision> {
        let b = self.belief;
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
}
