//! `homie compare` on real runs: the symbolic planner against the oracle on tasks it solves and
//! tasks it does not, a run against itself, and runs of other trials.

use crate::{homie, homie_ok, small_run};
use std::path::Path;

/// `homie compare A B --json`: its first comparison.
fn compare_json(a: &Path, b: &Path) -> serde_json::Value {
    let out = homie_ok(&[
        "compare",
        &a.display().to_string(),
        &b.display().to_string(),
        "--json",
    ]);
    let all: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    all[0]["comparison"].clone()
}

#[test]
fn compare_names_the_flipped_tasks_the_sr_difference_and_mcnemars_p() {
    let dir = tempfile::tempdir().expect("tempdir");
    // The symbolic planner solves t001 and t008 but not t005 and t011 (seed 7).
    let only = ["t001", "t005", "t008", "t011"];
    let oracle = small_run(dir.path(), "oracle", "oracle", &only, false);
    let symbolic = small_run(dir.path(), "symbolic", "symbolic", &only, false);

    let c = compare_json(&oracle, &symbolic);
    assert_eq!(
        (c["trials"].as_u64(), c["tasks"].as_u64()),
        (Some(4), Some(4))
    );
    let sr = &c["metrics"][0];
    assert_eq!(sr["metric"], "SR");
    assert_eq!((sr["a"].as_f64(), sr["b"].as_f64()), (Some(1.0), Some(0.5)));
    assert_eq!(sr["difference"]["value"].as_f64(), Some(-0.5));
    assert_eq!(sr["difference"]["method"], "bootstrap");
    let (low, high) = (
        sr["difference"]["low"].as_f64().expect("low"),
        sr["difference"]["high"].as_f64().expect("high"),
    );
    assert!(low <= -0.5 && (-0.5..=0.0).contains(&high), "{low} {high}");
    // Two discordant pairs, both the oracle's: p = 2 · (1/2)² = 0.5.
    assert_eq!(c["mcnemar"]["a_only"], 2);
    assert_eq!(c["mcnemar"]["b_only"], 0);
    assert_eq!(c["mcnemar"]["p_value"].as_f64(), Some(0.5));
    let flipped: Vec<&str> = c["flipped"]
        .as_array()
        .expect("flipped")
        .iter()
        .filter_map(|f| f["task"].as_str())
        .collect();
    assert_eq!(flipped, ["t005", "t011"]);

    let text = homie(&[
        "compare",
        &oracle.display().to_string(),
        &symbolic.display().to_string(),
    ]);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("SR      100.0   50.0  -50.0 ["), "{text}");
    assert!(
        text.contains("tasks that flip (2): t005 1→0/1, t011 1→0/1"),
        "{text}"
    );
    assert!(text.contains("p = 5.000e-1"), "{text}");

    // A run against itself: no difference anywhere, p = 1.
    let same = compare_json(&symbolic, &symbolic);
    for metric in same["metrics"].as_array().expect("metrics") {
        let d = &metric["difference"];
        if d.is_null() {
            continue;
        }
        for key in ["value", "low", "high"] {
            assert_eq!(d[key].as_f64(), Some(0.0), "{metric}");
        }
    }
    assert_eq!(same["mcnemar"]["p_value"].as_f64(), Some(1.0));
    assert_eq!(same["flipped"].as_array().map(Vec::len), Some(0));
}

#[test]
fn compare_refuses_runs_of_other_trials_naming_the_mismatch() {
    let dir = tempfile::tempdir().expect("tempdir");
    let two = small_run(dir.path(), "two", "oracle", &["t001", "t008"], false);
    let one = small_run(dir.path(), "one", "oracle", &["t008"], false);
    let out = homie(&[
        "compare",
        &two.display().to_string(),
        &one.display().to_string(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("do not hold the same trials: 1 only in A (t001 trial 1), 0 only in B"),
        "{stderr}"
    );
    let out = homie(&[
        "compare",
        &two.display().to_string(),
        &dir.path().join("none").display().to_string(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no committed journals"));
    let out = homie(&["compare", &two.display().to_string()]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "one run is refused by the arguments"
    );
}
