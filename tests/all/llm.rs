//! The `llm` planner against a real model server: llama.cpp serving SmolLM2-135M, a model small
//! enough for CI and too small to plan well. The assertions are on structure, never on wording:
//! every round is recorded with its asks, format failures are counted and fed back, tokens and
//! latency are reported per trial, a rerun answered from the response cache gives identical
//! journals without the server, and a run without the cache against the stopped server records
//! why each trial ended.

use homie::journal::JournalLine;
use homie_metrics::ErrorCode;
use homie_tests::experiment_config;
use homie_tests::llm_server::LlmServer;
use std::collections::BTreeMap;
use std::path::Path;

/// Every journal of a run directory, by file name.
fn journals(run: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(run.join("journals"))
        .expect("journals directory")
        .map(|entry| {
            let path = entry.expect("entry").path();
            let name = path
                .file_name()
                .expect("name")
                .to_string_lossy()
                .into_owned();
            (name, std::fs::read(&path).expect("journal"))
        })
        .collect()
}

fn parse(journal: &[u8]) -> Vec<JournalLine> {
    String::from_utf8_lossy(journal)
        .lines()
        .map(|line| serde_json::from_str(line).expect("journal line"))
        .collect()
}

#[test]
fn a_real_model_plans_two_tasks_and_a_cached_rerun_needs_no_server() {
    let Some(server) = LlmServer::start() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let extra = format!(
        "[llm]\nbase_url = \"{}\"\nmodel = \"smollm2\"\nmax_tokens = 48\nconcurrency = 2\nretries = 0\n\n\
         [limits]\nmax_rounds = 2\nmax_format_failures = 2\n",
        server.base_url
    );
    let experiment =
        experiment_config(dir.path(), "llm", &["t001", "t002"], 1, &extra).expect("config loads");
    let first = experiment
        .run(&dir.path().join("first"), &mut homie::experiment::Silent)
        .expect("the run completes");
    assert_eq!(first.trials.len(), 2);

    let mut asks_in_all = 0;
    for (name, journal) in journals(&dir.path().join("first")) {
        let lines = parse(&journal);
        assert!(
            matches!(lines.first(), Some(JournalLine::Start { .. })),
            "{name}"
        );
        let Some(JournalLine::End { record, .. }) = lines.last() else {
            panic!("{name} has no end line");
        };
        let rounds: Vec<_> = lines
            .iter()
            .filter_map(|line| match line {
                JournalLine::Round(round) => Some(round),
                _ => None,
            })
            .collect();
        assert!(!rounds.is_empty(), "{name} recorded no round");
        let mut asks = 0;
        let mut unparsed = 0;
        for round in &rounds {
            assert!(!round.asks.is_empty(), "{name} round {}", round.round);
            for (k, ask) in round.asks.iter().enumerate() {
                asks += 1;
                assert!(
                    ask.response.is_some(),
                    "{name}: every ask has the model's answer"
                );
                let usage = ask.usage.expect("every answer reports its usage");
                assert!(usage.prompt_tokens > 0 && usage.requests >= 1, "{usage:?}");
                if ask.parse_error.is_some() {
                    unparsed += 1;
                }
                if k > 0 {
                    assert!(
                        ask.prompt.contains("is not in the action list!"),
                        "{name}: a re-ask carries the format feedback: {}",
                        ask.prompt
                    );
                }
            }
        }
        let format_errors = record
            .errors
            .iter()
            .filter(|e| e.code == ErrorCode::F1)
            .count();
        assert!(
            format_errors >= unparsed,
            "{name}: every format failure is counted"
        );
        let usage = record.usage.expect("the trial sums its planner usage");
        assert_eq!(usage.requests as usize, asks, "{name}: one request per ask");
        assert!(
            usage.prompt_tokens > 0 && usage.latency_ms > 0.0,
            "{usage:?}"
        );
        asks_in_all += asks;
    }
    let usage = first.metrics.usage.as_ref().expect("metrics report usage");
    assert_eq!(usage.trials, 2);
    assert_eq!(
        first.llm_cache.map(|c| (c.hits, c.misses)),
        Some((0, asks_in_all as u64))
    );

    // The server is gone: the rerun is answered from the cache alone.
    server.stop();
    let second = experiment
        .run(&dir.path().join("second"), &mut homie::experiment::Silent)
        .expect("the cached rerun completes");
    assert_eq!(
        second.llm_cache.map(|c| (c.hits, c.misses)),
        Some((asks_in_all as u64, 0))
    );
    assert_eq!(
        journals(&dir.path().join("second")),
        journals(&dir.path().join("first")),
        "a cached rerun writes identical journals"
    );
    assert_eq!(second.metrics, first.metrics);

    // Without the cache (`homie run --no-cache`) every ask needs the server, which is gone:
    // each trial ends as a planner fault with the reason recorded, and the run completes.
    let mut uncached = experiment.clone();
    uncached.response_cache = false;
    let third = uncached
        .run(&dir.path().join("third"), &mut homie::experiment::Silent)
        .expect("a run against a dead endpoint still completes");
    assert_eq!(third.llm_cache, None);
    assert_eq!(third.trials.len(), 2);
    for trial in &third.trials {
        let reason = trial.record.aborted.as_deref().unwrap_or_default();
        assert!(reason.contains("/chat/completions"), "{reason}");
    }
}

#[test]
fn llm_trials_run_as_many_at_once_as_the_endpoint_is_given() {
    let dir = tempfile::tempdir().expect("tempdir");
    let llm = "[llm]\nbase_url = \"http://127.0.0.1:9/v1\"\nmodel = \"m\"\nconcurrency = 6\n";
    let experiment = experiment_config(dir.path(), "llm", &["t001"], 1, llm).expect("loads");
    assert_eq!(
        experiment.workers(),
        6,
        "llm.concurrency, whatever the cores"
    );
    let mut experiment = experiment;
    experiment.config = experiment.config.with_workers(2);
    assert_eq!(
        experiment.workers(),
        2,
        "an explicit experiment.workers wins"
    );
}
