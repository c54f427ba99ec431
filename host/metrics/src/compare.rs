//! Paired comparison of two runs of the same tasks and trials: per metric the difference (B − A)
//! with a paired bootstrap interval by task, an exact McNemar test on the paired trial outcomes,
//! and the tasks that flip (`docs/metrics.md` §5).

use crate::bootstrap::{Additive, percentile_intervals};
use crate::interval::Estimate;
use crate::summary::Tally;
use crate::{TrialRecord, TrialScore};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How many mismatched trials a refusal names.
const NAMED_MISMATCHES: usize = 5;

/// Why two runs cannot be compared.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CompareError {
    /// The runs do not hold the same trials.
    #[error(
        "the runs do not hold the same trials: {} only in A{}, {} only in B{}",
        only_in_a.len(),
        named(only_in_a),
        only_in_b.len(),
        named(only_in_b)
    )]
    Mismatch {
        /// `task trial N` (N from 1) of the trials only the first run holds.
        only_in_a: Vec<String>,
        /// `task trial N` (N from 1) of the trials only the second run holds.
        only_in_b: Vec<String>,
    },
    /// A run holds one trial twice.
    #[error("run {run} holds task {task} trial {} twice", trial + 1)]
    Duplicate {
        /// `A` or `B`.
        run: char,
        /// The task id.
        task: String,
        /// The trial index (from 0, as records hold it).
        trial: u32,
    },
    /// Neither run holds a trial.
    #[error("neither run holds a trial")]
    Empty,
}

/// ` (x, y, …)`: the first few of `keys`, or nothing.
fn named(keys: &[String]) -> String {
    if keys.is_empty() {
        return String::new();
    }
    let first: Vec<&str> = keys
        .iter()
        .take(NAMED_MISMATCHES)
        .map(String::as_str)
        .collect();
    let more = if keys.len() > NAMED_MISMATCHES {
        ", …"
    } else {
        ""
    };
    format!(" ({}{more})", first.join(", "))
}

/// One metric of both runs and their difference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricDifference {
    /// `SR`, `PLWSR`, `TP`, `SRR` or `SER`.
    pub metric: String,
    /// The first run's value.
    pub a: Option<f64>,
    /// The second run's value.
    pub b: Option<f64>,
    /// B − A with its paired bootstrap interval by task; `None` when either value is.
    pub difference: Option<Estimate>,
}

/// The exact McNemar test on paired trial outcomes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct McNemar {
    /// Pairs the first run solved and the second did not.
    pub a_only: usize,
    /// Pairs the second run solved and the first did not.
    pub b_only: usize,
    /// Two-sided p-value: twice the binomial(a_only + b_only, 1/2) tail of the smaller count,
    /// at most 1 (1 without discordant pairs).
    pub p_value: f64,
}

/// A task whose successes differ between the runs.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Flip {
    /// The task id.
    pub task: String,
    /// Its trials (the same in both runs).
    pub trials: usize,
    /// The first run's successes.
    pub a_successes: usize,
    /// The second run's successes.
    pub b_successes: usize,
}

/// The comparison of run B with run A.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// Paired trials.
    pub trials: usize,
    /// Tasks.
    pub tasks: usize,
    /// SR, PLWSR, TP, SRR and SER of both runs and their differences.
    pub metrics: Vec<MetricDifference>,
    /// McNemar's test of the SR difference.
    pub mcnemar: McNemar,
    /// Tasks solved more often by one run than by the other, by task id.
    pub flipped: Vec<Flip>,
}

/// One task's sums in both runs: the cluster the paired bootstrap resamples.
#[derive(Debug, Clone, Default)]
struct Paired {
    a: Tally,
    b: Tally,
}

impl Additive for Paired {
    fn add(&mut self, other: &Paired) {
        self.a.add(&other.a);
        self.b.add(&other.b);
    }
}

/// A metric's value on the sums of some trials.
type Metric = fn(&Tally) -> Option<f64>;

/// The metrics compared, with their values on a tally.
const METRICS: [(&str, Metric); 5] = [
    ("SR", Tally::sr),
    ("PLWSR", Tally::plwsr),
    ("TP", Tally::tp),
    ("SRR", Tally::srr),
    ("SER", Tally::ser),
];

/// The trials of `records` by (task, trial), refusing duplicates.
fn by_trial(
    records: &[TrialRecord],
    run: char,
) -> Result<BTreeMap<(&str, u32), &TrialRecord>, CompareError> {
    let mut map = BTreeMap::new();
    for record in records {
        if map
            .insert((record.task_id.as_str(), record.trial), record)
            .is_some()
        {
            return Err(CompareError::Duplicate {
                run,
                task: record.task_id.clone(),
                trial: record.trial,
            });
        }
    }
    Ok(map)
}

/// `task trial N` (N from 1, as journals are named) of the keys of `from` missing in `other`.
fn missing(
    from: &BTreeMap<(&str, u32), &TrialRecord>,
    other: &BTreeMap<(&str, u32), &TrialRecord>,
) -> Vec<String> {
    from.keys()
        .filter(|key| !other.contains_key(*key))
        .map(|(task, trial)| format!("{task} trial {}", trial + 1))
        .collect()
}

/// Compares run B (`b`) with run A (`a`): both must hold exactly the same (task, trial) pairs.
pub fn compare(a: &[TrialRecord], b: &[TrialRecord]) -> Result<Comparison, CompareError> {
    let (a, b) = (by_trial(a, 'A')?, by_trial(b, 'B')?);
    let (only_in_a, only_in_b) = (missing(&a, &b), missing(&b, &a));
    if !only_in_a.is_empty() || !only_in_b.is_empty() {
        return Err(CompareError::Mismatch {
            only_in_a,
            only_in_b,
        });
    }
    if a.is_empty() {
        return Err(CompareError::Empty);
    }
    let mut tasks: BTreeMap<&str, Paired> = BTreeMap::new();
    let mut total = Paired::default();
    let (mut a_only, mut b_only) = (0, 0);
    for (key, record_a) in &a {
        let record_b = b[key];
        let (score_a, score_b) = (TrialScore::of(record_a), TrialScore::of(record_b));
        let task = tasks.entry(key.0).or_default();
        for paired in [&mut *task, &mut total] {
            paired.a.add_trial(record_a, &score_a);
            paired.b.add_trial(record_b, &score_b);
        }
        match (score_a.success, score_b.success) {
            (true, false) => a_only += 1,
            (false, true) => b_only += 1,
            _ => {}
        }
    }
    let clusters: Vec<Paired> = tasks.values().cloned().collect();
    let differences =
        METRICS.map(|(_, metric)| move |p: &Paired| Some(metric(&p.b)? - metric(&p.a)?));
    let intervals = percentile_intervals(&clusters, differences);
    let metrics = METRICS
        .iter()
        .zip(intervals)
        .map(|(&(name, metric), interval)| {
            let (va, vb) = (metric(&total.a), metric(&total.b));
            let value = va.zip(vb).map(|(va, vb)| vb - va);
            MetricDifference {
                metric: name.to_string(),
                a: va,
                b: vb,
                difference: Estimate::bootstrap(value, interval),
            }
        })
        .collect();
    let flipped = flips(&tasks);
    Ok(Comparison {
        trials: a.len(),
        tasks: tasks.len(),
        metrics,
        mcnemar: McNemar {
            a_only,
            b_only,
            p_value: mcnemar_exact(a_only, b_only),
        },
        flipped,
    })
}

/// The tasks whose successes differ, by task id.
fn flips(tasks: &BTreeMap<&str, Paired>) -> Vec<Flip> {
    tasks
        .iter()
        .filter(|(_, p)| p.a.successes() != p.b.successes())
        .map(|(task, p)| Flip {
            task: task.to_string(),
            trials: p.a.trials(),
            a_successes: p.a.successes(),
            b_successes: p.b.successes(),
        })
        .collect()
}

/// The exact two-sided McNemar p-value: `min(1, 2 · P[X ≤ min(a, b)])` for `X ~ Binomial(a + b,
/// 1/2)`, summed in log space (no underflow at any count); 1 without discordant pairs.
pub fn mcnemar_exact(a_only: usize, b_only: usize) -> f64 {
    let n = a_only + b_only;
    if n == 0 {
        return 1.0;
    }
    let smaller = a_only.min(b_only);
    // ln P[X = i], from ln P[X = 0] = −n ln 2 by the ratio (n − i) / (i + 1).
    let mut log_pmf = -(n as f64) * std::f64::consts::LN_2;
    let mut logs = Vec::with_capacity(smaller + 1);
    for i in 0..=smaller {
        logs.push(log_pmf);
        log_pmf += ((n - i) as f64).ln() - ((i + 1) as f64).ln();
    }
    let peak = logs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let tail = peak.exp() * logs.iter().map(|l| (l - peak).exp()).sum::<f64>();
    (2.0 * tail).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Step;
    use crate::fixtures::{fail, go, ok, record};
    use homie_plugin_api::Subtask;

    fn trial(task: &str, index: u32, success: bool) -> TrialRecord {
        let keypaths = vec![vec![go("fridge"), Subtask::end()]];
        let steps = if success {
            vec![ok(go("fridge")), Step::end(true)]
        } else {
            vec![fail(go("fridge")), Step::end(true)]
        };
        let mut r = record(task, "train", &[], keypaths, steps);
        r.trial = index;
        r
    }

    /// Three trials per task; `solved[t]` = the successes of task t.
    fn run(solved: &[usize]) -> Vec<TrialRecord> {
        solved
            .iter()
            .enumerate()
            .flat_map(|(t, &s)| (0..3).map(move |i| trial(&format!("t{t}"), i, (i as usize) < s)))
            .collect()
    }

    #[test]
    fn mcnemar_matches_the_binomial_tail() {
        assert_eq!(mcnemar_exact(0, 0), 1.0);
        // 0 against 5: 2 · (1/2)^5 = 0.0625.
        assert!((mcnemar_exact(0, 5) - 0.0625).abs() < 1e-15);
        // 1 against 9: 2 · (1 + 10) / 1024.
        assert!((mcnemar_exact(9, 1) - 22.0 / 1024.0).abs() < 1e-15);
        assert_eq!(mcnemar_exact(4, 4), 1.0);
        // Far past where (1/2)^n underflows, the tail stays finite and tiny.
        let p = mcnemar_exact(0, 5000);
        assert!((0.0..1e-300).contains(&p), "{p}");
        // 600 against 400: 2 · Σ_{i ≤ 400} C(1000, i) / 2^1000 = 2.7284641560660e-10.
        let p = mcnemar_exact(600, 400);
        assert!((p / 2.728_464_156_066_018e-10 - 1.0).abs() < 1e-9, "{p}");
    }

    #[test]
    fn a_run_compared_with_itself_differs_by_nothing() {
        let a = run(&[3, 1, 0, 2]);
        let comparison = compare(&a, &a).expect("same trials");
        assert_eq!((comparison.trials, comparison.tasks), (12, 4));
        for metric in &comparison.metrics {
            let d = metric.difference.expect("defined");
            assert_eq!(
                (d.value, d.low, d.high),
                (0.0, 0.0, 0.0),
                "{}",
                metric.metric
            );
        }
        assert_eq!(comparison.mcnemar.p_value, 1.0);
        assert!(comparison.flipped.is_empty());
    }

    #[test]
    fn flipped_tasks_and_the_sr_difference_are_reported() {
        let a = run(&[3, 0, 0, 3]);
        let b = run(&[3, 3, 0, 0]);
        let comparison = compare(&a, &b).expect("same trials");
        let sr = &comparison.metrics[0];
        assert_eq!(sr.metric, "SR");
        assert_eq!((sr.a, sr.b), (Some(0.5), Some(0.5)));
        assert_eq!(
            comparison.mcnemar,
            McNemar {
                a_only: 3,
                b_only: 3,
                p_value: 1.0
            }
        );
        let flipped: Vec<(&str, usize, usize)> = comparison
            .flipped
            .iter()
            .map(|f| (f.task.as_str(), f.a_successes, f.b_successes))
            .collect();
        assert_eq!(flipped, [("t1", 0, 3), ("t3", 3, 0)]);
        let better = compare(&run(&[0, 0, 1, 0]), &run(&[3, 3, 3, 3])).expect("same trials");
        let d = better.metrics[0].difference.expect("defined");
        assert!((d.value - 11.0 / 12.0).abs() < 1e-12);
        assert!(d.low > 0.5 && d.high <= 1.0, "{d:?}");
        assert_eq!(better.mcnemar.b_only, 11);
        assert!(better.mcnemar.p_value < 0.001);
    }

    #[test]
    fn runs_of_other_trials_are_refused_with_the_mismatch_named() {
        let a = run(&[3, 3]);
        let mut b = run(&[3, 3, 3]);
        b.remove(0);
        let error = compare(&a, &b).expect_err("other trials");
        assert_eq!(
            error.to_string(),
            "the runs do not hold the same trials: 1 only in A (t0 trial 1), 3 only in B \
             (t2 trial 1, t2 trial 2, t2 trial 3)"
        );
        let doubled: Vec<TrialRecord> = a.iter().chain(&a).cloned().collect();
        assert!(matches!(
            compare(&doubled, &a),
            Err(CompareError::Duplicate { run: 'A', .. })
        ));
        assert_eq!(compare(&[], &[]), Err(CompareError::Empty));
    }
}
