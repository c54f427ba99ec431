//! A journal read as the exports need it: the system prompt, and each round's prompt and final
//! answer with whether the round succeeded.

use crate::journal::{self, JournalLine};
use homie_plugin_api::Action;
use std::collections::BTreeMap;

/// Why a round gives no turn.
pub(crate) const NO_ANSWER: &str = "the planner gave no answer";
/// Why a round gives no turn.
pub(crate) const CUT_ANSWER: &str = "the answer was cut at the journal's 16 KiB bound";

/// One round's prompt and final answer (the one the host parsed; earlier asks of the round
/// were answers it could not parse, asked again).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Turn {
    /// The round, from 1.
    pub round: u32,
    /// The round instruction the planner was sent.
    pub prompt: String,
    /// The planner's answer.
    pub answer: String,
    /// Whether the round succeeded.
    pub success: bool,
    /// Whether the round's subtask was End.
    pub end: bool,
}

/// One trial's journal, read for export.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Trial {
    /// The task.
    pub task: String,
    /// The trial index (from 0).
    pub trial: u32,
    /// The system prompt.
    pub system: String,
    /// Whether the trial succeeded (TP = 1).
    pub success: bool,
    /// Every round in order; `None` where the round has no usable answer (counted in
    /// `skipped`).
    pub turns: Vec<Option<Turn>>,
    /// Rounds without a turn, by reason.
    pub skipped: BTreeMap<&'static str, usize>,
}

impl Trial {
    /// Reads a committed journal; an error says what is missing.
    pub fn of(lines: &[JournalLine]) -> Result<Trial, &'static str> {
        let ends = journal::ends(lines)?;
        let mut skipped = BTreeMap::new();
        let turns = journal::rounds(lines)
            .map(|round| {
                let turn = turn_of(round);
                if let Err(reason) = &turn {
                    *skipped.entry(*reason).or_insert(0) += 1;
                }
                turn.ok()
            })
            .collect();
        Ok(Trial {
            task: ends.task.to_string(),
            trial: ends.trial,
            system: ends.system_prompt.to_string(),
            success: homie_metrics::is_success(&ends.record.keypaths, &ends.record.steps),
            turns,
            skipped,
        })
    }
}

/// The turn of a round, or why it has none.
fn turn_of(round: &journal::RoundRecord) -> Result<Turn, &'static str> {
    let ask = round.asks.last().ok_or(NO_ANSWER)?;
    let answer = ask.response.as_ref().ok_or(NO_ANSWER)?;
    if ask.response_cut > 0 {
        return Err(CUT_ANSWER);
    }
    let end = round.parsed.as_ref().and_then(|p| p.action) == Some(Action::End);
    Ok(Turn {
        round: round.round,
        prompt: ask.prompt.clone(),
        answer: answer.clone(),
        success: round.success,
        end,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A turn of round `round`.
    pub(crate) fn turn(round: u32, answer: &str, success: bool) -> Option<Turn> {
        Some(Turn {
            round,
            prompt: format!("instruction {round}"),
            answer: answer.to_string(),
            success,
            end: answer.contains("[End]"),
        })
    }

    /// A trial with the system prompt `system` and `turns`.
    pub(crate) fn trial(success: bool, turns: Vec<Option<Turn>>) -> Trial {
        Trial {
            task: "t1".into(),
            trial: 0,
            system: "system".into(),
            success,
            turns,
            skipped: BTreeMap::new(),
        }
    }

    #[test]
    fn a_journal_without_its_start_or_end_is_refused() {
        assert!(Trial::of(&[]).is_err());
    }
}
