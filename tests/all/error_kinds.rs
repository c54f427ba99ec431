//! A plugin's own error arrives as the same `PluginError`, kind and message, whatever carries
//! it: built in, a native library, a WebAssembly component, a process (both framings). Each
//! error fixture fails at ticks 10, 11 and 12 with `InvalidRequest`, `Internal` and `Exhausted`
//! ("deliberate error at tick N") and keeps serving; a process plugin of protocol 0.1, whose
//! errors are plain strings, is still understood.

use homie::conformance::micro_scene;
use homie::plugins::process::Framing;
use homie::plugins::{PluginSpec, Transport};
use homie::world::World;
use homie_plugin_api::{
    API_VERSION, Action, ErrorKind, PluginError, RobotSpec, Skill, SkillCommand, SkillInfo,
    SkillObservation, SkillRequest,
};
use homie_tests::guests::guests;
use homie_tests::root;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

/// The table: the tick at which each kind of error is returned.
const ROWS: [(u32, ErrorKind); 3] = [
    (10, ErrorKind::InvalidRequest),
    (11, ErrorKind::Internal),
    (12, ErrorKind::Exhausted),
];

/// The error every fixture returns at `tick`.
fn deliberate(kind: ErrorKind, tick: u32) -> PluginError {
    PluginError::new(kind, format!("deliberate error at tick {tick}"))
}

/// The built-in column: a trait object failing as the fixtures do.
struct Deliberate;

impl Skill for Deliberate {
    fn info(&self) -> SkillInfo {
        SkillInfo::new("deliberate", "0", vec![Action::Pick])
    }
    fn begin(&mut self, _: &SkillRequest) -> Result<(), PluginError> {
        Ok(())
    }
    fn step(&mut self, observation: &SkillObservation) -> Result<SkillCommand, PluginError> {
        match ROWS.iter().find(|(tick, _)| *tick == observation.tick) {
            Some(&(tick, kind)) => Err(deliberate(kind, tick)),
            None => Ok(SkillCommand::idle()),
        }
    }
}

/// A request and an observation on the conformance micro-scene.
fn sample() -> (SkillRequest, SkillObservation) {
    let scene = Arc::new(micro_scene().expect("the micro-scene loads"));
    let mut world = World::new(scene, RobotSpec::default(), [3.0, 3.45, 1.5]);
    let block = world
        .entities()
        .iter()
        .find(|e| e.name == "block")
        .map(|e| e.id)
        .expect("the micro-scene has a block");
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

fn spec(name: &str, transport: Transport) -> PluginSpec {
    PluginSpec {
        name: name.to_string(),
        transport,
        timeout: Some(Duration::from_secs(10)),
        manifest: None,
    }
}

fn python(script: PathBuf, framing: Framing) -> Transport {
    Transport::Process {
        command: "python3".into(),
        args: vec![script.display().to_string()],
        directory: root(),
        framing,
        startup_timeout: Duration::from_secs(10),
    }
}

/// Every column of the table, loaded the way an experiment loads it.
fn transports() -> Vec<(&'static str, Box<dyn Skill>)> {
    let script = root().join("tests/fixtures/plugins/error_skill.py");
    let native = Transport::Native {
        path: homie_tests::artifacts::NATIVE_PANIC.into(),
        sha256: None,
    };
    let wasm = Transport::Wasm {
        path: guests().fault.clone(),
        sha256: None,
        fuel: None,
        memory_bytes: None,
    };
    let open = |name: &str, transport| {
        spec(name, transport)
            .open_skill()
            .unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    vec![
        ("builtin", Box::new(Deliberate)),
        ("native", open("native", native)),
        ("wasm", open("wasm", wasm)),
        (
            "process/lines",
            open("lines", python(script.clone(), Framing::Lines)),
        ),
        (
            "process/length",
            open("length", python(script, Framing::Length)),
        ),
    ]
}

#[test]
fn every_error_kind_arrives_unchanged_over_every_transport() {
    let (request, observation) = sample();
    for (transport, mut skill) in transports() {
        skill
            .begin(&request)
            .unwrap_or_else(|e| panic!("{transport}: {e}"));
        for (tick, kind) in ROWS {
            let observation = SkillObservation {
                tick,
                ..observation.clone()
            };
            assert_eq!(
                skill.step(&observation).map(|_| ()),
                Err(deliberate(kind, tick)),
                "{transport}, tick {tick}"
            );
        }
        let idle = skill.step(&observation);
        assert!(
            idle.is_ok(),
            "{transport}: the plugin keeps serving: {idle:?}"
        );
        skill.end();
    }
}

#[test]
fn a_process_plugin_of_protocol_0_1_is_understood() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script = dir.path().join("old_skill.py");
    let api = serde_json::to_string(&API_VERSION).expect("json");
    std::fs::write(
        &script,
        format!(
            r#"import json, sys
info = {{"name": "old", "version": "1", "api_version": {api}, "actions": ["Pick"]}}
for line in sys.stdin:
    request = json.loads(line)
    method, rid = request["method"], request["id"]
    if method == "hello":
        hello = {{"protocol": "homie-plugin", "version": "0.1.0", "features": [],
                  "kind": "skill", "info": info}}
        answer = {{"id": rid, "result": hello}}
    elif method == "step":
        answer = {{"id": rid, "error": "ValueError: old style"}}
    else:
        answer = {{"id": rid, "result": None}}
    print(json.dumps(answer), flush=True)
"#
        ),
    )
    .expect("write the script");
    let mut skill = spec("old", python(script, Framing::Lines))
        .open_skill()
        .expect("a 0.1 plugin loads");
    let (request, observation) = sample();
    skill.begin(&request).expect("begins");
    assert_eq!(
        skill.step(&observation).map(|_| ()),
        Err(PluginError::Internal("ValueError: old style".into()))
    );
    skill.end();
}
