//! The oracle: a privileged planner that follows the task's first annotated keypath.
//!
//! Each round it counts how many keypath nodes the history has already completed (successful
//! entries matching the nodes in order, greedily) and issues the next one. A failed subtask is
//! thus issued again; after the last node, and when the task has no keypath, it answers `[End]`.
//!
//! One detour leaves the keypath: a Put that failed because the object is no longer in the hand
//! (it slipped out on the way, which only a physical grasp lets happen) sends the oracle back
//! for it: Go to the object, Pick it, Go to the Put's place again (the keypath's last Go to
//! before the Put), then the Put. The detour is derived from the history and the inventory
//! alone, so a re-asked round gets the same answer.
//! Its `Model:` line names the first offered model that performs the subtask's action.

use homie_plugin_api::{
    API_VERSION, Action, HistoryEntry, ModelInfo, PlanRequest, PlanResponse, Planner, PlannerInfo,
    PluginError, Subtask, TrialStart,
};

/// Follows the first keypath of the task (see the [module documentation](self)).
#[derive(Debug, Clone, Default)]
pub struct OraclePlanner {
    keypath: Vec<Subtask>,
    models: Vec<ModelInfo>,
}

/// Whether two names are the same, ignoring case and surrounding space.
fn same_name(a: Option<&str>, b: Option<&str>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => a.trim().eq_ignore_ascii_case(b.trim()),
        (None, None) => true,
        _ => false,
    }
}

/// The subtask of a history entry: as parsed by the host, or read from its text.
fn entry_subtask(entry: &HistoryEntry) -> Option<Subtask> {
    entry
        .subtask
        .clone()
        .or_else(|| Subtask::parse_bracket(&format!("[{}]", entry.text)).ok())
}

/// Whether a history entry is a Pick of `object`, whatever its outcome.
fn entry_is_pick_of(entry: &HistoryEntry, object: &str) -> bool {
    entry_subtask(entry)
        .is_some_and(|s| s.action == Action::Pick && same_name(s.target.as_deref(), Some(object)))
}

/// Whether a history entry is a successful execution of `node`.
fn completes(entry: &HistoryEntry, node: &Subtask) -> bool {
    if !entry.success {
        return false;
    }
    entry_subtask(entry).is_some_and(|s| {
        s.action == node.action
            && same_name(s.target.as_deref(), node.target.as_deref())
            && same_name(s.place.as_deref(), node.place.as_deref())
    })
}

impl OraclePlanner {
    /// An oracle with no keypath yet (it gets one in [`Planner::begin_trial`]).
    pub fn new() -> Self {
        Self::default()
    }

    /// The keypath it follows in the current trial (empty before the first trial or when the
    /// task has none).
    pub fn keypath(&self) -> &[Subtask] {
        &self.keypath
    }

    /// How many nodes of the keypath `history` has completed, matched greedily in order.
    pub fn progress(&self, history: &[HistoryEntry]) -> usize {
        self.completions(history).len()
    }

    /// The index in `history` of the entry that completed each node, for the nodes completed.
    fn completions(&self, history: &[HistoryEntry]) -> Vec<usize> {
        let mut matched = Vec::new();
        for (index, entry) in history.iter().enumerate() {
            match self.keypath.get(matched.len()) {
                Some(node) if completes(entry, node) => matched.push(index),
                Some(_) => {}
                None => break,
            }
        }
        matched
    }

    /// The subtask it issues after `history`: the next uncompleted node, or End.
    pub fn next_subtask(&self, history: &[HistoryEntry]) -> Subtask {
        self.keypath
            .get(self.progress(history))
            .cloned()
            .unwrap_or_else(Subtask::end)
    }

    /// The subtask it issues after `history` with `inventory` in the hand: the detour for an
    /// object lost before its Put (see the [module documentation](self)), else
    /// [`next_subtask`](Self::next_subtask).
    pub fn next_subtask_holding(&self, history: &[HistoryEntry], inventory: &[String]) -> Subtask {
        self.detour(history, inventory)
            .unwrap_or_else(|| self.next_subtask(history))
    }

    /// The detour's next step, while one is under way.
    fn detour(&self, history: &[HistoryEntry], inventory: &[String]) -> Option<Subtask> {
        let completions = self.completions(history);
        let put = self.keypath.get(completions.len())?;
        let object = put.target.as_deref()?;
        if put.action != Action::Put {
            return None;
        }
        let since = completions.last().map_or(0, |&index| index + 1);
        let recent = &history[since.min(history.len())..];
        let is = |entry: &HistoryEntry, action: Action, success: bool| {
            entry.success == success
                && entry_subtask(entry).is_some_and(|s| {
                    s.action == action && same_name(s.target.as_deref(), Some(object))
                })
        };
        // A lost object is noticed by the Put that fails on it.
        if !recent.iter().any(|e| is(e, Action::Put, false)) {
            return None;
        }
        let held = inventory
            .iter()
            .any(|name| same_name(Some(name), Some(object)));
        if !held {
            let at_object = recent
                .last()
                .is_some_and(|e| is(e, Action::GoTo, true) || entry_is_pick_of(e, object));
            let action = if at_object {
                Action::Pick
            } else {
                Action::GoTo
            };
            return Some(Subtask::new(action, object));
        }
        let picked = recent.iter().rposition(|e| is(e, Action::Pick, true))?;
        let place = self.keypath[..completions.len()]
            .iter()
            .rev()
            .find(|node| node.action == Action::GoTo)?;
        let there = recent[picked..].iter().any(|e| completes(e, place));
        (!there).then(|| place.clone())
    }

    /// The model named for `action`: the first of `models` that performs it; for End (or when
    /// none performs it) the first model offered; `None` when no model is offered.
    pub fn model_for(models: &[ModelInfo], action: Action) -> Option<&str> {
        models
            .iter()
            .find(|m| m.actions.contains(&action))
            .or_else(|| models.first())
            .map(|m| m.name.as_str())
    }
}

impl Planner for OraclePlanner {
    fn info(&self) -> PlannerInfo {
        PlannerInfo {
            name: "oracle".to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            api_version: API_VERSION,
            privileged: true,
            goal_informed: false,
        }
    }

    fn begin_trial(&mut self, start: &TrialStart) -> Result<(), PluginError> {
        self.keypath = start.keypaths.first().cloned().unwrap_or_default();
        self.models = start.models.clone();
        Ok(())
    }

    fn plan(&mut self, request: &PlanRequest) -> Result<PlanResponse, PluginError> {
        let done = self.progress(&request.history);
        let total = self.keypath.len();
        let subtask = self.next_subtask_holding(&request.history, &request.inventory);
        let detour = subtask != self.next_subtask(&request.history);
        let analysis = if detour {
            format!(
                "The object of subtask {} of {total} is no longer in the hand; I fetch it again \
                 before that subtask.",
                done + 1
            )
        } else if total == 0 {
            "No keypath is annotated for this task, so I end it.".to_string()
        } else if done >= total {
            "Every subtask of the annotated keypath is done, so the task is finished.".to_string()
        } else if request.history.last().is_some_and(|e| !e.success) {
            format!(
                "The last subtask failed; I try subtask {} of {total} of the annotated keypath \
                 again.",
                done + 1
            )
        } else {
            format!(
                "Following the annotated keypath: subtask {} of {total}.",
                done + 1
            )
        };
        let models = if self.models.is_empty() {
            &request.models
        } else {
            &self.models
        };
        let model = OraclePlanner::model_for(models, subtask.action).unwrap_or("None");
        Ok(PlanResponse::format(&analysis, &subtask, model))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use homie_plugin_api::{Observation, Prompt};

    fn models() -> Vec<ModelInfo> {
        vec![
            ModelInfo {
                name: "NoMaD".into(),
                actions: vec![Action::GoTo],
            },
            ModelInfo {
                name: "RT-1-X".into(),
                actions: vec![Action::Pick, Action::Put, Action::Open, Action::Close],
            },
            ModelInfo {
                name: "Grasp".into(),
                actions: vec![Action::Pick],
            },
        ]
    }

    fn keypath() -> Vec<Subtask> {
        vec![
            Subtask::new(Action::GoTo, "fridge"),
            Subtask::new(Action::Open, "fridge"),
            Subtask::new(Action::Pick, "apple"),
            Subtask::end(),
        ]
    }

    fn start(keypaths: Vec<Vec<Subtask>>) -> TrialStart {
        TrialStart {
            task_id: "1".into(),
            instruction: "Get the apple".into(),
            trial: 0,
            seed: 7,
            models: models(),
            keypaths,
            rooms: Vec::new(),
            goals: Vec::new(),
        }
    }

    fn request(history: &[HistoryEntry]) -> PlanRequest {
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

    /// Records the oracle's answer as the host would, with the given outcome.
    fn execute(history: &mut Vec<HistoryEntry>, text: &str, success: bool) {
        let parsed = homie_plugin_api::text::parse_response(text).expect("parseable answer");
        history.push(HistoryEntry {
            round: history.len() as u32 + 1,
            text: parsed.inner_text(),
            subtask: Some(parsed.subtask().expect("valid subtask")),
            success,
        });
    }

    fn answer(oracle: &mut OraclePlanner, history: &[HistoryEntry]) -> String {
        oracle.plan(&request(history)).expect("plan").text
    }

    #[test]
    fn is_privileged() {
        let info = OraclePlanner::new().info();
        assert!(info.privileged);
        assert_eq!(info.name, "oracle");
        assert_eq!(info.api_version, API_VERSION);
    }

    #[test]
    fn follows_the_first_keypath_reissuing_failures_and_ends() {
        let mut oracle = OraclePlanner::new();
        let other = vec![Subtask::new(Action::GoTo, "table"), Subtask::end()];
        oracle
            .begin_trial(&start(vec![keypath(), other]))
            .expect("begin");
        let mut history = Vec::new();

        let a = answer(&mut oracle, &history);
        assert_eq!(
            a,
            "Analysis: Following the annotated keypath: subtask 1 of 4.\n\
             Subtask: [Go to, fridge]\nModel: NoMaD"
        );
        execute(&mut history, &a, true);

        let a = answer(&mut oracle, &history);
        assert!(a.contains("Subtask: [Open, fridge]\nModel: RT-1-X"), "{a}");
        execute(&mut history, &a, false);

        // The failed subtask is issued again.
        let a = answer(&mut oracle, &history);
        assert!(a.contains("Subtask: [Open, fridge]\nModel: RT-1-X"), "{a}");
        assert!(a.contains("failed"), "{a}");
        execute(&mut history, &a, true);

        let a = answer(&mut oracle, &history);
        assert!(a.contains("Subtask: [Pick, apple]\nModel: RT-1-X"), "{a}");
        execute(&mut history, &a, true);

        let a = answer(&mut oracle, &history);
        assert!(a.contains("Subtask: [End]\nModel: NoMaD"), "{a}");
        execute(&mut history, &a, true);
        assert_eq!(oracle.progress(&history), 4);

        // Beyond the keypath it keeps answering End.
        let a = answer(&mut oracle, &history);
        assert!(a.contains("Subtask: [End]"), "{a}");
        assert!(a.contains("finished"), "{a}");
    }

    #[test]
    fn progress_ignores_unrelated_and_failed_entries() {
        let mut oracle = OraclePlanner::new();
        oracle.begin_trial(&start(vec![keypath()])).expect("begin");
        let entry = |text: &str, success: bool| HistoryEntry {
            round: 1,
            text: text.to_string(),
            subtask: None,
            success,
        };
        let history = vec![
            entry("Open, fridge", true), // out of order: not counted
            entry("go to, Fridge", true),
            entry("Jump, sofa", true),
            entry("Open, fridge", false),
        ];
        assert_eq!(oracle.progress(&history), 1);
        assert_eq!(
            oracle.next_subtask(&history),
            Subtask::new(Action::Open, "fridge")
        );
    }

    #[test]
    fn an_object_lost_before_its_put_is_fetched_again() {
        let mut oracle = OraclePlanner::new();
        let keypath = vec![
            Subtask::new(Action::GoTo, "table"),
            Subtask::new(Action::Pick, "apple"),
            Subtask::new(Action::GoTo, "sink"),
            Subtask::put("apple", "sink"),
            Subtask::end(),
        ];
        oracle.begin_trial(&start(vec![keypath])).expect("begin");
        let ask = |oracle: &mut OraclePlanner, history: &[HistoryEntry], held: bool| {
            let mut request = request(history);
            request.inventory = if held { vec!["Apple".into()] } else { vec![] };
            oracle.plan(&request).expect("plan").text
        };
        let mut history = Vec::new();
        for (held, success) in [(false, true), (false, true), (true, true)] {
            let a = ask(&mut oracle, &history, held);
            execute(&mut history, &a, success);
        }
        // The apple slipped out on the way: the Put fails on an empty hand.
        let a = ask(&mut oracle, &history, false);
        assert!(a.contains("Subtask: [Put, apple, sink]"), "{a}");
        execute(&mut history, &a, false);
        let steps = [
            (false, "[Go to, apple]", true),
            (false, "[Pick, apple]", false),
            (false, "[Pick, apple]", true),
            (true, "[Go to, sink]", true),
            (true, "[Put, apple, sink]", true),
            (false, "[End]", true),
        ];
        for (held, expected, success) in steps {
            let a = ask(&mut oracle, &history, held);
            assert!(
                a.contains(&format!("Subtask: {expected}")),
                "{expected}: {a}"
            );
            execute(&mut history, &a, success);
        }
        assert_eq!(oracle.progress(&history), 5);
    }

    #[test]
    fn a_put_failing_with_the_object_in_hand_is_tried_again() {
        let mut oracle = OraclePlanner::new();
        let keypath = vec![Subtask::put("apple", "sink"), Subtask::end()];
        oracle.begin_trial(&start(vec![keypath])).expect("begin");
        let mut history = Vec::new();
        let held = vec!["apple".to_string()];
        for _ in 0..2 {
            let subtask = oracle.next_subtask_holding(&history, &held);
            assert_eq!(subtask, Subtask::put("apple", "sink"));
            let text = format!("Analysis: a.\nSubtask: {subtask}\nModel: RT-1-X");
            execute(&mut history, &text, false);
        }
    }

    #[test]
    fn model_selection() {
        let models = models();
        assert_eq!(
            OraclePlanner::model_for(&models, Action::GoTo),
            Some("NoMaD")
        );
        assert_eq!(
            OraclePlanner::model_for(&models, Action::Pick),
            Some("RT-1-X")
        );
        assert_eq!(
            OraclePlanner::model_for(&models, Action::Close),
            Some("RT-1-X")
        );
        assert_eq!(
            OraclePlanner::model_for(&models, Action::End),
            Some("NoMaD")
        );
        let grasp_first = vec![models[2].clone(), models[1].clone(), models[0].clone()];
        assert_eq!(
            OraclePlanner::model_for(&grasp_first, Action::Pick),
            Some("Grasp")
        );
        assert_eq!(
            OraclePlanner::model_for(&grasp_first, Action::GoTo),
            Some("NoMaD")
        );
        assert_eq!(OraclePlanner::model_for(&[], Action::GoTo), None);
    }

    #[test]
    fn empty_keypath_ends_at_once() {
        let mut oracle = OraclePlanner::new();
        oracle.begin_trial(&start(vec![])).expect("begin");
        let a = answer(&mut oracle, &[]);
        assert!(a.contains("Subtask: [End]\nModel: NoMaD"), "{a}");
    }

    #[test]
    fn a_new_trial_replaces_the_keypath() {
        let mut oracle = OraclePlanner::new();
        oracle.begin_trial(&start(vec![keypath()])).expect("begin");
        let other = vec![Subtask::put("apple", "table"), Subtask::end()];
        oracle.begin_trial(&start(vec![other])).expect("begin");
        let a = answer(&mut oracle, &[]);
        assert!(
            a.contains("Subtask: [Put, apple, table]\nModel: RT-1-X"),
            "{a}"
        );
    }
}
