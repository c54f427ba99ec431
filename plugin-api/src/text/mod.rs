//! The EMMOE text protocol: the system prompt and the round instruction ([`prompt`]), the parser
//! for planner answers ([`parse`]: `Analysis: … / Subtask: [Action, target] / Model: …`), and
//! the normal form names are compared in ([`names`]).
//!
//! Everything here is deterministic, pure string work so that the host, language-model planners
//! and scoring tools render and read exactly the same text.
//!
//! ## Round instruction
//! [`render_instruction`] produces one line each (every line, the last included, ends in `\n`):
//!
//! ```text
//! Task: Put the apple in the fridge
//! Inventory: None
//! Historical Execution: (1) Go to, fridge(success) (2) Open, fridge(fail)
//! Feedback: Unable to open, the target is far away
//! Observation: You are in the kitchen. Front view: fridge (closed), apple (on table). Left view: nothing. Back view: nothing. Right view: nothing.
//! Now based on the instruction above, please output Analysis, Subtask and Model in the mentioned format.
//! ```
//!
//! (the history line keeps the trailing space of its last entry).
//!
//! ## Parsing answers
//! [`parse_response`] finds the labels `Analysis`, `Subtask` and `Model` case-insensitively
//! anywhere in the text, with or without markdown decoration (`**Subtask:**`, `### Subtask`,
//! bullets, code fences, backticks, quotes), and reads the first bracket pair after the first
//! `Subtask` label. An action outside the action list is *not* a parse error: it parses with
//! [`ParsedResponse::action`] `None`, so the host can report F1.

pub mod names;
pub mod parse;
pub mod prompt;

pub use names::normalize;
pub use parse::{ParsedResponse, ResponseError, ResponseErrorKind, parse_response};
pub use prompt::{
    INSTRUCTION_TAIL, history_line, observation_line, render_instruction, system_prompt,
};
