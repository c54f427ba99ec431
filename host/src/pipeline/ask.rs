//! Asking the planner for a round's subtask, EMMOE's `Pipeline.parse`: the round instruction is
//! rendered and sent, the answer parsed; an unparseable answer (F1) is asked again with the
//! format feedback, up to the round's limit.

use super::contained;
use super::feedback::sentence;
use crate::journal::{Ask, EndReason, bounded};
use homie_metrics::ErrorCode;
use homie_plugin_api::text::{ParsedResponse, parse_response, render_instruction};
use homie_plugin_api::{
    HistoryEntry, ModelInfo, Observation, PlanRequest, PlanResponse, Planner, Prompt, ViewImage,
};

/// The parse error recorded for an answer the planner reports as cut off.
const TRUNCATED: &str = "the answer was cut off at the model's token limit";

/// Everything one round asks the planner about.
#[derive(Debug, Clone, Copy)]
pub struct Question<'a> {
    /// Round number, from 1.
    pub round: u32,
    /// The task's instruction.
    pub instruction: &'a str,
    /// What the robot holds.
    pub inventory: &'a [String],
    /// The earlier rounds.
    pub history: &'a [HistoryEntry],
    /// The feedback of the previous round.
    pub feedback: Option<&'a str>,
    /// What the robot observes.
    pub observation: &'a Observation,
    /// The models (skills) offered.
    pub models: &'a [ModelInfo],
    /// The system prompt.
    pub system: &'a str,
    /// The head camera's views, when rendered.
    pub images: &'a [ViewImage],
    /// Most unparseable answers before the round gives up.
    pub max_format_failures: u32,
}

/// What asking gave.
#[derive(Debug, Clone, PartialEq)]
pub struct Asked {
    /// Every ask, in order.
    pub asks: Vec<Ask>,
    /// The feedback in force after the asks: the previous round's, or the format feedback of the
    /// last unparseable answer.
    pub feedback: Option<String>,
    /// The parsed answer, or why the trial ends instead: the planner failed, or no answer parsed.
    pub answer: Result<ParsedResponse, EndReason>,
}

/// Asks `planner` until an answer parses, the planner fails, or `max_format_failures` answers
/// did not parse.
pub fn ask(planner: &mut dyn Planner, question: &Question<'_>) -> Asked {
    let mut asks = Vec::new();
    let mut feedback = question.feedback.map(str::to_string);
    for reask in 0..question.max_format_failures {
        let request = request(question, reask, feedback.clone());
        let prompt = request.prompt.user.clone();
        let mut answer = match contained(|| planner.plan(&request)) {
            Ok(answer) => answer,
            Err(reason) => {
                asks.push(Ask {
                    prompt,
                    response: None,
                    response_cut: 0,
                    parse_error: None,
                    usage: None,
                });
                return Asked {
                    asks,
                    feedback,
                    answer: Err(EndReason::PlannerFault(reason)),
                };
            }
        };
        let response_cut = bounded::cut(&mut answer.text, bounded::MAX_ANSWER_BYTES);
        let parsed = parse(&answer);
        let parse_error = match &parsed {
            Ok(_) => None,
            Err((hint, error)) => {
                feedback = Some(sentence(ErrorCode::F1, hint, ""));
                Some(error.clone())
            }
        };
        asks.push(Ask {
            prompt,
            response: Some(answer.text),
            response_cut,
            parse_error,
            usage: answer.usage,
        });
        if let Ok(parsed) = parsed {
            return Asked {
                asks,
                feedback,
                answer: Ok(parsed),
            };
        }
    }
    Asked {
        asks,
        feedback,
        answer: Err(EndReason::FormatFailures),
    }
}

/// The request of one ask.
fn request(question: &Question<'_>, reask: u32, feedback: Option<String>) -> PlanRequest {
    let user = render_instruction(
        question.instruction,
        question.inventory,
        question.history,
        feedback.as_deref(),
        question.observation,
    );
    PlanRequest {
        round: question.round,
        reask,
        task: question.instruction.to_string(),
        inventory: question.inventory.to_vec(),
        history: question.history.to_vec(),
        feedback,
        observation: question.observation.clone(),
        models: question.models.to_vec(),
        prompt: Prompt {
            system: question.system.to_string(),
            user,
        },
        images: question.images.to_vec(),
    }
}

/// The parsed answer, or the action it seems to name (`none` when it names none) and why it
/// cannot be parsed.
fn parse(answer: &PlanResponse) -> Result<ParsedResponse, (String, String)> {
    if answer.truncated {
        return Err(("none".to_string(), TRUNCATED.to_string()));
    }
    parse_response(&answer.text).map_err(|e| {
        let hint = e.action_hint.clone().unwrap_or_else(|| "none".to_string());
        (hint, e.to_string())
    })
}
