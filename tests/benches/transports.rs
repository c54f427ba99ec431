//! Per-tick call cost of one skill over every transport, on the same observation: the built-in
//! pick skill as a trait object, and the same algorithm as a native library, a WebAssembly
//! component and a process plugin (both framings); then the same with a perception observation
//! (a 160 × 120 RGB-D frame and a detection), so the cost of carrying images shows per transport.

use criterion::{Criterion, criterion_group, criterion_main};
use homie::conformance::micro_scene;
use homie::pipeline::sense::Sensing;
use homie::plugins::native::{NativeConfig, NativeSkill};
use homie::plugins::process::{Framing, ProcessConfig, ProcessSkill};
use homie::world::World;
use homie_plugin_api::{Action, RobotSpec, Skill, SkillInfo, SkillObservation, SkillRequest};
use std::sync::Arc;
use std::time::Duration;

/// The micro-scene's world in `settings`, the base before the table, and its block.
fn micro_world(settings: homie::world::WorldSettings) -> (World, homie::world::EntityId) {
    let scene = Arc::new(micro_scene().unwrap_or_else(|e| panic!("{e}")));
    let start = [3.0, 3.45, std::f64::consts::FRAC_PI_2];
    let world = World::with_settings(scene, RobotSpec::default(), start, settings, 1);
    let block = world
        .entities()
        .iter()
        .find(|e| e.name == "block")
        .map(|e| e.id)
        .unwrap_or_else(|| panic!("the micro-scene has a block"));
    (world, block)
}

fn sample() -> (SkillRequest, SkillObservation) {
    let (mut world, block) = micro_world(Default::default());
    let request = SkillRequest {
        action: Action::Pick,
        target: world.target_info(block),
        place: None,
        robot: world.robot().spec.clone(),
        map: world.occupancy_grid(),
        budget_ticks: 900,
        attempt: 1,
        seed: 1,
        grasp: homie_plugin_api::GraspModel::Magic,
        observation: Default::default(),
        camera: None,
    };
    (request, world.skill_observation(0, block, None))
}

/// The observation of [`sample`] as the perception setting delivers it on a camera tick: a
/// 160 × 120 frame of the head camera (57.6 kB of colour, 76.8 kB of depth) and the detector's
/// box.
fn perception_sample() -> SkillObservation {
    let (mut world, block) = micro_world(homie::world::Profile::Perception.settings());
    let info = SkillInfo {
        perception: true,
        camera: Some(homie_plugin_api::CameraRequest {
            width: 160,
            height: 120,
            every_ticks: 3,
        }),
        ..SkillInfo::new("bench", "1", vec![Action::Pick])
    };
    let sensing = Sensing::for_skill(&world, &info).unwrap_or_else(|e| panic!("{e}"));
    let mut observation = sensing.observe(&mut world, 0, block, None);
    // The pick algorithm needs the privileged target state to do its work.
    observation.target = world.target_state(block);
    observation
}

fn process(framing: Framing) -> ProcessSkill {
    ProcessSkill::load(&ProcessConfig {
        name: "process-pick".to_string(),
        command: homie_tests::artifacts::PROCESS_PICK.into(),
        args: Vec::new(),
        directory: ".".into(),
        framing,
        call_timeout: Duration::from_secs(5),
        startup_timeout: Duration::from_secs(5),
    })
    .unwrap_or_else(|e| panic!("{e}"))
}

fn native() -> NativeSkill {
    NativeSkill::load(&NativeConfig {
        name: "native-pick".to_string(),
        path: homie_tests::artifacts::NATIVE_PICK.into(),
        sha256: None,
    })
    .unwrap_or_else(|e| panic!("{e}"))
}

fn wasm() -> homie_wasm::WasmSkill {
    let config = homie_wasm::WasmConfig::new("wasm-pick", &homie_tests::guests::guests().pick);
    homie_wasm::WasmSkill::load(&config).unwrap_or_else(|e| panic!("{e}"))
}

fn bench_step(c: &mut Criterion) {
    let (request, observation) = sample();
    let mut group = c.benchmark_group("skill_step");
    let mut skills: Vec<(&str, Box<dyn Skill>)> = vec![
        ("builtin", Box::new(homie_skills::Pick::new())),
        ("native", Box::new(native())),
        ("wasm", Box::new(wasm())),
        ("process_lines", Box::new(process(Framing::Lines))),
        ("process_length", Box::new(process(Framing::Length))),
    ];
    for (name, skill) in &mut skills {
        skill.begin(&request).unwrap_or_else(|e| panic!("{e}"));
        group.bench_function(*name, |b| b.iter(|| skill.step(&observation)));
    }
    group.finish();
    let observation = perception_sample();
    assert!(observation.camera.is_some(), "a frame at tick 0");
    let mut group = c.benchmark_group("skill_step_perception");
    for (name, skill) in &mut skills {
        group.bench_function(*name, |b| b.iter(|| skill.step(&observation)));
    }
    group.finish();
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
