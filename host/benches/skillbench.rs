//! The skill benchmark's speed: drawing an episode set, and running one episode per action with
//! the built-in skill (median time per episode; episodes per second is its inverse), and a pick
//! with the fingers.

use criterion::{Criterion, criterion_group, criterion_main};
use homie::pipeline::verify::SuccessCriteria;
use homie::scene::{self, Scene};
use homie::skillbench::{BENCH_ACTIONS, EpisodeSet, action_key, generate, run_episode};
use homie::trial::TrialSettings;
use homie::world::Profile;
use homie_plugin_api::RobotSpec;
use std::path::Path;
use std::sync::Arc;

fn scenes() -> Vec<Arc<Scene>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    ["apartment", "cottage", "loft", "townhouse"]
        .iter()
        .map(|name| {
            let path = root.join(format!("{name}.toml"));
            Arc::new(scene::load(&path).unwrap_or_else(|e| panic!("{e}")))
        })
        .collect()
}

fn bench_skillbench(c: &mut Criterion) {
    let scenes = scenes();
    let (robot, criteria) = (RobotSpec::default(), SuccessCriteria::default());
    let mut group = c.benchmark_group("skillbench");
    group.sample_size(10);
    group.bench_function("generate_5x40", |b| {
        b.iter(|| generate(&scenes, &robot, &criteria, 2025, 40, &BENCH_ACTIONS))
    });
    let set = generate(&scenes, &robot, &criteria, 2025, 8, &BENCH_ACTIONS);
    let privileged = TrialSettings::default();
    for action in BENCH_ACTIONS {
        let name = match action {
            homie_plugin_api::Action::GoTo => "navigate",
            other => other.lower(),
        };
        let bench = format!("episode_{}", action_key(action));
        bench_episodes(&mut group, &bench, &scenes, &set, action, name, &privileged);
    }
    // A pick with the fingers (`realistic`): the stance search and the tuck included.
    let physical = TrialSettings {
        world: Profile::Realistic.settings(),
        ..TrialSettings::default()
    };
    let pick = homie_plugin_api::Action::Pick;
    bench_episodes(
        &mut group,
        "episode_pick_physical",
        &scenes,
        &set,
        pick,
        "pick",
        &physical,
    );
    group.finish();
}

/// Benchmarks one episode of `action` at a time, cycling through the set's, with the built-in
/// skill `name` under `settings`.
fn bench_episodes(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    bench: &str,
    scenes: &[Arc<Scene>],
    set: &EpisodeSet,
    action: homie_plugin_api::Action,
    name: &str,
    settings: &TrialSettings,
) {
    let episodes: Vec<_> = set.episodes.iter().filter(|e| e.action == action).collect();
    let mut skill = homie_skills::builtin_skill(name).unwrap_or_else(|| panic!("built-in {name}"));
    let mut next = 0;
    group.bench_function(bench, |b| {
        b.iter(|| {
            let episode = episodes[next % episodes.len()];
            next += 1;
            let scene = scenes
                .iter()
                .find(|s| s.name == episode.scene)
                .unwrap_or_else(|| panic!("scene {}", episode.scene));
            run_episode(scene, episode, settings, skill.as_mut(), name, 1)
        })
    });
}

criterion_group!(benches, bench_skillbench);
criterion_main!(benches);
