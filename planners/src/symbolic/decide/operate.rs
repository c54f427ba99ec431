//! Open / closed goals: going to each furniture in turn and opening or closing it.

use super::explore::Purpose;
use super::{Context, Decision, Step, describe};
use homie_plugin_api::{Action, Goal, GoalKind, OpenState, Subtask};

impl Context<'_> {
    /// Open / closed: each furniture in turn.
    pub(super) fn operate(&self, goal: &Goal) -> Step {
        let b = self.belief;
        let what = describe(goal);
        let (action, wanted, verb) = if goal.kind == GoalKind::Open {
            (Action::Open, OpenState::Open, "open")
        } else {
            (Action::Close, OpenState::Closed, "close")
        };
        for object in &goal.objects {
            let Some(known) = b.get(object) else {
                if b.is_unavailable(object) {
                    return Step::Stuck(format!("{object} does not exist"));
                }
                let hand_full = b.held.is_some();
                return match self.explore(object, Purpose::Furniture, hand_full, Some(goal)) {
                    Some(d) => Step::Do(d),
                    None if hand_full
                        && self
                            .explore(object, Purpose::Furniture, false, Some(goal))
                            .is_some() =>
                    {
                        self.free_hand(None, &what)
                    }
                    None => Step::Stuck(format!("I have not found {object}")),
                };
            };
            if known.state == Some(wanted) {
                continue;
            }
            let name = known.name.clone();
            let subtask = Subtask::new(action, name.clone());
            if known.state.is_none() || b.banned(&subtask) || b.is_unavailable(&name) {
                return Step::Stuck(format!("I cannot {verb} the {name}"));
            }
            if b.held.is_some() {
                return self.free_hand(None, &what);
            }
            if b.is_at(&name) {
                return Step::Do(Decision::new(
                    subtask,
                    format!("{what}: I stand at the {name}, so I {verb} it."),
                ));
            }
            let go = Subtask::new(Action::GoTo, name.clone());
            if b.banned(&go) {
                return Step::Stuck(format!("I cannot reach the {name}"));
            }
            return Step::Do(Decision::new(
                go,
                format!("{what}: I go to the {name} to {verb} it."),
            ));
        }
        Step::Stuck(format!("{what} should already hold"))
    }
}
