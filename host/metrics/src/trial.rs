//! Per-trial metrics (`docs/emmoe.md` §3): node matching, task progress, success, the PLWSR term and
//! re-plans.

use crate::{Step, TrialRecord};
use homie_plugin_api::{Action, Subtask};
use serde::{Deserialize, Serialize};

/// Whether `step` matches the keypath node `node`: the step succeeded, the actions are equal, and
/// target and place are equal (a missing place equals a missing place). An End node matches any
/// successful End step.
pub fn node_matches(node: &Subtask, step: &Step) -> bool {
    if !step.success || step.action != node.action {
        return false;
    }
    node.action == Action::End || (step.target == node.target && step.place == node.place)
}

/// Number of nodes of `keypath` matched greedily in order along `steps`: each step is compared
/// with the first node not yet matched and, when it matches, moves on to the next node.
pub fn matched_nodes(keypath: &[Subtask], steps: &[Step]) -> usize {
    let mut matched = 0;
    for step in steps {
        let Some(node) = keypath.get(matched) else {
            break;
        };
        if node_matches(node, step) {
            matched += 1;
        }
    }
    matched
}

/// Progress along one keypath: matched nodes / keypath length, in `[0, 1]`. An empty keypath
/// requires nothing and proves nothing, so it scores 0.
pub fn keypath_progress(keypath: &[Subtask], steps: &[Step]) -> f64 {
    if keypath.is_empty() {
        return 0.0;
    }
    matched_nodes(keypath, steps) as f64 / keypath.len() as f64
}

/// Task progress (TP): the best [`keypath_progress`] over all keypaths, 0 when there are none.
pub fn task_progress(keypaths: &[Vec<Subtask>], steps: &[Step]) -> f64 {
    keypaths
        .iter()
        .map(|keypath| keypath_progress(keypath, steps))
        .fold(0.0, f64::max)
}

/// Whether the trial succeeded: TP = 1, i.e. some non-empty keypath is matched completely.
/// Decided on counts, not on floating-point equality.
pub fn is_success(keypaths: &[Vec<Subtask>], steps: &[Step]) -> bool {
    keypaths
        .iter()
        .any(|keypath| !keypath.is_empty() && matched_nodes(keypath, steps) == keypath.len())
}

/// One trial's term of the PLWSR sum: `L_expert / max(L_agent, L_expert)` for a successful trial,
/// 0 otherwise. `agent_rounds` is L_agent (planner rounds, End included) and `expert_length` is
/// L_expert (subtasks of the expert demonstration, End included). When both lengths are 0 the
/// term is 0 rather than NaN.
pub fn plwsr_term(success: bool, agent_rounds: u32, expert_length: usize) -> f64 {
    if !success {
        return 0.0;
    }
    let expert = expert_length as f64;
    let longest = f64::from(agent_rounds).max(expert);
    if longest > 0.0 { expert / longest } else { 0.0 }
}

/// Number of re-plans in a trajectory: a re-plan is the round that follows a failed round, so
/// this counts the failed steps that are followed by another step.
pub fn replans(steps: &[Step]) -> usize {
    steps.split_last().map_or(0, |(_, earlier)| {
        earlier.iter().filter(|s| !s.success).count()
    })
}

/// The per-trial metrics of one [`TrialRecord`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialScore {
    /// Task progress, in `[0, 1]`.
    pub task_progress: f64,
    /// Whether TP = 1.
    pub success: bool,
    /// The trial's PLWSR term ([`plwsr_term`]).
    pub plwsr: f64,
    /// Re-plans in the trajectory ([`replans`]).
    pub replans: usize,
}

impl TrialScore {
    /// Scores one trial.
    pub fn of(record: &TrialRecord) -> TrialScore {
        let success = is_success(&record.keypaths, &record.steps);
        TrialScore {
            task_progress: task_progress(&record.keypaths, &record.steps),
            success,
            plwsr: plwsr_term(success, record.rounds_used, record.expert_length),
            replans: replans(&record.steps),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::{fail, go, ok, pick, put, record};
    use proptest::prelude::*;

    fn kp(nodes: &[Subtask]) -> Vec<Subtask> {
        nodes.to_vec()
    }

    #[test]
    fn node_match_needs_success_action_and_target() {
        let node = go("fridge");
        assert!(node_matches(&node, &ok(go("fridge"))));
        assert!(!node_matches(&node, &fail(go("fridge"))));
        assert!(!node_matches(&node, &ok(go("table"))));
        assert!(!node_matches(
            &node,
            &ok(Subtask::new(Action::Open, "fridge"))
        ));
    }

    #[test]
    fn node_match_compares_place() {
        let node = put("apple", "table");
        assert!(node_matches(&node, &ok(put("apple", "table"))));
        assert!(!node_matches(&node, &ok(put("apple", "sofa"))));
        assert!(!node_matches(&node, &ok(put("pear", "table"))));
        // A missing place equals a missing place, but not a present one.
        assert!(node_matches(&pick("apple"), &ok(pick("apple"))));
        let with_place = Step::put("apple", "table", true);
        let mut pick_with_place = with_place.clone();
        pick_with_place.action = Action::Pick;
        assert!(!node_matches(&pick("apple"), &pick_with_place));
    }

    #[test]
    fn names_compare_as_plain_strings() {
        assert!(!node_matches(&go("Fridge"), &ok(go("fridge"))));
    }

    #[test]
    fn end_matches_a_successful_end_only() {
        assert!(node_matches(&Subtask::end(), &Step::end(true)));
        assert!(!node_matches(&Subtask::end(), &Step::end(false)));
        assert!(!node_matches(&Subtask::end(), &ok(go("fridge"))));
        let mut end_with_junk = Step::end(true);
        end_with_junk.target = Some("fridge".into());
        assert!(node_matches(&Subtask::end(), &end_with_junk));
    }

    #[test]
    fn greedy_in_order_matching() {
        let keypath = kp(&[go("fridge"), pick("apple"), go("table"), Subtask::end()]);
        // `pick apple` comes before `go fridge`, so it is skipped; afterwards the next expected
        // node is `pick apple` again, which never comes.
        let steps = vec![
            ok(pick("apple")),
            ok(go("fridge")),
            ok(go("table")),
            Step::end(true),
        ];
        assert_eq!(matched_nodes(&keypath, &steps), 1);
        assert_eq!(keypath_progress(&keypath, &steps), 0.25);
        assert!(!is_success(std::slice::from_ref(&keypath), &steps));

        let in_order = vec![
            ok(go("fridge")),
            ok(go("sofa")),
            ok(pick("apple")),
            ok(go("table")),
            Step::end(true),
        ];
        assert_eq!(matched_nodes(&keypath, &in_order), 4);
        assert_eq!(
            task_progress(std::slice::from_ref(&keypath), &in_order),
            1.0
        );
        assert!(is_success(std::slice::from_ref(&keypath), &in_order));
    }

    #[test]
    fn failed_steps_do_not_match_and_a_retry_does() {
        let keypath = kp(&[go("fridge"), pick("apple"), Subtask::end()]);
        let steps = vec![ok(go("fridge")), fail(pick("apple")), fail(pick("apple"))];
        assert_eq!(matched_nodes(&keypath, &steps), 1);
        let mut retried = steps.clone();
        retried.push(ok(pick("apple")));
        assert_eq!(matched_nodes(&keypath, &retried), 2);
        assert_eq!(
            task_progress(std::slice::from_ref(&keypath), &retried),
            2.0 / 3.0
        );
    }

    #[test]
    fn steps_after_a_complete_match_are_ignored() {
        let keypath = kp(&[go("fridge"), Subtask::end()]);
        let steps = vec![ok(go("fridge")), Step::end(true), ok(go("table"))];
        assert_eq!(matched_nodes(&keypath, &steps), 2);
    }

    #[test]
    fn tp_is_the_max_over_keypaths() {
        let keypaths = vec![
            kp(&[go("fridge"), pick("apple"), Subtask::end()]),
            kp(&[go("table"), pick("pear"), go("sofa"), Subtask::end()]),
        ];
        let steps = vec![ok(go("table")), ok(pick("pear")), ok(go("fridge"))];
        // First keypath: 1/3; second: 2/4.
        assert_eq!(keypath_progress(&keypaths[0], &steps), 1.0 / 3.0);
        assert_eq!(task_progress(&keypaths, &steps), 0.5);
        assert!(!is_success(&keypaths, &steps));
    }

    #[test]
    fn no_keypaths_and_empty_keypaths_score_zero() {
        let steps = vec![Step::end(true)];
        assert_eq!(task_progress(&[], &steps), 0.0);
        assert!(!is_success(&[], &steps));
        assert_eq!(task_progress(&[vec![]], &steps), 0.0);
        assert!(!is_success(&[vec![]], &steps));
        assert_eq!(task_progress(&[kp(&[Subtask::end()])], &[]), 0.0);
    }

    /// EMMOE's worked example: four keypaths, a failed 20-round trial (the cap, no End), and the
    /// best keypath half matched, so TP = 0.5.
    #[test]
    fn emmoe_worked_example_tp_one_half() {
        let keypaths = vec![
            // k1: 8 nodes; the trial matches the first 4 of them.
            kp(&[
                go("fridge"),
                Subtask::new(Action::Open, "fridge"),
                pick("apple"),
                go("kitchen_table"),
                put("apple", "kitchen_table"),
                go("fridge"),
                Subtask::new(Action::Close, "fridge"),
                Subtask::end(),
            ]),
            // k2: 6 nodes; matched 2 (go fridge, open fridge), then it expects pick orange.
            kp(&[
                go("fridge"),
                Subtask::new(Action::Open, "fridge"),
                pick("orange"),
                go("kitchen_table"),
                put("orange", "kitchen_table"),
                Subtask::end(),
            ]),
            // k3: 4 nodes; matched 1 (go drawer), every open drawer fails.
            kp(&[
                go("drawer"),
                Subtask::new(Action::Open, "drawer"),
                pick("apple"),
                Subtask::end(),
            ]),
            // k4: 2 nodes; the trial never goes to the sofa: 0.
            kp(&[go("sofa"), Subtask::end()]),
        ];
        let steps = vec![
            ok(go("fridge")),                           // 1  k1 #1, k2 #1
            fail(Subtask::new(Action::Open, "fridge")), // 2
            ok(Subtask::new(Action::Open, "fridge")),   // 3  k1 #2, k2 #2
            fail(pick("apple")),                        // 4
            fail(pick("apple")),                        // 5
            ok(pick("apple")),                          // 6  k1 #3
            ok(go("kitchen_table")),                    // 7  k1 #4
            fail(put("apple", "kitchen_table")),        // 8  (the apple fell)
            ok(go("fridge")),                           // 9
            fail(pick("apple")),                        // 10
            ok(go("drawer")),                           // 11 k3 #1
            fail(Subtask::new(Action::Open, "drawer")), // 12
            fail(Subtask::new(Action::Open, "drawer")), // 13
            fail(Subtask::new(Action::Open, "drawer")), // 14
            ok(go("kitchen_table")),                    // 15
            fail(put("apple", "kitchen_table")),        // 16
            fail(pick("orange")),                       // 17
            fail(pick("orange")),                       // 18
            fail(pick("apple")),                        // 19
            fail(go("bedroom")),                        // 20 the round cap is reached
        ];
        assert_eq!(steps.len(), 20);
        let matched: Vec<usize> = keypaths.iter().map(|k| matched_nodes(k, &steps)).collect();
        assert_eq!(matched, [4, 2, 1, 0]);
        assert_eq!(task_progress(&keypaths, &steps), 0.5);
        assert!(!is_success(&keypaths, &steps));

        let mut rec = record("1", "train", &[], keypaths, steps);
        rec.rounds_used = 20;
        rec.expert_length = 8;
        let score = TrialScore::of(&rec);
        assert_eq!(
            score,
            TrialScore {
                task_progress: 0.5,
                success: false,
                plwsr: 0.0,
                // 13 failed steps; the last (20th) is not followed by another: 12.
                replans: 12,
            }
        );
    }

    #[test]
    fn plwsr_term_weights_by_path_length() {
        // L_agent < L_expert: capped at 1.
        assert_eq!(plwsr_term(true, 4, 6), 1.0);
        // L_agent == L_expert.
        assert_eq!(plwsr_term(true, 6, 6), 1.0);
        // L_agent > L_expert.
        assert_eq!(plwsr_term(true, 8, 6), 0.75);
        // Failed trials contribute nothing.
        assert_eq!(plwsr_term(false, 6, 6), 0.0);
        // Degenerate lengths never give NaN.
        assert_eq!(plwsr_term(true, 0, 0), 0.0);
        assert_eq!(plwsr_term(true, 5, 0), 0.0);
    }

    #[test]
    fn replans_count_failed_steps_followed_by_another_step() {
        assert_eq!(replans(&[]), 0);
        assert_eq!(replans(&[fail(go("a"))]), 0);
        assert_eq!(replans(&[fail(go("a")), ok(go("a"))]), 1);
        assert_eq!(
            replans(&[fail(go("a")), fail(go("a")), ok(go("a")), fail(go("b"))]),
            2
        );
        assert_eq!(replans(&[ok(go("a")), ok(go("b")), Step::end(true)]), 0);
    }

    #[test]
    fn trial_score_of_a_successful_record() {
        let keypaths = vec![kp(&[go("fridge"), pick("apple"), Subtask::end()])];
        let steps = vec![
            ok(go("fridge")),
            fail(pick("apple")),
            ok(pick("apple")),
            Step::end(true),
        ];
        let mut rec = record("3", "test", &[], keypaths, steps);
        rec.rounds_used = 4;
        rec.expert_length = 3;
        assert_eq!(
            TrialScore::of(&rec),
            TrialScore {
                task_progress: 1.0,
                success: true,
                plwsr: 0.75,
                replans: 1,
            }
        );
    }

    fn arb_action() -> impl Strategy<Value = Action> {
        prop::sample::select(Action::ALL.to_vec())
    }

    fn arb_subtask() -> impl Strategy<Value = Subtask> {
        let names = prop::sample::select(vec!["fridge", "apple", "table"]);
        (arb_action(), names.clone(), names).prop_map(|(action, a, b)| match action {
            Action::End => Subtask::end(),
            Action::Put => Subtask::put(a, b),
            other => Subtask::new(other, a),
        })
    }

    fn arb_keypath() -> impl Strategy<Value = Vec<Subtask>> {
        prop::collection::vec(arb_subtask(), 0..5).prop_map(|mut nodes| {
            nodes.retain(|n| n.action != Action::End);
            nodes.push(Subtask::end());
            nodes
        })
    }

    fn arb_steps() -> impl Strategy<Value = Vec<Step>> {
        prop::collection::vec(
            (arb_subtask(), any::<bool>()).prop_map(|(s, ok)| Step::from_subtask(&s, ok)),
            0..20,
        )
    }

    proptest! {
        #[test]
        fn tp_is_bounded_and_one_needs_a_successful_end(
            keypaths in prop::collection::vec(arb_keypath(), 0..4),
            steps in arb_steps(),
        ) {
            let tp = task_progress(&keypaths, &steps);
            prop_assert!((0.0..=1.0).contains(&tp), "tp = {tp}");
            let has_end = steps.iter().any(|s| s.success && s.action == Action::End);
            if tp == 1.0 {
                prop_assert!(has_end);
            }
            prop_assert_eq!(tp == 1.0, is_success(&keypaths, &steps));
        }

        #[test]
        fn appending_steps_never_lowers_tp(
            keypaths in prop::collection::vec(arb_keypath(), 1..4),
            steps in arb_steps(),
            more in arb_steps(),
        ) {
            let before = task_progress(&keypaths, &steps);
            let mut longer = steps.clone();
            longer.extend(more);
            prop_assert!(task_progress(&keypaths, &longer) >= before);
        }
    }
}
