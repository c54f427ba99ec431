//! Skill success rates from the exact attempt logs.

use crate::TrialRecord;
use crate::interval::Estimate;
use homie_plugin_api::Action;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Execution attempts of one action's skill and how many succeeded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkillStat {
    /// Execution attempts.
    pub attempts: usize,
    /// Successful attempts.
    pub successes: usize,
    /// successes / attempts with its Wilson interval; `None` without attempts.
    pub sr: Option<Estimate>,
}

/// The five actions performed by skills; they are always reported, even without attempts.
const SKILL_ACTIONS: [Action; 5] = [
    Action::GoTo,
    Action::Pick,
    Action::Put,
    Action::Open,
    Action::Close,
];

/// Skill success rate per action name (`"Go to"`, `"Pick"`, …) over every attempt of every trial.
/// Go to, Pick, Put, Open and Close are always present; any other action appears only when
/// attempts of it were logged.
pub fn skill_stats(records: &[TrialRecord]) -> BTreeMap<String, SkillStat> {
    let mut tally = SkillTally::default();
    for record in records {
        tally.add(record);
    }
    tally.finish()
}

/// The running counts behind [`skill_stats`]: (attempts, successes) per action.
#[derive(Debug, Clone, Default)]
pub(crate) struct SkillTally {
    counts: BTreeMap<Action, (usize, usize)>,
}

impl SkillTally {
    /// Counts one trial's attempts.
    pub(crate) fn add(&mut self, record: &TrialRecord) {
        for attempt in &record.attempts {
            let entry = self.counts.entry(attempt.action).or_insert((0, 0));
            entry.0 += 1;
            entry.1 += usize::from(attempt.success);
        }
    }

    /// The statistics of every attempt counted so far, by action name.
    pub(crate) fn finish(&self) -> BTreeMap<String, SkillStat> {
        let mut counts: BTreeMap<String, (usize, usize)> = SKILL_ACTIONS
            .iter()
            .map(|action| (action.as_str().to_string(), (0, 0)))
            .collect();
        for (action, &count) in &self.counts {
            counts.insert(action.as_str().to_string(), count);
        }
        counts
            .into_iter()
            .map(|(name, (attempts, successes))| {
                let stat = SkillStat {
                    attempts,
                    successes,
                    sr: Estimate::wilson(successes, attempts),
                };
                (name, stat)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::AttemptRecord;
    use crate::fixtures::record;

    fn attempts(list: &[(Action, bool)]) -> TrialRecord {
        let mut rec = record("1", "train", &[], vec![], vec![]);
        rec.attempts = list
            .iter()
            .map(|&(action, success)| AttemptRecord { action, success })
            .collect();
        rec
    }

    #[test]
    fn skill_sr_is_exact_from_attempts() {
        let records = [
            attempts(&[
                (Action::GoTo, false),
                (Action::GoTo, true),
                (Action::Pick, false),
                (Action::Pick, false),
                (Action::Pick, false),
            ]),
            attempts(&[
                (Action::GoTo, true),
                (Action::Pick, true),
                (Action::Put, false),
            ]),
        ];
        let stats = skill_stats(&records);
        let names: Vec<&str> = stats.keys().map(String::as_str).collect();
        assert_eq!(names, ["Close", "Go to", "Open", "Pick", "Put"]);
        assert_eq!(
            stats["Go to"],
            SkillStat {
                attempts: 3,
                successes: 2,
                sr: Estimate::wilson(2, 3)
            }
        );
        assert_eq!(
            stats["Pick"],
            SkillStat {
                attempts: 4,
                successes: 1,
                sr: Estimate::wilson(1, 4)
            }
        );
        assert_eq!(
            stats["Put"],
            SkillStat {
                attempts: 1,
                successes: 0,
                sr: Estimate::wilson(0, 1)
            }
        );
        assert_eq!(
            stats["Open"],
            SkillStat {
                attempts: 0,
                successes: 0,
                sr: None
            }
        );
    }

    #[test]
    fn logged_end_attempts_are_reported_too() {
        let stats = skill_stats(&[attempts(&[(Action::End, true)])]);
        assert_eq!(stats.len(), 6);
        assert_eq!(stats["End"].sr.map(|e| e.value), Some(1.0));
    }
}
