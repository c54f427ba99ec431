//! Grounding: turning the names planners write into scene entities.
//!
//! Names are compared after [`normalize`] (case, spacing, `-`/space vs `_`, a leading "the",
//! surrounding quotes). A name resolves, in this order of preference, to
//! 1. the entity whose scene name it is;
//! 2. otherwise the entities that list it as an alias;
//! 3. otherwise the entities of that category.
//!
//! When several entities share the best match (the alias `table`, say), the one nearest the
//! robot's base wins (horizontal distance to its footprint), and among equally near ones the one
//! listed first in the scene file. The result is deterministic for a given world state.

use crate::scene::Scene;
use crate::world::{EntityId, World};
use std::collections::BTreeMap;

pub use homie_plugin_api::text::normalize;

/// How well a name matches an entity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Match {
    Name,
    Alias,
    Category,
}

/// The names of a scene's entities, for resolving names without a world (task validation).
#[derive(Debug, Clone, Default)]
pub struct Names {
    /// Normalized name → (match kind, canonical name), in scene order.
    table: BTreeMap<String, Vec<(Match, String)>>,
}

impl Names {
    /// The name table of a scene: rooms, furniture and objects with aliases and categories.
    pub fn of_scene(scene: &Scene) -> Names {
        let mut names = Names::default();
        for room in &scene.rooms {
            names.add(&room.name, &room.aliases, None);
        }
        for f in &scene.furniture {
            names.add(&f.name, &f.aliases, Some(&f.category));
        }
        for o in &scene.objects {
            names.add(&o.name, &o.aliases, Some(&o.category));
        }
        names
    }

    fn add(&mut self, name: &str, aliases: &[String], category: Option<&str>) {
        let mut push = |key: &str, kind: Match| {
            self.table
                .entry(normalize(key))
                .or_default()
                .push((kind, name.to_string()));
        };
        push(name, Match::Name);
        for alias in aliases {
            push(alias, Match::Alias);
        }
        if let Some(category) = category {
            push(category, Match::Category);
        }
    }

    /// The candidates of the best match kind for `name`, in scene order.
    fn best(&self, name: &str) -> Vec<&str> {
        let Some(entries) = self.table.get(&normalize(name)) else {
            return Vec::new();
        };
        let Some(best) = entries.iter().map(|(m, _)| *m).min() else {
            return Vec::new();
        };
        let mut out: Vec<&str> = Vec::new();
        for (m, n) in entries {
            if *m == best && !out.contains(&n.as_str()) {
                out.push(n);
            }
        }
        out
    }

    /// The scene name `name` stands for when it designates exactly one entity.
    pub fn unique(&self, name: &str) -> Option<&str> {
        match self.best(name).as_slice() {
            [one] => Some(one),
            _ => None,
        }
    }
}

/// Resolves a name in a world: the best-matching entity nearest the base (see the module docs).
pub fn resolve(world: &World, name: &str) -> Option<EntityId> {
    let key = normalize(name);
    if key.is_empty() {
        return None;
    }
    let rank = |e: &crate::world::Entity| -> Option<Match> {
        if normalize(&e.name) == key {
            Some(Match::Name)
        } else if e.aliases.iter().any(|a| normalize(a) == key) {
            Some(Match::Alias)
        } else if e.kind != homie_plugin_api::TargetKind::Room && normalize(&e.category) == key {
            Some(Match::Category)
        } else {
            None
        }
    };
    let ranked: Vec<(Match, EntityId)> = world
        .entities()
        .iter()
        .filter_map(|e| Some((rank(e)?, e.id)))
        .collect();
    let best = ranked.iter().map(|(m, _)| *m).min()?;
    ranked
        .into_iter()
        .filter(|(m, _)| *m == best)
        .map(|(_, id)| (world.base_distance(id), id))
        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
        .map(|(_, id)| id)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::tests::apartment;
    use homie_plugin_api::RobotSpec;

    #[test]
    fn names_beat_aliases_beat_categories() {
        let names = Names::of_scene(&apartment());
        assert_eq!(names.unique("refrigerator"), Some("fridge"));
        assert_eq!(names.unique("Kitchen Table"), Some("kitchen_table"));
        assert_eq!(names.unique("table"), None, "three tables share the alias");
        assert_eq!(names.unique("can"), Some("short_can"));
        assert_eq!(names.unique("spaceship"), None);
    }

    #[test]
    fn ambiguous_names_resolve_to_the_nearest_instance() {
        let scene = apartment();
        let near_coffee_table = World::new(scene.clone(), RobotSpec::default(), [7.0, 2.5, 0.0]);
        let near_dining_table = World::new(scene, RobotSpec::default(), [2.4, 5.5, 0.0]);
        let name = |w: &World, n: &str| resolve(w, n).map(|id| w.entity(id).name.clone());
        assert_eq!(
            name(&near_coffee_table, "table").as_deref(),
            Some("coffee_table")
        );
        assert_eq!(
            name(&near_dining_table, "the table").as_deref(),
            Some("dining_table")
        );
        assert_eq!(
            name(&near_dining_table, "Living Room").as_deref(),
            Some("living_room")
        );
        assert_eq!(name(&near_dining_table, "teleporter"), None);
        // "drawer" is an alias of both drawers; the exact name wins over any alias.
        assert_eq!(
            name(&near_dining_table, "bottom_drawer").as_deref(),
            Some("bottom_drawer")
        );
    }
}
