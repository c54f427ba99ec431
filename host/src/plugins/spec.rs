//! A plugin from outside the host, as a configuration (or a `plugin.toml` manifest) describes
//! it: its transport and limits. [`PluginSpec::open`] loads it over that transport, whatever it
//! is, so every caller (experiments, `homie plugins list`, `homie conformance`) loads plugins
//! the same way.

use super::manifest::Manifest;
use super::native::{NativeChannel, NativeConfig, NativeLibrary};
use super::process::{Framing, ProcessChannel, ProcessConfig};
use super::{PluginError, file_sha256};
use homie_plugin_api::protocol::PluginKind;
use homie_plugin_api::remote::{Channel, Open, Remote};
use homie_plugin_api::{Action, ApiVersion, Planner, Skill};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Duration;

/// What a plugin is: a planner or a skill.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// A high-level planner.
    Planner,
    /// A low-level skill.
    Skill,
}

impl Role {
    /// `planner` or `skill`.
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Planner => "planner",
            Role::Skill => "skill",
        }
    }

    /// Default per-call deadline of a plugin in this role: planners may be slow language
    /// models, skills are stepped at the control rate.
    pub fn default_timeout(self) -> Duration {
        match self {
            Role::Planner => Duration::from_secs(30),
            Role::Skill => Duration::from_secs(2),
        }
    }
}

impl From<Role> for PluginKind {
    fn from(role: Role) -> PluginKind {
        match role {
            Role::Planner => PluginKind::Planner,
            Role::Skill => PluginKind::Skill,
        }
    }
}

impl From<PluginKind> for Role {
    fn from(kind: PluginKind) -> Role {
        match kind {
            PluginKind::Planner => Role::Planner,
            PluginKind::Skill => Role::Skill,
        }
    }
}

/// How the host reaches a plugin.
#[derive(Debug, Clone, PartialEq)]
pub enum Transport {
    /// A child process speaking the `homie-plugin` protocol on stdin/stdout.
    Process {
        /// Program to run.
        command: PathBuf,
        /// Its arguments.
        args: Vec<String>,
        /// Working directory (the configuration's or manifest's directory).
        directory: PathBuf,
        /// Message framing.
        framing: Framing,
        /// Deadline of the start-up handshake.
        startup_timeout: Duration,
    },
    /// A dynamic library loaded in-process through the C ABI.
    Native {
        /// The library.
        path: PathBuf,
        /// The sha256 it must have (lower-case hex), when pinned.
        sha256: Option<String>,
    },
    /// A WebAssembly component run in wasmtime.
    Wasm {
        /// The component file.
        path: PathBuf,
        /// The sha256 it must have (lower-case hex), when pinned.
        sha256: Option<String>,
        /// Fuel per call, when not the default.
        fuel: Option<u64>,
        /// Memory cap, bytes, when not the default.
        memory_bytes: Option<usize>,
    },
}

impl Transport {
    /// `process`, `native` or `wasm`.
    pub fn kind(&self) -> &'static str {
        match self {
            Transport::Process { .. } => "process",
            Transport::Native { .. } => "native",
            Transport::Wasm { .. } => "wasm",
        }
    }
}

/// One plugin from outside the host.
#[derive(Debug, Clone, PartialEq)]
pub struct PluginSpec {
    /// The configuration entry's name (used in messages and logs).
    pub name: String,
    /// How to reach it.
    pub transport: Transport,
    /// Per-call deadline; `None` for the role's default ([`Role::default_timeout`]; 1 s per
    /// call for WebAssembly).
    pub timeout: Option<Duration>,
    /// The plugin's own `plugin.toml`, when the entry points at one; what it declares is
    /// checked against what the plugin reports when it is loaded.
    pub manifest: Option<Manifest>,
}

/// A loaded plugin of either role.
pub enum Plugin {
    /// A planner.
    Planner(Box<dyn Planner>),
    /// A skill.
    Skill(Box<dyn Skill>),
}

impl std::fmt::Debug for Plugin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.describe() {
            Ok(description) => write!(f, "Plugin({description:?})"),
            Err(error) => write!(f, "Plugin(<{error}>)"),
        }
    }
}

/// What a loaded plugin says about itself.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Description {
    /// Planner or skill.
    pub role: Role,
    /// The name it reports.
    pub name: String,
    /// Its own version.
    pub version: String,
    /// The plugin API version it was built against.
    pub api_version: ApiVersion,
    /// The actions it implements (empty for planners).
    pub actions: Vec<Action>,
}

impl Description {
    /// The actions as `Go to, Pick`, or `plans` for a planner.
    pub fn actions_text(&self) -> String {
        match self.role {
            Role::Planner => "plans".to_string(),
            Role::Skill => self
                .actions
                .iter()
                .map(|a| a.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        }
    }
}

impl Plugin {
    /// Asks the plugin for its info (a panic becomes an error).
    pub fn describe(&self) -> Result<Description, String> {
        match self {
            Plugin::Planner(planner) => super::guarded(|| planner.info()).map(|info| Description {
                role: Role::Planner,
                name: info.name,
                version: info.version,
                api_version: info.api_version,
                actions: Vec::new(),
            }),
            Plugin::Skill(skill) => super::guarded(|| skill.info()).map(|info| Description {
                role: Role::Skill,
                name: info.name,
                version: info.version,
                api_version: info.api_version,
                actions: info.actions,
            }),
        }
    }
}

impl PluginSpec {
    /// The process configuration of a process plugin in `role`.
    fn process_config(&self, role: Role) -> Option<ProcessConfig> {
        match &self.transport {
            Transport::Process {
                command,
                args,
                directory,
                framing,
                startup_timeout,
            } => Some(ProcessConfig {
                name: self.name.clone(),
                command: command.clone(),
                args: args.clone(),
                directory: directory.clone(),
                framing: *framing,
                call_timeout: self.timeout.unwrap_or_else(|| role.default_timeout()),
                startup_timeout: *startup_timeout,
            }),
            _ => None,
        }
    }

    /// Loads the plugin, whichever role it has; with `role`, refuses the other one. Every
    /// transport ends in the same handshake ([`Remote`]): it checks the kind and the plugin API
    /// version. A process plugin's default deadline follows the role it says it has.
    pub fn open(&self, role: Option<Role>) -> Result<Plugin, PluginError> {
        let expected = role.map(PluginKind::from);
        let plugin = match &self.transport {
            Transport::Process { .. } => self.open_process(role)?,
            Transport::Native { path, sha256 } => {
                let config = NativeConfig {
                    name: self.name.clone(),
                    path: path.clone(),
                    sha256: sha256.clone(),
                };
                let channel = NativeChannel::new(NativeLibrary::open(&config)?);
                let remote = Remote::connect(channel, expected)
                    .map_err(|e| NativeChannel::refused(&config, e))?;
                plugin_of(remote)
            }
            Transport::Wasm { .. } => self.open_wasm(expected)?,
        };
        if let Some(manifest) = &self.manifest {
            let description = plugin.describe().map_err(|message| PluginError::Load {
                name: self.name.clone(),
                message,
            })?;
            manifest
                .check(&description)
                .map_err(|message| PluginError::Manifest {
                    name: self.name.clone(),
                    path: manifest.file.clone(),
                    message,
                })?;
        }
        Ok(plugin)
    }

    /// Starts a process plugin, runs the handshake and connects it.
    fn open_process(&self, role: Option<Role>) -> Result<Plugin, PluginError> {
        let load = |message: String| PluginError::Load {
            name: self.name.clone(),
            message,
        };
        let config = self
            .process_config(role.unwrap_or(Role::Planner))
            .ok_or_else(|| self.unreachable())?;
        let mut channel = ProcessChannel::new(config);
        let hello = channel.start().map_err(load)?;
        if self.timeout.is_none() {
            channel.set_call_timeout(Role::from(hello.kind).default_timeout());
        }
        Remote::accept(channel, hello, role.map(PluginKind::from))
            .map(plugin_of)
            .map_err(|e| load(e.to_string()))
    }

    /// Loads the plugin as a planner.
    pub fn open_planner(&self) -> Result<Box<dyn Planner>, PluginError> {
        match self.open(Some(Role::Planner))? {
            Plugin::Planner(planner) => Ok(planner),
            Plugin::Skill(_) => Err(self.unreachable()),
        }
    }

    /// Loads the plugin as a skill.
    pub fn open_skill(&self) -> Result<Box<dyn Skill>, PluginError> {
        match self.open(Some(Role::Skill))? {
            Plugin::Skill(skill) => Ok(skill),
            Plugin::Planner(_) => Err(self.unreachable()),
        }
    }

    fn unreachable(&self) -> PluginError {
        PluginError::Load {
            name: self.name.clone(),
            message: "internal: transport and role disagree".to_string(),
        }
    }

    #[cfg(feature = "wasm")]
    fn open_wasm(&self, expected: Option<PluginKind>) -> Result<Plugin, PluginError> {
        let Transport::Wasm {
            path,
            sha256,
            fuel,
            memory_bytes,
        } = &self.transport
        else {
            return Err(self.unreachable());
        };
        let error = |message: String| PluginError::Load {
            name: self.name.clone(),
            message,
        };
        if let Some(expected) = sha256 {
            let found = file_sha256(path)
                .map_err(|e| error(format!("cannot read {}: {e}", path.display())))?;
            if &found != expected {
                return Err(error(format!(
                    "sha256 mismatch for {}: expected {expected}, found {found}",
                    path.display()
                )));
            }
        }
        let mut config = homie_wasm::WasmConfig::new(self.name.clone(), path.clone());
        if let Some(timeout) = self.timeout {
            config.limits.call_deadline_ms = (timeout.as_millis() as u64).max(1);
        }
        if let Some(fuel) = fuel {
            config.limits.fuel_per_call = *fuel;
        }
        if let Some(bytes) = memory_bytes {
            config.limits.memory_bytes = *bytes;
        }
        homie_wasm::connect(&config, expected)
            .map(plugin_of)
            .map_err(|e| error(e.to_string()))
    }

    #[cfg(not(feature = "wasm"))]
    fn open_wasm(&self, _expected: Option<PluginKind>) -> Result<Plugin, PluginError> {
        Err(PluginError::Load {
            name: self.name.clone(),
            message: "this homie was built without WebAssembly support (cargo feature `wasm`)"
                .to_string(),
        })
    }

    /// What identifies the plugin's code, for the run directory's manifest: the file (native,
    /// wasm) or command and its file arguments (process), each with its sha256.
    pub fn fingerprint(&self) -> Fingerprint {
        let files: Vec<PathBuf> = match &self.transport {
            Transport::Native { path, .. } | Transport::Wasm { path, .. } => vec![path.clone()],
            Transport::Process {
                command,
                args,
                directory,
                ..
            } => std::iter::once(command.clone())
                .chain(args.iter().map(|a| directory.join(a)))
                .filter(|p| p.is_file())
                .collect(),
        };
        Fingerprint {
            name: self.name.clone(),
            transport: self.transport.kind().to_string(),
            command: match &self.transport {
                Transport::Process { command, args, .. } => {
                    std::iter::once(command.display().to_string())
                        .chain(args.iter().cloned())
                        .collect()
                }
                _ => Vec::new(),
            },
            manifest: self.manifest.as_ref().map(|m| m.file.display().to_string()),
            files: files
                .iter()
                .map(|path| FileHash {
                    path: path.display().to_string(),
                    sha256: file_sha256(path).ok(),
                })
                .collect(),
        }
    }
}

/// A connected plugin as the host holds it.
fn plugin_of<C: Channel + 'static>(remote: Remote<C>) -> Plugin {
    match remote {
        Remote::Planner(planner) => Plugin::Planner(Box::new(planner)),
        Remote::Skill(skill) => Plugin::Skill(Box::new(skill)),
    }
}

/// A plugin's code as recorded in a run's `manifest.json`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct Fingerprint {
    /// The configuration entry.
    pub name: String,
    /// `process`, `native` or `wasm`.
    pub transport: String,
    /// Command line (process plugins).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub command: Vec<String>,
    /// The manifest file, when the entry names one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub manifest: Option<String>,
    /// The plugin's files with their sha256 (`None` when unreadable).
    pub files: Vec<FileHash>,
}

/// A file and its sha256.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct FileHash {
    /// The path.
    pub path: String,
    /// Lower-case hex sha256.
    pub sha256: Option<String>,
}
