//! What the planner observes each round: the room, the objects visible in the four head-camera
//! views (ray casts, so nothing inside a closed container shows), their states and supports, and
//! the inventory.

use crate::world::{EntityId, World};
use homie_plugin_api::{Observation, OpenState, SeenObject, Support, View, ViewDirection};

/// The planner's observation of the world now.
pub fn observe(world: &World) -> Observation {
    // Each entity is listed once, in the view whose direction is nearest its bearing.
    let mut views: Vec<View> = ViewDirection::ALL
        .iter()
        .map(|d| View {
            direction: *d,
            objects: Vec::new(),
        })
        .collect();
    let mut listed: Vec<EntityId> = Vec::new();
    for direction in ViewDirection::ALL {
        for (id, distance) in world.visible(direction.yaw_offset()) {
            if listed.contains(&id) {
                continue;
            }
            listed.push(id);
            let bearing = world.bearing(id);
            let nearest = ViewDirection::ALL
                .iter()
                .enumerate()
                .min_by(|a, b| {
                    let off = |d: &ViewDirection| {
                        crate::world::geometry::wrap_angle(bearing - d.yaw_offset()).abs()
                    };
                    off(a.1).total_cmp(&off(b.1))
                })
                .map_or(0, |(k, _)| k);
            views[nearest].objects.push(seen(world, id, distance));
        }
    }
    for view in &mut views {
        view.objects.sort_by(|a, b| {
            a.distance
                .total_cmp(&b.distance)
                .then_with(|| a.name.cmp(&b.name))
        });
    }
    Observation {
        room: world.base_room().map(|r| world.entity(r).name.clone()),
        views,
        inventory: inventory(world),
    }
}

/// Names of the held objects.
pub fn inventory(world: &World) -> Vec<String> {
    world
        .held()
        .map(|h| world.entity(h).name.clone())
        .into_iter()
        .collect()
}

fn seen(world: &World, id: EntityId, distance: f64) -> SeenObject {
    let entity = world.entity(id);
    let state = world.is_open(id).map(|open| {
        if open {
            OpenState::Open
        } else {
            OpenState::Closed
        }
    });
    let support = world.support_of(id).map(|(place, _, relation)| Support {
        relation,
        place: world.entity(place).name.clone(),
    });
    SeenObject {
        name: entity.name.clone(),
        category: entity.category.clone(),
        state,
        support,
        distance: (distance * 100.0).round() / 100.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::tests::apartment;
    use homie_plugin_api::RobotSpec;

    #[test]
    fn the_observation_lists_each_visible_object_once_with_room_and_state() {
        let world = World::new(
            apartment(),
            RobotSpec::default(),
            [2.0, 4.0, std::f64::consts::PI],
        );
        let observation = observe(&world);
        assert_eq!(observation.room.as_deref(), Some("kitchen"));
        assert!(observation.inventory.is_empty());
        let all: Vec<&SeenObject> = observation.views.iter().flat_map(|v| &v.objects).collect();
        let fridge = all
            .iter()
            .find(|o| o.name == "fridge")
            .expect("fridge in view");
        assert_eq!(fridge.state, Some(OpenState::Closed));
        let front = &observation.views[0];
        assert!(
            front.objects.iter().any(|o| o.name == "fridge"),
            "{front:?}"
        );
        let mut names: Vec<&str> = all.iter().map(|o| o.name.as_str()).collect();
        let count = names.len();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), count, "an object is listed twice");
        assert!(!names.contains(&"milk"), "milk is inside the closed fridge");
        let apple = all
            .iter()
            .find(|o| o.name == "apple")
            .expect("apple on the counter is visible");
        assert_eq!(
            apple.support,
            Some(Support {
                relation: homie_plugin_api::Relation::On,
                place: "counter".to_string()
            })
        );
    }
}
