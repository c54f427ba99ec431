//! homie-wasm end to end: the example guests against their built-in originals, the sandbox's
//! limits on misbehaving guests, and the compiled-component cache.

use homie_planners::OraclePlanner;
use homie_plugin_api::{
    API_VERSION, Action, ArmCommand, HistoryEntry, ModelInfo, Observation, PlanRequest, Planner,
    PluginError, Prompt, RobotSpec, Skill, SkillCommand, SkillObservation, SkillStatus, Subtask,
    TrialStart,
};
use homie_skills::Pick;
use homie_skills::testing::Sim;
use homie_tests::guests::guests;
use homie_wasm::{WasmConfig, WasmError, WasmLimits, WasmPlanner, WasmPlugin, WasmSkill, load_any};
use std::path::Path;
use std::time::{Duration, Instant};

/// A configuration whose cache lives in `cache` (never the user's).
fn config(name: &str, path: &Path, cache: &Path) -> WasmConfig {
    WasmConfig {
        cache_dir: Some(cache.to_path_buf()),
        ..WasmConfig::new(name, path)
    }
}

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary directory")
}

const APPLE: u32 = 1;
const TABLE: u32 = 10;

/// A table with an apple, the robot standing in front of it.
fn table_scene() -> Sim {
    let mut sim = Sim::new(RobotSpec::default(), [5.0, 4.0], 0.05, [2.3, 2.0, 0.0]);
    sim.add_furniture(TABLE, "table", [3.5, 2.0, 0.4], 0.0, [0.5, 0.4, 0.4], true);
    let top = sim.surfaces.len() - 1;
    sim.add_object(APPLE, "apple", top, [3.2, 2.0], [0.04, 0.04, 0.04]);
    sim
}

/// Runs the built-in pick closed-loop in the simulator and records what it saw and answered.
fn canned_pick() -> (
    homie_plugin_api::SkillRequest,
    Vec<SkillObservation>,
    Vec<SkillCommand>,
) {
    let mut sim = table_scene();
    let request = sim
        .request(Action::Pick, APPLE, None, 900)
        .expect("request");
    let mut pick = Pick::new();
    pick.begin(&request).expect("begin");
    let (mut observations, mut commands) = (Vec::new(), Vec::new());
    sim.tick = 0;
    for _ in 0..request.budget_ticks {
        let observation = sim.observe(APPLE, None);
        let command = pick.step(&observation).expect("step");
        sim.apply(&command);
        observations.push(observation);
        commands.push(command.clone());
        if command.status != SkillStatus::Running {
            break;
        }
    }
    pick.end();
    (request, observations, commands)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

/// Same commands up to the last bits of floating point (the guest's libm is not the host's).
fn same_command(a: &SkillCommand, b: &SkillCommand) -> bool {
    let arm = match (a.arm, b.arm) {
        (ArmCommand::Hold, ArmCommand::Hold) => true,
        (ArmCommand::Velocity(x), ArmCommand::Velocity(y))
        | (ArmCommand::Position(x), ArmCommand::Position(y)) => {
            x.iter().zip(y.iter()).all(|(x, y)| close(*x, *y))
        }
        _ => false,
    };
    arm && close(a.base[0], b.base[0])
        && close(a.base[1], b.base[1])
        && a.gripper == b.gripper
        && a.status == b.status
}

#[test]
fn wasm_pick_gives_the_builtin_picks_commands() {
    let cache = tempdir();
    let mut skill =
        WasmSkill::load(&config("wasm-pick", &guests().pick, cache.path())).expect("load");
    assert_eq!(skill.info(), Pick::new().info());
    let (request, observations, expected) = canned_pick();
    assert_eq!(
        expected.last().map(|c| &c.status),
        Some(&SkillStatus::Done),
        "the canned attempt succeeds"
    );
    assert!(expected.len() > 20, "a real sequence: {}", expected.len());
    skill.begin(&request).expect("begin");
    for (tick, (observation, want)) in observations.iter().zip(&expected).enumerate() {
        let got = skill.step(observation).expect("step");
        assert!(
            same_command(&got, want),
            "tick {tick}: wasm {got:?} vs built-in {want:?}"
        );
    }
    skill.end();
    // Errors keep their kind across the boundary.
    let mut wrong = request.clone();
    wrong.action = Action::GoTo;
    assert!(matches!(
        skill.begin(&wrong),
        Err(PluginError::InvalidRequest(_))
    ));
}

fn models() -> Vec<ModelInfo> {
    vec![
        ModelInfo {
            name: "navigate".into(),
            actions: vec![Action::GoTo],
        },
        ModelInfo {
            name: "pick".into(),
            actions: vec![Action::Pick],
        },
    ]
}

fn plan_request(history: &[HistoryEntry]) -> PlanRequest {
    PlanRequest {
        round: history.len() as u32 + 1,
        reask: 0,
        task: "Get the apple".into(),
        inventory: vec![],
        history: history.to_vec(),
        feedback: None,
        observation: Observation {
            room: None,
            views: vec![],
            inventory: vec![],
        },
        models: models(),
        prompt: Prompt {
            system: String::new(),
            user: String::new(),
        },
        images: Vec::new(),
    }
}

#[test]
fn wasm_keypath_planner_answers_like_the_oracle() {
    let cache = tempdir();
    let mut wasm =
        WasmPlanner::load(&config("wasm-keypath", &guests().keypath, cache.path())).expect("load");
    let mut oracle = OraclePlanner::new();
    assert_eq!(wasm.info(), oracle.info());
    let start = TrialStart {
        task_id: "1".into(),
        instruction: "Get the apple".into(),
        trial: 0,
        seed: 7,
        models: models(),
        keypaths: vec![vec![
            Subtask::new(Action::GoTo, "table"),
            Subtask::new(Action::Pick, "apple"),
        ]],
        rooms: Vec::new(),
        goals: Vec::new(),
    };
    wasm.begin_trial(&start).expect("begin wasm");
    oracle.begin_trial(&start).expect("begin oracle");
    let mut history = Vec::new();
    for (round, success) in [(1, true), (2, false), (3, true), (4, true)] {
        let request = plan_request(&history);
        let want = oracle.plan(&request).expect("oracle");
        let got = wasm.plan(&request).expect("wasm");
        assert_eq!(got, want, "round {round}");
        let parsed = homie_plugin_api::text::parse_response(&got.text).expect("parseable");
        history.push(HistoryEntry {
            round,
            text: parsed.inner_text(),
            subtask: parsed.subtask(),
            success,
        });
    }
    assert!(
        wasm.plan(&plan_request(&history))
            .expect("end")
            .text
            .contains("[End]")
    );
}

#[test]
fn load_any_finds_the_kind_of_a_component() {
    let cache = tempdir();
    match load_any(&config("wasm-pick", &guests().pick, cache.path())).expect("skill") {
        WasmPlugin::Skill(skill) => assert_eq!(skill.info(), Pick::new().info()),
        WasmPlugin::Planner(_) => panic!("the pick component is a skill"),
    }
    match load_any(&config("wasm-keypath", &guests().keypath, cache.path())).expect("planner") {
        WasmPlugin::Planner(planner) => assert_eq!(planner.info(), OraclePlanner::new().info()),
        WasmPlugin::Skill(_) => panic!("the keypath component is a planner"),
    }
}

#[test]
fn a_skill_is_not_a_planner_and_garbage_is_not_a_component() {
    let cache = tempdir();
    let err = WasmPlanner::load(&config("pick", &guests().pick, cache.path()))
        .expect_err("not a planner");
    assert!(matches!(err, WasmError::NotAPlugin { .. }), "{err}");
    let garbage = cache.path().join("garbage.wasm");
    std::fs::write(&garbage, b"\0asm not really").expect("write");
    let err = WasmSkill::load(&config("garbage", &garbage, cache.path())).expect_err("garbage");
    assert!(matches!(err, WasmError::Compile { .. }), "{err}");
    let err = WasmSkill::load(&config(
        "missing",
        &cache.path().join("none.wasm"),
        cache.path(),
    ))
    .expect_err("missing");
    assert!(matches!(err, WasmError::Read { .. }), "{err}");
}

#[test]
fn wrong_api_version_is_a_clear_error() {
    let cache = tempdir();
    let cfg = config("old-plugin", &guests().wrong_api, cache.path());
    let err = WasmSkill::load(&cfg).expect_err("rejected");
    assert!(matches!(err, WasmError::ApiMismatch { .. }), "{err}");
    let text = err.to_string();
    assert!(
        text.contains("99.0") && text.contains(&API_VERSION.to_string()),
        "{text}"
    );
    assert!(matches!(load_any(&cfg), Err(WasmError::ApiMismatch { .. })));
}

#[test]
fn bad_limits_are_rejected() {
    let cache = tempdir();
    let mut cfg = config("fault", &guests().fault, cache.path());
    cfg.limits.memory_bytes = WasmLimits::MAX_MEMORY_BYTES + 1;
    assert!(matches!(
        WasmSkill::load(&cfg),
        Err(WasmError::Limits { .. })
    ));
    cfg.limits = WasmLimits {
        fuel_per_call: 0,
        ..WasmLimits::default()
    };
    assert!(matches!(
        WasmSkill::load(&cfg),
        Err(WasmError::Limits { .. })
    ));
}

/// An observation with the given tick (the fault fixture misbehaves by tick).
fn tick(n: u32) -> SkillObservation {
    let mut observation = table_scene().observe(APPLE, None);
    observation.tick = n;
    observation
}

/// The fixture's step count, reported at tick 5 (1 on a fresh instance).
fn steps(skill: &mut WasmSkill) -> String {
    match skill.step(&tick(5)).expect("tick 5 answers").status {
        SkillStatus::Failed(reason) => reason,
        other => panic!("unexpected {other:?}"),
    }
}

fn fault(limits: WasmLimits, cache: &Path) -> WasmSkill {
    let mut cfg = config("fault", &guests().fault, cache);
    cfg.limits = limits;
    let mut skill = WasmSkill::load(&cfg).expect("load");
    let request = table_scene()
        .request(Action::Pick, APPLE, None, 10)
        .expect("request");
    skill.begin(&request).expect("begin");
    skill
}

/// Runs a misbehaving tick: it must fail with `words` in the reason, kill the instance, and
/// leave the next call working on a fresh one.
fn fails_only_that_call(skill: &mut WasmSkill, bad_tick: u32, words: &str) -> Duration {
    assert_eq!(steps(skill), "steps=1");
    assert_eq!(steps(skill), "steps=2");
    let started = Instant::now();
    let err = skill.step(&tick(bad_tick)).expect_err("the call fails");
    let elapsed = started.elapsed();
    let text = err.to_string();
    assert!(matches!(err, PluginError::Internal(_)), "{text}");
    assert!(text.contains(words), "tick {bad_tick}: {text}");
    assert!(text.contains("step"), "{text}");
    assert!(
        !skill.channel().is_instantiated(),
        "the trapped instance is discarded"
    );
    assert_eq!(
        steps(skill),
        "steps=1",
        "the next call runs on a fresh instance"
    );
    assert_eq!(
        skill.step(&tick(0)).expect("idle").status,
        SkillStatus::Running
    );
    elapsed
}

#[test]
fn a_guest_panic_fails_only_that_call() {
    let cache = tempdir();
    let mut skill = fault(WasmLimits::default(), cache.path());
    fails_only_that_call(&mut skill, 1, "unreachable");
}

#[test]
fn an_infinite_loop_is_stopped_by_the_deadline() {
    let cache = tempdir();
    let limits = WasmLimits {
        call_deadline_ms: 50,
        fuel_per_call: u64::MAX / 2,
        ..WasmLimits::default()
    };
    let mut skill = fault(limits, cache.path());
    let elapsed = fails_only_that_call(&mut skill, 2, "deadline of 50 ms");
    assert!(elapsed < Duration::from_secs(2), "stopped in {elapsed:?}");
}

#[test]
fn an_infinite_loop_is_stopped_by_fuel() {
    let cache = tempdir();
    let limits = WasmLimits {
        call_deadline_ms: 60_000,
        fuel_per_call: 20_000_000,
        ..WasmLimits::default()
    };
    let mut skill = fault(limits, cache.path());
    fails_only_that_call(&mut skill, 2, "out of fuel");
}

#[test]
fn unbounded_allocation_is_stopped_by_the_memory_cap() {
    let cache = tempdir();
    let limits = WasmLimits {
        memory_bytes: 32 << 20,
        ..WasmLimits::default()
    };
    let mut skill = fault(limits, cache.path());
    fails_only_that_call(&mut skill, 3, "memory cap of 33554432 bytes");
}

#[test]
fn unbounded_recursion_is_stopped() {
    // Rust's wasm32 stack lives in linear memory: overflowing it is an out-of-bounds access.
    let cache = tempdir();
    let mut skill = fault(WasmLimits::default(), cache.path());
    fails_only_that_call(&mut skill, 4, "out of bounds memory access");
}

#[test]
fn a_guest_error_keeps_the_instance() {
    let cache = tempdir();
    let mut skill = fault(WasmLimits::default(), cache.path());
    assert_eq!(steps(&mut skill), "steps=1");
    let err = skill.step(&tick(6)).expect_err("refused");
    assert!(err.to_string().contains("refused"), "{err}");
    assert!(skill.channel().is_instantiated());
    assert_eq!(steps(&mut skill), "steps=3", "same instance");
}

fn cached_files(cache: &Path) -> Vec<std::path::PathBuf> {
    let Ok(entries) = std::fs::read_dir(cache.join("wasm")) else {
        return Vec::new();
    };
    let mut files: Vec<_> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "cwasm"))
        .collect();
    files.sort();
    files
}

#[test]
fn the_second_load_hits_the_cache_and_corruption_falls_back_to_compiling() {
    let cache = tempdir();
    let cfg = config("wasm-keypath", &guests().keypath, cache.path());
    let first = WasmPlanner::load(&cfg).expect("first load");
    assert!(!first.channel().loaded_from_cache());
    let files = cached_files(cache.path());
    assert_eq!(files.len(), 1, "{files:?}");
    let second = WasmPlanner::load(&cfg).expect("second load");
    assert!(second.channel().loaded_from_cache());
    assert_eq!(cached_files(cache.path()), files);

    // Corrupt the compiled code: the load compiles again (and rewrites the cache).
    let mut data = std::fs::read(&files[0]).expect("read");
    let middle = data.len() / 2;
    for byte in &mut data[middle..middle + 64] {
        *byte ^= 0x5a;
    }
    std::fs::write(&files[0], &data).expect("corrupt");
    let mut third = WasmPlanner::load(&cfg).expect("load after corruption");
    assert!(!third.channel().loaded_from_cache());
    assert!(third.plan(&plan_request(&[])).is_ok());
    assert!(
        WasmPlanner::load(&cfg)
            .expect("fourth")
            .channel()
            .loaded_from_cache()
    );

    // Truncated to nothing: the same.
    std::fs::write(&files[0], b"").expect("truncate");
    assert!(
        !WasmPlanner::load(&cfg)
            .expect("after truncation")
            .channel()
            .loaded_from_cache()
    );

    // A cache directory that cannot be created: compile, no error.
    let blocker = cache.path().join("a-file");
    std::fs::write(&blocker, b"x").expect("write");
    let cfg = config("wasm-keypath", &guests().keypath, &blocker);
    assert!(
        !WasmPlanner::load(&cfg)
            .expect("uncacheable")
            .channel()
            .loaded_from_cache()
    );
}
