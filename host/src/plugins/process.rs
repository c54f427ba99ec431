//! The process transport: a plugin is a child process speaking the `homie-plugin` protocol
//! (JSON requests and responses over stdin/stdout, `docs/plugins.md`; the messages, framing and
//! handshake are [`homie_plugin_api::protocol`]'s).
//!
//! This module is only the channel: it starts the child, says hello and moves one request's
//! bytes at a time. Every call has a deadline. A crash, a hang past the deadline or an
//! unreadable answer fails the call with its reason and kills the child; the remote
//! ([`homie_plugin_api::remote`]) starts a fresh one at the next call. The child's stderr goes
//! to the log.

use homie_plugin_api::protocol::{
    Hello, HelloParams, Method, PluginKind, Response, encode_request,
};
use homie_plugin_api::remote::{
    Channel, ChannelError, ConnectError, Open, RemotePlanner, RemoteSkill,
};
use homie_plugin_api::stream::{FrameReader, StreamError};
use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::time::Duration;

pub use homie_plugin_api::protocol::Framing;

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

/// A running child and the threads moving its bytes.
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

impl Running {
    /// Starts the child of `config` and its writer, reader and log threads.
    fn spawn(config: &ProcessConfig) -> Result<Running, String> {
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
        let mut reader = FrameReader::new(stdout, config.framing);
        std::thread::spawn(move || {
            loop {
                let message = match reader.read_frame() {
                    Ok(Some(message)) => Ok(message),
                    Ok(None) => Err("the plugin closed its output (exited)".to_string()),
                    Err(StreamError::Io(e)) => Err(format!("cannot read from the plugin: {e}")),
                    Err(StreamError::Frame(e)) => Err(e.to_string()),
                };
                let last = message.is_err();
                if sender.send(message).is_err() || last {
                    return;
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

    /// How the child ended, when it has: ` (exit status: 3)`.
    fn status(&mut self) -> String {
        self.child
            .try_wait()
            .ok()
            .flatten()
            .map(|s| format!(" ({s})"))
            .unwrap_or_default()
    }
}

/// The channel to a plugin process: the child, restarted on demand.
pub struct ProcessChannel {
    config: ProcessConfig,
    running: Option<Running>,
    next_id: u64,
    label: String,
}

impl std::fmt::Debug for ProcessChannel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ProcessChannel")
            .field("config", &self.config)
            .field("running", &self.running.is_some())
            .finish_non_exhaustive()
    }
}

impl ProcessChannel {
    /// A channel that starts its process when it is started.
    pub fn new(config: ProcessConfig) -> ProcessChannel {
        let label = format!("plugin `{}`", config.name);
        ProcessChannel {
            config,
            running: None,
            next_id: 0,
            label,
        }
    }

    /// The plugin's configuration.
    pub fn config(&self) -> &ProcessConfig {
        &self.config
    }

    /// Changes the deadline of each later call.
    pub fn set_call_timeout(&mut self, timeout: Duration) {
        self.config.call_timeout = timeout;
    }

    /// Whether a child is running.
    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    /// Kills the child (if any).
    pub fn stop(&mut self) {
        self.running = None;
    }

    /// Sends one request and waits for its response: the raw result or the plugin's error,
    /// inside; a transport failure (the child is then killed) outside.
    fn exchange(
        &mut self,
        method: Method,
        params: &[u8],
        timeout: Duration,
    ) -> Result<Result<Vec<u8>, homie_plugin_api::PluginError>, String> {
        let running = self.running.as_mut().ok_or("not running")?;
        self.next_id += 1;
        let id = self.next_id;
        let framed = self
            .config
            .framing
            .encode(&encode_request(id, method, params))
            .map_err(|e| format!("cannot send the request: {e}"))?;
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
        let response = Response::parse(&message)?;
        response.expect_id(id)?;
        match response.outcome {
            Ok(result) => serde_json::to_vec(&result)
                .map(Ok)
                .map_err(|e| format!("cannot read the result: {e}")),
            Err(error) => Ok(Err(error)),
        }
    }

    /// The transport failure of `method` as a fault: the child is killed.
    fn fault(&mut self, method: Method, reason: &str) -> String {
        let status = self
            .running
            .as_mut()
            .map(Running::status)
            .unwrap_or_default();
        self.stop();
        format!("{}: {method}: {reason}{status}", self.label)
    }
}

impl Channel for ProcessChannel {
    fn start(&mut self) -> Result<Hello, String> {
        self.stop();
        self.running = Some(Running::spawn(&self.config)?);
        let params = serde_json::to_vec(&HelloParams::host())
            .map_err(|e| format!("cannot encode hello: {e}"))?;
        let answer = match self.exchange(Method::Info, &params, self.config.startup_timeout) {
            Ok(answer) => answer,
            Err(reason) => {
                let status = self
                    .running
                    .as_mut()
                    .map(Running::status)
                    .unwrap_or_default();
                self.stop();
                return Err(format!("{method}: {reason}{status}", method = Method::Info));
            }
        };
        let result = answer.map_err(|error| format!("hello: {error}"))?;
        serde_json::from_slice(&result).map_err(|e| format!("hello: malformed result: {e}"))
    }

    fn call(&mut self, method: Method, request: &[u8]) -> Result<Vec<u8>, ChannelError> {
        match self.exchange(method, request, self.config.call_timeout) {
            Ok(Ok(result)) => Ok(result),
            Ok(Err(error)) => Err(ChannelError::Plugin(error)),
            Err(reason) => Err(ChannelError::Fault(self.fault(method, &reason))),
        }
    }

    fn label(&self) -> &str {
        &self.label
    }

    fn report(&self, message: &str) {
        tracing::warn!(plugin = %self.config.name, "{message}");
    }
}

impl Open for ProcessChannel {
    type Config = ProcessConfig;
    type Error = crate::plugins::PluginError;

    fn open(config: &ProcessConfig, _kind: PluginKind) -> Result<ProcessChannel, Self::Error> {
        Ok(ProcessChannel::new(config.clone()))
    }

    fn refused(config: &ProcessConfig, error: ConnectError) -> Self::Error {
        crate::plugins::PluginError::Load {
            name: config.name.clone(),
            message: error.to_string(),
        }
    }
}

/// A planner in a child process (`ProcessPlanner::load(&config)`).
pub type ProcessPlanner = RemotePlanner<ProcessChannel>;

/// A skill in a child process (`ProcessSkill::load(&config)`).
pub type ProcessSkill = RemoteSkill<ProcessChannel>;
