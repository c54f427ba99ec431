//! The process transport: a plugin is a child process speaking the `homie-plugin` protocol
//! (JSON requests and responses over stdin/stdout, `docs/plugins.md`).
//!
//! Every call has a deadline. A crash, a hang past the deadline or an unreadable answer fails
//! the call with its reason and kills the child; the next trial (planner) or attempt (skill)
//! starts a fresh one. The child's stderr goes to the log.

use homie_plugin_api::{
    API_VERSION, PlanRequest, PlanResponse, Planner, PlannerInfo, PluginError, Skill, SkillCommand,
    SkillInfo, SkillObservation, SkillRequest, TrialStart,
};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::io::{BufRead, BufReader, Read, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::time::Duration;

/// Name of the protocol.
pub const PROTOCOL: &str = "homie-plugin";
/// Version of the protocol this host speaks.
pub const PROTOCOL_VERSION: &str = "0.1.0";
/// Largest message accepted from a plugin, bytes.
const MAX_MESSAGE: u64 = 64 << 20;

/// How messages are delimited on the pipes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Framing {
    /// One JSON document per line.
    #[default]
    Lines,
    /// A 4-byte little-endian length, then that many bytes of JSON.
    Length,
}

impl Framing {
    fn as_str(self) -> &'static str {
        match self {
            Framing::Lines => "lines",
            Framing::Length => "length",
        }
    }
}

/// How to start a process plugin.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcessConfig {
    /// Name of the plugin (its configuration entry), for messages and logs.
    pub name: String,
    /// Program to run.
    pub command: PathBuf,
    /// Its arguments.
    pub args: Vec<String>,
    /// Working directory.
    pub directory: PathBuf,
    /// Message framing.
    pub framing: Framing,
    /// Deadline of each call.
    pub call_timeout: Duration,
    /// Deadline of the start-up handshake.
    pub startup_timeout: Duration,
}

/// What a plugin says in its `hello`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hello {
    /// Protocol name; must be [`PROTOCOL`].
    pub protocol: String,
    /// Protocol version (semver).
    pub version: String,
    /// Optional features.
    #[serde(default)]
    pub features: Vec<String>,
    /// `planner` or `skill`.
    pub kind: String,
    /// Its `PlannerInfo` or `SkillInfo`.
    pub info: Value,
}

/// Whether two semver versions are compatible: same major; for 0.x, same minor.
pub fn semver_compatible(host: &str, plugin: &str) -> bool {
    let parse = |v: &str| -> Option<(u64, u64)> {
        let mut parts = v.trim().split('.');
        Some((parts.next()?.parse().ok()?, parts.next()?.parse().ok()?))
    };
    match (parse(host), parse(plugin)) {
        (Some((0, a)), Some((0, b))) => a == b,
        (Some((a, _)), Some((b, _))) => a == b,
        _ => false,
    }
}

struct Running {
    child: Child,
    /// Framed requests for the writer thread (writing never blocks the host, even when the
    /// child stops reading).
    requests: Sender<Vec<u8>>,
    responses: Receiver<Result<Vec<u8>, String>>,
}

impl Drop for Running {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A connection to a plugin process, restarted on demand.
pub struct Connection {
    config: ProcessConfig,
    running: Option<Running>,
    next_id: u64,
}

fn read_message(reader: &mut impl BufRead, framing: Framing) -> Result<Option<Vec<u8>>, String> {
    match framing {
        Framing::Lines => {
            let mut line = Vec::new();
            let read = reader
                .take(MAX_MESSAGE)
                .read_until(b'\n', &mut line)
                .map_err(|e| format!("cannot read from the plugin: {e}"))?;
            if read == 0 {
                return Ok(None);
            }
            if line.last() != Some(&b'\n') && read as u64 >= MAX_MESSAGE {
                return Err(format!("message longer than {MAX_MESSAGE} bytes"));
            }
            Ok(Some(line))
        }
        Framing::Length => {
            let mut prefix = [0u8; 4];
            match reader.read_exact(&mut prefix) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(None),
                Err(e) => return Err(format!("cannot read from the plugin: {e}")),
            }
            let length = u64::from(u32::from_le_bytes(prefix));
            if length > MAX_MESSAGE {
                return Err(format!("message of {length} bytes exceeds {MAX_MESSAGE}"));
            }
            let mut body = vec![0u8; length as usize];
            reader
                .read_exact(&mut body)
                .map_err(|e| format!("truncated message: {e}"))?;
            Ok(Some(body))
        }
    }
}

impl Connection {
    /// A connection that starts its process on the first call.
    pub fn new(config: ProcessConfig) -> Connection {
        Connection {
            config,
            running: None,
            next_id: 0,
        }
    }

    /// The plugin's configuration.
    pub fn config(&self) -> &ProcessConfig {
        &self.config
    }

    /// Whether a child is running.
    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    fn spawn(&self) -> Result<Running, String> {
        let config = &self.config;
        let mut child = Command::new(&config.command)
            .args(&config.args)
            .current_dir(&config.directory)
            .env("HOMIE_FRAMING", config.framing.as_str())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| format!("cannot start `{}`: {e}", config.command.display()))?;
        let stdin: ChildStdin = child.stdin.take().ok_or("no stdin pipe")?;
        let stdout = child.stdout.take().ok_or("no stdout pipe")?;
        let stderr = child.stderr.take().ok_or("no stderr pipe")?;
        let (requests, pending) = channel::<Vec<u8>>();
        std::thread::spawn(move || {
            let mut stdin = stdin;
            for message in pending {
                if stdin
                    .write_all(&message)
                    .and_then(|()| stdin.flush())
                    .is_err()
                {
                    return;
                }
            }
        });
        let (sender, responses) = channel();
        let framing = config.framing;
        std::thread::spawn(move || {
            let mut reader = BufReader::new(stdout);
            loop {
                match read_message(&mut reader, framing) {
                    Ok(Some(message)) => {
                        if sender.send(Ok(message)).is_err() {
                            return;
                        }
                    }
                    Ok(None) => {
                        let _ =
                            sender.send(Err("the plugin closed its output (exited)".to_string()));
                        return;
                    }
                    Err(e) => {
                        let _ = sender.send(Err(e));
                        return;
                    }
                }
            }
        });
        let name = config.name.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines() {
                match line {
                    Ok(line) => tracing::info!(plugin = %name, "{line}"),
                    Err(_) => return,
                }
            }
        });
        Ok(Running {
            child,
            requests,
            responses,
        })
    }

    /// Kills the child (if any); the next call starts a fresh one.
    pub fn stop(&mut self) {
        self.running = None;
    }

    /// Sends one request and waits for its response, starting the process when needed. Any
    /// transport failure kills the child and is returned as the reason.
    pub fn call(
        &mut self,
        method: &str,
        params: Value,
        timeout: Duration,
    ) -> Result<Value, PluginError> {
        if self.running.is_none() {
            self.running = Some(self.spawn().map_err(PluginError::Internal)?);
        }
        self.next_id += 1;
        let id = self.next_id;
        let result = self.exchange(id, method, &params, timeout);
        match result {
            Ok(Ok(value)) => Ok(value),
            Ok(Err(plugin_error)) => Err(PluginError::Internal(plugin_error)),
            Err(transport) => {
                let status = self
                    .running
                    .as_mut()
                    .and_then(|r| r.child.try_wait().ok().flatten())
                    .map(|s| format!(" ({s})"))
                    .unwrap_or_default();
                self.stop();
                Err(PluginError::Internal(format!(
                    "plugin `{}`: {method}: {transport}{status}",
                    self.config.name
                )))
            }
        }
    }

    /// The transport-level exchange; the inner result is the plugin's own answer or error.
    fn exchange(
        &mut self,
        id: u64,
        method: &str,
        params: &Value,
        timeout: Duration,
    ) -> Result<Result<Value, String>, String> {
        let running = self.running.as_mut().ok_or("not running")?;
        let request = serde_json::to_vec(&json!({"id": id, "method": method, "params": params}))
            .map_err(|e| format!("cannot encode the request: {e}"))?;
        let framed = match self.config.framing {
            Framing::Lines => [request.as_slice(), b"\n"].concat(),
            Framing::Length => [
                &(request.len() as u32).to_le_bytes()[..],
                request.as_slice(),
            ]
            .concat(),
        };
        running
            .requests
            .send(framed)
            .map_err(|_| "cannot write to the plugin (its input is closed)".to_string())?;
        let message = match running.responses.recv_timeout(timeout) {
            Ok(message) => message?,
            Err(RecvTimeoutError::Timeout) => {
                return Err(format!("no answer within {:.1} s", timeout.as_secs_f64()));
            }
            Err(RecvTimeoutError::Disconnected) => {
                return Err("the plugin's output closed".to_string());
            }
        };
        let value: Value = serde_json::from_slice(&message).map_err(|e| {
            let text = String::from_utf8_lossy(&message);
            let shown: String = text.chars().take(120).collect();
            format!("invalid answer ({e}): {shown:?}")
        })?;
        if value.get("id").and_then(Value::as_u64) != Some(id) {
            return Err(format!(
                "answer has id {:?}, expected {id}",
                value.get("id")
            ));
        }
        if let Some(error) = value.get("error") {
            let text = error
                .as_str()
                .map_or_else(|| error.to_string(), str::to_string);
            return Ok(Err(text));
        }
        value
            .get("result")
            .cloned()
            .map(Ok)
            .ok_or_else(|| "answer has neither result nor error".to_string())
    }

    /// Runs the `hello` handshake and checks protocol, version and kind.
    pub fn handshake(&mut self, kind: &str) -> Result<Hello, PluginError> {
        let params = json!({"protocol": PROTOCOL, "version": PROTOCOL_VERSION, "features": []});
        let value = self.call("hello", params, self.config.startup_timeout)?;
        let hello: Hello = decode(&self.config.name, "hello", value)?;
        let problem = if hello.protocol != PROTOCOL {
            Some(format!(
                "speaks protocol `{}`, not `{PROTOCOL}`",
                hello.protocol
            ))
        } else if !semver_compatible(PROTOCOL_VERSION, &hello.version) {
            Some(format!(
                "speaks {PROTOCOL} {}, incompatible with {PROTOCOL_VERSION}",
                hello.version
            ))
        } else if hello.kind != kind {
            Some(format!("is a {}, expected a {kind}", hello.kind))
        } else {
            None
        };
        match problem {
            Some(problem) => {
                self.stop();
                Err(PluginError::InvalidRequest(format!(
                    "plugin `{}` {problem}",
                    self.config.name
                )))
            }
            None => Ok(hello),
        }
    }
}

impl Connection {
    /// Runs the handshake whatever the plugin's kind and stops the process: which kind
    /// (`planner` or `skill`) the plugin says it is.
    pub fn handshake_any(&mut self) -> Result<String, PluginError> {
        let params = json!({"protocol": PROTOCOL, "version": PROTOCOL_VERSION, "features": []});
        let value = self.call("hello", params, self.config.startup_timeout)?;
        let hello: Hello = decode(&self.config.name, "hello", value)?;
        self.stop();
        Ok(hello.kind)
    }
}

fn decode<T: DeserializeOwned>(plugin: &str, method: &str, value: Value) -> Result<T, PluginError> {
    serde_json::from_value(value).map_err(|e| {
        PluginError::Internal(format!(
            "plugin `{plugin}`: {method}: malformed result: {e}"
        ))
    })
}

fn encode<T: Serialize>(value: &T) -> Result<Value, PluginError> {
    serde_json::to_value(value).map_err(|e| PluginError::Internal(format!("cannot encode: {e}")))
}

fn check_api(name: &str, version: homie_plugin_api::ApiVersion) -> Result<(), PluginError> {
    if API_VERSION.accepts(version) {
        Ok(())
    } else {
        Err(PluginError::InvalidRequest(format!(
            "plugin `{name}` speaks API {version}, this host speaks {API_VERSION}"
        )))
    }
}

/// A planner in a child process.
pub struct ProcessPlanner {
    connection: Connection,
    info: PlannerInfo,
}

impl ProcessPlanner {
    /// Starts the process and runs the handshake.
    pub fn start(config: ProcessConfig) -> Result<ProcessPlanner, PluginError> {
        let mut connection = Connection::new(config);
        let hello = connection.handshake("planner")?;
        let info: PlannerInfo = decode(&connection.config.name, "hello", hello.info)?;
        check_api(&connection.config.name, info.api_version)?;
        Ok(ProcessPlanner { connection, info })
    }

    fn ensure_running(&mut self) -> Result<(), PluginError> {
        if !self.connection.is_running() {
            self.connection.handshake("planner")?;
        }
        Ok(())
    }
}

impl Planner for ProcessPlanner {
    fn info(&self) -> PlannerInfo {
        self.info.clone()
    }

    fn begin_trial(&mut self, start: &TrialStart) -> Result<(), PluginError> {
        self.ensure_running()?;
        let timeout = self.connection.config.call_timeout;
        self.connection
            .call("begin_trial", encode(start)?, timeout)
            .map(|_| ())
    }

    fn plan(&mut self, request: &PlanRequest) -> Result<PlanResponse, PluginError> {
        let timeout = self.connection.config.call_timeout;
        let value = self.connection.call("plan", encode(request)?, timeout)?;
        decode(&self.connection.config.name, "plan", value)
    }
}

/// A skill in a child process.
pub struct ProcessSkill {
    connection: Connection,
    info: SkillInfo,
}

impl ProcessSkill {
    /// Starts the process and runs the handshake.
    pub fn start(config: ProcessConfig) -> Result<ProcessSkill, PluginError> {
        let mut connection = Connection::new(config);
        let hello = connection.handshake("skill")?;
        let info: SkillInfo = decode(&connection.config.name, "hello", hello.info)?;
        check_api(&connection.config.name, info.api_version)?;
        Ok(ProcessSkill { connection, info })
    }
}

impl Skill for ProcessSkill {
    fn info(&self) -> SkillInfo {
        self.info.clone()
    }

    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
        if !self.connection.is_running() {
            self.connection.handshake("skill")?;
        }
        let timeout = self.connection.config.call_timeout;
        self.connection
            .call("begin", encode(request)?, timeout)
            .map(|_| ())
    }

    fn step(&mut self, observation: &SkillObservation) -> Result<SkillCommand, PluginError> {
        let timeout = self.connection.config.call_timeout;
        let value = self
            .connection
            .call("step", encode(observation)?, timeout)?;
        decode(&self.connection.config.name, "step", value)
    }

    fn end(&mut self) {
        if self.connection.is_running() {
            let timeout = self.connection.config.call_timeout;
            if let Err(error) = self.connection.call("end", Value::Null, timeout) {
                tracing::warn!("{error}");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn semver_compatibility() {
        assert!(semver_compatible("0.1.0", "0.1.7"));
        assert!(!semver_compatible("0.1.0", "0.2.0"));
        assert!(semver_compatible("1.2.0", "1.0.3"));
        assert!(!semver_compatible("1.2.0", "2.0.0"));
        assert!(!semver_compatible("0.1.0", "banana"));
    }

    #[test]
    fn both_framings_read_messages() {
        let mut lines = BufReader::new(&b"{\"a\":1}\n{\"b\":2}\n"[..]);
        assert_eq!(
            read_message(&mut lines, Framing::Lines),
            Ok(Some(b"{\"a\":1}\n".to_vec()))
        );
        assert_eq!(
            read_message(&mut lines, Framing::Lines),
            Ok(Some(b"{\"b\":2}\n".to_vec()))
        );
        assert_eq!(read_message(&mut lines, Framing::Lines), Ok(None));
        let mut framed = Vec::new();
        framed.extend_from_slice(&7u32.to_le_bytes());
        framed.extend_from_slice(b"{\"a\":1}");
        let mut reader = BufReader::new(&framed[..]);
        assert_eq!(
            read_message(&mut reader, Framing::Length),
            Ok(Some(b"{\"a\":1}".to_vec()))
        );
        assert_eq!(read_message(&mut reader, Framing::Length), Ok(None));
        let mut short = BufReader::new(&[9u8, 0, 0, 0, b'{'][..]);
        assert!(read_message(&mut short, Framing::Length).is_err());
    }
}
