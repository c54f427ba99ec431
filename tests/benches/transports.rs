//! Per-tick call cost of one skill over every transport, on the same observation: the built-in
//! pick skill as a trait object, and the same algorithm as a native library, a WebAssembly
//! component and a process plugin (both framings).

use criterion::{Criterion, criterion_group, criterion_main};
use homie::conformance::micro_scene;
use homie::plugins::native::{NativeConfig, NativeSkill};
use homie::plugins::process::{Framing, ProcessConfig, ProcessSkill};
use homie::world::World;
use homie_plugin_api::{Action, RobotSpec, Skill, SkillObservation, SkillRequest};
use std::sync::Arc;
use std::time::Duration;

fn sample() -> (SkillRequest, SkillObservation) {
    let scene = Arc::new(micro_scene().unwrap_or_else(|e| panic!("{e}")));
    let mut world = World::new(
        scene,
        RobotSpec::default(),
        [3.0, 3.45, std::f64::consts::FRAC_PI_2],
    );
    let block = world
        .entities()
        .iter()
        .find(|e| e.name == "block")
        .map(|e| e.id)
        .unwrap_or_else(|| panic!("the micro-scene has a block"));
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
    };
    (request, world.skill_observation(0, block, None))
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
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
