//! The symbolic planner: a classical, non-LLM baseline that plans from the task's goal
//! conditions.
//!
//! It is *goal-informed* (it receives the goal conditions and the room names at the start of the
//! trial) but not privileged: it gets no keypaths and no object locations, so it must find
//! things by looking. Each round it
//!
//! 1. updates its [`belief`] from the history, the feedback sentence on the last round
//!    ([`feedback`]) and the observation: what it has seen, where each object rests, which
//!    containers are open, what it holds and where it stands;
//! 2. decides ([`decide`]) the next subtask toward the first goal it can make progress on (in the
//!    task's order, a `closed` goal once nothing else needs the container, `held` goals last):
//!    fetch an object (from an openable container: go to the container, open it, pick), bring it
//!    to the place (opening a closed container first, with a free hand), open or close
//!    furniture;
//! 3. explores for what it has not seen: furniture in rooms it has not entered; objects in
//!    containers the goals or the instruction name, in rooms the instruction names, in
//!    containers near other goal objects, in new rooms, in the other containers, and last by
//!    visiting furniture from close by;
//! 4. answers `[End]` when every goal holds in its belief (after going to the room the
//!    instruction says to end in, if any), or when nothing is left to try.
//!
//! Failures are re-planned from the feedback: "far away" goes to the target first, "closed"
//! opens the container, "hand is full" puts the held object down (back where it came from, or a
//! goal object on the nearest surface), "does not exist" and "can not" rule the target out,
//! "time out" and "too difficult" retry (re-approaching before the last try) and then move on
//! to an alternative object or approach (going to what the object rests on), "object is
//! missing" searches the object again; a `Go to` that cannot complete right after opening a
//! door closes it first. Every subtask has a bounded number of tries and of successes, so a
//! trial always ends. The planner is deterministic: it uses no randomness at all, and it never
//! relies on the names of a particular scene, only on the names it observes, the goals' names
//! and the room names.

pub mod belief;
pub mod decide;
pub mod feedback;

use belief::Belief;
use decide::{Context, Decision, final_room, instruction_words};
use homie_plugin_api::{
    API_VERSION, Action, Goal, ModelInfo, PlanRequest, PlanResponse, Planner, PlannerInfo,
    PluginError, Subtask, TrialStart,
};

/// After this many rounds of its own the planner ends, whatever the host's round cap.
pub const MAX_ROUNDS: usize = 100;

/// The goal-informed symbolic planner (see the [module documentation](self)).
#[derive(Debug, Clone, Default)]
pub struct SymbolicPlanner {
    goals: Vec<Goal>,
    words: String,
    final_room: Option<String>,
    models: Vec<ModelInfo>,
    belief: Belief,
}

impl SymbolicPlanner {
    /// A planner with no trial yet (it gets the goals in [`Planner::begin_trial`]).
    pub fn new() -> Self {
        Self::default()
    }

    /// Its belief about the current trial.
    pub fn belief(&self) -> &Belief {
        &self.belief
    }

    /// The goals of the current trial.
    pub fn goals(&self) -> &[Goal] {
        &self.goals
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

    /// Updates the belief from `request` and decides the next subtask.
    pub fn next(&mut self, request: &PlanRequest) -> Decision {
        self.belief
            .record(&request.history, request.feedback.as_deref());
        self.belief
            .observe(&request.observation, &request.inventory);
        if request.history.len() >= MAX_ROUNDS {
            return Decision {
                subtask: Subtask::end(),
                analysis: format!("I have used {MAX_ROUNDS} rounds, so I stop here."),
            };
        }
        Context {
            belief: &self.belief,
            goals: &self.goals,
            words: &self.words,
            final_room: self.final_room.as_deref(),
        }
        .decide()
    }
}

impl Planner for SymbolicPlanner {
    fn info(&self) -> PlannerInfo {
        PlannerInfo {
            name: "symbolic".to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            api_version: API_VERSION,
            privileged: false,
            goal_informed: true,
        }
    }

    fn begin_trial(&mut self, start: &TrialStart) -> Result<(), PluginError> {
        self.goals = start.goals.clone();
        self.words = instruction_words(&start.instruction);
        self.final_room = final_room(&start.instruction, &start.rooms).cloned();
        self.models = start.models.clone();
        self.belief = Belief::new(&start.rooms, &start.goals);
        Ok(())
    }

    fn plan(&mut self, request: &PlanRequest) -> Result<PlanResponse, PluginError> {
        let decision = self.next(request);
        let models = if request.models.is_empty() {
            &self.models
        } else {
            &request.models
        };
        let model = SymbolicPlanner::model_for(models, decision.subtask.action).unwrap_or("None");
        Ok(PlanResponse::format(
            &decision.analysis,
            &decision.subtask,
            model,
        ))
    }
}

#[cfg(test)]
mod tests;
