//! Drawing the episode set from the scenes: navigation stratified by shortest-path distance and
//! doorways, picks from every kind of support at every height, puts onto surfaces and into
//! containers, opens and closes of every articulated piece.
//!
//! Episode `k` of an action is drawn in scene `k mod scenes` with its own random stream (from the
//! seed, the action and `k`), so an episode never depends on the ones before it. A manipulation
//! episode starts where Go to would have succeeded: a free base pose within the success distance
//! of the target's footprint, facing it (within ±0.3 rad).

use super::episode::{EPISODE_SET_VERSION, Episode, EpisodeSet};
use super::geodesic::{Floor, doorways};
use crate::experiment::trial_seed;
use crate::journal::round4;
use crate::pipeline::verify::SuccessCriteria;
use crate::scene::{Furniture, Scene, WorldBox};
use crate::world::{EntityId, InitialState, World, WorldSettings};
use homie_plugin_api::{Action, JointKind, RobotSpec, TargetKind};
use homie_skills::grid::Cell;
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::sync::Arc;

/// Clearance kept between the base and obstacles at a start, m (as a trial's start).
const START_MARGIN: f64 = 0.05;
/// Largest offset of a manipulation start's heading from facing the target, rad.
const HEADING_SPREAD: f64 = 0.3;
/// Navigation's distance strata: shortest path length from, m, and name.
const DISTANCE_STRATA: [(f64, &str); 3] = [(0.5, "near"), (2.5, "mid"), (5.0, "far")];
/// Draws of a start before navigation gives up on a stratum in a scene.
const NAVIGATION_TRIES: usize = 48;
/// Support kinds a pick is stratified by, in the order they take turns.
const SUPPORT_KINDS: [&str; 4] = ["surface", "shelf", "drawer", "container"];
/// Open positions a close starts from, evenly from the open threshold to fully open.
const CLOSE_LEVELS: u32 = 4;
/// Margin between an object and the fingers when it must fit the open gripper, m.
const FIT_MARGIN: f64 = 0.02;

/// Draws `per_action` episodes of each of `actions` from `scenes`.
pub fn generate(
    scenes: &[Arc<Scene>],
    robot: &RobotSpec,
    criteria: &SuccessCriteria,
    seed: u64,
    per_action: u32,
    actions: &[Action],
) -> EpisodeSet {
    let mut generator = Generator {
        scenes,
        robot,
        criteria,
        probes: BTreeMap::new(),
    };
    let mut episodes = Vec::new();
    for &action in actions {
        for k in 0..per_action {
            if let Some(episode) = generator.draw(action, k, seed) {
                episodes.push(episode);
            }
        }
    }
    EpisodeSet {
        version: EPISODE_SET_VERSION,
        seed,
        per_action,
        scenes: scenes.iter().map(|s| s.name.clone()).collect(),
        episodes,
    }
}

/// The file-name spelling of an action (`go_to`, `pick`, …).
pub fn action_key(action: Action) -> String {
    action.lower().replace(' ', "_")
}

/// A world built in a start state, for its geometry: entity boxes and the free floor.
struct Probe {
    world: World,
    floor: Option<Floor>,
    /// The floor's free cells, in row order.
    free: Vec<Cell>,
}

struct Generator<'a> {
    scenes: &'a [Arc<Scene>],
    robot: &'a RobotSpec,
    criteria: &'a SuccessCriteria,
    /// Probes by scene and start state (its JSON).
    probes: BTreeMap<(usize, String), Probe>,
}

/// What one draw produced before it becomes an episode.
struct Draft {
    start: [f64; 3],
    initial: InitialState,
    target: String,
    place: Option<String>,
    stratum: String,
    geodesic: Option<f64>,
    clutter: Option<u32>,
}

impl Generator<'_> {
    /// Episode `k` of `action`: drawn in scene `k mod n`, or the next scene that offers the
    /// action; `None` when none does.
    fn draw(&mut self, action: Action, k: u32, seed: u64) -> Option<Episode> {
        let key = action_key(action);
        let id = format!("{key}-{:04}", k + 1);
        let mut rng = ChaCha8Rng::seed_from_u64(trial_seed(seed, &id, 0));
        let n = self.scenes.len();
        let round = k as usize / n.max(1);
        (0..n).find_map(|shift| {
            let scene = (k as usize + shift) % n;
            let draft = match action {
                Action::GoTo => self.go_to(scene, round, &mut rng),
                Action::Pick => self.pick(scene, round, &mut rng),
                Action::Put => self.put(scene, round, &mut rng),
                Action::Open | Action::Close => self.articulated(scene, action, round, &mut rng),
                Action::End => None,
            }?;
            Some(Episode {
                id: id.clone(),
                action,
                scene: self.scenes[scene].name.clone(),
                start: draft.start.map(round4),
                initial: draft.initial,
                target: draft.target,
                place: draft.place,
                stratum: draft.stratum,
                geodesic: draft.geodesic.map(round4),
                clutter: draft.clutter,
            })
        })
    }

    /// The probe of `scene` in start state `initial`, built once.
    /// (The held object plays no part in the geometry: probes are built without it.)
    fn probe(&mut self, scene: usize, initial: &InitialState) -> Option<&Probe> {
        let geometry = InitialState {
            held: None,
            ..initial.clone()
        };
        let key = (scene, serde_json::to_string(&geometry).ok()?);
        if !self.probes.contains_key(&key) {
            let world = World::with_initial_state(
                Arc::clone(&self.scenes[scene]),
                self.robot.clone(),
                self.scenes[scene].robot_start,
                WorldSettings::default(),
                0,
                &geometry,
            )
            .ok()?;
            let floor = Floor::new(
                &world.occupancy_grid(),
                self.robot.base_radius + START_MARGIN,
            );
            let free = floor.as_ref().map(Floor::free_cells).unwrap_or_default();
            let probe = Probe { world, floor, free };
            self.probes.insert(key.clone(), probe);
        }
        self.probes.get(&key)
    }

    /// A navigation episode in the distance stratum `round` takes the turn of.
    fn go_to(&mut self, scene: usize, round: usize, rng: &mut ChaCha8Rng) -> Option<Draft> {
        let (low, name) = DISTANCE_STRATA[round % DISTANCE_STRATA.len()];
        let high = DISTANCE_STRATA
            .iter()
            .map(|(from, _)| *from)
            .find(|from| *from > low)
            .unwrap_or(f64::INFINITY);
        let goto_distance = self.criteria.goto_distance;
        let rooms = self.scenes[scene].rooms.clone();
        let probe = self.probe(scene, &InitialState::default())?;
        let (floor, free) = (probe.floor.as_ref()?, &probe.free);
        let targets: Vec<EntityId> = probe.world.entities().iter().map(|e| e.id).collect();
        let room_of = |p: [f64; 2]| rooms.iter().position(|r| r.contains(p));
        for _ in 0..NAVIGATION_TRIES {
            let start = floor.center(*free.choose(rng)?);
            let field = floor.field_from(start)?;
            let target = *targets.choose(rng)?;
            let entity = probe.world.entity(target);
            let footprint = probe.world.entity_box(target);
            let route = if entity.kind == TargetKind::Room {
                let room = &rooms[entity.scene_index];
                field.route_to(|p| room.contains(p))
            } else {
                field.route_to(|p| footprint.footprint_distance(p) <= goto_distance)
            };
            let Some(route) = route.filter(|r| (low..high).contains(&r.length)) else {
                continue;
            };
            let passes = doorways(&route.points, room_of);
            let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            return Some(Draft {
                start: [start[0], start[1], yaw],
                initial: InitialState::default(),
                target: entity.name.clone(),
                place: None,
                stratum: format!("{name}, {}", doorway_words(passes)),
                geodesic: Some(route.length),
                clutter: None,
            });
        }
        None
    }

    /// A pick from the support kind `round` takes the turn of (among those the scene has), its
    /// container or drawer open.
    fn pick(&mut self, scene: usize, round: usize, rng: &mut ChaCha8Rng) -> Option<Draft> {
        let s = Arc::clone(&self.scenes[scene]);
        let mut by_kind: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
        for (index, object) in s.objects.iter().enumerate() {
            if object.affordances.graspable {
                let furniture = &s.furniture[object.furniture];
                by_kind
                    .entry(support_kind(furniture, object.surface))
                    .or_default()
                    .push(index);
            }
        }
        let kinds: Vec<usize> = by_kind.keys().copied().collect();
        let kind = *kinds.get(round % kinds.len().max(1))?;
        let index = *by_kind.get(&kind)?.choose(rng)?;
        let object = &s.objects[index];
        let initial = open_state(&s.furniture[object.furniture]);
        let clutter = s
            .objects
            .iter()
            .enumerate()
            .filter(|(i, o)| {
                *i != index && o.furniture == object.furniture && o.surface == object.surface
            })
            .count() as u32;
        let reach = self.criteria.goto_distance;
        let probe = self.probe(scene, &initial)?;
        let target = find(&probe.world, TargetKind::Object, &object.name)?;
        let footprint = probe.world.entity_box(target);
        let bottom = footprint.center[2] - footprint.half[2];
        let start = stand_near(probe, &footprint, reach, rng)?;
        Some(Draft {
            start,
            initial,
            target: object.name.clone(),
            place: None,
            stratum: format!("{}, {}", SUPPORT_KINDS[kind], height_words(bottom)),
            geodesic: None,
            clutter: Some(clutter),
        })
    }

    /// A put of an object that fits the gripper, held from the start, onto a surface or into a
    /// container (opened) as `round` takes the turn of.
    fn put(&mut self, scene: usize, round: usize, rng: &mut ChaCha8Rng) -> Option<Draft> {
        let s = Arc::clone(&self.scenes[scene]);
        let opening = self.robot.gripper.max_opening - FIT_MARGIN;
        let objects: Vec<usize> = (0..s.objects.len())
            .filter(|&i| s.objects[i].affordances.graspable)
            .filter(|&i| s.objects[i].shape.grip_width() <= opening)
            .collect();
        let index = *objects.choose(rng)?;
        let object = &s.objects[index];
        let half = object.shape.half_extents();
        let fits = |f: &Furniture, inside: bool| {
            (f.affordances.receptacle || f.affordances.container)
                && f.surfaces.iter().any(|surface| {
                    surface.inside == inside
                        && surface.half[0].min(surface.half[1]) >= half[0].max(half[1])
                        && surface.clearance >= 2.0 * half[2]
                })
        };
        let inside = round % 2 == 1;
        let places: Vec<usize> = (0..s.furniture.len())
            .filter(|&f| fits(&s.furniture[f], inside))
            .collect();
        let place = &s.furniture[*places.choose(rng)?];
        let mut initial = open_state(place);
        initial.held = Some(object.name.clone());
        let reach = self.criteria.goto_distance;
        let probe = self.probe(scene, &initial)?;
        let id = find(&probe.world, TargetKind::Furniture, &place.name)?;
        let footprint = probe.world.entity_box(id);
        let start = stand_near(probe, &footprint, reach, rng)?;
        let kind = if inside {
            "into a container"
        } else {
            "onto a surface"
        };
        Some(Draft {
            start,
            initial,
            target: object.name.clone(),
            place: Some(place.name.clone()),
            stratum: kind.to_string(),
            geodesic: None,
            clutter: None,
        })
    }

    /// An open (from closed) or a close (from a random open position) of the articulated piece
    /// `round` takes the turn of.
    fn articulated(
        &mut self,
        scene: usize,
        action: Action,
        round: usize,
        rng: &mut ChaCha8Rng,
    ) -> Option<Draft> {
        let s = Arc::clone(&self.scenes[scene]);
        let openable: Vec<&Furniture> = s.furniture.iter().filter(|f| f.joint.is_some()).collect();
        let furniture = *openable.get(round % openable.len().max(1))?;
        let joint = furniture.joint.as_ref()?;
        let initial = if action == Action::Close {
            // One of a few open positions, so that episodes share their probe worlds.
            let step = (joint.range[1] - joint.open_at).max(0.0) / (CLOSE_LEVELS - 1) as f64;
            let q = joint.open_at + step * rng.random_range(0..CLOSE_LEVELS) as f64;
            InitialState {
                joints: vec![(furniture.name.clone(), round4(q))],
                held: None,
            }
        } else {
            InitialState::default()
        };
        let reach = self.criteria.goto_distance;
        let probe = self.probe(scene, &initial)?;
        let id = find(&probe.world, TargetKind::Furniture, &furniture.name)?;
        let footprint = probe.world.entity_box(id);
        let start = stand_near(probe, &footprint, reach, rng)?;
        let kind = match joint.kind {
            JointKind::Prismatic => "drawer",
            JointKind::Revolute => "hinged door",
        };
        Some(Draft {
            start,
            initial,
            target: furniture.name.clone(),
            place: None,
            stratum: if furniture.category == kind {
                kind.to_string()
            } else {
                format!("{kind}, {}", furniture.category)
            },
            geodesic: None,
            clutter: None,
        })
    }
}

/// The index in [`SUPPORT_KINDS`] of what surface `surface` of `furniture` is.
fn support_kind(furniture: &Furniture, surface: usize) -> usize {
    let Some(s) = furniture.surfaces.get(surface) else {
        return 0;
    };
    match (s.on_link, s.inside, furniture.joint.is_some()) {
        (true, _, _) => 2,
        (false, true, true) => 3,
        (false, true, false) => 1,
        (false, false, _) => 0,
    }
}

/// The start state with `furniture` fully open, when it opens.
fn open_state(furniture: &Furniture) -> InitialState {
    InitialState {
        joints: furniture
            .joint
            .iter()
            .map(|j| (furniture.name.clone(), j.range[1]))
            .collect(),
        held: None,
    }
}

/// The entity of `kind` named `name`.
fn find(world: &World, kind: TargetKind, name: &str) -> Option<EntityId> {
    world
        .entities()
        .iter()
        .find(|e| e.kind == kind && e.name == name)
        .map(|e| e.id)
}

/// A free base pose within `distance` (less a cell) of `footprint`, facing its centre within
/// ±[`HEADING_SPREAD`].
fn stand_near(
    probe: &Probe,
    footprint: &WorldBox,
    distance: f64,
    rng: &mut ChaCha8Rng,
) -> Option<[f64; 3]> {
    let floor = probe.floor.as_ref()?;
    let reach = distance - floor.resolution();
    let cells: Vec<Cell> = probe
        .free
        .iter()
        .copied()
        .filter(|&c| footprint.footprint_distance(floor.center(c)) <= reach)
        .collect();
    let p = floor.center(*cells.choose(rng)?);
    let facing = (footprint.center[1] - p[1]).atan2(footprint.center[0] - p[0]);
    let yaw = facing + rng.random_range(-HEADING_SPREAD..=HEADING_SPREAD);
    Some([p[0], p[1], crate::world::geometry::wrap_angle(yaw)])
}

/// `same room`, `1 doorway`, `2+ doorways`.
fn doorway_words(passes: u32) -> &'static str {
    match passes {
        0 => "same room",
        1 => "1 doorway",
        _ => "2+ doorways",
    }
}

/// `low` (below 0.5 m), `middle` (to 1 m) or `high`.
fn height_words(height: f64) -> &'static str {
    if height < 0.5 {
        "low"
    } else if height < 1.0 {
        "middle"
    } else {
        "high"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;
    use std::path::Path;

    fn bundled_scenes() -> Vec<Arc<Scene>> {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
        ["apartment", "cottage", "loft", "townhouse"]
            .iter()
            .map(|name| {
                let path = root.join(format!("{name}.toml"));
                Arc::new(crate::scene::load(&path).expect("bundled scene"))
            })
            .collect()
    }

    fn set(seed: u64, per_action: u32) -> EpisodeSet {
        generate(
            &bundled_scenes(),
            &RobotSpec::default(),
            &SuccessCriteria::default(),
            seed,
            per_action,
            &crate::skillbench::BENCH_ACTIONS,
        )
    }

    #[test]
    fn the_set_is_reproducible_and_every_action_has_its_episodes() {
        let a = set(7, 12);
        assert_eq!(a, set(7, 12), "the same seed draws the same set");
        assert_ne!(
            a.episodes,
            set(8, 12).episodes,
            "another seed draws another"
        );
        for action in crate::skillbench::BENCH_ACTIONS {
            let count = a.episodes.iter().filter(|e| e.action == action).count();
            assert_eq!(count, 12, "{action}");
        }
        let ids: BTreeSet<&str> = a.episodes.iter().map(|e| e.id.as_str()).collect();
        assert_eq!(ids.len(), a.episodes.len(), "ids are unique");
        assert_eq!(a.version, EPISODE_SET_VERSION);
    }

    #[test]
    fn strata_cover_distances_supports_and_joint_kinds() {
        let a = set(7, 24);
        let strata = |action: Action| -> BTreeSet<String> {
            a.episodes
                .iter()
                .filter(|e| e.action == action)
                .map(|e| e.stratum.split(',').next().unwrap_or("").to_string())
                .collect()
        };
        assert_eq!(
            strata(Action::GoTo),
            ["far", "mid", "near"].map(String::from).into()
        );
        for kind in ["surface", "drawer", "container"] {
            assert!(
                strata(Action::Pick).contains(kind),
                "{:?}",
                strata(Action::Pick)
            );
        }
        assert_eq!(
            strata(Action::Put),
            ["into a container", "onto a surface"]
                .map(String::from)
                .into()
        );
        assert_eq!(
            strata(Action::Open),
            ["drawer", "hinged door"].map(String::from).into()
        );
        for episode in &a.episodes {
            if let Some(length) = episode.geodesic {
                let (low, high) = match episode.stratum.split(',').next() {
                    Some("near") => (0.5, 2.5),
                    Some("mid") => (2.5, 5.0),
                    _ => (5.0, f64::INFINITY),
                };
                assert!((low..high).contains(&length), "{episode:?}");
            }
        }
    }

    #[test]
    fn manipulation_starts_are_where_go_to_succeeds_and_free() {
        let scenes = bundled_scenes();
        let a = set(11, 8);
        let criteria = SuccessCriteria::default();
        for episode in a.episodes.iter().filter(|e| e.action != Action::GoTo) {
            let scene = scenes
                .iter()
                .find(|s| s.name == episode.scene)
                .expect("scene");
            let world = World::with_initial_state(
                Arc::clone(scene),
                RobotSpec::default(),
                episode.start,
                WorldSettings::default(),
                0,
                &episode.initial,
            )
            .expect("the start state sets up");
            let name = episode.place.as_deref().unwrap_or(&episode.target);
            let id = crate::ground::resolve(&world, name).expect("resolves");
            assert!(
                world.base_distance(id) <= criteria.goto_distance,
                "{episode:?}"
            );
            assert!(
                world.bearing(id).abs() <= criteria.goto_bearing,
                "{episode:?}"
            );
            let floor = Floor::new(&world.occupancy_grid(), RobotSpec::default().base_radius)
                .expect("grid");
            assert!(
                floor.is_free([episode.start[0], episode.start[1]]),
                "{episode:?}"
            );
        }
    }
}
