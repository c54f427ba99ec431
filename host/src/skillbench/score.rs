//! Scoring episode journals: per action, the success rate with its Wilson interval, SPL for
//! navigation, time to success, collisions, contact impulses, limit violations and drops; the
//! success rate again per stratum and per scene. Derived from the journals alone.

use super::run::{EpisodeJournal, Measures, Outcome};
use crate::journal::round4;
use homie_metrics::Rate;
use homie_plugin_api::{Action, ObservationMode};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write;

/// The figures of one action's episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActionReport {
    /// The action.
    pub action: Action,
    /// The skill that ran it.
    pub skill: String,
    /// What the skill observed (absent: privileged): perception only when the setting asks
    /// for it and the skill takes it.
    #[serde(default, skip_serializing_if = "ObservationMode::is_privileged")]
    pub observation: ObservationMode,
    /// Episodes that ran.
    pub episodes: u64,
    /// Episodes whose start could not be set up (in no rate).
    pub invalid: u64,
    /// Success rate with its 95 % interval.
    pub success: Option<Rate>,
    /// Mean SPL (navigation).
    pub spl: Option<f64>,
    /// Mean seconds to success, over the successes.
    pub seconds_to_success: Option<f64>,
    /// Mean physics steps per episode in which the base touched an obstacle.
    pub collision_steps: Option<f64>,
    /// Mean contact impulse per episode between the base or finger pads and the world, N·s.
    #[serde(default)]
    pub contact_impulse: Option<f64>,
    /// Mean over episodes of each one's largest contact force on the base and pads, N.
    #[serde(default)]
    pub peak_contact_force: Option<f64>,
    /// Mean ticks per episode whose command broke a velocity or joint limit.
    pub limit_ticks: Option<f64>,
    /// Objects that slipped or dropped out of the closed hand, in all.
    pub drops: u64,
    /// Success by stratum.
    pub strata: Vec<GroupReport>,
    /// Success by scene.
    pub scenes: Vec<GroupReport>,
}

/// The success of a group of episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupReport {
    /// The stratum or scene.
    pub name: String,
    /// Success rate with its 95 % interval.
    pub success: Option<Rate>,
    /// Mean SPL (navigation).
    pub spl: Option<f64>,
}

/// Running sums over a group of episodes.
#[derive(Debug, Default)]
struct Tally {
    runs: u64,
    successes: u64,
    spl: Vec<f64>,
    seconds: Vec<f64>,
    collisions: u64,
    impulse: f64,
    peak_force: f64,
    limits: u64,
    drops: u64,
    invalid: u64,
}

impl Tally {
    fn add(&mut self, outcome: &Outcome) {
        match outcome {
            Outcome::Invalid { .. } => self.invalid += 1,
            Outcome::Ran { measures, .. } => self.add_measures(measures),
        }
    }

    fn add_measures(&mut self, m: &Measures) {
        self.runs += 1;
        self.successes += u64::from(m.success);
        self.spl.extend(m.spl);
        self.seconds.extend(m.seconds_to_success);
        self.collisions += m.collision_steps;
        self.impulse += m.contact_impulse;
        self.peak_force += m.peak_contact_force;
        self.limits += u64::from(m.base_limit_ticks + m.arm_limit_ticks + m.non_finite_ticks);
        self.drops += u64::from(m.drops);
    }

    fn group(&self, name: &str) -> GroupReport {
        GroupReport {
            name: name.to_string(),
            success: Rate::of(self.successes, self.runs),
            spl: mean(&self.spl),
        }
    }
}

fn mean(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| round4(values.iter().sum::<f64>() / values.len() as f64))
}

fn per_run(total: u64, runs: u64) -> Option<f64> {
    mean_of(total as f64, runs)
}

fn mean_of(total: f64, runs: u64) -> Option<f64> {
    (runs > 0).then(|| round4(total / runs as f64))
}

/// Scores journals, one report per action present, in the order of [`Action::ALL`].
pub fn score(journals: &[EpisodeJournal]) -> Vec<ActionReport> {
    Action::ALL
        .iter()
        .filter_map(|&action| {
            let of_action: Vec<&EpisodeJournal> = journals
                .iter()
                .filter(|j| j.episode.action == action)
                .collect();
            let first = of_action.first()?;
            let mut all = Tally::default();
            let mut strata: BTreeMap<&str, Tally> = BTreeMap::new();
            let mut scenes: BTreeMap<&str, Tally> = BTreeMap::new();
            for journal in &of_action {
                all.add(&journal.outcome);
                strata
                    .entry(&journal.episode.stratum)
                    .or_default()
                    .add(&journal.outcome);
                scenes
                    .entry(&journal.episode.scene)
                    .or_default()
                    .add(&journal.outcome);
            }
            let groups =
                |map: &BTreeMap<&str, Tally>| map.iter().map(|(name, t)| t.group(name)).collect();
            let observation = of_action
                .iter()
                .find_map(|j| match &j.outcome {
                    Outcome::Ran { execution, .. } => execution.attempts.first(),
                    Outcome::Invalid { .. } => None,
                })
                .map_or(ObservationMode::Privileged, |a| a.observation);
            Some(ActionReport {
                action,
                skill: first.skill.clone(),
                observation,
                episodes: all.runs,
                invalid: all.invalid,
                success: Rate::of(all.successes, all.runs),
                spl: mean(&all.spl),
                seconds_to_success: mean(&all.seconds),
                collision_steps: per_run(all.collisions, all.runs),
                contact_impulse: mean_of(all.impulse, all.runs),
                peak_contact_force: mean_of(all.peak_force, all.runs),
                limit_ticks: per_run(all.limits, all.runs),
                drops: all.drops,
                strata: groups(&strata),
                scenes: groups(&scenes),
            })
        })
        .collect()
}

/// The reports as a fixed-width table: one line per action, then its strata and scenes.
pub fn render(reports: &[ActionReport]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<24} {:>5} {:>7} {:>15} {:>6} {:>7} {:>8} {:>8} {:>8} {:>5}",
        "action / group",
        "n",
        "SR",
        "95% interval",
        "SPL",
        "t (s)",
        "coll/ep",
        "N·s/ep",
        "limit/ep",
        "drops"
    );
    let figure = |v: Option<f64>, digits: usize| match v {
        Some(v) => format!("{v:.digits$}"),
        None => "-".to_string(),
    };
    let rate = |r: &Option<Rate>| match r {
        Some(r) => (
            format!("{:.1}%", 100.0 * r.rate),
            format!("[{:.1}, {:.1}]", 100.0 * r.low, 100.0 * r.high),
        ),
        None => ("-".to_string(), "-".to_string()),
    };
    for report in reports {
        let (sr, interval) = rate(&report.success);
        let name = match report.observation {
            ObservationMode::Privileged => format!("{} ({})", report.action, report.skill),
            mode => format!("{} ({}, {})", report.action, report.skill, mode.name()),
        };
        let _ = writeln!(
            out,
            "{name:<24} {:>5} {sr:>7} {interval:>15} {:>6} {:>7} {:>8} {:>8} {:>8} {:>5}",
            report.episodes,
            figure(report.spl, 3),
            figure(report.seconds_to_success, 1),
            figure(report.collision_steps, 1),
            figure(report.contact_impulse, 2),
            figure(report.limit_ticks, 1),
            report.drops,
        );
        let strata = report.strata.iter().map(|g| (g, ""));
        for (group, prefix) in strata.chain(report.scenes.iter().map(|g| (g, "scene "))) {
            let (sr, interval) = rate(&group.success);
            let n = group.success.map_or(0, |r| r.n);
            let name = format!("  {prefix}{}", group.name);
            let _ = writeln!(
                out,
                "{name:<24} {n:>5} {sr:>7} {interval:>15} {:>6}",
                figure(group.spl, 3)
            );
        }
        if report.invalid > 0 {
            let _ = writeln!(out, "  ({} episodes could not be set up)", report.invalid);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::journal::Execution;
    use crate::skillbench::Episode;
    use crate::world::WorldSettings;

    fn journal(id: &str, measures: Measures) -> EpisodeJournal {
        EpisodeJournal {
            episode: Episode {
                id: id.to_string(),
                action: Action::Open,
                scene: "apartment".to_string(),
                start: [0.0; 3],
                initial: Default::default(),
                target: "fridge".to_string(),
                place: None,
                stratum: "revolute".to_string(),
                geodesic: None,
                clutter: None,
            },
            skill: "open".to_string(),
            world: WorldSettings::default(),
            seed: 1,
            outcome: Outcome::Ran {
                execution: Execution {
                    attempts: vec![],
                    success: measures.success,
                    error: None,
                    feedback: None,
                },
                measures,
            },
        }
    }

    #[test]
    fn contact_figures_are_means_over_the_episodes_that_ran() {
        let rammed = Measures {
            success: true,
            contact_impulse: 3.0,
            peak_contact_force: 40.0,
            ..Measures::default()
        };
        let gentle = Measures {
            contact_impulse: 1.0,
            peak_contact_force: 10.0,
            ..Measures::default()
        };
        let reports = score(&[journal("open-0001", rammed), journal("open-0002", gentle)]);
        let open = &reports[0];
        assert_eq!(open.contact_impulse, Some(2.0));
        assert_eq!(open.peak_contact_force, Some(25.0));
        assert!(render(&reports).contains("N·s/ep"));
    }
}
