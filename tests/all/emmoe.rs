//! The original EMMOE-100 files: import of the fixture in `tests/fixtures/emmoe` and scoring of
//! its runs in both modes, against numbers worked out by hand.

use homie_emmoe::{self as emmoe, EmmoeError, ScoreMode, ScoreReport, SplitScore};
use std::path::PathBuf;

fn fixture() -> PathBuf {
    homie_tests::root().join("tests/fixtures/emmoe")
}

fn run(mode: ScoreMode) -> ScoreReport {
    let root = fixture();
    emmoe::score(
        &root.join("exp/HomieBot"),
        &root.join("data"),
        &root.join("name_dict.txt"),
        mode,
    )
    .expect("the fixture can be scored")
}

/// `actual` equals the fraction `n/d` (to rounding).
fn frac(actual: Option<f64>, n: u32, d: u32) {
    let value = actual.expect("defined");
    let expected = f64::from(n) / f64::from(d);
    assert!(
        (value - expected).abs() < 1e-12,
        "{value} != {n}/{d} = {expected}"
    );
}

/// Checks SR, PLWSR, TP, SRR, SER (as fractions) and the trial count of a group.
fn check(
    group: &SplitScore,
    trials: usize,
    sr: (u32, u32),
    plwsr: (u32, u32),
    tp: (u32, u32),
    srr: (u32, u32),
    ser: (u32, u32),
) {
    assert_eq!(group.trials, trials, "{group:?}");
    frac(group.sr, sr.0, sr.1);
    frac(group.plwsr, plwsr.0, plwsr.1);
    frac(group.tp, tp.0, tp.1);
    frac(group.srr, srr.0, srr.1);
    frac(group.ser, ser.0, ser.1);
}

fn has_problem(report: &[emmoe::Problem], file_end: &str, line: usize, part: &str) -> bool {
    report
        .iter()
        .any(|p| p.file.ends_with(file_end) && p.line == line && p.message.contains(part))
}

// The fixture's trials (task/trial: the saved rounds; ✓ success, ✗ fail, ? the last round, whose
// outcome is never saved). Keypaths, with their names mapped through the original's dictionary:
//   1: [Go to, fridge] [Open, fridge] [Pick, apple] [Go to, table] [Put, apple, table] [End]  (6)
//   2: [Go to, kitchen_counter] [Pick, short_can] [Go to, sofa] [Put, short_can, sofa] [End] (5)
//   3: [Go to, fridge] [Close, fridge] [End]                                                  (3)
//  91: k1 [Go to, apple] [Pick, apple] [Go to, sofa] [Put, apple, sofa] [End]                 (5)
//      k2 [Go to, table] [Pick, apple] [Go to, living_room] [Put, apple, sofa] [End]          (5)
// L_expert: info.txt has 6 / 5 / 3 / 5 subtasks; the notebooks count lines containing
// "Subtask", which for task 3 is 4 (an Analysis line says "the first Subtask").
//
//  1/1  Go to fridge ✓, Open fridge ✗, Open fridge ✓, Pick red_apple ✓, Go to brown table ✓,
//       Put apple table ✓, End ?                                   (7 rounds)
//  1/2  go to fridge ✓ (lower case), Open ✓, Pick apple ✓, Go to table ✓, Put apple table ✗,
//       End ?                                                      (6 rounds)
//  1/3  Go to fridge ✓, Pick apple ✗, Open fridge ✓, End ?          (4 rounds)
//  2/1  Go to kitchen counter ✓, Pick can ✓, Go to sofa ✓, Put can sofa ✓, End ?  (5 rounds)
//  2/2  malformed JSON
//  2/3  Go to kitchen_counter ✓, Pick short_can ✗, Pick short_can ✓, Go to sofa ✓,
//       Put short_can sofa ? — its analysis says "I must not End before …"; then round 6
//       never parsed (forced end)                                  (5 rounds)
//  3/1  Go to fridge ✗, Go to fridge ✓, Close fridge ✗, Close fridge ? (forced end, 4 rounds)
//  3/2  GO TO Fridge ✓, Close FRIDGE ✓, [end] ? (lower case, no "End" anywhere)  (3 rounds)
//  3/3  Go to fridge ✓, Close fridge ✓, Go to living room ✗, End ?  (4 rounds)
//  4/1  a valid run of task 4, whose keypath.json is malformed
//  91/1 Go to table ✓, Pick apple ✓, Go to living room ✓, Put apple blue_sofa ✗,
//       Put apple sofa ✓, End ?                                    (6 rounds)
//  91/2 Go to apple ✓, Pick apple ✓, Go to couch ✓ (not in the alias file), End ?  (4 rounds)
//  91/3 an empty list (round 1 never parsed)

#[test]
fn reference_compatible_numbers_match_the_hand_computation() {
    let report = run(ScoreMode::ReferenceCompatible);
    // Hand computation with the notebooks' rules. Trajectory = the last round's history, plus a
    // successful End when "End" occurs in the last round; actions compare case-sensitively;
    // names through the original's dictionary (`can` -> 010_potted_meat_can, the later entry).
    // Not scored: 2/2 (malformed), 4/1 (keypath.json unreadable), 91/3 (conv[-1] fails) -> 10.
    //
    //        TP                                  succ  End   PLW term        re-plans (srr.ipynb)
    //  1/1   6/6 = 1                              yes   yes   6/max(7,6)=6/7  r2 -> 1
    //  1/2   0/6: "go to" != "Go to"; later       no    yes   0               r5 is last -> 0
    //        steps never match node 1 either
    //  1/3   2/6 = 1/3 (Go to, Open)              no    yes   0               r2 -> 1
    //  2/1   1/5: `can` maps to 010, short_can    no    yes   0               0
    //        to 007
    //  2/3   3/5 (Go to, Pick, Go to; the End     no    yes!  0               r2 -> 1 (r4 last)
    //        appended from the analysis text
    //        does not match the Put node)
    //  3/1   1/3 (r2)                             no    no    0               r1, r3 (placeholder
    //                                                                         appended) -> 2
    //  3/2   0/3: "GO TO" != "Go to"              no    no    0               0
    //  3/3   3/3 = 1                              yes   yes   4/max(4,4)=1    r3 is last -> 0
    //  91/1  k1 0/5, k2 5/5 = 1                   yes   yes   5/max(6,5)=5/6  r4 -> 1
    //  91/2  k1 2/5 (couch: KeyError -> no        no    yes   0               0
    //        match), k2 0/5 -> 2/5
    //
    // Overall (10 trials): SR = 3/10.
    //   TP    = (1 + 0 + 1/3 + 1/5 + 3/5 + 1/3 + 0 + 1 + 1 + 2/5)/10 = (73/15)/10 = 73/150.
    //   PLWSR = (6/7 + 1 + 5/6)/10 = (113/42)/10 = 113/420.
    //   SRR   = re-plans in successes (1 + 0 + 1) / all re-plans (1+0+1+0+1+2+0+0+1+0) = 2/6 = 1/3.
    //   SER   = successes 3 / End trials 8 (all but 3/1, 3/2) = 3/8.
    // Train (8 trials): SR 2/8 = 1/4; TP (52/15)/8 = 13/30; PLWSR (6/7 + 1)/8 = 13/56;
    //   SRR 1/5; SER 2/6 = 1/3.
    // Test (91/1, 91/2): SR 1/2; TP (1 + 2/5)/2 = 7/10; PLWSR (5/6)/2 = 5/12; SRR 1/1; SER 1/2.
    check(
        &report.overall,
        10,
        (3, 10),
        (113, 420),
        (73, 150),
        (1, 3),
        (3, 8),
    );
    check(&report.train, 8, (1, 4), (13, 56), (13, 30), (1, 5), (1, 3));
    check(&report.test, 2, (1, 2), (5, 12), (7, 10), (1, 1), (1, 2));
    assert_eq!(report.overall.successes, 3);
    assert_eq!(report.overall.ended, 8);
    assert_eq!(report.skipped, 3);

    let p = &report.problems;
    assert!(
        has_problem(p, "2/2/conversation.json", 3, "list of strings"),
        "{p:#?}"
    );
    assert!(has_problem(p, "train/4/keypath.json", 3, "JSON"), "{p:#?}");
    assert!(
        has_problem(p, "4/1/conversation.json", 0, "keypath.json"),
        "{p:#?}"
    );
    assert!(
        has_problem(p, "91/3/conversation.json", 1, "IndexError"),
        "{p:#?}"
    );
    // `couch` is reported once, on the line of the last saved round of 91/2.
    let couch: Vec<_> = p.iter().filter(|p| p.message.contains("`couch`")).collect();
    assert_eq!(couch.len(), 1, "{p:#?}");
    assert!(couch[0].file.ends_with("91/2/conversation.json"));
    assert_eq!(couch[0].line, 5);
    assert_eq!(p.len(), 5, "{p:#?}");
}

#[test]
fn corrected_numbers_match_the_hand_computation() {
    let report = run(ScoreMode::Corrected);
    // Hand computation with docs/emmoe.md §3 (homie-metrics). Steps 1..n-1 from the last round's
    // history, actions in any case, names normalized and resolved (a shared alias counts as the
    // one the task's keypaths use), step n = the last round's own subtask: a successful End when
    // it is [End] in any case, else a failed step. Re-plans = failed steps followed by another.
    // Not scored: 2/2, 4/1 -> 11 trials (91/3 counts, with no steps).
    //
    //        TP                                  succ  End   PLW term        re-plans
    //  1/1   1                                    yes   yes   6/7             r2 -> 1
    //  1/2   4/6 = 2/3 (Put failed)               no    yes   0               r5 -> 1
    //  1/3   2/6 = 1/3                            no    yes   0               r2 -> 1
    //  2/1   1 (`can` -> 007, the keypath's)      yes   yes   5/max(5,5)=1    0
    //  2/3   3/5 (r5 Put: outcome unknown)        no    no    0               r2 -> 1
    //  3/1   1/3                                  no    no    0               r1, r3 -> 2
    //  3/2   1 (GO TO, Fridge, [end])             yes   yes   3/max(3,3)=1    0
    //  3/3   1                                    yes   yes   3/max(4,3)=3/4  r3 -> 1
    //  91/1  1 (k2)                               yes   yes   5/6             r4 -> 1
    //  91/2  2/5 (couch is not sofa)              no    yes   0               0
    //  91/3  0 (no rounds)                        no    no    0               0
    //
    // Overall (11 trials): SR = 5/11.
    //   TP    = (1 + 2/3 + 1/3 + 1 + 3/5 + 1/3 + 1 + 1 + 1 + 2/5 + 0)/11 = (22/3)/11 = 2/3.
    //   PLWSR = (6/7 + 1 + 1 + 3/4 + 5/6)/11 = (373/84)/11 = 373/924.
    //   SRR   = (1 + 0 + 0 + 1 + 1) / (1+1+1+0+1+2+0+1+1+0+0) = 3/8.
    //   SER   = 5 successes / 8 planner Ends = 5/8.
    // Train (8): SR 4/8 = 1/2; TP (89/15)/8 = 89/120; PLWSR (101/28)/8 = 101/224; SRR 2/7;
    //   SER 4/6 = 2/3.
    // Test (91/1, 91/2, 91/3): SR 1/3; TP (7/5)/3 = 7/15; PLWSR (5/6)/3 = 5/18; SRR 1/1;
    //   SER 1/2.
    check(
        &report.overall,
        11,
        (5, 11),
        (373, 924),
        (2, 3),
        (3, 8),
        (5, 8),
    );
    check(
        &report.train,
        8,
        (1, 2),
        (101, 224),
        (89, 120),
        (2, 7),
        (2, 3),
    );
    check(&report.test, 3, (1, 3), (5, 18), (7, 15), (1, 1), (1, 2));
    assert_eq!(report.overall.successes, 5);
    assert_eq!(report.overall.ended, 8);
    assert_eq!(report.skipped, 2);

    let p = &report.problems;
    assert!(
        has_problem(p, "2/2/conversation.json", 3, "list of strings"),
        "{p:#?}"
    );
    assert!(has_problem(p, "train/4/keypath.json", 3, "JSON"), "{p:#?}");
    assert!(
        has_problem(p, "4/1/conversation.json", 0, "keypaths"),
        "{p:#?}"
    );
    assert!(
        has_problem(
            p,
            "91/2/conversation.json",
            5,
            "`couch` is not in the alias file"
        ),
        "{p:#?}"
    );
    assert_eq!(p.len(), 4, "{p:#?}");
}

#[test]
fn corrected_records_show_the_reading() {
    let root = fixture();
    let runs = emmoe::records(
        &root.join("exp/HomieBot"),
        &root.join("data"),
        &root.join("name_dict.txt"),
    )
    .expect("records");
    let ids: Vec<(String, u32)> = runs
        .records
        .iter()
        .map(|r| (r.task_id.clone(), r.trial))
        .collect();
    assert_eq!(ids.len(), 11);
    assert_eq!(ids[0], ("1".to_string(), 1));
    assert_eq!(ids[10], ("91".to_string(), 3));

    let trial = |task: &str, n: u32| {
        runs.records
            .iter()
            .find(|r| r.task_id == task && r.trial == n)
            .expect("trial present")
    };
    // 2/1: `can` resolved to the keypath's tuna can, `kitchen counter` to kitchen_counter.
    let t = trial("2", 1);
    let texts: Vec<String> = t.steps.iter().map(|s| s.subtask().to_string()).collect();
    assert_eq!(
        texts,
        [
            "[Go to, kitchen_counter]",
            "[Pick, 007_tuna_fish_can]",
            "[Go to, frl_apartment_sofa]",
            "[Put, 007_tuna_fish_can, frl_apartment_sofa]",
            "[End]"
        ]
    );
    assert_eq!(t.split, "train");
    assert_eq!(t.attributes, ["short-horizon", "logical", "human-style"]);
    assert_eq!((t.rounds_used, t.expert_length), (5, 5));
    // 2/3: the last round's Put is a failed step of unknown outcome; no planner End.
    let t = trial("2", 3);
    let last = t.steps.last().expect("steps");
    assert_eq!(
        last.subtask().to_string(),
        "[Put, 007_tuna_fish_can, frl_apartment_sofa]"
    );
    assert!(!last.success);
    assert!(!t.ended_by_planner);
    // 3/2: upper-case actions and a lower-case [end].
    let t = trial("3", 2);
    assert!(t.ended_by_planner);
    assert_eq!(t.steps[0].subtask().to_string(), "[Go to, fridge]");
    // 91/3: no rounds at all.
    let t = trial("91", 3);
    assert!(t.steps.is_empty());
    assert_eq!(t.rounds_used, 0);
    assert_eq!(t.keypaths.len(), 2);
}

#[test]
fn the_report_serializes_to_one_flat_object() {
    let report = run(ScoreMode::ReferenceCompatible);
    let json = serde_json::to_value(&report).expect("json");
    for field in [
        "sr",
        "plwsr",
        "tp",
        "srr",
        "ser",
        "trials",
        "successes",
        "ended",
    ] {
        assert!(json.get(field).is_some(), "missing {field}: {json}");
        assert!(json["train"].get(field).is_some(), "train.{field}");
        assert!(json["test"].get(field).is_some(), "test.{field}");
    }
    assert_eq!(json["mode"], "reference-compatible");
    assert_eq!(json["trials"], 10);
    assert_eq!(json["skipped"], 3);
    assert_eq!(json["sr"], 0.3);
    let problems = json["problems"].as_array().expect("problems");
    assert!(
        problems
            .iter()
            .all(|p| p["file"].is_string() && p["line"].is_u64())
    );

    let table = emmoe::render_table(&report);
    assert!(table.contains("reference-compatible"), "{table}");
    assert!(table.contains("overall      10   30.00"), "{table}");
    assert!(table.contains("problems (5):"), "{table}");
}

#[test]
fn undefined_ratios_are_null() {
    // Only task 91/3 (an empty conversation) in a copy of the fixture: corrected scores it as one
    // failed trial; nothing ended and nothing was re-planned, so SER and SRR are 0/0.
    let dir = tempfile::tempdir().expect("tempdir");
    let exp = dir.path().join("exp");
    std::fs::create_dir_all(exp.join("91/3")).expect("mkdir");
    std::fs::write(exp.join("91/3/conversation.json"), "[]").expect("write");
    let root = fixture();
    let report = emmoe::score(
        &exp,
        &root.join("data"),
        &root.join("name_dict.txt"),
        ScoreMode::Corrected,
    )
    .expect("score");
    assert_eq!(report.overall.trials, 1);
    assert_eq!(report.overall.sr, Some(0.0));
    assert_eq!(report.overall.srr, None);
    assert_eq!(report.overall.ser, None);
    assert_eq!(report.train, SplitScore::empty());
    let json = serde_json::to_value(&report).expect("json");
    assert!(json["srr"].is_null() && json["ser"].is_null() && json["train"]["sr"].is_null());
    // The reference reading cannot score it at all.
    let reference = emmoe::score(
        &exp,
        &root.join("data"),
        &root.join("name_dict.txt"),
        ScoreMode::ReferenceCompatible,
    )
    .expect("score");
    assert_eq!((reference.overall.trials, reference.skipped), (0, 1));
    assert!(reference.overall.sr.is_none());
}

#[test]
fn an_inconsistent_history_is_reported_and_used() {
    // Round 1 planned [Go to, fridge], but round 2's history lists `Go to, sofa`.
    let now = "Now based on the instruction above, please output Analysis, Subtask and Model in the mentioned format.";
    let round = |history: &str, subtask: &str| {
        format!(
            "USER:\nTask: Please close the fridge.\nInventory: None\nHistorical Execution: {history}\nFeedback: None\n{now}\nASSISTANT:\nAnalysis: a\nSubtask: [{subtask}]\nModel: PixNav\n"
        )
    };
    let rounds = vec![
        round("None", "Go to, fridge"),
        round("(1) Go to, sofa(success) ", "End"),
    ];
    let dir = tempfile::tempdir().expect("tempdir");
    let exp = dir.path().join("exp");
    std::fs::create_dir_all(exp.join("3/1")).expect("mkdir");
    let text = serde_json::to_string_pretty(&rounds).expect("json");
    std::fs::write(exp.join("3/1/conversation.json"), text).expect("write");
    let root = fixture();
    let report = emmoe::score(
        &exp,
        &root.join("data"),
        &root.join("name_dict.txt"),
        ScoreMode::Corrected,
    )
    .expect("score");
    assert_eq!(report.overall.trials, 1);
    // The history (Go to sofa, then End) is scored: 0 of 3 nodes.
    assert_eq!(report.overall.tp, Some(0.0));
    assert_eq!(report.problems.len(), 1, "{:#?}", report.problems);
    let p = &report.problems[0];
    assert_eq!((p.line, p.field.as_str()), (2, "ASSISTANT"));
    assert!(p.message.contains("`Go to, fridge`"), "{p}");
}

#[test]
fn unreadable_inputs_are_errors() {
    let root = fixture();
    let dir = tempfile::tempdir().expect("tempdir");
    let err = emmoe::score(
        &root.join("exp/HomieBot"),
        &root.join("data"),
        &root.join("missing_dict.txt"),
        ScoreMode::Corrected,
    )
    .expect_err("no alias file");
    assert!(matches!(err, EmmoeError::Read { .. }), "{err}");
    assert!(err.to_string().contains("missing_dict.txt"), "{err}");
    let err = emmoe::score(
        &root.join("exp/Nobody"),
        &root.join("data"),
        &root.join("name_dict.txt"),
        ScoreMode::ReferenceCompatible,
    )
    .expect_err("no runs");
    assert!(matches!(err, EmmoeError::Read { .. }), "{err}");
    let err = emmoe::import(
        dir.path(),
        &root.join("name_dict.txt"),
        &dir.path().join("out"),
    )
    .expect_err("no train/test");
    assert!(matches!(err, EmmoeError::NoData { .. }), "{err}");
}

/// A stand-in for the user's ReplicaCAD scene, holding the objects the fixture's tasks name.
const STAND_IN_SCENE: &str = r#"
[scene]
name = "replicacad-stand-in"
size = [10.0, 6.0]

[robot]
start = [5.0, 3.0, 0.0]

[[room]]
name = "living_room"
aliases = ["living room"]
min = [0.0, 0.0]
max = [10.0, 6.0]

[[furniture]]
name = "fridge"
aliases = ["refrigerator"]
category = "fridge"
position = [1.0, 1.0]
affordances = ["receptacle"]
parts = [{ size = [0.8, 0.8, 1.8], at = [0.0, 0.0, 0.9] }]
[[furniture.surface]]
at = [0.0, 0.0, 1.8]
size = [0.8, 0.8]

[[furniture]]
name = "kitchen_counter"
category = "counter"
position = [3.0, 1.0]
affordances = ["receptacle"]
parts = [{ size = [1.6, 0.6, 0.9], at = [0.0, 0.0, 0.45] }]
[[furniture.surface]]
at = [0.0, 0.0, 0.9]
size = [1.6, 0.6]

[[furniture]]
name = "frl_apartment_table_01"
aliases = ["table"]
category = "table"
position = [6.0, 1.0]
affordances = ["receptacle"]
parts = [{ size = [1.0, 1.0, 0.75], at = [0.0, 0.0, 0.375] }]
[[furniture.surface]]
at = [0.0, 0.0, 0.75]
size = [1.0, 1.0]

[[furniture]]
name = "frl_apartment_sofa"
aliases = ["sofa", "couch"]
category = "sofa"
position = [8.0, 4.0]
affordances = ["receptacle"]
parts = [{ size = [2.0, 0.9, 0.45], at = [0.0, 0.0, 0.225] }]
[[furniture.surface]]
at = [0.0, 0.0, 0.45]
size = [2.0, 0.9]

[[furniture]]
name = "frl_apartment_tv_screen"
category = "tv"
position = [8.0, 1.0]
affordances = ["receptacle"]
parts = [{ size = [1.2, 0.4, 0.5], at = [0.0, 0.0, 0.25] }]
[[furniture.surface]]
at = [0.0, 0.0, 0.5]
size = [1.2, 0.4]

[[object]]
name = "013_apple"
category = "apple"
shape = "sphere"
size = [0.08, 0.08, 0.08]
on = "frl_apartment_table_01"

[[object]]
name = "007_tuna_fish_can"
category = "can"
shape = "cylinder"
size = [0.08, 0.08, 0.04]
on = "kitchen_counter"
"#;

#[test]
fn import_writes_task_files_and_the_alias_table() {
    let root = fixture();
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out");
    let report =
        emmoe::import(&root.join("data"), &root.join("name_dict.txt"), &out).expect("import");
    assert_eq!((report.tasks, report.train, report.test), (5, 4, 1));
    assert_eq!((report.aliases, report.shared), (10, 3));
    assert_eq!(
        report.files,
        [
            out.join("tasks/train.toml"),
            out.join("tasks/test.toml"),
            out.join("aliases.toml")
        ]
    );

    // Problems: the three shared aliases, the stray file, task 4's keypath.json, task 5's
    // info.txt, the unknown `couch` of task 91's expert path.
    let p = &report.problems;
    let shared: Vec<&str> = p
        .iter()
        .filter(|p| p.file.ends_with("name_dict.txt"))
        .map(|p| p.message.as_str())
        .collect();
    assert_eq!(shared.len(), 3, "{p:#?}");
    assert!(
        shared[0].starts_with("alias `can` is listed for 007_tuna_fish_can, 010_potted_meat_can")
    );
    assert!(shared[0].contains("the last (010_potted_meat_can)"));
    assert!(
        has_problem(p, "train/notes.txt", 0, "not a task folder"),
        "{p:#?}"
    );
    assert!(
        has_problem(p, "train/4/keypath.json", 3, "task 4 not imported"),
        "{p:#?}"
    );
    assert!(
        p.iter().any(|p| p.file.ends_with("train/5/info.txt")
            && p.line == 5
            && p.field == "Feedback"
            && p.message.contains("expert path is left out")),
        "{p:#?}"
    );
    assert!(
        p.iter().any(|p| p.file.ends_with("test/91/info.txt")
            && p.line == 13
            && p.field == "Subtask"
            && p.message.contains("`couch` is not in the alias file")),
        "{p:#?}"
    );
    assert_eq!(p.len(), 7, "{p:#?}");

    let train = std::fs::read_to_string(out.join("tasks/train.toml")).expect("train.toml");
    assert!(train.contains("\nscene = \"replicacad.toml\"\n"), "{train}");
    assert!(
        train.contains("# The tasks refer to ReplicaCAD objects"),
        "{train}"
    );
    let task2 = "[[task]]\n\
        id = \"2\"\n\
        instruction = \"I would like the tuna can on the sofa, please.\"\n\
        split = \"train\"\n\
        attributes = [\"short-horizon\", \"logical\", \"human-style\"]\n\
        keypaths = [\n    \
        [\"[Go to, kitchen_counter]\", \"[Pick, 007_tuna_fish_can]\", \"[Go to, frl_apartment_sofa]\", \"[Put, 007_tuna_fish_can, frl_apartment_sofa]\", \"[End]\"],\n\
        ]\n\
        expert = [\"[Go to, kitchen_counter]\", \"[Pick, 007_tuna_fish_can]\", \"[Go to, frl_apartment_sofa]\", \"[Put, 007_tuna_fish_can, frl_apartment_sofa]\", \"[End]\"]\n";
    assert!(train.contains(task2), "{train}");
    // Task 5 has no expert path (its info.txt is malformed); task 4 is not there.
    let task5 = train.split("id = \"5\"").nth(1).expect("task 5");
    assert!(!task5.contains("expert"), "{train}");
    assert!(
        task5.contains("[\"[Go to, frl_apartment_tv_screen]\", \"[End]\"]"),
        "{train}"
    );
    assert!(!train.contains("id = \"4\""), "{train}");

    let test = std::fs::read_to_string(out.join("tasks/test.toml")).expect("test.toml");
    assert!(test.contains("split = \"test\""), "{test}");
    assert!(
        test.contains("\"[Go to, couch]\""),
        "unknown names are kept: {test}"
    );
    assert!(
        test.contains("[\"[Go to, frl_apartment_table_01]\", \"[Pick, 013_apple]\", \"[Go to, living_room]\", \"[Put, 013_apple, frl_apartment_sofa]\", \"[End]\"],"),
        "{test}"
    );

    let aliases = std::fs::read_to_string(out.join("aliases.toml")).expect("aliases.toml");
    let table: toml::Table = toml::from_str(&aliases).expect("aliases.toml is TOML");
    let groups = table["alias"].as_array().expect("alias groups");
    assert_eq!(groups.len(), 10);
    let tuna = groups
        .iter()
        .find(|g| g["name"].as_str() == Some("007_tuna_fish_can"))
        .expect("tuna group");
    let tuna_aliases: Vec<&str> = tuna["aliases"]
        .as_array()
        .expect("list")
        .iter()
        .filter_map(|a| a.as_str())
        .collect();
    assert_eq!(tuna_aliases, ["fish_can", "can", "short_can", "tuna can"]);
    let shared = table["shared"].as_array().expect("shared");
    assert_eq!(shared.len(), 3);
    assert_eq!(shared[0]["alias"].as_str(), Some("can"));
    assert_eq!(shared[0]["original"].as_str(), Some("010_potted_meat_can"));

    // The task files load in homie once a scene is in place.
    std::fs::write(out.join("tasks/replicacad.toml"), STAND_IN_SCENE).expect("scene");
    let files = [out.join("tasks/train.toml"), out.join("tasks/test.toml")];
    let tasks = homie::task::load_all(&files).expect("imported tasks load");
    let ids: Vec<&str> = tasks.iter().map(|t| t.id.as_str()).collect();
    assert_eq!(ids, ["1", "2", "3", "5", "91"]);
    let task1 = tasks.iter().find(|t| t.id == "1").expect("task 1");
    assert_eq!(task1.expert.len(), 6);
    assert_eq!(task1.attributes, ["long-horizon", "logical", "human-style"]);
    let task5 = tasks.iter().find(|t| t.id == "5").expect("task 5");
    assert_eq!(
        task5.expert, task5.keypaths[0],
        "defaults to the first keypath"
    );

    let text = emmoe::render_import(&report);
    assert!(
        text.starts_with("imported 5 tasks (4 train, 1 test)"),
        "{text}"
    );
    assert!(text.contains("problems (7):"), "{text}");
}
