//! The planner contract: each round the host sends a [`PlanRequest`] and the planner answers with
//! text in EMMOE's format (`Analysis: … / Subtask: [Action, target] / Model: …`).
//!
//! The host renders the full EMMOE prompt into [`PlanRequest::prompt`] (for language models) and
//! passes the same facts as structured data (for symbolic planners). The host parses the answer
//! itself, so format errors are measured the same way for every planner.

use crate::{ApiVersion, PluginError, Subtask};
use serde::{Deserialize, Serialize};

/// What a planner says about itself.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlannerInfo {
    /// Name shown in reports.
    pub name: String,
    /// The planner's own version.
    pub version: String,
    /// The plugin API version it was built against.
    pub api_version: ApiVersion,
    /// A privileged planner (an oracle) receives the task's annotated keypaths in
    /// [`TrialStart::keypaths`]; others receive none.
    pub privileged: bool,
    /// A goal-informed planner (a symbolic planner) receives the task's goal conditions in
    /// [`TrialStart::goals`] (but no keypaths and no object locations); others receive none.
    #[serde(default)]
    pub goal_informed: bool,
}

/// What a goal condition asks of the final world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GoalKind {
    /// One of `objects` rests on `place`.
    On,
    /// One of `objects` rests inside `place`.
    In,
    /// One of `objects` is held.
    Held,
    /// Each of `objects` (openable furniture) is open.
    Open,
    /// Each of `objects` (openable furniture) is closed.
    Closed,
}

/// A goal condition on the final world state. All conditions of a task must hold; `objects` lists alternatives for
/// on/in/held (open-ended tasks) and the furniture concerned for open/closed.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Goal {
    /// The kind.
    pub kind: GoalKind,
    /// Scene names of the objects concerned.
    pub objects: Vec<String>,
    /// Scene name of the place (on/in).
    pub place: Option<String>,
}

/// Sent once at the start of every trial, before the first [`PlanRequest`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialStart {
    /// Task identifier.
    pub task_id: String,
    /// The instruction given to the robot.
    pub instruction: String,
    /// Trial index within the task (0-based).
    pub trial: u32,
    /// Seed for any randomness the planner uses.
    pub seed: u64,
    /// The models (skills) the planner may name on its `Model:` line.
    pub models: Vec<ModelInfo>,
    /// The task's keypaths; only filled for privileged planners.
    pub keypaths: Vec<Vec<Subtask>>,
    /// Names of the home's rooms, which any planner may name as a `Go to` target (the robot
    /// knows the floor plan, not where things are).
    #[serde(default)]
    pub rooms: Vec<String>,
    /// The task's goal conditions; only filled for goal-informed planners.
    #[serde(default)]
    pub goals: Vec<Goal>,
}

/// A model (skill) offered to the planner.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModelInfo {
    /// Name to write on the `Model:` line.
    pub name: String,
    /// Actions it performs.
    pub actions: Vec<crate::Action>,
}

/// One line of the execution history.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HistoryEntry {
    /// Round number, from 1.
    pub round: u32,
    /// The subtask as the planner wrote it, without brackets (`Go to, fridge`).
    pub text: String,
    /// The parsed subtask, when the action was valid.
    pub subtask: Option<Subtask>,
    /// Whether the round succeeded.
    pub success: bool,
}

/// Whether an openable object is open.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OpenState {
    /// Open past its open threshold.
    Open,
    /// Not open.
    Closed,
}

/// How an object rests on another.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Relation {
    /// On top of a receptacle surface.
    On,
    /// Inside a container.
    In,
}

/// What an object rests on or in.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Support {
    /// On or in.
    pub relation: Relation,
    /// Name of the supporting object.
    pub place: String,
}

/// An object the head camera can see.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeenObject {
    /// Scene name of the object.
    pub name: String,
    /// Its category (`apple`, `fridge`, …).
    pub category: String,
    /// Open or closed, for openable objects.
    pub state: Option<OpenState>,
    /// What it rests on or in, when known.
    pub support: Option<Support>,
    /// Horizontal distance from the robot's base, m.
    pub distance: f64,
}

/// The four view directions, 90° apart, the robot turning in place.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ViewDirection {
    /// Straight ahead.
    Front,
    /// Turned 90° to the left.
    Left,
    /// Turned 180°.
    Back,
    /// Turned 90° to the right.
    Right,
}

impl ViewDirection {
    /// The four directions in EMMOE's order.
    pub const ALL: [ViewDirection; 4] = [
        ViewDirection::Front,
        ViewDirection::Left,
        ViewDirection::Back,
        ViewDirection::Right,
    ];

    /// Yaw offset from the robot's heading, rad.
    pub fn yaw_offset(self) -> f64 {
        use std::f64::consts::{FRAC_PI_2, PI};
        match self {
            ViewDirection::Front => 0.0,
            ViewDirection::Left => FRAC_PI_2,
            ViewDirection::Back => PI,
            ViewDirection::Right => -FRAC_PI_2,
        }
    }

    /// Lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            ViewDirection::Front => "front",
            ViewDirection::Left => "left",
            ViewDirection::Back => "back",
            ViewDirection::Right => "right",
        }
    }
}

/// What the head camera sees in one direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct View {
    /// Direction of this view.
    pub direction: ViewDirection,
    /// Visible objects, nearest first.
    pub objects: Vec<SeenObject>,
}

/// What the robot observes at the start of a round.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// The room the base stands in, if any.
    pub room: Option<String>,
    /// The four views, in [`ViewDirection::ALL`] order.
    pub views: Vec<View>,
    /// Names of the held objects.
    pub inventory: Vec<String>,
}

/// The rendered prompt, ready to send to a language model.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Prompt {
    /// The system prompt.
    pub system: String,
    /// This round's instruction (`Task: …` / `Inventory: …` / … / `Now based on …`).
    pub user: String,
}

/// One first-person picture of the head camera, sent to multimodal planners when the experiment
/// renders images (`[images] views = true`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ViewImage {
    /// Direction of the view.
    pub direction: ViewDirection,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The PNG file, base64-encoded (standard alphabet, padded), ready for a `data:image/png`
    /// URL.
    pub png_base64: String,
}

/// One round's question to the planner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanRequest {
    /// Round number, from 1.
    pub round: u32,
    /// How many answers of this round were already rejected as unparseable (0 on the first ask).
    pub reask: u32,
    /// The task instruction.
    pub task: String,
    /// Names of the held objects.
    pub inventory: Vec<String>,
    /// Execution history so far.
    pub history: Vec<HistoryEntry>,
    /// Feedback on the last round; `None` after a success.
    pub feedback: Option<String>,
    /// What the robot observes now.
    pub observation: Observation,
    /// The models offered on the `Model:` line.
    pub models: Vec<ModelInfo>,
    /// The same facts rendered as EMMOE prompt text.
    pub prompt: Prompt,
    /// The four first-person views in [`ViewDirection::ALL`] order, when the experiment renders
    /// images; empty otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub images: Vec<ViewImage>,
}

/// What answering one ask cost a model-backed planner.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Usage {
    /// Tokens of the prompt, as the model server counted them.
    pub prompt_tokens: u64,
    /// Tokens of the answer.
    pub completion_tokens: u64,
    /// Requests sent for this ask (more than 1 after retries).
    pub requests: u32,
    /// Wall time from the first request to the answer, ms.
    pub latency_ms: f64,
    /// Price of the tokens, when the experiment prices them (in the config's currency).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost: Option<f64>,
}

impl Usage {
    /// The sum of two usages (cost is summed where either has one).
    pub fn plus(self, other: Usage) -> Usage {
        Usage {
            prompt_tokens: self.prompt_tokens + other.prompt_tokens,
            completion_tokens: self.completion_tokens + other.completion_tokens,
            requests: self.requests + other.requests,
            latency_ms: self.latency_ms + other.latency_ms,
            cost: match (self.cost, other.cost) {
                (None, None) => None,
                (a, b) => Some(a.unwrap_or(0.0) + b.unwrap_or(0.0)),
            },
        }
    }
}

/// The planner's answer: free text, parsed by the host.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanResponse {
    /// The answer text.
    pub text: String,
    /// The answer was cut off (a language model stopped at its token limit): the host counts it
    /// as a format failure and asks again, whatever the text holds.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub truncated: bool,
    /// What the answer cost, for model-backed planners.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub usage: Option<Usage>,
}

impl PlanResponse {
    /// A complete answer with this text and no usage.
    pub fn text(text: impl Into<String>) -> Self {
        PlanResponse {
            text: text.into(),
            truncated: false,
            usage: None,
        }
    }

    /// A well-formed answer for `subtask` with the given analysis and model.
    pub fn format(analysis: &str, subtask: &Subtask, model: &str) -> Self {
        PlanResponse::text(format!(
            "Analysis: {analysis}\nSubtask: {subtask}\nModel: {model}"
        ))
    }
}

/// A high-level planner.
///
/// The host calls [`Planner::begin_trial`] once per trial and then [`Planner::plan`] once per
/// ask (several times in one round when an answer could not be parsed).
pub trait Planner: Send {
    /// Name, version and API version.
    fn info(&self) -> PlannerInfo;

    /// Resets per-trial state.
    fn begin_trial(&mut self, start: &TrialStart) -> Result<(), PluginError>;

    /// Answers one round.
    fn plan(&mut self, request: &PlanRequest) -> Result<PlanResponse, PluginError>;
}

/// A boxed planner (a `Box<dyn Planner>`, say) is a planner.
impl<T: Planner + ?Sized> Planner for Box<T> {
    fn info(&self) -> PlannerInfo {
        (**self).info()
    }

    fn begin_trial(&mut self, start: &TrialStart) -> Result<(), PluginError> {
        (**self).begin_trial(start)
    }

    fn plan(&mut self, request: &PlanRequest) -> Result<PlanResponse, PluginError> {
        (**self).plan(request)
    }
}
