//! The channel to a component: a prepared skill or planner, instantiated on start and
//! re-instantiated (by the remote's restart policy) after a trap.

use crate::planner::PlannerRuntime;
use crate::skill::SkillRuntime;
use crate::{WasmConfig, WasmError, load_component};
use homie_plugin_api::protocol::{
    HandshakeError, Hello, MAX_RESPONSE_BYTES, Method, PluginKind, error_from_text,
};
use homie_plugin_api::remote::{Channel, ChannelError, ConnectError, Open};

/// The world a component exports.
enum Runtime {
    Skill(SkillRuntime),
    Planner(PlannerRuntime),
}

/// The channel to one component (see [the crate](crate) for its sandbox).
pub struct WasmChannel {
    name: String,
    label: String,
    runtime: Runtime,
    from_cache: bool,
    /// The epoch deadline of one call.
    deadline: std::time::Duration,
}

impl std::fmt::Debug for WasmChannel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WasmChannel")
            .field("name", &self.name)
            .field("kind", &self.kind())
            .field("instantiated", &self.is_instantiated())
            .field("loaded_from_cache", &self.from_cache)
            .finish_non_exhaustive()
    }
}

impl WasmChannel {
    /// Loads the component of `config` (compiling it or reading it from the cache) and prepares
    /// it as a `kind`, or, with `None`, as whichever kind it is.
    pub fn load(config: &WasmConfig, kind: Option<PluginKind>) -> Result<WasmChannel, WasmError> {
        let loaded = load_component(config)?;
        let runtime = match kind {
            Some(PluginKind::Skill) => Runtime::Skill(SkillRuntime::prepare(config, &loaded)?),
            Some(PluginKind::Planner) => {
                Runtime::Planner(PlannerRuntime::prepare(config, &loaded)?)
            }
            None => match SkillRuntime::prepare(config, &loaded) {
                Ok(skill) => Runtime::Skill(skill),
                Err(WasmError::NotAPlugin {
                    reason: as_skill, ..
                }) => match PlannerRuntime::prepare(config, &loaded) {
                    Ok(planner) => Runtime::Planner(planner),
                    Err(WasmError::NotAPlugin {
                        reason: as_planner, ..
                    }) => {
                        return Err(WasmError::NotAPlugin {
                            name: config.name.clone(),
                            path: config.path.clone(),
                            expected: "skill or planner",
                            reason: format!("as a skill: {as_skill}; as a planner: {as_planner}"),
                        });
                    }
                    Err(e) => return Err(e),
                },
                Err(e) => return Err(e),
            },
        };
        Ok(WasmChannel {
            name: config.name.clone(),
            label: format!("wasm plugin `{}`", config.name),
            runtime,
            from_cache: loaded.from_cache,
            deadline: std::time::Duration::from_millis(config.limits.call_deadline_ms),
        })
    }

    /// The world the component exports.
    pub fn kind(&self) -> PluginKind {
        match self.runtime {
            Runtime::Skill(_) => PluginKind::Skill,
            Runtime::Planner(_) => PluginKind::Planner,
        }
    }

    /// Whether the compiled component came from the on-disk cache.
    pub fn loaded_from_cache(&self) -> bool {
        self.from_cache
    }

    /// Whether an instance is alive now (false after a trap, until the next call).
    pub fn is_instantiated(&self) -> bool {
        match &self.runtime {
            Runtime::Skill(skill) => skill.is_live(),
            Runtime::Planner(planner) => planner.is_live(),
        }
    }
}

impl Channel for WasmChannel {
    fn start(&mut self) -> Result<Hello, String> {
        let info = match &mut self.runtime {
            Runtime::Skill(skill) => skill.start()?,
            Runtime::Planner(planner) => planner.start()?,
        };
        let info = within_limit(info).map_err(|reason| format!("info: {reason}"))?;
        let info = serde_json::from_str(&info)
            .map_err(|e| format!("info: malformed {} info JSON: {e}", self.kind()))?;
        Ok(Hello::local(self.kind(), info, None))
    }

    fn call(&mut self, method: Method, request: &[u8]) -> Result<Vec<u8>, ChannelError> {
        let label = &self.label;
        let request = std::str::from_utf8(request)
            .map_err(|e| ChannelError::Failed(format!("{label}: {method}: not UTF-8: {e}")))?;
        let answer = match &mut self.runtime {
            Runtime::Skill(skill) => skill.call(method, request),
            Runtime::Planner(planner) => planner.call(method, request),
        };
        let too_long = |reason| ChannelError::Failed(format!("{label}: {method}: {reason}"));
        match answer {
            Ok(Ok(result)) => Ok(within_limit(result).map_err(too_long)?.into_bytes()),
            Ok(Err(message)) => Err(
                match error_from_text(&within_limit(message).map_err(too_long)?) {
                    Ok(error) => ChannelError::Plugin(error),
                    Err(text) => ChannelError::Failed(format!("{label}: {method}: {text}")),
                },
            ),
            Err(trap) => Err(ChannelError::Fault(format!("{label}: {method}: {trap}"))),
        }
    }

    fn label(&self) -> &str {
        &self.label
    }

    fn deadline(&self) -> Option<std::time::Duration> {
        Some(self.deadline)
    }

    fn report(&self, message: &str) {
        tracing::warn!(plugin = %self.name, "{message}");
    }
}

/// `answer`, unless it is longer than [`MAX_RESPONSE_BYTES`]: the guest's memory cap bounds
/// what the host lifted, this bounds what it parses and keeps (the same limit as a process
/// plugin's).
fn within_limit(answer: String) -> Result<String, String> {
    if answer.len() > MAX_RESPONSE_BYTES {
        return Err(format!(
            "the answer of {} bytes exceeds the limit of {MAX_RESPONSE_BYTES} bytes",
            answer.len()
        ));
    }
    Ok(answer)
}

impl Open for WasmChannel {
    type Config = WasmConfig;
    type Error = WasmError;

    fn open(config: &WasmConfig, kind: PluginKind) -> Result<WasmChannel, WasmError> {
        WasmChannel::load(config, Some(kind))
    }

    fn refused(config: &WasmConfig, error: ConnectError) -> WasmError {
        match error {
            ConnectError::Refused(HandshakeError::Api(mismatch)) => WasmError::ApiMismatch {
                name: config.name.clone(),
                plugin: mismatch.found,
                host: mismatch.host,
            },
            other => WasmError::Instantiate {
                name: config.name.clone(),
                reason: other.to_string(),
            },
        }
    }
}
