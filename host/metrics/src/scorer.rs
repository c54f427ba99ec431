//! Scoring one trial at a time: [`Scorer`] keeps running sums (per group and per task), never
//! the records, so a run of any length is scored in memory proportional to its tasks.

use crate::errors::ErrorTally;
use crate::ratio::ratio;
use crate::skills::SkillTally;
use crate::summary::Accumulator;
use crate::tasks::{TaskOutcomes, pass_k};
use crate::usage::UsageTally;
use crate::{ErrorStats, MetricsReport, TrialRecord, TrialScore};
use std::collections::{BTreeMap, BTreeSet};

/// The running sums behind a [`MetricsReport`]: [`Scorer::add`] each trial, then
/// [`Scorer::finish`]. Adding trials in the same order gives the same report, bit for bit.
#[derive(Debug, Clone, Default)]
pub struct Scorer {
    overall: Accumulator,
    splits: BTreeMap<String, Accumulator>,
    attributes: BTreeMap<String, Accumulator>,
    skills: SkillTally,
    successful: ErrorTally,
    failed: ErrorTally,
    goals_held: usize,
    goals_reported: usize,
    usage: UsageTally,
}

/// The accumulator of `name` in `groups`, created on first use (without allocating a key for a
/// group already there).
fn group<'a>(groups: &'a mut BTreeMap<String, Accumulator>, name: &str) -> &'a mut Accumulator {
    if !groups.contains_key(name) {
        groups.insert(name.to_string(), Accumulator::default());
    }
    groups.get_mut(name).expect("inserted above")
}

impl Scorer {
    /// Scores one trial and adds it to every group it belongs to.
    pub fn add(&mut self, record: &TrialRecord) {
        let score = TrialScore::of(record);
        self.overall.add(record, &score);
        group(&mut self.splits, &record.split).add(record, &score);
        let named: BTreeSet<&str> = record.attributes.iter().map(String::as_str).collect();
        for attribute in named {
            group(&mut self.attributes, attribute).add(record, &score);
        }
        self.skills.add(record);
        if score.success {
            self.successful.add(record);
        } else {
            self.failed.add(record);
        }
        if let Some(held) = record.goal_satisfied {
            self.goals_reported += 1;
            self.goals_held += usize::from(held);
        }
        self.usage.add(record);
    }

    /// The report of every trial added so far.
    pub fn finish(&self) -> MetricsReport {
        let tasks: BTreeMap<String, TaskOutcomes> = self.overall.task_outcomes();
        MetricsReport {
            overall: self.overall.finish(),
            by_split: finish_all(&self.splits),
            by_attribute: finish_all(&self.attributes),
            skills: self.skills.finish(),
            errors: ErrorStats {
                successful: self.successful.finish(),
                failed: self.failed.finish(),
            },
            goal_satisfied: ratio(self.goals_held, self.goals_reported),
            pass_k: pass_k(&tasks),
            tasks,
            usage: self.usage.finish(),
        }
    }
}

fn finish_all(groups: &BTreeMap<String, Accumulator>) -> BTreeMap<String, crate::Summary> {
    groups
        .iter()
        .map(|(name, acc)| (name.clone(), acc.finish()))
        .collect()
}
