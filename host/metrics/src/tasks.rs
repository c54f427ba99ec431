//! Per-task success counts and pass^k, the share of tasks whose k trials all succeed.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How one task's trials went.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TaskOutcomes {
    /// Trials of the task.
    pub trials: usize,
    /// Successful trials (TP = 1).
    pub successes: usize,
}

/// pass^k for one k.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PassK {
    /// The number of trials that must all succeed.
    pub k: usize,
    /// The mean over tasks with at least k trials of the chance that k of its trials, drawn
    /// without replacement, all succeeded: `C(c, k) / C(n, k)` for a task with `c` successes in
    /// `n` trials (exactly "all k trials succeeded" when `n` = k). `None` without such tasks.
    pub value: Option<f64>,
    /// The tasks with at least k trials.
    pub tasks: usize,
}

/// `C(successes, k) / C(trials, k)`, as a product of ratios (no factorial overflows).
fn all_k_succeed(outcomes: TaskOutcomes, k: usize) -> f64 {
    (0..k)
        .map(|i| outcomes.successes.saturating_sub(i) as f64 / (outcomes.trials - i) as f64)
        .product()
}

/// pass^k for k = 1 up to the most trials any task has.
pub fn pass_k(tasks: &BTreeMap<String, TaskOutcomes>) -> Vec<PassK> {
    let most = tasks.values().map(|t| t.trials).max().unwrap_or(0);
    (1..=most)
        .map(|k| {
            let eligible: Vec<TaskOutcomes> =
                tasks.values().copied().filter(|t| t.trials >= k).collect();
            let sum: f64 = eligible.iter().map(|&t| all_k_succeed(t, k)).sum();
            PassK {
                k,
                value: (!eligible.is_empty()).then(|| sum / eligible.len() as f64),
                tasks: eligible.len(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outcomes(list: &[(&str, usize, usize)]) -> BTreeMap<String, TaskOutcomes> {
        list.iter()
            .map(|&(id, trials, successes)| (id.to_string(), TaskOutcomes { trials, successes }))
            .collect()
    }

    #[test]
    fn with_k_equal_to_the_trials_pass_k_is_the_share_of_all_solved_tasks() {
        let tasks = outcomes(&[("a", 3, 3), ("b", 3, 2), ("c", 3, 0), ("d", 3, 3)]);
        let all = pass_k(&tasks);
        assert_eq!(all.len(), 3);
        assert_eq!(all[2].value, Some(0.5));
        // pass^1 is the mean success rate: (1 + 2/3 + 0 + 1) / 4.
        assert!((all[0].value.expect("defined") - (8.0 / 12.0)).abs() < 1e-12);
        // pass^2: (1 + C(2,2)/C(3,2) + 0 + 1) / 4 = (2 + 1/3) / 4.
        assert!((all[1].value.expect("defined") - (7.0 / 12.0)).abs() < 1e-12);
        assert!(all.iter().all(|p| p.tasks == 4));
    }

    #[test]
    fn pass_k_never_rises_with_k() {
        let tasks = outcomes(&[("a", 5, 4), ("b", 5, 1), ("c", 5, 5)]);
        let values: Vec<f64> = pass_k(&tasks).iter().filter_map(|p| p.value).collect();
        assert_eq!(values.len(), 5);
        assert!(values.windows(2).all(|w| w[1] <= w[0]), "{values:?}");
    }

    #[test]
    fn tasks_with_fewer_trials_leave_the_larger_k() {
        let tasks = outcomes(&[("a", 1, 1), ("b", 2, 1)]);
        let all = pass_k(&tasks);
        assert_eq!(all[0].tasks, 2);
        assert_eq!(all[1].tasks, 1);
        assert_eq!(all[1].value, Some(0.0));
        assert!(pass_k(&BTreeMap::new()).is_empty());
    }
}
