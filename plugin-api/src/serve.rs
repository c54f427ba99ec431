//! The plugin side of the process protocol (`docs/plugins.md`) for Rust plugins: any [`Planner`]
//! or [`Skill`] becomes a program with one call.
//!
//! ```text
//! fn main() -> std::io::Result<()> {
//!     homie_plugin_api::serve::serve_skill(homie_skills::Pick::new())
//! }
//! ```
//!
//! is the whole of the `homie-process-pick` example (`skills/process-pick`). Messages are the
//! protocol module's ([`crate::protocol`]); each call is answered by
//! [`crate::protocol::dispatch`], as over every other transport.

use crate::protocol::{
    Dispatch, Framing, Hello, HelloParams, Method, PlannerCalls, Request, SkillCalls,
    encode_response, speaks_typed_errors,
};
use crate::stream::{FrameReader, StreamError, write_frame};
use crate::{Planner, PluginError, Skill};
use serde_json::Value;
use std::io::{Read, Write};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// The framing the host asked for: `HOMIE_FRAMING=length` selects length prefixes, anything
/// else one message per line.
fn framing_from_env() -> Framing {
    match std::env::var("HOMIE_FRAMING") {
        Ok(name) => Framing::from_name(&name).unwrap_or_default(),
        Err(_) => Framing::Lines,
    }
}

/// Serves a skill over stdin/stdout until the host closes the input.
pub fn serve_skill(skill: impl Skill) -> std::io::Result<()> {
    serve_stdio(SkillCalls(skill))
}

/// Serves a planner over stdin/stdout until the host closes the input.
pub fn serve_planner(planner: impl Planner) -> std::io::Result<()> {
    serve_stdio(PlannerCalls(planner))
}

fn serve_stdio(plugin: impl Dispatch) -> std::io::Result<()> {
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    serve(plugin, framing_from_env(), stdin.lock(), stdout.lock())
}

/// Answers the requests read from `input` on `output` until `input` ends. A message that cannot
/// be framed ends the session with an error (the stream is out of step); one that is not a
/// request is answered with an error.
pub fn serve(
    mut plugin: impl Dispatch,
    framing: Framing,
    input: impl Read,
    mut output: impl Write,
) -> std::io::Result<()> {
    let mut reader = FrameReader::new(input, framing);
    let mut session = Session::default();
    loop {
        let message = match reader.read_frame() {
            Ok(Some(message)) => message,
            Ok(None) => return Ok(()),
            Err(StreamError::Io(e)) => return Err(e),
            Err(StreamError::Frame(e)) => return Err(std::io::Error::other(e)),
        };
        let response = session.answer(&mut plugin, &message);
        write_frame(&mut output, framing, &response).map_err(|e| match e {
            StreamError::Io(e) => e,
            StreamError::Frame(e) => std::io::Error::other(e),
        })?;
    }
}

/// What the serving loop knows about the host.
#[derive(Debug, Default)]
struct Session {
    /// The host speaks protocol 0.2 or later: errors are sent with their kind.
    typed_errors: bool,
}

impl Session {
    /// The response to one message.
    fn answer<D: Dispatch>(&mut self, plugin: &mut D, message: &[u8]) -> Vec<u8> {
        let request = match Request::parse(message) {
            Ok(request) => request,
            Err(bad) => {
                let error = PluginError::InvalidRequest(bad.reason);
                return encode_response(&bad.id, Err(&error), self.typed_errors);
            }
        };
        let outcome = match request.method {
            Method::Info => self.hello(plugin, request.params),
            method => {
                let params = request.params.to_string();
                contained(method, || plugin.dispatch(method, params.as_bytes()))
            }
        };
        encode_response(&request.id, outcome.as_deref(), self.typed_errors)
    }

    /// The answer to `hello`, in the version the host speaks.
    fn hello<D: Dispatch>(
        &mut self,
        plugin: &mut D,
        params: Value,
    ) -> Result<Vec<u8>, PluginError> {
        let host: Option<HelloParams> = serde_json::from_value(params).ok();
        self.typed_errors = host
            .as_ref()
            .is_some_and(|h| speaks_typed_errors(&h.version));
        let info = contained(Method::Info, || plugin.dispatch(Method::Info, b""))?;
        let info = serde_json::from_slice(&info)
            .map_err(|e| PluginError::Internal(format!("cannot encode the info: {e}")))?;
        serde_json::to_vec(&Hello::answer(host.as_ref(), D::KIND, info))
            .map_err(|e| PluginError::Internal(format!("cannot encode the hello: {e}")))
    }
}

/// Runs one dispatch with panics contained.
fn contained(
    method: Method,
    call: impl FnOnce() -> Result<Vec<u8>, crate::protocol::DispatchError>,
) -> Result<Vec<u8>, PluginError> {
    match catch_unwind(AssertUnwindSafe(call)) {
        Ok(outcome) => outcome.map_err(crate::protocol::DispatchError::into_plugin_error),
        Err(payload) => Err(PluginError::Internal(format!(
            "{method}: the plugin panicked: {}",
            crate::protocol::dispatch::panic_message(payload.as_ref())
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{API_VERSION, PlanRequest, PlanResponse, PlannerInfo, TrialStart};
    use serde_json::json;

    /// Plans `[End]`; refuses round 2 as exhausted and panics on round 3.
    struct Ender;

    impl Planner for Ender {
        fn info(&self) -> PlannerInfo {
            PlannerInfo {
                name: "ender".into(),
                version: "1".into(),
                api_version: API_VERSION,
                privileged: false,
                goal_informed: false,
            }
        }
        fn begin_trial(&mut self, _: &TrialStart) -> Result<(), PluginError> {
            Ok(())
        }
        fn plan(&mut self, request: &PlanRequest) -> Result<PlanResponse, PluginError> {
            match request.round {
                2 => Err(PluginError::Exhausted("no more".into())),
                3 => panic!("round three"),
                _ => Ok(PlanResponse::text("[End]")),
            }
        }
    }

    fn plan(id: u64, round: u32) -> Value {
        json!({"id": id, "method": "plan", "params": {
            "round": round, "reask": 0, "task": "t", "inventory": [], "history": [],
            "feedback": null, "observation": {"room": null, "views": [], "inventory": []},
            "models": [], "prompt": {"system": "s", "user": "u"}}})
    }

    /// The responses to `requests` (lines framing).
    fn exchange(requests: &[Value]) -> Vec<Value> {
        let mut input = Vec::new();
        for request in requests {
            write_frame(&mut input, Framing::Lines, request.to_string().as_bytes()).expect("write");
        }
        input.extend_from_slice(b"this is not json\n");
        let mut output = Vec::new();
        serve(PlannerCalls(Ender), Framing::Lines, &input[..], &mut output).expect("serves");
        output
            .split(|&b| b == b'\n')
            .filter(|line| !line.is_empty())
            .map(|line| serde_json::from_slice(line).expect("json"))
            .collect()
    }

    #[test]
    fn a_new_host_gets_typed_errors() {
        let hello = json!({"id": 1, "method": "hello", "params": HelloParams::host()});
        let answers = exchange(&[
            hello,
            plan(2, 1),
            plan(3, 2),
            plan(4, 3),
            json!({"id": 5, "method": "fly"}),
        ]);
        assert_eq!(
            answers[0]["result"]["version"],
            crate::protocol::PROTOCOL_VERSION
        );
        assert_eq!(answers[0]["result"]["kind"], "planner");
        assert_eq!(answers[1]["result"]["text"], "[End]");
        assert_eq!(
            answers[2],
            json!({"id": 3, "error": {"Exhausted": "no more"}})
        );
        assert_eq!(
            answers[3]["error"]["Internal"],
            "plan: the plugin panicked: round three"
        );
        assert_eq!(
            answers[4]["error"]["InvalidRequest"],
            "unknown method `fly`"
        );
        assert_eq!(answers[5]["id"], Value::Null, "garbage is answered");
        assert!(answers[5]["error"]["InvalidRequest"].is_string());
    }

    #[test]
    fn an_old_host_gets_the_old_forms() {
        let hello = json!({"id": 1, "method": "hello",
                           "params": {"protocol": "homie-plugin", "version": "0.1.0", "features": []}});
        let answers = exchange(&[hello, plan(2, 2)]);
        assert_eq!(answers[0]["result"]["version"], "0.1.0");
        assert_eq!(answers[1], json!({"id": 2, "error": "exhausted: no more"}));
    }

    #[test]
    fn an_oversized_message_ends_the_session_with_an_error() {
        let mut input = (u32::MAX).to_le_bytes().to_vec();
        input.extend_from_slice(b"{}");
        let mut output = Vec::new();
        let error = serve(
            PlannerCalls(Ender),
            Framing::Length,
            &input[..],
            &mut output,
        )
        .expect_err("refused");
        assert!(error.to_string().contains("exceeds the limit"), "{error}");
        assert!(output.is_empty());
    }
}
