//! The conventions between skills, as the contract states them (API 0.6): Go to's admissible end
//! poses, a door's or drawer's opening direction, a drawer floor's `on_link`; and the
//! conformance checks that hold a skill to them.

use homie::conformance::{Budgets, Verdict, check_skill, micro_scene};
use homie::ground::resolve;
use homie::pipeline::checks::Grounded;
use homie::pipeline::execute::{ExecutionLimits, execute};
use homie::pipeline::verify::{Baseline, SuccessCriteria, verify};
use homie::world::{Profile, World};
use homie_plugin_api::{
    Action, MAX_VIEWPOINTS, ObservationMode, PluginError, RobotSpec, Skill, SkillCommand,
    SkillInfo, SkillObservation, SkillRequest, Subtask,
};
use std::sync::Arc;

/// The micro-scene's start: in the room, between the table and the drawer.
const IN_ROOM: [f64; 3] = [4.0, 2.5, 0.0];

/// A Go to skill that keeps the request it is given and gives up at once; it takes the
/// perception observation under the perception setting.
#[derive(Default)]
struct Probe {
    requests: Vec<SkillRequest>,
}

impl Skill for Probe {
    fn info(&self) -> SkillInfo {
        SkillInfo {
            perception: true,
            ..SkillInfo::new("probe", "0", vec![Action::GoTo])
        }
    }

    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
        self.requests.push(request.clone());
        Ok(())
    }

    fn step(&mut self, _: &SkillObservation) -> Result<SkillCommand, PluginError> {
        Ok(SkillCommand::failed("probing"))
    }
}

fn grounded(world: &World, subtask: &Subtask) -> Grounded {
    Grounded {
        subtask: subtask.clone(),
        target: subtask.target.as_deref().and_then(|t| resolve(world, t)),
        place: subtask.place.as_deref().and_then(|p| resolve(world, p)),
        model: None,
    }
}

fn one_attempt() -> ExecutionLimits {
    ExecutionLimits {
        attempts: 1,
        ..ExecutionLimits::default()
    }
}

/// The Go to request for `target` from `start` under `profile`.
fn go_to_request(target: &str, start: [f64; 3], profile: Profile) -> SkillRequest {
    let scene = Arc::new(micro_scene().expect("the micro-scene loads"));
    let mut world = World::with_settings(scene, RobotSpec::default(), start, profile.settings(), 5);
    let mut probe = Probe::default();
    let subtask = grounded(&world, &Subtask::new(Action::GoTo, target));
    execute(
        &mut world,
        &mut probe,
        "probe",
        &subtask,
        &one_attempt(),
        SuccessCriteria::default(),
        1,
    );
    probe.requests.pop().expect("the probe was begun")
}

/// Runs `subtask` with the built-in skill for its action in `world`; whether it succeeded.
fn builtin(world: &mut World, subtask: &Subtask) -> bool {
    let name = match subtask.action {
        Action::GoTo => "navigate",
        other => other.lower(),
    };
    let mut skill = homie_skills::builtin_skill(name).expect("a built-in");
    let grounded = grounded(world, subtask);
    execute(
        world,
        skill.as_mut(),
        name,
        &grounded,
        &one_attempt(),
        SuccessCriteria::default(),
        3,
    )
    .success
}

#[test]
fn every_viewpoint_passes_go_to_and_the_best_hands_over_to_the_built_in_skills() {
    let scene = Arc::new(micro_scene().expect("the micro-scene loads"));
    let cases = [
        ("table", Some(Subtask::new(Action::Pick, "block"))),
        ("drawer", Some(Subtask::new(Action::Open, "drawer"))),
        ("cupboard", Some(Subtask::new(Action::Open, "cupboard"))),
        ("hall", None),
    ];
    for (target, next) in cases {
        let request = go_to_request(target, IN_ROOM, Profile::Emmoe);
        let views = &request.target.viewpoints;
        assert!(
            !views.is_empty() && views.len() <= MAX_VIEWPOINTS,
            "{target}: {views:?}"
        );
        for view in views {
            let world = World::new(Arc::clone(&scene), RobotSpec::default(), *view);
            let id = resolve(&world, target).expect("the target");
            let verdict = verify(
                &world,
                Action::GoTo,
                id,
                None,
                Baseline::of(&world, id),
                SuccessCriteria::default(),
            );
            assert_eq!(verdict, Ok(()), "{target}: from the viewpoint {view:?}");
        }
        if let Some(next) = next {
            let mut world = World::new(Arc::clone(&scene), RobotSpec::default(), views[0]);
            assert!(builtin(&mut world, &next), "{next} from {:?}", views[0]);
        }
    }
}

#[test]
fn viewpoints_are_for_go_to_under_the_privileged_observation_only() {
    let request = go_to_request("safe", IN_ROOM, Profile::Emmoe);
    assert!(
        request.target.viewpoints.is_empty(),
        "the walled-in safe has no reachable viewpoint: {:?}",
        request.target.viewpoints
    );
    let request = go_to_request("table", IN_ROOM, Profile::Perception);
    assert_eq!(request.observation, ObservationMode::Perception);
    assert!(request.target.viewpoints.is_empty());
    let scene = Arc::new(micro_scene().expect("the micro-scene loads"));
    let world = World::new(scene, RobotSpec::default(), IN_ROOM);
    let table = resolve(&world, "table").expect("the table");
    assert!(world.target_info(table).viewpoints.is_empty());
}

#[test]
fn doors_and_drawers_say_which_way_they_open_and_drawer_floors_are_on_their_link() {
    let scene = Arc::new(micro_scene().expect("the micro-scene loads"));
    let world = World::new(scene, RobotSpec::default(), IN_ROOM);
    let info = |name| world.target_info(resolve(&world, name).expect(name));
    // The stand's drawer slides out towards +y; the cupboard's door faces -x.
    let drawer = info("drawer");
    let front = drawer
        .joint
        .as_ref()
        .and_then(|j| j.front)
        .expect("a front");
    assert!(
        front[0].abs() < 1e-4 && (front[1] - 1.0).abs() < 1e-4,
        "{front:?}"
    );
    assert!(drawer.surfaces.iter().all(|s| s.on_link && s.inside));
    let cupboard = info("cupboard");
    let front = cupboard
        .joint
        .as_ref()
        .and_then(|j| j.front)
        .expect("a front");
    // A door's is the way its handle starts to swing: out of the cupboard, a few degrees off
    // the panel's normal since the handle stands proud of the panel.
    assert!(front[0] < -0.99 && front[1].abs() < 0.1, "{front:?}");
    assert!(cupboard.surfaces.iter().all(|s| !s.on_link && s.inside));
    assert!(info("table").joint.is_none());
}

/// The built-in Go to, told nothing of a target's door or drawer and given no viewpoints: it
/// stops at the nearest free place 0.40–0.75 m from the footprint, whichever side that is.
/// Its Go to succeeds; the built-in Open from there may not.
struct Jointless(Box<dyn Skill>);

impl Skill for Jointless {
    fn info(&self) -> SkillInfo {
        SkillInfo::new("jointless", "0", vec![Action::GoTo])
    }

    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
        let mut request = request.clone();
        request.target.joint = None;
        request.target.viewpoints.clear();
        self.0.begin(&request)
    }

    fn step(&mut self, obs: &SkillObservation) -> Result<SkillCommand, PluginError> {
        self.0.step(obs)
    }
}

#[test]
fn conformance_fails_a_go_to_that_stops_where_the_built_in_skills_cannot_take_over() {
    let mut skill = Jointless(homie_skills::builtin_skill("navigate").expect("navigate"));
    let report = check_skill(&mut skill, &Budgets::default());
    let check = report
        .checks
        .iter()
        .find(|c| c.name == "replace one skill")
        .unwrap_or_else(|| panic!("no hand-over check: {}", report.table()));
    assert_eq!(check.verdict, Verdict::Fail, "{}", report.table());
    assert!(
        check.detail.contains("after the plugin's [Go to, "),
        "{}",
        check.detail
    );
    assert!(!report.passed);
    // With the viewpoints it was given, the same skill hands over cleanly.
    let mut navigate = homie_skills::builtin_skill("navigate").expect("navigate");
    let report = check_skill(navigate.as_mut(), &Budgets::default());
    assert!(report.passed, "{}", report.table());
}
