//! The ABI from both sides: tables made by the guest half driven by the host half.

use super::host::{error_message, take_bytes};
use super::*;
use crate::protocol::Method;
use crate::{
    API_VERSION, Action, ApiVersion, PlanResponse, PlannerInfo, SkillCommand, SkillInfo,
    SkillStatus,
};
use crate::{PlanRequest, Planner, PluginError, Skill, SkillObservation, SkillRequest, TrialStart};

/// Panics in `step` at tick 1, fails with `Exhausted` at tick 2, else echoes the tick.
#[derive(Default)]
struct Echo {
    begun: bool,
}

impl Skill for Echo {
    fn info(&self) -> SkillInfo {
        SkillInfo {
            name: "echo".into(),
            version: "1.2.3".into(),
            api_version: API_VERSION,
            actions: vec![Action::Pick, Action::GoTo],
            perception: false,
            camera: None,
            profiles: Vec::new(),
        }
    }
    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
        if request.attempt > 5 {
            return Err(PluginError::InvalidRequest("too many attempts".into()));
        }
        self.begun = true;
        Ok(())
    }
    fn step(&mut self, observation: &SkillObservation) -> Result<SkillCommand, PluginError> {
        match observation.tick {
            1 => panic!("echo exploded at tick {}", observation.tick),
            2 => Err(PluginError::Exhausted("tired".into())),
            tick => Ok(SkillCommand {
                base: [f64::from(tick), -0.5],
                status: if self.begun {
                    SkillStatus::Failed(format!("tick {tick} ✓"))
                } else {
                    SkillStatus::Running
                },
                ..SkillCommand::idle()
            }),
        }
    }
}

#[derive(Default)]
struct Constant;

impl Planner for Constant {
    fn info(&self) -> PlannerInfo {
        PlannerInfo {
            name: "constant".into(),
            version: "0".into(),
            api_version: API_VERSION,
            privileged: true,
            goal_informed: false,
        }
    }
    fn begin_trial(&mut self, start: &TrialStart) -> Result<(), PluginError> {
        if start.seed == 13 {
            panic!("unlucky seed");
        }
        Ok(())
    }
    fn plan(&mut self, request: &PlanRequest) -> Result<PlanResponse, PluginError> {
        Ok(PlanResponse::text(format!(
            "round {}: {}",
            request.round, request.task
        )))
    }
}

#[derive(Default)]
struct Fragile;

impl Skill for Fragile {
    fn info(&self) -> SkillInfo {
        panic!("no info today")
    }
    fn begin(&mut self, _: &SkillRequest) -> Result<(), PluginError> {
        Ok(())
    }
    fn step(&mut self, _: &SkillObservation) -> Result<SkillCommand, PluginError> {
        Ok(SkillCommand::idle())
    }
}

static ECHO: HomiePluginTable = skill_table::<Echo>();
static CONSTANT: HomiePluginTable = planner_table::<Constant>();
static FRAGILE: HomiePluginTable = skill_table::<Fragile>();

fn instance(table: &'static HomiePluginTable) -> PluginInstance {
    // SAFETY: the tables come from `skill_table` / `planner_table`.
    unsafe { PluginInstance::new(table) }.expect("instance")
}

fn observation(tick: u32) -> SkillObservation {
    let arm = vec![0.0; crate::kinematics::ARM_DOF];
    let json = serde_json::json!({
        "tick": tick, "base": [0.0, 0.0, 0.0], "base_velocity": [0.0, 0.0],
        "arm": arm, "grasp_point": [0.0, 0.0, 1.0],
        "gripper": {"closed": false, "holding": null, "handle": null},
        "target": {"position": [1.0, 2.0, 0.5], "yaw": 0.0, "joint_position": null, "handle": null},
        "place": null,
        "lidar": {"angle_min": 0.0, "angle_increment": 0.1, "max_range": 5.0, "ranges": [1.0, 2.5]}
    });
    serde_json::from_value(json).expect("observation")
}

#[test]
fn tables_describe_their_kind_and_versions() {
    assert_eq!(ECHO.abi_version, HOMIE_ABI_VERSION);
    assert_eq!(ECHO.kind, HOMIE_KIND_SKILL);
    assert_eq!(CONSTANT.kind, HOMIE_KIND_PLANNER);
    assert_eq!(
        ApiVersion {
            major: ECHO.api_major,
            minor: ECHO.api_minor
        },
        API_VERSION
    );
}

#[test]
fn skill_messages_round_trip_as_json() {
    let mut echo = instance(&ECHO);
    let info: SkillInfo = echo.call::<(), _>(Method::Info, None).expect("info");
    assert_eq!(info, Echo::default().info());
    let command: SkillCommand = echo
        .call(Method::Step, Some(&observation(7)))
        .expect("step");
    assert_eq!(command.base, [7.0, -0.5]);
    assert_eq!(command.status, SkillStatus::Running);
    let raw = echo
        .call_bytes(
            Method::Step,
            &serde_json::to_vec(&observation(3)).expect("json"),
        )
        .expect("step");
    let text = String::from_utf8(raw).expect("utf-8");
    assert!(text.contains(r#""status":{"status":"running"}"#), "{text}");
    echo.call::<(), ()>(Method::End, None).expect("end");
}

#[test]
fn planner_messages_round_trip_as_json() {
    let mut planner = instance(&CONSTANT);
    let info: PlannerInfo = planner.call::<(), _>(Method::Info, None).expect("info");
    assert!(info.privileged);
    let request: PlanRequest = serde_json::from_value(serde_json::json!({
        "round": 4, "reask": 0, "task": "tidy up ünïcode", "inventory": [], "history": [],
        "feedback": null, "observation": {"room": null, "views": [], "inventory": []},
        "models": [], "prompt": {"system": "s", "user": "u"}
    }))
    .expect("request");
    let response: PlanResponse = planner.call(Method::Plan, Some(&request)).expect("plan");
    assert_eq!(response.text, "round 4: tidy up ünïcode");
}

#[test]
fn panics_become_errors_and_the_instance_stays_callable() {
    let mut echo = instance(&ECHO);
    let error = echo
        .call::<_, SkillCommand>(Method::Step, Some(&observation(1)))
        .expect_err("panics");
    assert_eq!(error, CallError::Panic("echo exploded at tick 1".into()));
    let command: SkillCommand = echo
        .call(Method::Step, Some(&observation(0)))
        .expect("still callable");
    assert_eq!(command.base[0], 0.0);

    let mut planner = instance(&CONSTANT);
    let start: TrialStart = serde_json::from_value(serde_json::json!({
        "task_id": "t", "instruction": "i", "trial": 0, "seed": 13, "models": [], "keypaths": []
    }))
    .expect("start");
    let error = planner
        .call::<_, ()>(Method::BeginTrial, Some(&start))
        .expect_err("panics");
    assert_eq!(error, CallError::Panic("unlucky seed".into()));

    let mut fragile = instance(&FRAGILE);
    let error = fragile
        .call::<(), SkillInfo>(Method::Info, None)
        .expect_err("panics");
    assert_eq!(error, CallError::Panic("no info today".into()));
}

#[test]
fn plugin_errors_keep_their_kind() {
    let mut echo = instance(&ECHO);
    let error = echo
        .call::<_, SkillCommand>(Method::Step, Some(&observation(2)))
        .expect_err("exhausted");
    assert_eq!(
        error,
        CallError::Plugin(PluginError::Exhausted("tired".into()))
    );
    assert_eq!(error.to_string(), "exhausted: tired");
}

#[test]
fn bad_requests_and_unknown_methods_are_reported() {
    let mut echo = instance(&ECHO);
    let error = echo
        .call_bytes(Method::Step, b"{not json")
        .expect_err("bad request");
    assert!(
        matches!(&error, CallError::BadRequest(m) if m.contains("cannot decode")),
        "{error}"
    );
    let error = echo
        .call_bytes(Method::Plan, b"")
        .expect_err("not a skill method");
    assert!(matches!(error, CallError::UnknownMethod(_)), "{error}");
    let mut planner = instance(&CONSTANT);
    let error = planner
        .call_bytes(Method::Step, b"")
        .expect_err("not a planner method");
    assert!(matches!(error, CallError::UnknownMethod(_)), "{error}");
}

#[test]
fn null_pointers_are_refused_not_dereferenced() {
    let call = ECHO.call.expect("call");
    let mut response = HomieBytes::empty();
    // SAFETY: a null instance is part of the contract's checked inputs; `response` is valid.
    let status = unsafe {
        call(
            std::ptr::null_mut(),
            HOMIE_METHOD_INFO,
            std::ptr::null(),
            0,
            &mut response,
        )
    };
    assert_eq!(status, HOMIE_STATUS_BAD_REQUEST);
    let free = ECHO.free_bytes.expect("free");
    // SAFETY: `response` was just returned by this table.
    let message = unsafe { take_bytes(response, free) };
    assert_eq!(error_message(&message), "null instance");
    let create = ECHO.create.expect("create");
    // SAFETY: null out-pointers are checked by `create`.
    let status = unsafe { create(std::ptr::null_mut(), std::ptr::null_mut()) };
    assert_eq!(status, HOMIE_STATUS_BAD_REQUEST);
}

#[test]
fn tables_with_missing_functions_are_refused() {
    static BROKEN: HomiePluginTable = HomiePluginTable {
        call: None,
        ..skill_table::<Echo>()
    };
    // SAFETY: the table's other functions come from `skill_table`.
    let error = unsafe { PluginInstance::new(&BROKEN) }.expect_err("no call");
    assert_eq!(error, CallError::Protocol("the table has no `call`".into()));
}

#[test]
fn the_abi_numbers_stay_what_version_1_says() {
    let methods = [
        HOMIE_METHOD_INFO,
        HOMIE_METHOD_BEGIN_TRIAL,
        HOMIE_METHOD_PLAN,
        HOMIE_METHOD_BEGIN,
        HOMIE_METHOD_STEP,
        HOMIE_METHOD_END,
    ];
    assert_eq!(methods, [1, 2, 3, 4, 5, 6]);
    assert_eq!((HOMIE_KIND_PLANNER, HOMIE_KIND_SKILL), (1, 2));
    let statuses = [
        HOMIE_STATUS_OK,
        HOMIE_STATUS_INVALID_REQUEST,
        HOMIE_STATUS_INTERNAL,
        HOMIE_STATUS_EXHAUSTED,
        HOMIE_STATUS_PANIC,
        HOMIE_STATUS_BAD_REQUEST,
        HOMIE_STATUS_UNKNOWN_METHOD,
    ];
    assert_eq!(statuses, [0, 1, 2, 3, 4, 5, 6]);
}

#[test]
fn an_unknown_method_number_is_refused() {
    let (create, call) = (ECHO.create.expect("create"), ECHO.call.expect("call"));
    let (free, destroy) = (
        ECHO.free_bytes.expect("free"),
        ECHO.destroy.expect("destroy"),
    );
    let mut instance: *mut std::ffi::c_void = std::ptr::null_mut();
    let mut error = HomieBytes::empty();
    // SAFETY: both out-pointers are valid locals.
    assert_eq!(
        unsafe { create(&mut instance, &mut error) },
        HOMIE_STATUS_OK
    );
    let mut response = HomieBytes::empty();
    // SAFETY: a live instance, an empty request and a valid out-pointer.
    let status = unsafe { call(instance, 99, std::ptr::null(), 0, &mut response) };
    assert_eq!(status, HOMIE_STATUS_UNKNOWN_METHOD);
    // SAFETY: `response` was just returned by this table.
    let message = error_message(&unsafe { take_bytes(response, free) });
    assert_eq!(message, "a skill has no method 99");
    // SAFETY: the instance came from `create` and is destroyed once.
    unsafe { destroy(instance) };
}
