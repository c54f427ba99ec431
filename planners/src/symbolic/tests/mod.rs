//! The symbolic planner against a small symbolic home (`home`) that checks subtasks like the
//! host (in EMMOE's order, with its feedback sentences) and can be told to fail some of them.
//!
//! The tests are grouped like the decisions: delivering and fetching (`deliver`), exploring
//! (`explore`), and recovering from failures (`recovery`); the goals' order, ending and the
//! planner's bookkeeping are tested here.

mod deliver;
mod explore;
mod home;
mod recovery;

use super::*;
use home::{Home, home};
use homie_plugin_api::text::parse_response;
use homie_plugin_api::{GoalKind, HistoryEntry, Prompt};

fn models() -> Vec<ModelInfo> {
    vec![
        ModelInfo {
            name: "navigate".into(),
            actions: vec![Action::GoTo],
        },
        ModelInfo {
            name: "manipulate".into(),
            actions: vec![Action::Pick, Action::Put, Action::Open, Action::Close],
        },
    ]
}

fn goal(kind: GoalKind, objects: &[&str], place: Option<&str>) -> Goal {
    Goal {
        kind,
        objects: objects.iter().map(|s| s.to_string()).collect(),
        place: place.map(str::to_string),
    }
}

fn on(objects: &[&str], place: &str) -> Goal {
    goal(GoalKind::On, objects, Some(place))
}

fn inside(objects: &[&str], place: &str) -> Goal {
    goal(GoalKind::In, objects, Some(place))
}

fn start(instruction: &str, goals: Vec<Goal>, rooms: &[String]) -> TrialStart {
    TrialStart {
        task_id: "t".into(),
        instruction: instruction.into(),
        trial: 0,
        seed: 1,
        models: models(),
        keypaths: Vec::new(),
        rooms: rooms.to_vec(),
        goals,
    }
}

/// A planner in a trial of the home, with the rounds played so far.
struct Trial {
    planner: SymbolicPlanner,
    history: Vec<HistoryEntry>,
}

impl Trial {
    /// Begins a trial of `instruction` with `goals` in the rooms of `home`.
    fn begin(home: &Home, instruction: &str, goals: Vec<Goal>) -> Trial {
        let mut planner = SymbolicPlanner::new();
        planner
            .begin_trial(&start(instruction, goals, &home.rooms))
            .expect("begin");
        Trial {
            planner,
            history: Vec::new(),
        }
    }

    /// Records the next round: `subtask` and whether it succeeded.
    fn played(&mut self, subtask: Subtask, success: bool) {
        self.history.push(HistoryEntry {
            round: self.round(),
            text: subtask.inner_text(),
            subtask: Some(subtask),
            success,
        });
    }

    /// The number of the next round.
    fn round(&self) -> u32 {
        self.history.len() as u32 + 1
    }

    /// The request for the next round, with `feedback` on the last one, observing `home`.
    fn request(&self, home: &Home, feedback: Option<&str>) -> PlanRequest {
        let observation = home.observation();
        PlanRequest {
            round: self.round(),
            reask: 0,
            task: String::new(),
            inventory: observation.inventory.clone(),
            history: self.history.clone(),
            feedback: feedback.map(str::to_string),
            observation,
            models: models(),
            prompt: Prompt {
                system: String::new(),
                user: String::new(),
            },
            images: Vec::new(),
        }
    }

    /// The planner's decision for the next round.
    fn next(&mut self, home: &Home, feedback: Option<&str>) -> Decision {
        let request = self.request(home, feedback);
        self.planner.next(&request)
    }
}

/// A finished run: the subtasks as written (`[Go to, apple]`), whether the last was End, and
/// whether every goal held at the end.
struct Run {
    subtasks: Vec<String>,
    ended: bool,
    goals_hold: bool,
    answers: Vec<String>,
}

fn run(home: &mut Home, instruction: &str, goals: Vec<Goal>, max_rounds: u32) -> Run {
    let mut trial = Trial::begin(home, instruction, goals.clone());
    let mut feedback: Option<String> = None;
    let mut answers = Vec::new();
    let mut ended = false;
    for _ in 1..=max_rounds {
        let answer = trial
            .planner
            .plan(&trial.request(home, feedback.as_deref()))
            .expect("plan")
            .text;
        let parsed = parse_response(&answer).expect("the answer parses");
        let subtask = parsed.subtask().expect("a valid subtask");
        let action_model =
            SymbolicPlanner::model_for(&models(), subtask.action).map(str::to_string);
        assert_eq!(parsed.model, action_model, "{answer}");
        answers.push(answer);
        if subtask.action == Action::End {
            ended = true;
            trial.played(subtask, true);
            break;
        }
        let outcome = home.execute(&subtask);
        feedback = outcome.clone().err();
        trial.played(subtask, outcome.is_ok());
    }
    Run {
        subtasks: trial
            .history
            .iter()
            .map(|e| {
                let mark = if e.success { "" } else { " (fail)" };
                format!("[{}]{mark}", e.text)
            })
            .collect(),
        ended,
        goals_hold: goals.iter().all(|g| home.holds(g)),
        answers,
    }
}

#[test]
fn info_is_goal_informed_but_not_privileged() {
    let info = SymbolicPlanner::new().info();
    assert_eq!(info.name, "symbolic");
    assert!(!info.privileged);
    assert!(info.goal_informed);
    assert_eq!(info.api_version, API_VERSION);
}

#[test]
fn closes_a_container_as_soon_as_no_other_goal_needs_it() {
    let mut h = home();
    let r = run(
        &mut h,
        "Put the apple in the fridge and close it, and leave the pillow on the coffee table.",
        vec![
            inside(&["apple"], "fridge"),
            goal(GoalKind::Closed, &["fridge"], None),
            on(&["pillow"], "coffee_table"),
        ],
        30,
    );
    assert_eq!(
        r.subtasks,
        [
            "[Go to, kitchen]",
            "[Go to, fridge]",
            "[Open, fridge]",
            "[Go to, apple]",
            "[Pick, apple]",
            "[Go to, fridge]",
            "[Put, apple, fridge]",
            "[Close, fridge]",
            "[Go to, pillow]",
            "[Pick, pillow]",
            "[Go to, coffee_table]",
            "[Put, pillow, coffee_table]",
            "[End]"
        ]
    );
    assert!(r.goals_hold);
}

#[test]
fn open_closed_and_held_goals() {
    let mut h = home();
    let r = run(
        &mut h,
        "Open the fridge and hold the apple.",
        vec![
            goal(GoalKind::Held, &["apple"], None),
            goal(GoalKind::Open, &["fridge"], None),
        ],
        20,
    );
    // The held goal waits until the hand is no longer needed.
    assert_eq!(
        r.subtasks,
        [
            "[Go to, kitchen]",
            "[Go to, fridge]",
            "[Open, fridge]",
            "[Go to, apple]",
            "[Pick, apple]",
            "[End]"
        ]
    );
    assert!(r.goals_hold);
}

#[test]
fn ends_at_once_when_the_goals_already_hold() {
    let mut h = home();
    let r = run(
        &mut h,
        "Make sure the pillow is on the sofa.",
        vec![on(&["pillow"], "sofa")],
        20,
    );
    assert_eq!(r.subtasks, ["[End]"]);
    let r = run(&mut h, "Nothing.", vec![], 20);
    assert_eq!(r.subtasks, ["[End]"]);
    assert!(r.answers[0].contains("no goal"), "{}", r.answers[0]);
}

#[test]
fn the_robot_goes_where_the_instruction_says_at_the_end() {
    let mut h = home();
    let r = run(
        &mut h,
        "Put the remote on the sofa, then go to the kitchen.",
        vec![on(&["remote"], "sofa")],
        20,
    );
    assert_eq!(
        &r.subtasks[3..],
        ["[Put, remote, sofa]", "[Go to, kitchen]", "[End]"].as_slice()
    );
}

#[test]
fn is_deterministic() {
    let goals = vec![
        inside(&["apple"], "fridge"),
        goal(GoalKind::Closed, &["fridge"], None),
        on(&["milk", "juice"], "coffee_table"),
    ];
    let first = run(&mut home(), "Mixed task.", goals.clone(), 40);
    let second = run(&mut home(), "Mixed task.", goals, 40);
    assert_eq!(first.answers, second.answers);
    assert!(first.goals_hold && first.ended, "{:?}", first.subtasks);
}

#[test]
fn a_new_trial_forgets_the_last_one() {
    let mut h = home();
    let goals = vec![on(&["remote"], "sofa")];
    let mut trial = Trial::begin(&h, "Remote on the sofa.", goals.clone());
    h.room = "kitchen".into();
    trial.next(&h, None);
    assert!(trial.planner.belief().get("apple").is_some());
    trial
        .planner
        .begin_trial(&start("Remote on the sofa.", goals, &h.rooms))
        .expect("begin");
    assert!(trial.planner.belief().objects.is_empty());
    assert_eq!(trial.planner.goals().len(), 1);
}

#[test]
fn the_room_to_end_in_is_read_from_the_instruction() {
    let rooms: Vec<String> = ["kitchen", "living_room", "bedroom"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let cases = [
        ("Then wait in the bedroom.", Some("bedroom")),
        (
            "Put the laptop away, then go to the living room.",
            Some("living_room"),
        ),
        (
            "... and then wait for me in the living room?",
            Some("living_room"),
        ),
        ("Bring it to the kitchen table.", None),
        ("I'm working in the bedroom.", None),
    ];
    for (instruction, expected) in cases {
        assert_eq!(
            decide::final_room(instruction, &rooms).map(String::as_str),
            expected,
            "{instruction}"
        );
    }
}
