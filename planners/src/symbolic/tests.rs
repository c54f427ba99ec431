//! The symbolic planner against a small symbolic home that checks subtasks like the host (in
//! EMMOE's order, with its feedback sentences) and can be told to fail some of them.

use super::*;
use homie_plugin_api::text::parse_response;
use homie_plugin_api::{
    GoalKind, HistoryEntry, Observation, OpenState, Prompt, Relation, SeenObject, Support, View,
    ViewDirection,
};
use std::collections::BTreeMap;

#[derive(Debug, Clone)]
struct Thing {
    name: String,
    room: String,
    openable: bool,
    open: bool,
    container: bool,
    graspable: bool,
    support: Option<(Relation, String)>,
}

/// How an injected failure fails.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Fault {
    TimeOut,
    TooDifficult,
    Missing,
}

#[derive(Debug, Clone)]
struct Home {
    rooms: Vec<String>,
    things: Vec<Thing>,
    room: String,
    at: Option<String>,
    held: Option<String>,
    faults: BTreeMap<(Action, String), Vec<Fault>>,
    /// Names listed in observations that the host cannot ground (F2).
    phantoms: Vec<(String, String)>,
    /// Containers whose inside does not show from where they were opened (until the robot goes
    /// to them again).
    blind: Vec<String>,
}

fn furniture(name: &str, room: &str) -> Thing {
    Thing {
        name: name.into(),
        room: room.into(),
        openable: false,
        open: false,
        container: false,
        graspable: false,
        support: None,
    }
}

fn container(name: &str, room: &str) -> Thing {
    Thing {
        openable: true,
        container: true,
        ..furniture(name, room)
    }
}

fn object(name: &str, room: &str, relation: Relation, place: &str) -> Thing {
    Thing {
        graspable: true,
        support: Some((relation, place.into())),
        ..furniture(name, room)
    }
}

/// A kitchen (counter with apple, banana and cereal, a closed fridge with milk and juice, a
/// closed drawer with a spoon, a sink, a table), a living room (sofa, coffee table with a
/// remote, a pillow on the sofa) and a study (a closed cabinet with a book); the robot starts
/// in the living room.
fn home() -> Home {
    let k = "kitchen";
    let l = "living_room";
    let s = "study";
    Home {
        rooms: vec![k.into(), l.into(), s.into()],
        things: vec![
            furniture("counter", k),
            container("fridge", k),
            container("drawer", k),
            Thing {
                openable: false,
                ..container("sink", k)
            },
            furniture("kitchen_table", k),
            furniture("sofa", l),
            furniture("coffee_table", l),
            container("cabinet", s),
            object("apple", k, Relation::On, "counter"),
            object("banana", k, Relation::On, "counter"),
            object("cereal", k, Relation::On, "counter"),
            object("milk", k, Relation::In, "fridge"),
            object("juice", k, Relation::In, "fridge"),
            object("spoon", k, Relation::In, "drawer"),
            object("remote", l, Relation::On, "coffee_table"),
            object("pillow", l, Relation::On, "sofa"),
            object("book", s, Relation::In, "cabinet"),
        ],
        room: l.into(),
        at: None,
        held: None,
        faults: BTreeMap::new(),
        phantoms: Vec::new(),
        blind: Vec::new(),
    }
}

impl Home {
    fn thing(&self, name: &str) -> Option<&Thing> {
        self.things.iter().find(|t| t.name == name)
    }

    fn thing_mut(&mut self, name: &str) -> Option<&mut Thing> {
        self.things.iter_mut().find(|t| t.name == name)
    }

    fn hidden(&self, t: &Thing) -> bool {
        self.held.as_deref() == Some(t.name.as_str())
            || t.support.as_ref().is_some_and(|(r, p)| {
                *r == Relation::In
                    && (self.thing(p).is_some_and(|c| c.openable && !c.open)
                        || self.blind.contains(p))
            })
    }

    fn distance(&self, name: &str) -> f64 {
        let Some(t) = self.thing(name) else {
            return 3.0;
        };
        if self.at.as_deref() == Some(name) {
            0.6
        } else if t
            .support
            .as_ref()
            .is_some_and(|(_, p)| self.at.as_deref() == Some(p.as_str()))
        {
            0.9
        } else {
            3.0
        }
    }

    fn observation(&self) -> Observation {
        let mut objects: Vec<SeenObject> = self
            .things
            .iter()
            .filter(|t| t.room == self.room && !self.hidden(t))
            .map(|t| SeenObject {
                name: t.name.clone(),
                category: t.name.clone(),
                state: t.openable.then_some(if t.open {
                    OpenState::Open
                } else {
                    OpenState::Closed
                }),
                support: t.support.as_ref().map(|(relation, place)| Support {
                    relation: *relation,
                    place: place.clone(),
                }),
                distance: self.distance(&t.name),
            })
            .collect();
        for (name, room) in &self.phantoms {
            if *room == self.room {
                objects.push(SeenObject {
                    name: name.clone(),
                    category: name.clone(),
                    state: None,
                    support: None,
                    distance: 0.2,
                });
            }
        }
        objects.sort_by(|a, b| a.distance.total_cmp(&b.distance).then(a.name.cmp(&b.name)));
        Observation {
            room: Some(self.room.clone()),
            views: vec![View {
                direction: ViewDirection::Front,
                objects,
            }],
            inventory: self.held.clone().into_iter().collect(),
        }
    }

    /// Executes `s` as the host would: checks, then the (possibly failing) execution.
    fn execute(&mut self, s: &Subtask) -> Result<(), String> {
        let verb = s.action.lower();
        let target = s.target.clone().unwrap_or_default();
        let place = s.place.clone().unwrap_or_default();
        if self.held.is_some() && matches!(s.action, Action::Pick | Action::Open | Action::Close) {
            return Err(format!("Unable to {verb}, the hand is full"));
        }
        if self.held.is_none() && s.action == Action::Put {
            return Err(format!("Unable to {verb}, the hand is empty"));
        }
        let closed = |t: &Thing| t.container && t.openable && !t.open;
        if s.action == Action::Put && self.thing(&place).is_some_and(closed) {
            return Err(format!(
                "Unable to {verb}, the {place} is closed, you should open it first"
            ));
        }
        if s.action == Action::Pick
            && let Some((Relation::In, c)) = self.thing(&target).and_then(|t| t.support.clone())
            && self.thing(&c).is_some_and(closed)
        {
            return Err(format!(
                "Unable to {verb}, the {c} is closed, you should open it first"
            ));
        }
        let is_room = self.rooms.contains(&target);
        if s.action != Action::End && !is_room && self.thing(&target).is_none() {
            return Err(format!(
                "{target} does not exist! Please choose another object"
            ));
        }
        match s.action {
            Action::Open | Action::Close if !self.thing(&target).is_some_and(|t| t.openable) => {
                return Err(format!(
                    "Can not {verb} {target}! Please choose another object"
                ));
            }
            Action::Pick if !self.thing(&target).is_some_and(|t| t.graspable) => {
                return Err(format!(
                    "Can not {verb} {target}! Please choose another object"
                ));
            }
            _ => {}
        }
        if !matches!(s.action, Action::GoTo | Action::End) {
            let reach = if s.action == Action::Put {
                &place
            } else {
                &target
            };
            if self.distance(reach) > 2.0 {
                return Err(format!("Unable to {verb}, the target is far away"));
            }
        }
        if let Some(faults) = self.faults.get_mut(&(s.action, target.clone()))
            && !faults.is_empty()
        {
            let fault = faults.remove(0);
            return Err(match fault {
                // A failed Go to leaves the robot where it was.
                Fault::TimeOut => format!("Unable to {verb}, time out"),
                Fault::TooDifficult => {
                    format!("Unable to {verb}, the subtask is too difficult to perform")
                }
                Fault::Missing => {
                    self.held = None;
                    if let Some(t) = self.thing_mut(&target) {
                        t.support = None;
                    }
                    format!("Unable to {verb}, and the object is missing")
                }
            });
        }
        match s.action {
            Action::GoTo => {
                if self.thing(&target).is_some_and(|t| t.open || !t.openable) {
                    self.blind.retain(|b| *b != target);
                }
                if is_room {
                    self.room = target.clone();
                } else if let Some(t) = self.thing(&target) {
                    self.room = t.room.clone();
                }
                self.at = Some(target);
            }
            Action::Pick => {
                self.held = Some(target.clone());
                if let Some(t) = self.thing_mut(&target) {
                    t.support = None;
                }
            }
            Action::Put => {
                let relation = if self.thing(&place).is_some_and(|p| p.container) {
                    Relation::In
                } else {
                    Relation::On
                };
                let room = self.room.clone();
                if let Some(t) = self.thing_mut(&target) {
                    t.support = Some((relation, place));
                    t.room = room;
                }
                self.held = None;
            }
            Action::Open | Action::Close => {
                let open = s.action == Action::Open;
                if let Some(t) = self.thing_mut(&target) {
                    t.open = open;
                }
            }
            Action::End => {}
        }
        Ok(())
    }

    /// Whether `goal` holds.
    fn holds(&self, goal: &Goal) -> bool {
        let support = |o: &String| self.thing(o).and_then(|t| t.support.clone());
        match goal.kind {
            GoalKind::On | GoalKind::In => {
                let relation = if goal.kind == GoalKind::On {
                    Relation::On
                } else {
                    Relation::In
                };
                goal.objects.iter().any(|o| {
                    support(o) == goal.place.clone().map(|p| (relation, p))
                        && self.held.as_ref() != Some(o)
                })
            }
            GoalKind::Held => goal.objects.iter().any(|o| self.held.as_ref() == Some(o)),
            GoalKind::Open => goal
                .objects
                .iter()
                .all(|o| self.thing(o).is_some_and(|t| t.open)),
            GoalKind::Closed => goal
                .objects
                .iter()
                .all(|o| self.thing(o).is_some_and(|t| !t.open)),
        }
    }
}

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

fn request(
    round: u32,
    history: &[HistoryEntry],
    feedback: Option<String>,
    observation: Observation,
) -> PlanRequest {
    PlanRequest {
        round,
        reask: 0,
        task: String::new(),
        inventory: observation.inventory.clone(),
        history: history.to_vec(),
        feedback,
        observation,
        models: models(),
        prompt: Prompt {
            system: String::new(),
            user: String::new(),
        },
        images: Vec::new(),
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
    let mut planner = SymbolicPlanner::new();
    planner
        .begin_trial(&start(instruction, goals.clone(), &home.rooms))
        .expect("begin");
    let mut history: Vec<HistoryEntry> = Vec::new();
    let mut feedback = None;
    let mut answers = Vec::new();
    let mut ended = false;
    for round in 1..=max_rounds {
        let answer = planner
            .plan(&request(
                round,
                &history,
                feedback.clone(),
                home.observation(),
            ))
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
            history.push(HistoryEntry {
                round,
                text: subtask.inner_text(),
                subtask: Some(subtask),
                success: true,
            });
            break;
        }
        let outcome = home.execute(&subtask);
        feedback = outcome.clone().err();
        history.push(HistoryEntry {
            round,
            text: subtask.inner_text(),
            subtask: Some(subtask),
            success: outcome.is_ok(),
        });
    }
    Run {
        subtasks: history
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

fn on(objects: &[&str], place: &str) -> Goal {
    goal(GoalKind::On, objects, Some(place))
}

fn inside(objects: &[&str], place: &str) -> Goal {
    goal(GoalKind::In, objects, Some(place))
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
fn fetches_a_visible_object_to_a_visible_place() {
    let mut h = home();
    let r = run(
        &mut h,
        "Put the remote on the sofa.",
        vec![on(&["remote"], "sofa")],
        20,
    );
    assert_eq!(
        r.subtasks,
        [
            "[Go to, remote]",
            "[Pick, remote]",
            "[Go to, sofa]",
            "[Put, remote, sofa]",
            "[End]"
        ]
    );
    assert!(r.ended && r.goals_hold);
}

#[test]
fn explores_rooms_then_the_container_the_instruction_names() {
    let mut h = home();
    let r = run(
        &mut h,
        "Take the milk out of the fridge and put it on the kitchen table.",
        vec![on(&["milk"], "kitchen_table")],
        20,
    );
    assert_eq!(
        r.subtasks,
        [
            "[Go to, kitchen]",
            "[Go to, fridge]",
            "[Open, fridge]",
            "[Pick, milk]",
            "[Go to, kitchen_table]",
            "[Put, milk, kitchen_table]",
            "[End]"
        ]
    );
    assert!(r.goals_hold);
}

#[test]
fn an_opened_container_whose_inside_does_not_show_is_looked_at_again() {
    let mut h = home();
    h.blind.push("drawer".into());
    let r = run(
        &mut h,
        "Get the spoon out of the drawer and put it in the sink.",
        vec![inside(&["spoon"], "sink")],
        20,
    );
    assert_eq!(
        r.subtasks,
        [
            "[Go to, kitchen]",
            "[Go to, drawer]",
            "[Open, drawer]",
            "[Go to, drawer]",
            "[Pick, spoon]",
            "[Go to, sink]",
            "[Put, spoon, sink]",
            "[End]"
        ]
    );
    assert!(r.goals_hold);
}

#[test]
fn exploration_visits_new_rooms_before_opening_unnamed_containers() {
    let mut h = home();
    let r = run(
        &mut h,
        "Bring me something to read, I am on the sofa.",
        vec![on(&["book"], "sofa")],
        20,
    );
    // Rooms not entered come first (in the given order), then the closed containers seen.
    assert_eq!(
        r.subtasks,
        [
            "[Go to, kitchen]",
            "[Go to, study]",
            "[Go to, cabinet]",
            "[Open, cabinet]",
            "[Pick, book]",
            "[Go to, sofa]",
            "[Put, book, sofa]",
            "[End]"
        ]
    );
    assert!(r.goals_hold);
}

#[test]
fn opens_a_closed_goal_container_before_fetching() {
    let mut h = home();
    let r = run(
        &mut h,
        "Put the banana in the drawer.",
        vec![inside(&["banana"], "drawer")],
        20,
    );
    assert_eq!(
        r.subtasks,
        [
            "[Go to, kitchen]",
            "[Go to, drawer]",
            "[Open, drawer]",
            "[Go to, banana]",
            "[Pick, banana]",
            "[Go to, drawer]",
            "[Put, banana, drawer]",
            "[End]"
        ]
    );
    assert!(r.goals_hold);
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
fn picks_the_nearest_seen_alternative() {
    let mut h = home();
    h.room = "kitchen".into();
    h.at = Some("fridge".into());
    h.thing_mut("fridge").expect("fridge").open = true;
    // Only the juice is near the fridge door; the milk is elsewhere.
    h.thing_mut("milk").expect("milk").support = Some((Relation::On, "counter".into()));
    let r = run(
        &mut h,
        "Something cold to drink on the kitchen table, please.",
        vec![on(&["milk", "juice"], "kitchen_table")],
        20,
    );
    // The juice is in the fridge: go to the fridge and take it out.
    assert_eq!(
        &r.subtasks[..2],
        ["[Go to, fridge]", "[Pick, juice]"].as_slice()
    );
    assert!(r.goals_hold && r.ended);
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
fn ends_when_an_object_is_nowhere_to_be_found() {
    let mut h = home();
    let r = run(
        &mut h,
        "Bring the unicorn to the sofa.",
        vec![on(&["unicorn"], "sofa")],
        40,
    );
    assert!(r.ended, "{:?}", r.subtasks);
    // It looked everywhere before giving up: every room and every closed container.
    for looked in [
        "[Go to, kitchen]",
        "[Go to, study]",
        "[Open, fridge]",
        "[Open, drawer]",
        "[Open, cabinet]",
        "[Go to, living_room]",
    ] {
        assert!(
            r.subtasks.iter().any(|s| s == looked),
            "{looked} in {:?}",
            r.subtasks
        );
    }
    assert!(
        r.answers
            .last()
            .is_some_and(|a| a.contains("Nothing is left to try"))
    );
}

#[test]
fn far_away_goes_to_the_target_first() {
    let mut h = home();
    let mut planner = SymbolicPlanner::new();
    planner
        .begin_trial(&start(
            "Apple to the kitchen table.",
            vec![on(&["apple"], "kitchen_table")],
            &h.rooms,
        ))
        .expect("begin");
    h.room = "kitchen".into();
    h.at = Some("apple".into());
    let history = vec![HistoryEntry {
        round: 1,
        text: "Go to, apple".into(),
        subtask: Some(Subtask::new(Action::GoTo, "apple")),
        success: true,
    }];
    let d = planner.next(&request(2, &history, None, h.observation()));
    assert_eq!(d.subtask, Subtask::new(Action::Pick, "apple"));
    let mut history = history;
    history.push(HistoryEntry {
        round: 2,
        text: "Pick, apple".into(),
        subtask: Some(Subtask::new(Action::Pick, "apple")),
        success: false,
    });
    h.at = None;
    let d = planner.next(&request(
        3,
        &history,
        Some("Unable to pick, the target is far away".into()),
        h.observation(),
    ));
    assert_eq!(d.subtask, Subtask::new(Action::GoTo, "apple"));
}

#[test]
fn a_closed_container_in_the_feedback_is_opened() {
    let mut h = home();
    h.room = "kitchen".into();
    h.at = Some("drawer".into());
    let mut planner = SymbolicPlanner::new();
    planner
        .begin_trial(&start(
            "Spoon into the sink.",
            vec![inside(&["spoon"], "sink")],
            &h.rooms,
        ))
        .expect("begin");
    // The planner has never seen the spoon, but the host says it is in the closed drawer.
    let history = vec![
        HistoryEntry {
            round: 1,
            text: "Go to, drawer".into(),
            subtask: Some(Subtask::new(Action::GoTo, "drawer")),
            success: true,
        },
        HistoryEntry {
            round: 2,
            text: "Pick, spoon".into(),
            subtask: Some(Subtask::new(Action::Pick, "spoon")),
            success: false,
        },
    ];
    let d = planner.next(&request(
        3,
        &history,
        Some("Unable to pick, the drawer is closed, you should open it first".into()),
        h.observation(),
    ));
    assert_eq!(d.subtask, Subtask::new(Action::Open, "drawer"));
}

#[test]
fn a_put_into_a_closed_container_frees_the_hand_and_opens_it() {
    let mut h = home();
    h.room = "kitchen".into();
    h.at = Some("fridge".into());
    h.held = Some("apple".into());
    h.thing_mut("apple").expect("apple").support = None;
    let r = run(
        &mut h,
        "Apple in the fridge.",
        vec![inside(&["apple"], "fridge")],
        20,
    );
    assert_eq!(
        &r.subtasks[..4],
        [
            "[Go to, counter]",
            "[Put, apple, counter]",
            "[Go to, fridge]",
            "[Open, fridge]"
        ]
        .as_slice(),
        "{:?}",
        r.subtasks
    );
    assert!(r.goals_hold && r.ended, "{:?}", r.subtasks);
}

#[test]
fn a_full_hand_puts_a_stray_object_back_first() {
    let mut h = home();
    h.room = "kitchen".into();
    h.at = Some("counter".into());
    h.held = Some("cereal".into());
    h.thing_mut("cereal").expect("cereal").support = None;
    let mut planner = SymbolicPlanner::new();
    planner
        .begin_trial(&start(
            "Remote on the sofa.",
            vec![on(&["remote"], "sofa")],
            &h.rooms,
        ))
        .expect("begin");
    // An L1 on a pick: the hand holds the cereal, which no goal needs.
    let history = vec![
        HistoryEntry {
            round: 1,
            text: "Go to, counter".into(),
            subtask: Some(Subtask::new(Action::GoTo, "counter")),
            success: true,
        },
        HistoryEntry {
            round: 2,
            text: "Pick, apple".into(),
            subtask: Some(Subtask::new(Action::Pick, "apple")),
            success: false,
        },
    ];
    let d = planner.next(&request(
        3,
        &history,
        Some("Unable to pick, the hand is full".into()),
        h.observation(),
    ));
    // It stands at the counter, a surface it has seen things on.
    assert_eq!(d.subtask, Subtask::put("cereal", "counter"));
    let r = run(
        &mut h,
        "Remote on the sofa.",
        vec![on(&["remote"], "sofa")],
        20,
    );
    assert_eq!(
        &r.subtasks[..2],
        ["[Go to, counter]", "[Put, cereal, counter]"].as_slice()
    );
    assert!(r.goals_hold && r.ended);
}

#[test]
fn a_name_that_does_not_exist_is_given_up_for_an_alternative() {
    let mut h = home();
    h.room = "kitchen".into();
    h.phantoms.push(("ghost_apple".into(), "kitchen".into()));
    let r = run(
        &mut h,
        "A fruit on the kitchen table.",
        vec![on(&["ghost_apple", "apple"], "kitchen_table")],
        20,
    );
    assert_eq!(
        &r.subtasks[..3],
        [
            "[Go to, ghost_apple] (fail)",
            "[Go to, apple]",
            "[Pick, apple]"
        ]
        .as_slice(),
        "{:?}",
        r.subtasks
    );
    assert!(r.goals_hold && r.ended);
}

#[test]
fn time_outs_are_retried_then_re_approached_then_an_alternative_is_taken() {
    let mut h = home();
    h.room = "kitchen".into();
    h.faults.insert(
        (Action::Pick, "apple".into()),
        vec![Fault::TimeOut, Fault::TooDifficult, Fault::TimeOut],
    );
    let r = run(
        &mut h,
        "A fruit on the kitchen table.",
        vec![on(&["apple", "banana"], "kitchen_table")],
        30,
    );
    assert_eq!(
        &r.subtasks[..7],
        [
            "[Go to, apple]",
            "[Pick, apple] (fail)",
            "[Pick, apple] (fail)",
            "[Go to, apple]",
            "[Pick, apple] (fail)",
            "[Go to, banana]",
            "[Pick, banana]",
        ]
        .as_slice(),
        "{:?}",
        r.subtasks
    );
    assert!(r.goals_hold && r.ended);
}

#[test]
fn a_go_to_that_keeps_failing_is_approached_through_the_support() {
    let mut h = home();
    h.room = "kitchen".into();
    h.faults.insert(
        (Action::GoTo, "apple".into()),
        vec![Fault::TooDifficult, Fault::TooDifficult],
    );
    let r = run(
        &mut h,
        "Apple on the kitchen table.",
        vec![on(&["apple"], "kitchen_table")],
        20,
    );
    assert_eq!(
        &r.subtasks[..4],
        [
            "[Go to, apple] (fail)",
            "[Go to, apple] (fail)",
            "[Go to, counter]",
            "[Pick, apple]",
        ]
        .as_slice(),
        "{:?}",
        r.subtasks
    );
    assert!(r.goals_hold && r.ended);
}

#[test]
fn a_missing_object_is_found_again() {
    let mut h = home();
    h.room = "kitchen".into();
    h.faults
        .insert((Action::Put, "apple".into()), vec![Fault::Missing]);
    let r = run(
        &mut h,
        "Apple on the kitchen table.",
        vec![on(&["apple"], "kitchen_table")],
        20,
    );
    assert_eq!(
        r.subtasks,
        [
            "[Go to, apple]",
            "[Pick, apple]",
            "[Go to, kitchen_table]",
            "[Put, apple, kitchen_table] (fail)",
            "[Go to, apple]",
            "[Pick, apple]",
            "[Go to, kitchen_table]",
            "[Put, apple, kitchen_table]",
            "[End]"
        ]
    );
    assert!(r.goals_hold);
}

#[test]
fn never_loops_forever_when_everything_fails() {
    for action in [Action::GoTo, Action::Pick, Action::Put, Action::Open] {
        let mut h = home();
        for thing in h.things.clone() {
            h.faults
                .insert((action, thing.name.clone()), vec![Fault::TimeOut; 100]);
        }
        for room in h.rooms.clone() {
            h.faults.insert((action, room), vec![Fault::TimeOut; 100]);
        }
        let r = run(
            &mut h,
            "Milk and apple to the coffee table, and close the fridge.",
            vec![
                on(&["milk"], "coffee_table"),
                on(&["apple"], "coffee_table"),
                goal(GoalKind::Closed, &["fridge"], None),
            ],
            200,
        );
        assert!(r.ended, "{action:?}: {:?}", r.subtasks);
        assert!(
            r.subtasks.len() < 80,
            "{action:?}: {} rounds",
            r.subtasks.len()
        );
    }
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
    let mut planner = SymbolicPlanner::new();
    let goals = vec![on(&["remote"], "sofa")];
    planner
        .begin_trial(&start("Remote on the sofa.", goals.clone(), &h.rooms))
        .expect("begin");
    h.room = "kitchen".into();
    planner.next(&request(1, &[], None, h.observation()));
    assert!(planner.belief().get("apple").is_some());
    planner
        .begin_trial(&start("Remote on the sofa.", goals, &h.rooms))
        .expect("begin");
    assert!(planner.belief().objects.is_empty());
    assert_eq!(planner.goals().len(), 1);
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

fn move_to(h: &mut Home, name: &str, room: &str, relation: Relation, place: &str) {
    let t = h.thing_mut(name).expect("thing");
    t.room = room.into();
    t.support = Some((relation, place.into()));
}

#[test]
fn a_seen_object_is_picked_before_looking_for_an_unseen_surface() {
    let mut h = home();
    h.room = "kitchen".into();
    let r = run(
        &mut h,
        "Apple on the sofa.",
        vec![on(&["apple"], "sofa")],
        20,
    );
    assert_eq!(
        r.subtasks,
        [
            "[Go to, apple]",
            "[Pick, apple]",
            "[Go to, living_room]",
            "[Go to, sofa]",
            "[Put, apple, sofa]",
            "[End]"
        ]
    );
}

#[test]
fn furniture_is_looked_for_in_rooms_not_in_containers() {
    let mut h = home();
    h.room = "kitchen".into();
    let r = run(
        &mut h,
        "Banana into the cabinet.",
        vec![inside(&["banana"], "cabinet")],
        20,
    );
    // The closed fridge and drawer are not opened to find a cabinet.
    assert_eq!(
        &r.subtasks[..5],
        [
            "[Go to, living_room]",
            "[Go to, study]",
            "[Go to, cabinet]",
            "[Open, cabinet]",
            "[Go to, banana]"
        ]
        .as_slice(),
        "{:?}",
        r.subtasks
    );
    assert!(r.goals_hold && r.ended);
}

#[test]
fn a_container_the_goals_name_is_searched_first() {
    let mut h = home();
    h.room = "kitchen".into();
    let r = run(
        &mut h,
        "Bring something to eat with to the table and close what you open.",
        vec![
            on(&["spoon"], "kitchen_table"),
            goal(GoalKind::Closed, &["drawer"], None),
        ],
        20,
    );
    assert_eq!(
        r.subtasks,
        [
            "[Go to, drawer]",
            "[Open, drawer]",
            "[Pick, spoon]",
            "[Go to, kitchen_table]",
            "[Put, spoon, kitchen_table]",
            "[Go to, drawer]",
            "[Close, drawer]",
            "[End]"
        ]
    );
}

#[test]
fn containers_near_other_goal_objects_come_before_new_rooms() {
    let mut h = home();
    h.things.push(furniture("desk", "study"));
    h.things.push(object("pen", "study", Relation::On, "desk"));
    h.room = "study".into();
    let r = run(
        &mut h,
        "Pen and book to the desk.",
        vec![on(&["book"], "desk"), on(&["pen"], "desk")],
        20,
    );
    // The pen was seen in the study: its closed cabinet is opened before other rooms.
    assert_eq!(
        &r.subtasks[..3],
        ["[Go to, cabinet]", "[Open, cabinet]", "[Pick, book]"].as_slice(),
        "{:?}",
        r.subtasks
    );
    assert!(r.goals_hold && r.ended);
}

#[test]
fn a_container_that_would_not_open_is_not_explored_again() {
    let mut h = home();
    h.rooms = vec!["kitchen".into()];
    h.room = "kitchen".into();
    move_to(&mut h, "book", "kitchen", Relation::In, "fridge");
    h.faults
        .insert((Action::Open, "drawer".into()), vec![Fault::TooDifficult]);
    let r = run(
        &mut h,
        "Book on the kitchen table.",
        vec![on(&["book"], "kitchen_table")],
        20,
    );
    assert_eq!(
        &r.subtasks[..5],
        [
            "[Go to, drawer]",
            "[Open, drawer] (fail)",
            "[Go to, fridge]",
            "[Open, fridge]",
            "[Pick, book]"
        ]
        .as_slice(),
        "{:?}",
        r.subtasks
    );
    assert!(r.goals_hold && r.ended);
}

#[test]
fn an_open_door_is_closed_when_the_robot_cannot_get_away() {
    let mut h = home();
    h.rooms = vec!["kitchen".into()];
    h.room = "kitchen".into();
    h.faults
        .insert((Action::GoTo, "drawer".into()), vec![Fault::TooDifficult]);
    let r = run(
        &mut h,
        "Look in the fridge, then bring the spoon to the kitchen table.",
        vec![on(&["spoon"], "kitchen_table")],
        20,
    );
    let failed = r
        .subtasks
        .iter()
        .position(|s| s == "[Go to, drawer] (fail)")
        .expect("the go to failed");
    assert_eq!(
        r.subtasks.get(failed + 1).map(String::as_str),
        Some("[Close, fridge]"),
        "{:?}",
        r.subtasks
    );
    assert!(r.ended, "{:?}", r.subtasks);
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
fn a_basin_a_goal_puts_things_in_is_looked_into() {
    let mut h = home();
    h.room = "kitchen".into();
    h.things
        .push(object("sponge", "kitchen", Relation::In, "sink"));
    h.blind.push("sink".into());
    let r = run(
        &mut h,
        "Sponge to the kitchen table, apple into the sink.",
        vec![on(&["sponge"], "kitchen_table"), inside(&["apple"], "sink")],
        20,
    );
    assert_eq!(
        &r.subtasks[..3],
        ["[Go to, sink]", "[Go to, sponge]", "[Pick, sponge]"].as_slice(),
        "{:?}",
        r.subtasks
    );
    assert!(r.goals_hold && r.ended);
}
