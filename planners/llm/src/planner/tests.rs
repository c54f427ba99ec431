//! The planner against a scripted HTTP server.

use super::*;
use crate::scripted_server::{Canned, ScriptedServer, completion, sample_request};
use crate::settings::Price;
use homie_plugin_api::{ViewDirection, ViewImage};
use serde_json::json;

const ANSWER: &str = "Analysis: go\nSubtask: [Go to, fridge]\nModel: NoMaD";

fn settings(server: &ScriptedServer) -> LlmSettings {
    let mut settings = LlmSettings::new(server.base_url(), "test-model");
    settings.retries = 2;
    settings.backoff_seconds = 0.01;
    settings.timeout_seconds = 5.0;
    settings
}

fn no_env(_: &str) -> Option<String> {
    None
}

fn planner(settings: LlmSettings) -> LlmPlanner {
    LlmPlanner::with_env(settings, None, &no_env).expect("valid settings")
}

fn trial(seed: u64) -> TrialStart {
    TrialStart {
        task_id: "1".into(),
        instruction: "Put the apple in the fridge".into(),
        trial: 0,
        seed,
        models: Vec::new(),
        keypaths: Vec::new(),
        rooms: Vec::new(),
        goals: Vec::new(),
    }
}

fn usage(response: &PlanResponse) -> Usage {
    response.usage.expect("usage")
}

#[test]
fn info_names_the_planner() {
    let server = ScriptedServer::start(Vec::new());
    let info = planner(settings(&server)).info();
    assert_eq!(info.name, "llm");
    assert_eq!(info.version, env!("CARGO_PKG_VERSION"));
    assert_eq!(info.api_version, API_VERSION);
    assert!(!info.privileged && !info.goal_informed);
}

#[test]
fn retries_after_429_with_retry_after() {
    let server = ScriptedServer::start(vec![
        Canned::new(429, r#"{"error":"slow down"}"#).header("Retry-After", "0"),
        Canned::answer(ANSWER),
    ]);
    let mut settings = settings(&server);
    // Retry-After: 0 replaces this backoff, so the test would take 20 s without it.
    settings.backoff_seconds = 20.0;
    let mut planner = planner(settings);
    let start = std::time::Instant::now();
    let response = planner.plan(&sample_request("U")).expect("answered");
    assert!(start.elapsed().as_secs_f64() < 10.0, "Retry-After ignored");
    assert_eq!(response.text, ANSWER);
    assert!(!response.truncated);
    let usage = usage(&response);
    assert_eq!(usage.requests, 2);
    assert_eq!((usage.prompt_tokens, usage.completion_tokens), (12, 5));
    assert!(usage.latency_ms > 0.0);
    assert_eq!(usage.cost, None);
    assert_eq!(server.finish().len(), 2);
}

#[test]
fn retries_503_twice() {
    let server = ScriptedServer::start(vec![
        Canned::new(503, "busy"),
        Canned::new(503, "busy"),
        Canned::answer(ANSWER),
    ]);
    let mut planner = planner(settings(&server));
    let response = planner.plan(&sample_request("U")).expect("answered");
    assert_eq!(response.text, ANSWER);
    assert_eq!(usage(&response).requests, 3);
    assert_eq!(server.finish().len(), 3);
}

#[test]
fn gives_up_after_the_retries() {
    let server = ScriptedServer::start(vec![
        Canned::new(500, "boom 1"),
        Canned::new(502, "boom 2"),
        Canned::new(503, "boom 3"),
        Canned::answer(ANSWER),
    ]);
    let mut planner = planner(settings(&server));
    let error = planner
        .plan(&sample_request("U"))
        .expect_err("retries spent");
    let text = error.to_string();
    assert!(
        text.contains("HTTP 503") && text.contains("boom 3"),
        "{text}"
    );
    assert!(text.contains("after 3 attempts"), "{text}");
    assert!(
        text.contains(&format!("{}/chat/completions", server.base_url())),
        "{text}"
    );
    assert_eq!(server.finish().len(), 3);
}

#[test]
fn timeout_gives_up_after_the_retries() {
    let server = ScriptedServer::start(vec![
        Canned::answer(ANSWER).delayed(1.0),
        Canned::answer(ANSWER).delayed(1.0),
        Canned::answer(ANSWER),
    ]);
    let mut settings = settings(&server);
    settings.timeout_seconds = 0.2;
    settings.retries = 1;
    settings.backoff_seconds = 0.01;
    let mut planner = planner(settings);
    // Without the time-out the first attempt would be answered (after 1 s).
    let error = planner.plan(&sample_request("U")).expect_err("timed out");
    let text = error.to_string();
    assert!(text.contains("timed out after 0.2 s"), "{text}");
    assert!(text.contains("after 2 attempts"), "{text}");
    assert_eq!(server.finish().len(), 2);
}

#[test]
fn timeout_then_success() {
    let server = ScriptedServer::start(vec![
        Canned::answer("late").delayed(1.0),
        Canned::answer(ANSWER),
    ]);
    let mut settings = settings(&server);
    settings.timeout_seconds = 0.2;
    settings.retries = 1;
    let mut planner = planner(settings);
    let response = planner.plan(&sample_request("U")).expect("answered");
    assert_eq!(response.text, ANSWER);
    let usage = usage(&response);
    assert_eq!(usage.requests, 2);
    assert!(
        usage.latency_ms >= 200.0,
        "latency counts the timed-out attempt: {usage:?}"
    );
    assert_eq!(server.finish().len(), 2);
}

#[test]
fn truncated_answer() {
    let server = ScriptedServer::start(vec![Canned::new(
        200,
        completion("Analysis: I think", "length"),
    )]);
    let response = planner(settings(&server))
        .plan(&sample_request("U"))
        .expect("answered");
    assert_eq!(response.text, "Analysis: I think");
    assert!(response.truncated);
}

#[test]
fn empty_and_null_content_are_empty_text() {
    let server = ScriptedServer::start(vec![
        Canned::answer(""),
        Canned::new(
            200,
            r#"{"choices":[{"message":{"role":"assistant","content":null},"finish_reason":"stop"}]}"#,
        ),
        Canned::new(200, r#"{"choices":[{"finish_reason":"stop"}]}"#),
    ]);
    let mut planner = planner(settings(&server));
    for _ in 0..3 {
        let response = planner.plan(&sample_request("U")).expect("not an error");
        assert_eq!(response.text, "");
        assert!(!response.truncated);
        assert_eq!(usage(&response).requests, 1);
    }
    let exhausted = planner.plan(&sample_request("U"));
    assert!(exhausted.is_err(), "the queue is empty: {exhausted:?}");
}

#[test]
fn non_json_body_fails_after_retries() {
    let server = ScriptedServer::start(vec![
        Canned::new(200, "<html>gateway says hi</html>"),
        Canned::new(200, "<html>gateway says hi</html>"),
        Canned::new(200, "<html>gateway says hi</html>"),
        Canned::answer(ANSWER),
    ]);
    let mut planner = planner(settings(&server));
    let error = planner.plan(&sample_request("U")).expect_err("garbage");
    let text = error.to_string();
    assert!(text.contains("<html>gateway says hi</html>"), "{text}");
    assert!(text.contains("not JSON"), "{text}");
    assert_eq!(server.finish().len(), 3);
}

#[test]
fn malformed_json_then_success() {
    let server = ScriptedServer::start(vec![
        Canned::new(200, r#"{"object":"chat.completion"}"#),
        Canned::answer(ANSWER),
    ]);
    let response = planner(settings(&server))
        .plan(&sample_request("U"))
        .expect("answered");
    assert_eq!(
        (response.text.as_str(), usage(&response).requests),
        (ANSWER, 2)
    );
}

#[test]
fn unauthorized_fails_at_once() {
    let server = ScriptedServer::start(vec![
        Canned::new(401, r#"{"error":{"message":"Incorrect API key provided"}}"#),
        Canned::answer(ANSWER),
    ]);
    let mut planner = planner(settings(&server));
    let error = planner.plan(&sample_request("U")).expect_err("401");
    let text = error.to_string();
    assert!(
        text.contains("HTTP 401") && text.contains("Incorrect API key"),
        "{text}"
    );
    assert!(!text.contains("attempts"), "{text}");
    assert_eq!(server.finish().len(), 1);
}

#[test]
fn bad_model_fails_at_once() {
    let server = ScriptedServer::start(vec![
        Canned::new(404, r#"{"error":"model 'nope' not found"}"#),
        Canned::answer(ANSWER),
    ]);
    let error = planner(settings(&server))
        .plan(&sample_request("U"))
        .expect_err("404");
    assert!(
        error.to_string().contains("model 'nope' not found"),
        "{error}"
    );
    assert_eq!(server.finish().len(), 1);
}

#[test]
fn connection_refused_is_retried_then_reported() {
    let port = {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("binds");
        listener.local_addr().expect("address").port()
    };
    let mut settings = LlmSettings::new(format!("http://127.0.0.1:{port}/v1"), "m");
    settings.retries = 2;
    settings.backoff_seconds = 0.01;
    let error = planner(settings)
        .plan(&sample_request("U"))
        .expect_err("refused");
    let text = error.to_string();
    assert!(
        text.contains(&format!("127.0.0.1:{port}/v1/chat/completions")),
        "{text}"
    );
    assert!(text.contains("after 3 attempts"), "{text}");
}

#[test]
fn body_and_headers_as_sent() {
    let server = ScriptedServer::start(vec![Canned::answer(ANSWER), Canned::answer(ANSWER)]);
    let mut settings = settings(&server);
    settings.temperature = 0.25;
    settings.max_tokens = 100;
    settings.api_key_env = Some("HOMIE_LLM_KEY".into());
    settings.extra.insert("top_p".into(), json!(0.9));
    settings.extra.insert("presence_penalty".into(), json!(0.5));
    let env = |name: &str| (name == "HOMIE_LLM_KEY").then(|| "sk-test-123".to_string());
    let mut planner = LlmPlanner::with_env(settings, None, &env).expect("valid");
    assert!(
        !format!("{planner:?}").contains("sk-test"),
        "the key leaks into Debug"
    );
    planner.begin_trial(&trial(77)).expect("begins");
    planner
        .plan(&sample_request("USER TEXT"))
        .expect("answered");
    planner.begin_trial(&trial(78)).expect("begins");
    planner
        .plan(&sample_request("USER TEXT"))
        .expect("answered");
    let requests = server.finish();
    assert_eq!(requests.len(), 2);
    let first = &requests[0];
    assert_eq!(first.method, "POST");
    assert_eq!(first.path, "/v1/chat/completions");
    assert_eq!(first.header("authorization"), Some("Bearer sk-test-123"));
    assert_eq!(first.header("content-type"), Some("application/json"));
    assert_eq!(
        first.json(),
        json!({
            "model": "test-model",
            "messages": [
                {"role": "system", "content": "SYSTEM"},
                {"role": "user", "content": "USER TEXT"},
            ],
            "temperature": 0.25,
            "max_tokens": 100,
            "seed": 77,
            "top_p": 0.9,
            "presence_penalty": 0.5,
        })
    );
    assert!(!first.body.contains("stop"), "{}", first.body);
    assert_eq!(requests[1].json()["seed"], json!(78));
}

#[test]
fn configured_seed_and_stop() {
    let server = ScriptedServer::start(vec![Canned::answer(ANSWER), Canned::answer(ANSWER)]);
    let mut settings = settings(&server);
    settings.seed = Some(5);
    settings.stop = vec!["\nObservation:".into()];
    let mut planner = planner(settings);
    planner.begin_trial(&trial(77)).expect("begins");
    planner.plan(&sample_request("U")).expect("answered");
    let mut unseeded = planner_without_seed(&server);
    unseeded.plan(&sample_request("U")).expect("answered");
    let requests = server.finish();
    let body = requests[0].json();
    assert_eq!(body["seed"], json!(5));
    assert_eq!(body["stop"], json!(["\nObservation:"]));
    // No begin_trial and no seed setting: no seed field.
    assert!(
        requests[1].json().get("seed").is_none(),
        "{}",
        requests[1].body
    );
    assert!(requests[0].header("authorization").is_none());
}

fn planner_without_seed(server: &ScriptedServer) -> LlmPlanner {
    planner(settings(server))
}

#[test]
fn images_are_sent_as_data_urls() {
    let server = ScriptedServer::start(vec![Canned::answer(ANSWER)]);
    let mut request = sample_request("LOOK");
    request.images = ViewDirection::ALL
        .iter()
        .map(|&direction| ViewImage {
            direction,
            width: 4,
            height: 3,
            png_base64: format!("iVBOR{}", direction.as_str()),
        })
        .collect();
    planner(settings(&server)).plan(&request).expect("answered");
    let body = server.finish()[0].json();
    let parts = body["messages"][1]["content"]
        .as_array()
        .expect("parts")
        .clone();
    assert_eq!(parts[0], json!({"type": "text", "text": "LOOK"}));
    let urls: Vec<&str> = parts
        .iter()
        .filter(|p| p["type"] == "image_url")
        .map(|p| p["image_url"]["url"].as_str().expect("url"))
        .collect();
    assert_eq!(
        urls,
        [
            "data:image/png;base64,iVBORfront",
            "data:image/png;base64,iVBORleft",
            "data:image/png;base64,iVBORback",
            "data:image/png;base64,iVBORright",
        ]
    );
    let labels: Vec<&str> = parts[1..]
        .iter()
        .filter_map(|p| p.get("text").and_then(|t| t.as_str()))
        .collect();
    assert_eq!(
        labels,
        ["front view:", "left view:", "back view:", "right view:"]
    );
    assert_eq!(body["messages"][0]["content"], json!("SYSTEM"));
}

#[test]
fn templates_shape_the_messages() {
    let dir = tempfile::tempdir().expect("tempdir");
    let system = dir.path().join("system.j2");
    std::fs::write(
        &system,
        "{{ system }} (round {{ round }}, ask {{ reask }})\n",
    )
    .expect("writes");
    let user = dir.path().join("user.j2");
    std::fs::write(&user, "{{ user }}\nYou hold: {{ inventory | join(' ') }}\n").expect("writes");
    let server = ScriptedServer::start(vec![Canned::answer(ANSWER)]);
    let mut settings = settings(&server);
    settings.system_template = Some(system);
    settings.user_template = Some(user);
    planner(settings)
        .plan(&sample_request("DEFAULT"))
        .expect("answered");
    let body = server.finish()[0].json();
    assert_eq!(
        body["messages"][0]["content"],
        json!("SYSTEM (round 3, ask 0)")
    );
    assert_eq!(
        body["messages"][1]["content"],
        json!("DEFAULT\nYou hold: apple")
    );
}

#[test]
fn new_rejects_a_bad_template_with_file_and_line() {
    let dir = tempfile::tempdir().expect("tempdir");
    let user = dir.path().join("user.j2");
    std::fs::write(&user, "fine\nfine\n{% for x in history %}\n").expect("writes");
    let mut settings = LlmSettings::new("http://127.0.0.1:9/v1", "m");
    settings.user_template = Some(user.clone());
    let error = LlmPlanner::new(settings, None).expect_err("bad template");
    assert_eq!(error.field, "user_template");
    assert!(
        error.message.contains(&user.display().to_string()),
        "{error}"
    );
    assert!(error.message.contains("line 3"), "{error}");
}

#[test]
fn cache_answers_repeated_requests() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cache = Arc::new(ResponseCache::open(dir.path()).expect("opens"));
    let server = ScriptedServer::start(vec![
        Canned::new(503, "busy"),
        Canned::answer(ANSWER),
        Canned::answer("other answer"),
    ]);
    let settings = settings(&server);
    let mut first =
        LlmPlanner::with_env(settings.clone(), Some(Arc::clone(&cache)), &no_env).expect("valid");
    first.begin_trial(&trial(1)).expect("begins");
    let fresh = first.plan(&sample_request("U")).expect("answered");
    assert_eq!(usage(&fresh).requests, 2);
    assert_eq!((cache.hits(), cache.misses()), (0, 1));
    let again = first.plan(&sample_request("U")).expect("cached");
    assert_eq!(again, fresh);
    assert_eq!((cache.hits(), cache.misses()), (1, 1));
    // A rerun: a new planner over the same directory.
    let reopened = Arc::new(ResponseCache::open(dir.path()).expect("opens"));
    let mut second =
        LlmPlanner::with_env(settings, Some(Arc::clone(&reopened)), &no_env).expect("valid");
    second.begin_trial(&trial(1)).expect("begins");
    assert_eq!(second.plan(&sample_request("U")).expect("cached"), fresh);
    assert_eq!((reopened.hits(), reopened.misses()), (1, 0));
    assert_eq!(server.requests().len(), 2, "the cache asked the server");
    // Another round text is another request.
    let other = second.plan(&sample_request("U, later")).expect("answered");
    assert_eq!(other.text, "other answer");
    assert_eq!((reopened.hits(), reopened.misses()), (1, 1));
    assert_eq!(server.finish().len(), 3);
    // The entry keeps the raw answer for auditing, and never the key.
    let files: Vec<_> = std::fs::read_dir(dir.path()).expect("lists").collect();
    assert_eq!(files.len(), 2);
}

#[test]
fn reask_is_another_cache_entry() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cache = Arc::new(ResponseCache::open(dir.path()).expect("opens"));
    let server = ScriptedServer::start(vec![Canned::answer("garbage"), Canned::answer(ANSWER)]);
    let mut planner =
        LlmPlanner::with_env(settings(&server), Some(Arc::clone(&cache)), &no_env).expect("valid");
    let mut request = sample_request("U");
    assert_eq!(planner.plan(&request).expect("answered").text, "garbage");
    request.reask = 1;
    assert_eq!(planner.plan(&request).expect("answered").text, ANSWER);
    request.reask = 0;
    assert_eq!(planner.plan(&request).expect("cached").text, "garbage");
    assert_eq!((cache.hits(), cache.misses()), (1, 2));
    assert_eq!(server.finish().len(), 2);
}

#[test]
fn corrupt_cache_file_is_a_miss_and_rewritten() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cache = Arc::new(ResponseCache::open(dir.path()).expect("opens"));
    let server = ScriptedServer::start(vec![Canned::answer(ANSWER), Canned::answer(ANSWER)]);
    let mut planner =
        LlmPlanner::with_env(settings(&server), Some(Arc::clone(&cache)), &no_env).expect("valid");
    let first = planner.plan(&sample_request("U")).expect("answered");
    let files: Vec<_> = std::fs::read_dir(dir.path())
        .expect("lists")
        .map(|e| e.expect("entry").path())
        .collect();
    assert_eq!(files.len(), 1);
    let entry: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&files[0]).expect("reads")).expect("JSON");
    assert_eq!(entry["raw"]["id"], json!("cmpl-1"));
    assert_eq!(entry["response"]["text"], json!(ANSWER));
    std::fs::write(&files[0], b"\x00\x01 not json").expect("corrupts");
    let second = planner.plan(&sample_request("U")).expect("answered");
    assert_eq!(second.text, first.text);
    assert_eq!((cache.hits(), cache.misses()), (0, 2));
    assert_eq!(server.finish().len(), 2);
    // Rewritten: the next ask is a hit.
    assert_eq!(planner.plan(&sample_request("U")).expect("cached"), second);
    assert_eq!(cache.hits(), 1);
}

#[test]
fn failed_calls_are_not_cached() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cache = Arc::new(ResponseCache::open(dir.path()).expect("opens"));
    let server = ScriptedServer::start(vec![
        Canned::new(400, "bad request"),
        Canned::answer(ANSWER),
    ]);
    let mut planner =
        LlmPlanner::with_env(settings(&server), Some(Arc::clone(&cache)), &no_env).expect("valid");
    assert!(planner.plan(&sample_request("U")).is_err());
    assert_eq!(std::fs::read_dir(dir.path()).expect("lists").count(), 0);
    assert_eq!(
        planner.plan(&sample_request("U")).expect("answered").text,
        ANSWER
    );
    assert_eq!(cache.misses(), 2);
    assert_eq!(server.finish().len(), 2);
}

#[test]
fn cost_from_price() {
    let server = ScriptedServer::start(vec![Canned::answer(ANSWER)]);
    let mut settings = settings(&server);
    settings.price = Some(Price {
        input_per_million: 3.0,
        output_per_million: 15.0,
    });
    let response = planner(settings)
        .plan(&sample_request("U"))
        .expect("answered");
    let cost = usage(&response).cost.expect("priced");
    // 12 prompt tokens at 3 per million, 5 completion tokens at 15 per million.
    assert!(
        (cost - (12.0 * 3.0 + 5.0 * 15.0) / 1e6).abs() < 1e-15,
        "{cost}"
    );
}
