//! The trial journal: the one source of truth about a trial. One JSON line per entry: a
//! [`JournalLine::Start`], one [`JournalLine::Round`] per round, one [`JournalLine::End`].
//!
//! Everything a trial decided is recorded here as plain data: the asks and answers ([`Ask`]), the
//! parsed subtask, what its names resolved to ([`GroundingRecord`]), the pre-check that rejected
//! it ([`Rejection`]), every execution attempt ([`Execution`], [`AttemptLog`]), the feedback and
//! the robot's state after the round. The scored [`TrialRecord`] is derived from these lines
//! ([`record::derive`]), never kept beside them by hand, so scores, resumes and merges can all be
//! recomputed from committed journals.

mod attempt;
pub mod bounded;
pub mod record;

pub use attempt::{AttemptEnd, AttemptLog, Execution, Rejection};

/// Rounds a journal figure to 0.1 mm (or 0.1 mrad, 0.1 ms), so journals stay readable.
pub(crate) fn round4(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

use crate::goals::GoalResult;
use homie_metrics::TrialRecord;
use homie_plugin_api::text::ParsedResponse;
use homie_plugin_api::{PlannerInfo, Usage};
use serde::{Deserialize, Serialize};

/// Why a trial ended.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "reason", content = "detail")]
pub enum EndReason {
    /// The planner's own End.
    PlannerEnd,
    /// The round cap was reached.
    RoundCap,
    /// Too many unparseable answers in one round (forced End).
    FormatFailures,
    /// The planner failed (error or panic); the trial is aborted.
    PlannerFault(String),
}

/// One ask of a round (several when answers cannot be parsed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ask {
    /// The round instruction sent.
    pub prompt: String,
    /// The planner's answer (`None`: the planner failed instead of answering).
    pub response: Option<String>,
    /// How many bytes of the answer were cut off before it was parsed (it was longer than
    /// [`bounded::MAX_ANSWER_BYTES`]); absent when none.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub response_cut: usize,
    /// Why it could not be parsed.
    pub parse_error: Option<String>,
    /// What the answer cost, when the planner reports usage.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub usage: Option<Usage>,
}

/// Whether a count is zero (for `skip_serializing_if`).
pub(crate) fn is_zero(count: &usize) -> bool {
    *count == 0
}

/// What the names of a subtask resolved to, by scene names: the entities acted on when the
/// pre-checks passed; for a rejected subtask, the names that resolved (an unresolved name is
/// `None`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct GroundingRecord {
    /// Scene name of the target.
    pub target: Option<String>,
    /// Scene name of the place.
    pub place: Option<String>,
    /// The offered model the answer named.
    pub model: Option<String>,
}

/// One round of a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoundRecord {
    /// Round number, from 1 (unparsed asks belong to the round they were asked for).
    pub round: u32,
    /// The asks of this round.
    pub asks: Vec<Ask>,
    /// The parsed answer, when one parsed.
    pub parsed: Option<ParsedResponse>,
    /// What the subtask's names resolved to.
    pub grounding: Option<GroundingRecord>,
    /// The pre-check that failed.
    pub rejection: Option<Rejection>,
    /// The execution, when the subtask ran.
    pub execution: Option<Execution>,
    /// Whether the round succeeded.
    pub success: bool,
    /// Feedback given for the next round.
    pub feedback: Option<String>,
    /// Inventory after the round.
    pub inventory: Vec<String>,
    /// Base pose after the round.
    pub base: [f64; 3],
    /// Control ticks the round's skills ran (arm resets included).
    pub ticks: u32,
    /// Base path length during the round, m.
    pub base_path: f64,
}

/// A line of a trial journal (JSON lines: one `start`, one `round` per round, one `end`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum JournalLine {
    /// The trial's setup.
    Start {
        /// Task id.
        task: String,
        /// Trial index.
        trial: u32,
        /// The trial's seed.
        seed: u64,
        /// Scene name.
        scene: String,
        /// Instruction.
        instruction: String,
        /// The planner.
        planner: PlannerInfo,
        /// The robot's start pose.
        start: [f64; 3],
        /// The system prompt.
        system_prompt: String,
    },
    /// A round.
    Round(Box<RoundRecord>),
    /// The trial's end.
    End {
        /// Why it ended.
        end: EndReason,
        /// Goal conditions on the final world.
        goals: Vec<GoalResult>,
        /// The record scored by the metrics, derived from the lines before ([`record::derive`]).
        record: Box<TrialRecord>,
    },
}

/// Why a journal could not be encoded or read back.
#[derive(Debug, thiserror::Error)]
pub enum JournalError {
    /// A line could not be encoded as JSON.
    #[error("cannot encode journal line {line}: {source}")]
    Encode {
        /// 1-based line number.
        line: usize,
        /// The cause.
        source: serde_json::Error,
    },
    /// A line is not a journal line.
    #[error("line {line}: not a journal line: {source}")]
    Decode {
        /// 1-based line number.
        line: usize,
        /// The cause.
        source: serde_json::Error,
    },
}

/// The journal as JSON lines, one per entry.
pub fn to_bytes(journal: &[JournalLine]) -> Result<Vec<u8>, JournalError> {
    let mut bytes = Vec::new();
    for (index, line) in journal.iter().enumerate() {
        serde_json::to_writer(&mut bytes, line).map_err(|source| JournalError::Encode {
            line: index + 1,
            source,
        })?;
        bytes.push(b'\n');
    }
    Ok(bytes)
}

/// Reads a journal written by [`to_bytes`]; blank lines are skipped.
pub fn from_text(text: &str) -> Result<Vec<JournalLine>, JournalError> {
    text.lines()
        .enumerate()
        .filter(|(_, line)| !line.trim().is_empty())
        .map(|(index, line)| {
            serde_json::from_str(line).map_err(|source| JournalError::Decode {
                line: index + 1,
                source,
            })
        })
        .collect()
}

/// What the first and last lines of a committed journal say: the trial's setup and its record.
#[derive(Debug, Clone, Copy)]
pub struct Ends<'a> {
    /// The task id.
    pub task: &'a str,
    /// The trial index (from 0).
    pub trial: u32,
    /// The scene's name.
    pub scene: &'a str,
    /// The instruction.
    pub instruction: &'a str,
    /// The system prompt.
    pub system_prompt: &'a str,
    /// The record scored by the metrics.
    pub record: &'a TrialRecord,
}

/// The setup and record of a committed journal (a start line first, an end line last); an
/// error says which is missing.
pub fn ends(journal: &[JournalLine]) -> Result<Ends<'_>, &'static str> {
    let Some(JournalLine::Start {
        task,
        trial,
        scene,
        instruction,
        system_prompt,
        ..
    }) = journal.first()
    else {
        return Err("the journal does not begin with a start line");
    };
    let Some(JournalLine::End { record, .. }) = journal.last() else {
        return Err("the journal does not end with an end line");
    };
    Ok(Ends {
        task,
        trial: *trial,
        scene,
        instruction,
        system_prompt,
        record,
    })
}

/// The rounds of a journal, in order.
pub fn rounds(journal: &[JournalLine]) -> impl Iterator<Item = &RoundRecord> {
    journal.iter().filter_map(|line| match line {
        JournalLine::Round(round) => Some(round.as_ref()),
        _ => None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_round_trip_and_bad_lines_name_their_number() {
        let journal = vec![JournalLine::Round(Box::new(RoundRecord {
            round: 1,
            asks: Vec::new(),
            parsed: None,
            grounding: None,
            rejection: None,
            execution: None,
            success: false,
            feedback: None,
            inventory: Vec::new(),
            base: [0.0; 3],
            ticks: 0,
            base_path: 0.0,
        }))];
        let bytes = to_bytes(&journal).expect("encodes");
        let text = String::from_utf8(bytes).expect("utf-8");
        assert_eq!(from_text(&text).expect("decodes"), journal);
        let err = from_text(&format!("{text}\n{{\"kind\":\"nope\"}}\n")).expect_err("bad line");
        assert!(err.to_string().starts_with("line 3:"), "{err}");
    }
}
