//! The plugin side of every transport: one call of a [`Method`] on a [`Planner`] or [`Skill`],
//! JSON bytes in, JSON bytes out. The C ABI's exported table, the process protocol's serving
//! loop and a WebAssembly guest all answer through here, so a plugin means the same on each.

use super::method::{Method, PluginKind};
use crate::{Planner, PluginError, Skill};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// Why a call got no result.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DispatchError {
    /// The plugin's own error.
    #[error(transparent)]
    Plugin(PluginError),
    /// The request bytes are not the method's message.
    #[error("cannot decode the request: {0}")]
    BadRequest(String),
    /// This kind of plugin has no such method.
    #[error("a {kind} has no method {method}")]
    UnknownMethod {
        /// The plugin's kind.
        kind: PluginKind,
        /// What was asked (a name or a number).
        method: String,
    },
    /// The result could not be encoded.
    #[error("cannot encode the result: {0}")]
    Encode(String),
}

impl DispatchError {
    /// As a [`PluginError`], for wires that carry nothing else: a bad or unknown request is the
    /// plugin refusing it, an encoding failure its own failure.
    pub fn into_plugin_error(self) -> PluginError {
        match self {
            DispatchError::Plugin(error) => error,
            DispatchError::BadRequest(_) | DispatchError::UnknownMethod { .. } => {
                PluginError::InvalidRequest(self.to_string())
            }
            DispatchError::Encode(_) => PluginError::Internal(self.to_string()),
        }
    }
}

/// A planner or a skill that answers calls.
pub trait Dispatch {
    /// What it is.
    const KIND: PluginKind;

    /// Runs `method` on the request's JSON bytes (no bytes: `null`), returning the result's.
    fn dispatch(&mut self, method: Method, request: &[u8]) -> Result<Vec<u8>, DispatchError>;
}

/// The message of a panic's payload (a plugin's panic, contained by the transport).
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic payload".to_string())
}

fn decode<T: DeserializeOwned>(request: &[u8]) -> Result<T, DispatchError> {
    let request: &[u8] = if request.is_empty() { b"null" } else { request };
    serde_json::from_slice(request).map_err(|e| DispatchError::BadRequest(e.to_string()))
}

fn encode<T: Serialize>(value: &T) -> Result<Vec<u8>, DispatchError> {
    serde_json::to_vec(value).map_err(|e| DispatchError::Encode(e.to_string()))
}

fn unknown(kind: PluginKind, method: Method) -> DispatchError {
    DispatchError::UnknownMethod {
        kind,
        method: method.wire_name().to_string(),
    }
}

/// A skill answering calls.
#[derive(Debug, Default)]
pub struct SkillCalls<S>(pub S);

/// A planner answering calls.
#[derive(Debug, Default)]
pub struct PlannerCalls<P>(pub P);

impl<S: Skill> Dispatch for SkillCalls<S> {
    const KIND: PluginKind = PluginKind::Skill;

    fn dispatch(&mut self, method: Method, request: &[u8]) -> Result<Vec<u8>, DispatchError> {
        let skill = &mut self.0;
        match method {
            Method::Info => encode(&skill.info()),
            Method::Begin => {
                skill
                    .begin(&decode(request)?)
                    .map_err(DispatchError::Plugin)?;
                encode(&())
            }
            Method::Step => {
                let command = skill
                    .step(&decode(request)?)
                    .map_err(DispatchError::Plugin)?;
                encode(&command)
            }
            Method::End => {
                skill.end();
                encode(&())
            }
            Method::BeginTrial | Method::Plan => Err(unknown(Self::KIND, method)),
        }
    }
}

impl<P: Planner> Dispatch for PlannerCalls<P> {
    const KIND: PluginKind = PluginKind::Planner;

    fn dispatch(&mut self, method: Method, request: &[u8]) -> Result<Vec<u8>, DispatchError> {
        let planner = &mut self.0;
        match method {
            Method::Info => encode(&planner.info()),
            Method::BeginTrial => {
                planner
                    .begin_trial(&decode(request)?)
                    .map_err(DispatchError::Plugin)?;
                encode(&())
            }
            Method::Plan => {
                let response = planner
                    .plan(&decode(request)?)
                    .map_err(DispatchError::Plugin)?;
                encode(&response)
            }
            Method::Begin | Method::Step | Method::End => Err(unknown(Self::KIND, method)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        API_VERSION, Action, PlanRequest, PlanResponse, PlannerInfo, SkillCommand, SkillInfo,
        SkillObservation, SkillRequest, TrialStart,
    };

    struct Stubborn;

    impl Skill for Stubborn {
        fn info(&self) -> SkillInfo {
            SkillInfo {
                name: "stubborn".into(),
                version: "1".into(),
                api_version: API_VERSION,
                actions: vec![Action::Pick],
                perception: false,
                camera: None,
                profiles: Vec::new(),
            }
        }
        fn begin(&mut self, _: &SkillRequest) -> Result<(), PluginError> {
            Ok(())
        }
        fn step(&mut self, _: &SkillObservation) -> Result<SkillCommand, PluginError> {
            Ok(SkillCommand::idle())
        }
    }

    struct Echo;

    impl Planner for Echo {
        fn info(&self) -> PlannerInfo {
            PlannerInfo {
                name: "echo".into(),
                version: "1".into(),
                api_version: API_VERSION,
                privileged: false,
                goal_informed: false,
            }
        }
        fn begin_trial(&mut self, start: &TrialStart) -> Result<(), PluginError> {
            match start.seed {
                13 => Err(PluginError::Exhausted("seed 13".into())),
                _ => Ok(()),
            }
        }
        fn plan(&mut self, request: &PlanRequest) -> Result<PlanResponse, PluginError> {
            Ok(PlanResponse::text(request.task.clone()))
        }
    }

    #[test]
    fn skills_answer_their_methods_only() {
        let mut skill = SkillCalls(Stubborn);
        let info: SkillInfo =
            serde_json::from_slice(&skill.dispatch(Method::Info, b"").expect("info"))
                .expect("json");
        assert_eq!(info.name, "stubborn");
        assert_eq!(skill.dispatch(Method::End, b"").expect("end"), b"null");
        assert!(matches!(
            skill.dispatch(Method::Step, b"{"),
            Err(DispatchError::BadRequest(_))
        ));
        assert_eq!(
            skill
                .dispatch(Method::Plan, b"")
                .expect_err("a planner's")
                .to_string(),
            "a skill has no method plan"
        );
    }

    #[test]
    fn plugin_errors_pass_through_and_others_become_plugin_errors() {
        let start = br#"{"task_id": "t", "instruction": "i", "trial": 0, "seed": 13,
                         "models": [], "keypaths": []}"#;
        assert_eq!(
            PlannerCalls(Echo).dispatch(Method::BeginTrial, start),
            Err(DispatchError::Plugin(PluginError::Exhausted(
                "seed 13".into()
            )))
        );
        assert!(matches!(
            DispatchError::BadRequest("x".into()).into_plugin_error(),
            PluginError::InvalidRequest(_)
        ));
        assert!(matches!(
            DispatchError::Encode("x".into()).into_plugin_error(),
            PluginError::Internal(_)
        ));
    }

    #[test]
    fn planners_answer_their_methods_only() {
        let mut planner = PlannerCalls(Echo);
        let request = serde_json::json!({
            "round": 1, "reask": 0, "task": "tidy", "inventory": [], "history": [],
            "feedback": null, "observation": {"room": null, "views": [], "inventory": []},
            "models": [], "prompt": {"system": "s", "user": "u"}
        });
        let bytes = planner
            .dispatch(Method::Plan, &serde_json::to_vec(&request).expect("json"))
            .expect("plan");
        let response: PlanResponse = serde_json::from_slice(&bytes).expect("json");
        assert_eq!(response.text, "tidy");
        assert!(matches!(
            planner.dispatch(Method::Step, b""),
            Err(DispatchError::UnknownMethod { .. })
        ));
    }
}
