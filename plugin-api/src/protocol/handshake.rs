//! The handshake: what a host says to a plugin it starts, what the plugin answers, and the checks
//! on that answer. Every transport ends its start-up in [`Hello::accept`], so the protocol, the
//! kind and the plugin API version are checked the same way, once, whatever carries the bytes.

use super::method::PluginKind;
use super::version::{
    ApiMismatch, OLDEST_PROTOCOL_VERSION, PROTOCOL, PROTOCOL_VERSION, accept_api,
    protocol_compatible,
};
use crate::ApiVersion;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The host's `hello` (the params of the process protocol's first request).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct HelloParams {
    /// [`PROTOCOL`].
    pub protocol: String,
    /// The host's protocol version ([`PROTOCOL_VERSION`]).
    pub version: String,
    /// Optional features the host offers (none yet).
    #[serde(default)]
    pub features: Vec<String>,
}

impl HelloParams {
    /// What this host sends.
    pub fn host() -> HelloParams {
        HelloParams {
            protocol: PROTOCOL.to_string(),
            version: PROTOCOL_VERSION.to_string(),
            features: Vec::new(),
        }
    }
}

/// A plugin's answer to `hello`: the process protocol's `hello` result, and what the other
/// transports make of their own start-up (a library's table, a component's exported world).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hello {
    /// Protocol name; must be [`PROTOCOL`].
    pub protocol: String,
    /// The protocol version the plugin speaks (semver).
    pub version: String,
    /// Optional features.
    #[serde(default)]
    pub features: Vec<String>,
    /// Planner or skill.
    pub kind: PluginKind,
    /// Its `PlannerInfo` or `SkillInfo` as JSON.
    pub info: Value,
    /// The plugin API version the transport declares beside the info (a native library's table
    /// does); not part of the process protocol, where the info says it.
    #[serde(skip)]
    pub declared_api: Option<ApiVersion>,
}

impl Hello {
    /// The hello of a plugin reached without the process protocol: this side's protocol
    /// version, a kind and info.
    pub fn local(kind: PluginKind, info: Value, declared_api: Option<ApiVersion>) -> Hello {
        Hello {
            protocol: PROTOCOL.to_string(),
            version: PROTOCOL_VERSION.to_string(),
            features: Vec::new(),
            kind,
            info,
            declared_api,
        }
    }

    /// What a plugin of `kind` with `info` answers a host that sent `host` (the negotiated
    /// version: see [`answer_version`](super::answer_version)).
    pub fn answer(host: Option<&HelloParams>, kind: PluginKind, info: Value) -> Hello {
        Hello {
            version: super::version::answer_version(host.map(|h| h.version.as_str())).to_string(),
            ..Hello::local(kind, info, None)
        }
    }

    /// The plugin API version the plugin was built against: what the transport declares, or
    /// else what its info says.
    fn api_versions(&self) -> Result<Vec<ApiVersion>, HandshakeError> {
        let info = self
            .info
            .get("api_version")
            .ok_or_else(|| HandshakeError::Info("its info has no `api_version`".to_string()))?;
        let info: ApiVersion = serde_json::from_value(info.clone()).map_err(|e| {
            HandshakeError::Info(format!("malformed `api_version` in its info: {e}"))
        })?;
        Ok(self.declared_api.into_iter().chain([info]).collect())
    }

    /// Checks the answer: the protocol's name and version, the kind (when one is `expected`)
    /// and the plugin API version (every one declared). Returns the plugin's kind.
    pub fn accept(&self, expected: Option<PluginKind>) -> Result<PluginKind, HandshakeError> {
        if self.protocol != PROTOCOL {
            return Err(HandshakeError::Protocol(self.protocol.clone()));
        }
        if !protocol_compatible(&self.version) {
            return Err(HandshakeError::Version(self.version.clone()));
        }
        if let Some(expected) = expected.filter(|&k| k != self.kind) {
            return Err(HandshakeError::Kind {
                found: self.kind,
                expected,
            });
        }
        for api in self.api_versions()? {
            accept_api(api)?;
        }
        Ok(self.kind)
    }
}

/// Why a plugin's hello was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum HandshakeError {
    /// Another protocol.
    #[error("speaks protocol `{0}`, not `{PROTOCOL}`")]
    Protocol(String),
    /// A protocol version this host does not speak.
    #[error(
        "speaks {PROTOCOL} {0}, incompatible with {PROTOCOL_VERSION} (this host speaks \
         {OLDEST_PROTOCOL_VERSION} up to {PROTOCOL_VERSION})"
    )]
    Version(String),
    /// The other kind of plugin.
    #[error("is a {found}, expected a {expected}")]
    Kind {
        /// What it is.
        found: PluginKind,
        /// What was asked for.
        expected: PluginKind,
    },
    /// A plugin API version this host does not speak.
    #[error(transparent)]
    Api(#[from] ApiMismatch),
    /// The info is unusable.
    #[error("{0}")]
    Info(String),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::API_VERSION;
    use serde_json::json;

    fn hello(version: &str, kind: PluginKind, api: Value) -> Hello {
        Hello {
            version: version.to_string(),
            ..Hello::local(kind, json!({"name": "p", "api_version": api}), None)
        }
    }

    fn api() -> Value {
        serde_json::to_value(API_VERSION).expect("json")
    }

    #[test]
    fn a_good_hello_is_accepted_with_its_kind() {
        let planner = hello("0.1.0", PluginKind::Planner, api());
        assert_eq!(planner.accept(None), Ok(PluginKind::Planner));
        assert_eq!(
            planner.accept(Some(PluginKind::Planner)),
            Ok(PluginKind::Planner)
        );
        let text = r#"{"protocol":"homie-plugin","version":"0.2.0","kind":"skill",
                       "info":{"api_version":{"major":0,"minor":1}}}"#;
        let parsed: Hello = serde_json::from_str(text).expect("features default to none");
        assert_eq!(
            parsed.accept(Some(PluginKind::Skill)),
            Ok(PluginKind::Skill)
        );
    }

    #[test]
    fn each_check_refuses_with_its_reason() {
        let mut other = hello("0.2.0", PluginKind::Skill, api());
        other.protocol = "nushell".into();
        assert_eq!(
            other.accept(None),
            Err(HandshakeError::Protocol("nushell".into()))
        );
        let old = hello("9.0.0", PluginKind::Skill, api());
        assert!(
            old.accept(None)
                .expect_err("version")
                .to_string()
                .contains("incompatible")
        );
        let skill = hello("0.2.0", PluginKind::Skill, api());
        assert_eq!(
            skill
                .accept(Some(PluginKind::Planner))
                .expect_err("kind")
                .to_string(),
            "is a skill, expected a planner"
        );
        let future = hello("0.2.0", PluginKind::Skill, json!({"major": 99, "minor": 0}));
        assert!(
            future
                .accept(None)
                .expect_err("api")
                .to_string()
                .contains("plugin API 99.0")
        );
        let garbled = hello("0.2.0", PluginKind::Skill, json!("0.3"));
        assert!(matches!(garbled.accept(None), Err(HandshakeError::Info(_))));
        let mut bare = skill.clone();
        bare.info = json!({});
        assert!(matches!(bare.accept(None), Err(HandshakeError::Info(_))));
    }

    #[test]
    fn a_declared_api_version_is_checked_beside_the_info() {
        let mut declared = hello("0.2.0", PluginKind::Skill, api());
        declared.declared_api = Some(ApiVersion {
            major: 99,
            minor: 0,
        });
        let error = declared
            .accept(None)
            .expect_err("the table's version counts");
        assert!(error.to_string().contains("99.0"), "{error}");
    }

    #[test]
    fn a_plugin_answers_an_old_host_in_the_old_version() {
        let old_host = HelloParams {
            version: "0.1.0".into(),
            ..HelloParams::host()
        };
        let answer = Hello::answer(Some(&old_host), PluginKind::Skill, json!({}));
        assert_eq!(answer.version, OLDEST_PROTOCOL_VERSION);
        let answer = Hello::answer(Some(&HelloParams::host()), PluginKind::Skill, json!({}));
        assert_eq!(answer.version, PROTOCOL_VERSION);
    }
}
