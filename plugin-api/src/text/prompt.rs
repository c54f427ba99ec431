//! Rendering the EMMOE prompts: the system prompt offering the models, and each round's
//! instruction (task, inventory, history, feedback, observation).

use crate::{Action, HistoryEntry, ModelInfo, Observation, OpenState, Relation};

/// The last line of every round instruction.
pub const INSTRUCTION_TAIL: &str = "Now based on the instruction above, please output Analysis, Subtask and Model in the mentioned format.";

/// Replaces line breaks by spaces so that a value stays on its line.
fn one_line(text: &str) -> String {
    if text.contains(['\n', '\r']) {
        text.replace("\r\n", " ").replace(['\n', '\r'], " ")
    } else {
        text.to_string()
    }
}

/// Renders the EMMOE-style system prompt offering `models` (in the given order).
///
/// It states the five inputs, the one-hand rules, the visibility rule, open-before-pick,
/// go-to-before-interacting, the action list, the exact three-line output format and the offered
/// models with the actions each performs.
pub fn system_prompt(models: &[ModelInfo]) -> String {
    let mut s = String::new();
    s.push_str(
        "You are the high-level planner of a one-hand mobile manipulation robot in a household \
         environment. Your job is to break the task down into subtasks and to output only the next \
         subtask the robot should execute.\n\n",
    );
    s.push_str("Each round you receive five inputs:\n");
    s.push_str("1. Task: the task you need to complete.\n");
    s.push_str("2. Inventory: the object held in your hand, or None if your hand is empty.\n");
    s.push_str(
        "3. Historical Execution: the subtasks executed so far, each followed by (success) or \
         (fail); None in the first round.\n",
    );
    s.push_str(
        "4. Feedback: the feedback on the last subtask, explaining why it failed; None if it \
         succeeded.\n",
    );
    s.push_str(
        "5. Observation: what you see from where you stand, in four first-person views (front, \
         left, back and right; you turn in place by exactly 90 degrees between views), with the \
         visible objects, whether they are open or closed, and what they are on or in.\n\n",
    );
    s.push_str("Rules:\n");
    s.push_str(
        "- You are a one-hand robot: you cannot Pick, Open or Close while your hand is holding \
         an object, and you cannot Put when your hand is empty.\n",
    );
    s.push_str("- You can only go to or interact with objects you can see in the observation.\n");
    s.push_str(
        "- If an object is inside a closed receptacle, you must Open the receptacle before you \
         Pick the object from it; likewise open it before you Put something into it.\n",
    );
    s.push_str(
        "- You must Go to an object before you interact with it (Pick, Put, Open or Close).\n",
    );
    s.push_str(
        "- Output only the next subtask, strictly in the format below, and nothing else.\n\n",
    );
    s.push_str("Action list: Go to, Pick, Put, Open, Close, End\n");
    s.push_str("- [Go to, target]: move to an object, a piece of furniture or a room.\n");
    s.push_str("- [Pick, object]: pick up the object.\n");
    s.push_str("- [Put, object, place]: put the held object on or into the place.\n");
    s.push_str("- [Open, target]: open a door or a drawer.\n");
    s.push_str("- [Close, target]: close a door or a drawer.\n");
    s.push_str("- [End]: the task is finished.\n\n");
    s.push_str(
        "Model list (write one of these names on the Model line; it must perform the action of \
         your subtask):\n",
    );
    if models.is_empty() {
        s.push_str("- (no models offered)\n");
    }
    for model in models {
        let actions: Vec<&str> = model.actions.iter().map(|a| a.as_str()).collect();
        s.push_str(&format!(
            "- {}: {}\n",
            one_line(&model.name),
            actions.join(", ")
        ));
    }
    s.push('\n');
    s.push_str("Output format (exactly these three lines):\n");
    s.push_str("Analysis: <your reasoning about the situation and the next step>\n");
    s.push_str("Subtask: [Action, target]\n");
    s.push_str("Model: <one model name from the model list>\n");
    s.push_str("For Put write [Put, object, place]; when the task is finished write [End].\n");
    if let Some(go_to) = models.iter().find(|m| m.actions.contains(&Action::GoTo)) {
        s.push_str("\nExample:\n");
        s.push_str(
            "Analysis: The task needs the apple, which I can see on the table in front of me; my \
             hand is empty, so I should go to the apple first.\n",
        );
        s.push_str("Subtask: [Go to, apple]\n");
        s.push_str(&format!("Model: {}\n", one_line(&go_to.name)));
    }
    s
}

/// The history as EMMOE writes it: each entry `({round}) {text}({success|fail}) `, all
/// concatenated on one line, e.g. `(1) Go to, fridge(success) (2) Open, fridge(fail) `.
///
/// An empty history gives the empty string ([`render_instruction`] writes `None` instead).
pub fn history_line(history: &[HistoryEntry]) -> String {
    let mut line = String::new();
    for entry in history {
        let outcome = if entry.success { "success" } else { "fail" };
        line.push_str(&format!(
            "({}) {}({}) ",
            entry.round,
            one_line(&entry.text),
            outcome
        ));
    }
    line
}

/// Describes an observation on one line (without the `Observation: ` label): the room, then
/// each view in the order front, left, back, right with its visible objects as given (nearest
/// first), each with its open state and support, e.g.
/// `You are in the kitchen. Front view: fridge (closed), apple (on table). Left view: nothing. …`.
pub fn observation_line(observation: &Observation) -> String {
    let mut line = match &observation.room {
        Some(room) => format!("You are in the {}.", one_line(room)),
        None => "You are not in any room.".to_string(),
    };
    for direction in crate::ViewDirection::ALL {
        let objects: Vec<String> = observation
            .views
            .iter()
            .find(|v| v.direction == direction)
            .map(|view| {
                view.objects
                    .iter()
                    .map(|object| {
                        let mut notes = Vec::new();
                        match object.state {
                            Some(OpenState::Open) => notes.push("open".to_string()),
                            Some(OpenState::Closed) => notes.push("closed".to_string()),
                            None => {}
                        }
                        if let Some(support) = &object.support {
                            let relation = match support.relation {
                                Relation::On => "on",
                                Relation::In => "in",
                            };
                            notes.push(format!("{relation} {}", one_line(&support.place)));
                        }
                        let name = one_line(&object.name);
                        if notes.is_empty() {
                            name
                        } else {
                            format!("{name} ({})", notes.join(", "))
                        }
                    })
                    .collect()
            })
            .unwrap_or_default();
        let listed = if objects.is_empty() {
            "nothing".to_string()
        } else {
            objects.join(", ")
        };
        let name = direction.as_str();
        let mut chars = name.chars();
        let capitalised: String = chars
            .next()
            .map(|c| c.to_ascii_uppercase())
            .into_iter()
            .chain(chars)
            .collect();
        line.push_str(&format!(" {capitalised} view: {listed}."));
    }
    line
}

/// Renders the round instruction, one line each, every line ending in `\n`:
/// `Task: …`, `Inventory: …` (`None` or the names joined by single spaces),
/// `Historical Execution: …` (`None` when empty, else [`history_line`]), `Feedback: …`
/// (`None` when absent or empty), `Observation: …` ([`observation_line`]) and
/// [`INSTRUCTION_TAIL`]. Line breaks inside values are replaced by spaces.
pub fn render_instruction(
    task: &str,
    inventory: &[String],
    history: &[HistoryEntry],
    feedback: Option<&str>,
    observation: &Observation,
) -> String {
    let inventory = if inventory.is_empty() {
        "None".to_string()
    } else {
        one_line(&inventory.join(" "))
    };
    let history = if history.is_empty() {
        "None".to_string()
    } else {
        history_line(history)
    };
    let feedback = match feedback.map(str::trim) {
        Some(f) if !f.is_empty() => one_line(f),
        _ => "None".to_string(),
    };
    format!(
        "Task: {}\nInventory: {inventory}\nHistorical Execution: {history}\nFeedback: {feedback}\n\
         Observation: {}\n{INSTRUCTION_TAIL}\n",
        one_line(task),
        observation_line(observation),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::text::parse_response;
    use crate::{Action, SeenObject, Subtask, Support, View, ViewDirection};

    fn ok(text: &str) -> crate::text::ParsedResponse {
        parse_response(text).expect("parses")
    }

    fn entry(round: u32, text: &str, success: bool) -> HistoryEntry {
        HistoryEntry {
            round,
            text: text.to_string(),
            subtask: Subtask::parse_bracket(&format!("[{text}]")).ok(),
            success,
        }
    }

    fn seen(name: &str, state: Option<OpenState>, support: Option<(Relation, &str)>) -> SeenObject {
        SeenObject {
            name: name.to_string(),
            category: name.to_string(),
            state,
            support: support.map(|(relation, place)| Support {
                relation,
                place: place.to_string(),
            }),
            distance: 1.0,
        }
    }

    #[test]
    fn history_line_matches_emmoe() {
        let history = [
            entry(1, "Go to, fridge", true),
            entry(2, "Open, fridge", false),
        ];
        assert_eq!(
            history_line(&history),
            "(1) Go to, fridge(success) (2) Open, fridge(fail) "
        );
        assert_eq!(history_line(&[]), "");
    }

    #[test]
    fn render_instruction_exact() {
        let history = [
            entry(1, "Go to, fridge", true),
            entry(2, "Open, fridge", false),
        ];
        let observation = Observation {
            room: Some("kitchen".into()),
            views: vec![
                View {
                    direction: ViewDirection::Front,
                    objects: vec![
                        seen("fridge", Some(OpenState::Closed), None),
                        seen("apple", None, Some((Relation::On, "kitchen_table"))),
                    ],
                },
                View {
                    direction: ViewDirection::Left,
                    objects: vec![],
                },
                View {
                    direction: ViewDirection::Back,
                    objects: vec![seen(
                        "kitchen_drawer",
                        Some(OpenState::Open),
                        Some((Relation::In, "counter")),
                    )],
                },
                View {
                    direction: ViewDirection::Right,
                    objects: vec![seen("sofa", None, None)],
                },
            ],
            inventory: vec!["cup".into()],
        };
        let text = render_instruction(
            "Put the apple in the fridge",
            &["cup".to_string(), "spoon".to_string()],
            &history,
            Some("Unable to open, the hand is full"),
            &observation,
        );
        let expected = "Task: Put the apple in the fridge\n\
                        Inventory: cup spoon\n\
                        Historical Execution: (1) Go to, fridge(success) (2) Open, fridge(fail) \n\
                        Feedback: Unable to open, the hand is full\n\
                        Observation: You are in the kitchen. Front view: fridge (closed), apple (on \
                        kitchen_table). Left view: nothing. Back view: kitchen_drawer (open, in \
                        counter). Right view: sofa.\n\
                        Now based on the instruction above, please output Analysis, Subtask and \
                        Model in the mentioned format.\n";
        assert_eq!(text, expected);
    }

    #[test]
    fn render_instruction_first_round() {
        let observation = Observation {
            room: None,
            views: vec![],
            inventory: vec![],
        };
        let text = render_instruction("Task\nwith break", &[], &[], None, &observation);
        assert_eq!(
            text,
            "Task: Task with break\nInventory: None\nHistorical Execution: None\nFeedback: None\n\
             Observation: You are not in any room. Front view: nothing. Left view: nothing. Back \
             view: nothing. Right view: nothing.\n\
             Now based on the instruction above, please output Analysis, Subtask and Model in the \
             mentioned format.\n"
        );
        assert!(text.ends_with(&format!("{INSTRUCTION_TAIL}\n")));
        assert_eq!(text.lines().count(), 6);
        assert_eq!(
            render_instruction("t", &[], &[], Some("  "), &observation)
                .lines()
                .nth(3),
            Some("Feedback: None")
        );
    }

    #[test]
    fn system_prompt_lists_everything() {
        let models = [
            ModelInfo {
                name: "NoMaD".into(),
                actions: vec![Action::GoTo],
            },
            ModelInfo {
                name: "RT-1-X".into(),
                actions: vec![Action::Pick, Action::Put, Action::Open, Action::Close],
            },
        ];
        let prompt = system_prompt(&models);
        for needle in [
            "Task:",
            "Inventory:",
            "Historical Execution:",
            "Feedback:",
            "Observation:",
            "one-hand",
            "Action list: Go to, Pick, Put, Open, Close, End",
            "Subtask: [Action, target]",
            "[Put, object, place]",
            "[End]",
            "Model: <one model name from the model list>",
            "- NoMaD: Go to\n",
            "- RT-1-X: Pick, Put, Open, Close\n",
            "Model: NoMaD\n",
        ] {
            assert!(prompt.contains(needle), "missing {needle:?} in\n{prompt}");
        }
        assert_eq!(prompt, system_prompt(&models));
        let bare = system_prompt(&[]);
        assert!(bare.contains("(no models offered)"));
        assert!(!bare.contains("Example:"));
        // The example in the prompt parses.
        let example = &prompt[prompt.find("Example:").map_or(0, |k| k + 8)..];
        let p = ok(example);
        assert_eq!(p.subtask(), Some(Subtask::new(Action::GoTo, "apple")));
        assert_eq!(p.model.as_deref(), Some("NoMaD"));
    }
}
