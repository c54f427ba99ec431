//! `homie export` on a scripted run with a known failure and re-plan: the SFT samples and the
//! DPO pair are exactly those computed by hand from the run's journal.

use crate::{homie, homie_ok};
use homie_tests::schema::validate;
use std::path::{Path, PathBuf};

/// The answers: Open before going there (refused: too far), then Go to, Open and End.
const SCRIPT: &str = "Analysis: The fridge is in the kitchen.\nSubtask: [Open, fridge]\nModel: open\n\
---\nAnalysis: I must go there first.\nSubtask: [Go to, fridge]\nModel: navigate\n\
---\nAnalysis: Now open it.\nSubtask: [Open, fridge]\nModel: open\n\
---\nAnalysis: Done.\nSubtask: [End]\nModel: navigate\n";

/// The scripted run of t008 ("Open the fridge"), rendering each round's four views when
/// `views`; returns its directory.
fn scripted_run(dir: &Path, views: bool) -> PathBuf {
    std::fs::write(dir.join("script.txt"), SCRIPT).expect("script");
    let config = dir.join("scripted.toml");
    let text = format!(
        "[experiment]\nname = \"scripted\"\ntasks = [{:?}]\nonly = [\"t008\"]\ntrials = 1\n\
         output = {:?}\n\n[planner]\nname = \"scripted\"\n[planner.options]\nscript = {:?}\n\n\
         [images]\ntop_down = false\nviews = {views}\n",
        homie_tests::root()
            .join("scenes/tasks")
            .display()
            .to_string(),
        dir.display().to_string(),
        dir.join("script.txt").display().to_string(),
    );
    std::fs::write(&config, text).expect("config");
    homie_ok(&["run", &config.display().to_string(), "--quiet"]);
    dir.join("scripted")
}

/// `homie export FORMAT RUN --out OUT [--style STYLE]`, asserting it succeeds; what it said.
fn export_ok(format: &str, run: &Path, out: &Path, style: Option<&str>) -> String {
    let (run, out) = (run.display().to_string(), out.display().to_string());
    let mut args = vec!["export", format, &run, "--out", &out];
    args.extend(style.iter().flat_map(|style| ["--style", style]));
    homie_ok(&args)
}

/// The JSON lines of `path`.
fn lines(path: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path)
        .expect("export")
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect()
}

/// (system prompt, [(prompt, answer, success)]) of the run's one journal.
fn journal(run: &Path) -> (String, Vec<(String, String, bool)>) {
    let text = std::fs::read_to_string(run.join("journals/t008-1.jsonl")).expect("journal");
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).expect("json"))
        .collect();
    let system = lines[0]["system_prompt"]
        .as_str()
        .expect("system")
        .to_string();
    let rounds = lines
        .iter()
        .filter(|l| l["kind"] == "round")
        .map(|l| {
            let ask = &l["asks"][0];
            let text = |v: &serde_json::Value| v.as_str().expect("text").to_string();
            (
                text(&ask["prompt"]),
                text(&ask["response"]),
                l["success"] == true,
            )
        })
        .collect();
    (system, rounds)
}

#[test]
fn sft_and_dpo_exports_equal_the_hand_computed_records() {
    let dir = tempfile::tempdir().expect("tempdir");
    let run = scripted_run(dir.path(), false);
    let (system, rounds) = journal(&run);
    let success: Vec<bool> = rounds.iter().map(|r| r.2).collect();
    assert_eq!(success, [false, true, true, true], "the script's rounds");

    let dpo = dir.path().join("out/dpo.jsonl");
    let said = export_ok("dpo", &run, &dpo, None);
    assert!(
        said.starts_with("1 records from 1 trials written to"),
        "{said}"
    );
    assert_eq!(
        lines(&dpo),
        [serde_json::json!({
            "prompt": rounds[0].0,
            "chosen": rounds[1].1,
            "rejected": rounds[0].1,
        })]
    );

    let sft = dir.path().join("out/sft.jsonl");
    export_ok("sft", &run, &sft, None);
    let expected: Vec<serde_json::Value> = rounds[1..]
        .iter()
        .map(|(prompt, answer, _)| {
            serde_json::json!({"messages": [
                {"role": "system", "content": system},
                {"role": "user", "content": prompt},
                {"role": "assistant", "content": answer},
            ]})
        })
        .collect();
    assert_eq!(lines(&sft), expected);

    let share = dir.path().join("out/homie-sft.jsonl");
    let said = export_ok("sft", &run, &share, Some("sharegpt"));
    assert!(said.contains("dataset_info.json"), "{said}");
    assert_eq!(
        lines(&share)[0]["conversations"][1]["value"],
        rounds[1].1.as_str()
    );
    let info = std::fs::read_to_string(dir.path().join("out/dataset_info.json")).expect("info");
    assert!(info.contains("\"homie-sft\""), "{info}");

    // This run rendered no views: every LLaVA sample is left out, and said so.
    let llava = dir.path().join("out/llava.jsonl");
    let said = export_ok("sft", &run, &llava, Some("llava"));
    assert!(said.starts_with("0 records"), "{said}");
    assert!(
        said.contains("skipped 3: the run rendered no views"),
        "{said}"
    );

    // The same run exports the same bytes.
    let again = dir.path().join("out/dpo-again.jsonl");
    export_ok("dpo", &run, &again, None);
    assert_eq!(
        std::fs::read(&dpo).expect("a"),
        std::fs::read(&again).expect("b")
    );
}

#[test]
fn export_refuses_a_style_of_another_format_and_a_directory_without_journals() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("x.jsonl").display().to_string();
    let none = dir.path().display().to_string();
    let refused = homie(&["export", "dpo", &none, "--out", &out, "--style", "sharegpt"]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("does not apply"));
    let refused = homie(&["export", "sft", &none, "--out", &out]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("no committed journals"));
    let refused = homie(&["export", "csv", &none, "--out", &out]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("unknown export format"));
    assert!(!Path::new(&out).exists(), "a refused export writes nothing");
    let run = scripted_run(dir.path(), false);
    let among = run.join("journals/x.jsonl");
    let refused = homie(&[
        "export",
        "sft",
        &run.display().to_string(),
        "--out",
        &among.display().to_string(),
    ]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("journals/ folder"));
    assert!(!among.exists() && !run.join("journals/x.jsonl.partial").exists());
}

/// The committed schema `docs/schemas/<name>`.
fn committed_schema(name: &str) -> std::path::PathBuf {
    homie_tests::root().join("docs/schemas").join(name)
}

#[test]
fn the_committed_schemas_are_those_of_the_record_types() {
    for (name, schema) in homie::export::records::schemas() {
        let path = committed_schema(name);
        let text = homie::export::records::schema_text(&schema);
        if std::env::var_os("HOMIE_BLESS").is_some() {
            std::fs::create_dir_all(path.parent().expect("folder")).expect("docs/schemas");
            std::fs::write(&path, &text).expect("write the schema");
        }
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            committed == text,
            "{} is stale: regenerate it with `HOMIE_BLESS=1 cargo test --test all export::the_committed` and commit it",
            path.display()
        );
    }
}

#[test]
fn every_export_matches_its_committed_schema() {
    let dir = tempfile::tempdir().expect("tempdir");
    let run = scripted_run(dir.path(), true);
    let exports = [
        ("sft", "openai", "sft-openai.schema.json"),
        ("sft", "sharegpt", "sft-sharegpt.schema.json"),
        ("sft", "llava", "sft-llava.schema.json"),
        ("dpo", "trl", "dpo-trl.schema.json"),
        ("dpo", "openai", "dpo-openai.schema.json"),
    ];
    for (format, style, schema) in exports {
        let schema: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(committed_schema(schema)).expect("schema"),
        )
        .expect("a JSON schema");
        let out = dir.path().join(format!("{format}-{style}.jsonl"));
        export_ok(format, &run, &out, Some(style));
        let records = lines(&out);
        assert!(!records.is_empty(), "{format} {style}: no records");
        for record in &records {
            if let Err(e) = validate(&schema, record) {
                panic!("{format} {style}: {e}\n{record}");
            }
        }
        // The schema is strict: an extra field, a missing one or a wrong name is refused.
        let mut extra = records[0].clone();
        extra["extra"] = serde_json::json!(1);
        assert!(
            validate(&schema, &extra).is_err(),
            "{format} {style}: extra field"
        );
        let mut missing = records[0].clone();
        let first = missing.as_object().and_then(|o| o.keys().next().cloned());
        missing
            .as_object_mut()
            .expect("object")
            .remove(&first.expect("a field"));
        assert!(
            validate(&schema, &missing).is_err(),
            "{format} {style}: missing field"
        );
    }
    let chat: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(committed_schema("sft-openai.schema.json")).expect("schema"),
    )
    .expect("schema");
    let wrong_role = serde_json::json!({"messages": [
        {"content": "s", "role": "system"},
        {"content": "u", "role": "human"},
        {"content": "a", "role": "assistant"},
    ]});
    assert!(
        validate(&chat, &wrong_role).is_err(),
        "`human` is not a role"
    );
}

/// The committed schema `name`, read.
fn schema(name: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(committed_schema(name)).expect("schema");
    serde_json::from_str(&text).expect("a JSON schema")
}

/// Checks every JSON file of the `emmoe` export in `out` against its committed schema.
fn validate_emmoe_files(out: &Path) {
    let mut files = vec![(out.join("tasks.json"), "emmoe-tasks.schema.json")];
    let mut folders = vec![out.to_path_buf()];
    while let Some(folder) = folders.pop() {
        for entry in std::fs::read_dir(&folder).expect("folder").flatten() {
            let path = entry.path();
            match path.file_name().and_then(|n| n.to_str()) {
                _ if path.is_dir() => folders.push(path),
                Some("conversation.json") => files.push((path, "emmoe-conversation.schema.json")),
                Some("keypath.json") => files.push((path, "emmoe-keypath.schema.json")),
                _ => {}
            }
        }
    }
    assert!(files.len() >= 3, "{files:?}");
    for (path, name) in files {
        let value: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).expect("file")).expect("JSON");
        if let Err(e) = validate(&schema(name), &value) {
            panic!("{}: {e}", path.display());
        }
    }
}

/// `homie export emmoe RUN` into `out`, then `homie emmoe score` on it (corrected, JSON).
fn emmoe_scores(run: &Path, out: &Path, planner: &str) -> serde_json::Value {
    let said = export_ok("emmoe", run, out, None);
    assert!(said.contains("written to"), "{said}");
    validate_emmoe_files(out);
    let path = |p: &str| out.join(p).display().to_string();
    let exp = path(&format!("exp/{planner}"));
    let (data, names) = (path("data"), path("name_dict.txt"));
    let text = homie_ok(&[
        "emmoe", "score", "--exp", &exp, "--data", &data, "--names", &names, "--json",
    ]);
    serde_json::from_str(&text).expect("JSON")
}

#[test]
fn the_emmoe_export_scores_as_the_run_itself() {
    let dir = tempfile::tempdir().expect("tempdir");
    let tasks = [
        "t001", "t005", "t008", "t011", "t020", "t031", "t042", "t077",
    ];
    let symbolic = crate::small_run(dir.path(), "symbolic", "symbolic", &tasks, false);
    let scripted = scripted_run(dir.path(), false);
    for (run, planner) in [(&symbolic, "symbolic"), (&scripted, "scripted")] {
        let scores = emmoe_scores(run, &dir.path().join(format!("emmoe-{planner}")), planner);
        let metrics: serde_json::Value =
            serde_json::from_slice(&std::fs::read(run.join("metrics.json")).expect("metrics"))
                .expect("JSON");
        let overall = &metrics["overall"];
        assert_eq!(scores["trials"], overall["trials"], "{planner}");
        assert_eq!(scores["successes"], overall["successes"], "{planner}");
        for metric in ["sr", "plwsr", "tp", "srr", "ser"] {
            let own = overall[metric]["value"].as_f64();
            let emmoe = scores[metric].as_f64();
            let agree = match (own, emmoe) {
                (Some(a), Some(b)) => (a - b).abs() < 1e-12,
                (a, b) => a == b,
            };
            assert!(
                agree,
                "{planner} {metric}: homie {own:?}, emmoe score {emmoe:?}"
            );
        }
        assert_eq!(scores["problems"], serde_json::json!([]), "{planner}");
    }
    // The scripted run re-plans once: SRR is defined there, and agrees.
    let scripted_srr = &emmoe_scores(&scripted, &dir.path().join("again"), "scripted")["srr"];
    assert!(
        scripted_srr.as_f64().is_some_and(|srr| srr > 0.0),
        "{scripted_srr}"
    );

    // An export never writes into a folder that holds something.
    let out = homie(&[
        "export",
        "emmoe",
        &symbolic.display().to_string(),
        "--out",
        &symbolic.display().to_string(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not an empty folder"));
}
