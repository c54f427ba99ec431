//! Preference pairs (EMMOE.md §4): where the answer of round i failed and the re-planned answer
//! of round i + 1 of the same trial succeeded, prompt = instruction i, rejected = answer i,
//! chosen = answer i + 1.

use super::records::{ChatPair, Message, Record, Role, TextPair};
use super::{Style, Trial};
use std::collections::BTreeMap;

/// Why a failed-then-succeeded pair of rounds is left out.
pub(crate) const SAME_ANSWER: &str = "the re-plan repeated the failed answer";

/// The pairs of `trial` in `style`: TRL's standard form (`prompt`, `chosen` and `rejected` as
/// text; the prompt is instruction i alone, as EMMOE built them) or its conversational form
/// (`openai`: the system prompt and instruction i as messages, each answer an assistant
/// message); counts what is left out.
pub fn records(trial: &Trial, style: Style, skipped: &mut BTreeMap<String, usize>) -> Vec<Record> {
    let mut records = Vec::new();
    for pair in trial.turns.windows(2) {
        let [Some(failed), Some(replan)] = pair else {
            continue;
        };
        if failed.success || !replan.success || replan.round != failed.round + 1 {
            continue;
        }
        if failed.answer == replan.answer {
            *skipped.entry(SAME_ANSWER.to_string()).or_insert(0) += 1;
            continue;
        }
        records.push(match style {
            Style::OpenAi => Record::ChatPair(ChatPair {
                chosen: vec![Message::new(Role::Assistant, &replan.answer)],
                prompt: vec![
                    Message::new(Role::System, &trial.system),
                    Message::new(Role::User, &failed.prompt),
                ],
                rejected: vec![Message::new(Role::Assistant, &failed.answer)],
            }),
            _ => Record::TextPair(TextPair {
                chosen: replan.answer.clone(),
                prompt: failed.prompt.clone(),
                rejected: failed.answer.clone(),
            }),
        });
    }
    records
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::records::as_values;
    use crate::export::turns::tests::{trial, turn};
    use serde_json::json;

    #[test]
    fn a_failed_round_and_its_successful_replan_make_a_pair() {
        let t = trial(
            false,
            vec![
                turn(1, "[Open, fridge]", false),
                turn(2, "[Go to, fridge]", true),
                turn(3, "[Pick, milk]", false),
                turn(4, "[Pick, milk]", true),
                turn(5, "[Put, milk, sink]", false),
                None,
                turn(7, "[End]", true),
            ],
        );
        let mut skipped = BTreeMap::new();
        let pairs = as_values(&records(&t, Style::Trl, &mut skipped));
        assert_eq!(
            pairs,
            [json!({
                "prompt": "instruction 1",
                "chosen": "[Go to, fridge]",
                "rejected": "[Open, fridge]",
            })]
        );
        // Rounds 3 and 4 answered alike; round 5's re-plan has no usable answer.
        assert_eq!(skipped[SAME_ANSWER], 1);
        let conversational = as_values(&records(&t, Style::OpenAi, &mut BTreeMap::new()));
        assert_eq!(conversational[0]["prompt"][0]["role"], "system");
        assert_eq!(conversational[0]["prompt"][1]["content"], "instruction 1");
        assert_eq!(conversational[0]["chosen"][0]["content"], "[Go to, fridge]");
        assert_eq!(
            conversational[0]["rejected"][0]["content"],
            "[Open, fridge]"
        );
    }
}
