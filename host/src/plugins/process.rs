//! The process transport: a plugin is a child process speaking the `homie-plugin` protocol
//! (JSON requests and responses over stdin/stdout, `docs/plugins.md`; the messages, framing and
//! handshake are [`homie_plugin_api::protocol`]'s).
//!
//! This module is only the channel: it starts the child, says hello and moves one request's
//! bytes at a time. Every call has a deadline. A crash, a hang past the deadline or an
//! unreadable answer fails the call with its reason and kills the child; the remote
//! ([`homie_plugin_api::remote`]) starts a fresh one at the next call.
//!
//! On Unix the child leads a process group of its own, and the whole group is killed with it:
//! whatever the plugin started dies at its restart and at the host's exit, and no reader
//! thread is left waiting on a pipe a descendant holds open. The child's stderr goes to the
//! log line by line, and its last bytes are kept (bounded, `stderr.rs`) and shown in the error
//! when the child fails to start or dies.

use super::stderr::StderrTail;
use homie_plugin_api::protocol::{
    FrameDecoder, Hello, HelloParams, MAX_RESPONSE_BYTES, Method, PluginKind, Response,
    encode_request,
};
use homie_plugin_api::remote::{
    Channel, ChannelError, ConnectError, Open, RemotePlanner, RemoteSkill,
};
use homie_plugin_api::stream::{FrameReader, StreamError};
use std::io::Write;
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
    responses: Receiver<Result<Vec<u8>, ReadFailure>>,
    stderr: StderrTail,
    /// Whether the child's pipes were found closed: it is exiting, and its status is worth
    /// waiting a moment for.
    closed: bool,
}

/// Why the reader thread stopped.
struct ReadFailure {
    reason: String,
    /// The output ended (the child is exiting), rather than carrying something unreadable.
    closed: bool,
}

/// How long a dead child's stderr is waited for, so its last words make the error.
const STDERR_CLOSE_WAIT: Duration = Duration::from_millis(500);

impl Drop for Running {
    fn drop(&mut self) {
        kill_group(&self.child);
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Kills the process group `child` leads. The child is not reaped yet, so its id (the group's)
/// cannot have been reused.
#[cfg(unix)]
fn kill_group(child: &Child) {
    let group = i32::try_from(child.id())
        .ok()
        .and_then(rustix::process::Pid::from_raw);
    if let Some(group) = group {
        let _ = rustix::process::kill_process_group(group, rustix::process::Signal::KILL);
    }
}

#[cfg(not(unix))]
fn kill_group(_child: &Child) {}

/// A command whose child leads a new process group (on Unix).
fn in_own_group(command: &mut Command) -> &mut Command {
    #[cfg(unix)]
    std::os::unix::process::CommandExt::process_group(command, 0);
    command
}

impl Running {
    /// Starts the child of `config` and its writer, reader and log threads.
    fn spawn(config: &ProcessConfig) -> Result<Running, String> {
        let mut child = in_own_group(&mut Command::new(&config.command))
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
        // A longer response is refused before more of it is buffered.
        let decoder = FrameDecoder::with_limit(config.framing, MAX_RESPONSE_BYTES);
        let mut reader = FrameReader::with_decoder(stdout, decoder);
        std::thread::spawn(move || {
            loop {
                let failure = |reason: String, closed| Err(ReadFailure { reason, closed });
                let message = match reader.read_frame() {
                    Ok(Some(message)) => Ok(message),
                    Ok(None) => failure("the plugin closed its output (exited)".into(), true),
                    Err(StreamError::Io(e)) => {
                        failure(format!("cannot read from the plugin: {e}"), true)
                    }
                    Err(StreamError::Frame(e)) => failure(e.to_string(), false),
                };
                let last = message.is_err();
                if sender.send(message).is_err() || last {
                    return;
                }
            }
        });
        Ok(Running {
            child,
            requests,
            responses,
            stderr: StderrTail::read(stderr, config.name.clone()),
            closed: false,
        })
    }

    /// Kills the child and says how it ended when it had ended by itself: its exit status and
    /// the end of its stderr (` (exit status: 3); its stderr ended with: …`); empty for a child
    /// that was still running (a hang: what it wrote so far says nothing of an ending).
    fn stop(mut self) -> String {
        let wait = if self.closed {
            STDERR_CLOSE_WAIT
        } else {
            Duration::ZERO
        };
        let Some(status) = exit_status(&mut self.child, wait) else {
            return String::new();
        };
        // Descendants may hold the pipe open; the group goes first so it closes.
        kill_group(&self.child);
        let stderr = self.stderr.ending(STDERR_CLOSE_WAIT);
        if stderr.is_empty() {
            format!(" ({status})")
        } else {
            format!(" ({status}); its stderr ended with:\n{stderr}")
        }
    }
}

/// The child's exit status, waiting up to `wait` for it to exit.
fn exit_status(child: &mut Child, wait: Duration) -> Option<std::process::ExitStatus> {
    let deadline = std::time::Instant::now() + wait;
    loop {
        match child.try_wait() {
            Ok(Some(status)) => return Some(status),
            Ok(None) if std::time::Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(5));
            }
            Ok(None) | Err(_) => return None,
        }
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
        if running.requests.send(framed).is_err() {
            running.closed = true;
            return Err("cannot write to the plugin (its input is closed)".to_string());
        }
        let message = match running.responses.recv_timeout(timeout) {
            Ok(Ok(message)) => message,
            Ok(Err(failure)) => {
                running.closed = failure.closed;
                return Err(failure.reason);
            }
            Err(RecvTimeoutError::Timeout) => {
                return Err(format!("no answer within {:.1} s", timeout.as_secs_f64()));
            }
            Err(RecvTimeoutError::Disconnected) => {
                running.closed = true;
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

    /// Kills the child, saying how it ended when it ended by itself ([`Running::stop`]).
    fn end(&mut self) -> String {
        self.running.take().map(Running::stop).unwrap_or_default()
    }

    /// The transport failure of `method` as a fault: the child is killed.
    fn fault(&mut self, method: Method, reason: &str) -> String {
        let ending = self.end();
        format!("{}: {method}: {reason}{ending}", self.label)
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
                let ending = self.end();
                return Err(format!("{method}: {reason}{ending}", method = Method::Info));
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

    fn deadline(&self) -> Option<Duration> {
        Some(self.config.call_timeout)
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
