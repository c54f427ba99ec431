//! The remote's policy, on a scripted channel.

use super::link::Link;
use super::*;
use crate::API_VERSION;
use serde_json::{Value, json};
use std::sync::{Arc, Mutex};

/// What a [`Script`] channel saw: `start` or `<method> <request>`.
type Log = Arc<Mutex<Vec<String>>>;

/// A skill channel whose calls answer by their request: `{"fault": …}` faults, `{"fail": …}`
/// fails, `{"error": "<Kind>"}` returns that plugin error, `{"garbage": …}` answers bytes that
/// are not JSON; anything else is echoed.
#[derive(Debug)]
struct Script {
    log: Log,
    kind: PluginKind,
    api: Value,
}

impl Script {
    fn new(kind: PluginKind) -> (Script, Log) {
        let log = Log::default();
        let api = serde_json::to_value(API_VERSION).expect("json");
        let script = Script {
            log: Arc::clone(&log),
            kind,
            api,
        };
        (script, log)
    }
}

impl Channel for Script {
    fn start(&mut self) -> Result<Hello, String> {
        self.log.lock().expect("log").push("start".into());
        let info = json!({"name": "script", "version": "1", "api_version": self.api,
                          "actions": ["Pick"], "privileged": false});
        Ok(Hello::local(self.kind, info, None))
    }

    fn call(&mut self, method: Method, request: &[u8]) -> Result<Vec<u8>, ChannelError> {
        let text = String::from_utf8_lossy(request).into_owned();
        self.log
            .lock()
            .expect("log")
            .push(format!("{method} {text}"));
        let value: Value = serde_json::from_slice(request).unwrap_or(Value::Null);
        if value.get("fault").is_some() {
            return Err(ChannelError::Fault(format!("script: {method}: crashed")));
        }
        if value.get("fail").is_some() {
            return Err(ChannelError::Failed(format!("script: {method}: refused")));
        }
        if value.get("garbage").is_some() {
            return Ok(b"{garbage".to_vec());
        }
        if let Some(kind) = value.get("error").and_then(Value::as_str) {
            let kind = crate::ErrorKind::ALL
                .into_iter()
                .find(|k| k.name() == kind)
                .expect("a kind");
            return Err(ChannelError::Plugin(PluginError::new(kind, "scripted")));
        }
        Ok(request.to_vec())
    }

    fn label(&self) -> &str {
        "plugin `script`"
    }
}

fn skill() -> (Link<Script>, Log) {
    let (mut script, log) = Script::new(PluginKind::Skill);
    let hello = script.start().expect("starts");
    let (link, _) = Link::accept(script, &hello, Some(PluginKind::Skill)).expect("accepted");
    (link, log)
}

fn call(link: &mut Link<Script>, method: Method, request: Value) -> Result<Value, PluginError> {
    link.call(method, &request)
}

fn seen(log: &Log) -> Vec<String> {
    std::mem::take(&mut *log.lock().expect("log"))
}

#[test]
fn plugin_errors_of_every_kind_come_back_unchanged_and_keep_the_instance() {
    let (mut link, log) = skill();
    for kind in crate::ErrorKind::ALL {
        let error =
            call(&mut link, Method::Step, json!({"error": kind.name()})).expect_err("fails");
        assert_eq!(error, PluginError::new(kind, "scripted"));
    }
    assert_eq!(seen(&log).iter().filter(|l| *l == "start").count(), 1);
}

#[test]
fn a_fault_restarts_the_plugin_at_the_next_call_and_replays_the_attempt() {
    let (mut link, log) = skill();
    seen(&log);
    call(&mut link, Method::Begin, json!({"attempt": 1})).expect("begins");
    let error = call(&mut link, Method::Step, json!({"fault": 1})).expect_err("faults");
    assert_eq!(error, PluginError::Internal("script: step: crashed".into()));
    assert_eq!(
        call(&mut link, Method::Step, json!({"tick": 2})),
        Ok(json!({"tick": 2}))
    );
    assert_eq!(
        seen(&log),
        [
            r#"begin {"attempt":1}"#,
            r#"step {"fault":1}"#,
            "start",
            r#"begin {"attempt":1}"#,
            r#"step {"tick":2}"#,
        ]
    );
}

#[test]
fn end_is_skipped_on_a_dead_instance_and_a_new_attempt_starts_fresh() {
    let (mut link, log) = skill();
    call(&mut link, Method::Begin, json!({"attempt": 1})).expect("begins");
    call(&mut link, Method::Step, json!({"fault": 1})).expect_err("faults");
    seen(&log);
    link.end(Method::End);
    assert!(seen(&log).is_empty(), "nothing to end on a dead instance");
    call(&mut link, Method::Begin, json!({"attempt": 2})).expect("begins");
    assert_eq!(
        seen(&log),
        ["start", r#"begin {"attempt":2}"#],
        "no replay of attempt 1"
    );
    link.end(Method::End);
    call(&mut link, Method::Step, json!({"fault": 2})).expect_err("faults");
    call(&mut link, Method::Step, json!({"tick": 0})).expect("fresh");
    assert_eq!(
        seen(&log),
        ["end ", r#"step {"fault":2}"#, "start", r#"step {"tick":0}"#],
        "an ended attempt is not replayed"
    );
}

#[test]
fn failures_and_malformed_results_keep_the_instance() {
    let (mut link, log) = skill();
    seen(&log);
    let error = call(&mut link, Method::Step, json!({"fail": 1})).expect_err("fails");
    assert_eq!(error, PluginError::Internal("script: step: refused".into()));
    let error = call(&mut link, Method::Step, json!({"garbage": 1})).expect_err("garbage");
    assert!(
        matches!(&error, PluginError::Internal(m) if m.starts_with("plugin `script`: step: malformed result")),
        "{error}"
    );
    call(&mut link, Method::Step, json!({"tick": 1})).expect("still there");
    assert!(!seen(&log).contains(&"start".to_string()));
}

#[test]
fn the_handshake_checks_kind_and_api_version_once_for_every_transport() {
    let (script, _) = Script::new(PluginKind::Skill);
    let error = RemotePlanner::connect(script).expect_err("a skill");
    assert_eq!(error.to_string(), "is a skill, expected a planner");
    let (mut script, _) = Script::new(PluginKind::Planner);
    script.api = json!({"major": 99, "minor": 0});
    let error = Remote::connect(script, None).expect_err("future API");
    assert!(
        matches!(error, ConnectError::Refused(HandshakeError::Api(_))),
        "{error}"
    );
    let (script, _) = Script::new(PluginKind::Planner);
    let remote = Remote::connect(script, None).expect("a planner");
    assert_eq!(remote.kind(), PluginKind::Planner);
    match remote {
        Remote::Planner(planner) => {
            use crate::Planner;
            assert_eq!(planner.info().name, "script");
        }
        Remote::Skill(_) => panic!("a planner"),
    }
}
