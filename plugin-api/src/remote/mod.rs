//! The host side of every transport: one generic [`RemotePlanner`] and one generic
//! [`RemoteSkill`] over any [`Channel`].
//!
//! A transport supplies only the channel: it starts (or restarts) the plugin and says hello, and
//! moves one call's bytes (`call(method, request) -> response`). Everything else happens here,
//! once for every transport:
//!
//! - the handshake is checked ([`Hello::accept`]: protocol, version, kind, plugin API version);
//! - requests are encoded and results decoded with the serde forms of the API's types;
//! - a plugin's own [`PluginError`] comes back unchanged, kind and message;
//! - **one restart policy**: a call that faults (the process crashed, hung or wrote garbage, the
//!   library panicked, the component trapped) fails with its reason, and the channel is marked
//!   dead; the next call starts a fresh instance, checks its hello again and, unless that call
//!   begins a trial or an attempt itself, gives it the current trial's `begin_trial` or attempt's
//!   `begin` request again. A skill's `end` on a dead channel is skipped.
//!
//! No I/O happens here: this module builds for `wasm32-unknown-unknown` like the rest.

mod link;
mod planner;
mod skill;

pub use planner::RemotePlanner;
pub use skill::RemoteSkill;

use crate::PluginError;
use crate::protocol::{HandshakeError, Hello, Method, PluginKind};

/// A transport's connection to one plugin instance.
pub trait Channel: Send {
    /// Starts the plugin, replacing any instance there was, and returns its hello (unchecked:
    /// the remote checks it). The error is the reason, without the plugin's name.
    fn start(&mut self) -> Result<Hello, String>;

    /// Runs one call: `request` is the method's JSON message (no bytes for none), the answer the
    /// result's JSON bytes (no bytes read as `null`).
    fn call(&mut self, method: Method, request: &[u8]) -> Result<Vec<u8>, ChannelError>;

    /// The plugin as messages name it (``plugin `x` ``, ``wasm plugin `x` ``).
    fn label(&self) -> &str;

    /// Hears what a call cannot return (a skill's failed `end`), for the log. Ignored by default.
    fn report(&self, message: &str) {
        let _ = message;
    }

    /// The deadline of one call, when the channel enforces one (see [`crate::Skill::deadline`]).
    fn deadline(&self) -> Option<std::time::Duration> {
        None
    }
}

/// Why a call through a channel failed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ChannelError {
    /// The plugin's own error; the instance is fine.
    Plugin(PluginError),
    /// The call failed but the instance is fine (the plugin could not read the request, has no
    /// such method, answered an error that is not a [`PluginError`]); the full message.
    Failed(String),
    /// The instance is gone or not to be trusted (a crash, a hang, garbage, a panic, a trap):
    /// the full message. The next call starts a fresh one.
    Fault(String),
}

/// Why a plugin could not be connected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ConnectError {
    /// The channel could not start the plugin or get its hello.
    #[error("{0}")]
    Start(String),
    /// The hello was refused.
    #[error(transparent)]
    Refused(#[from] HandshakeError),
}

/// A channel that can be opened from a configuration: gives [`RemotePlanner::load`] and
/// [`RemoteSkill::load`].
pub trait Open: Channel + Sized {
    /// What says how to reach the plugin.
    type Config;
    /// Why it could not be loaded.
    type Error;

    /// Opens the channel to a plugin expected to be of `kind` (the remote checks that it is).
    fn open(config: &Self::Config, kind: PluginKind) -> Result<Self, Self::Error>;

    /// The error for a plugin whose handshake failed.
    fn refused(config: &Self::Config, error: ConnectError) -> Self::Error;
}

/// A connected plugin of either kind.
#[derive(Debug)]
pub enum Remote<C> {
    /// A planner.
    Planner(RemotePlanner<C>),
    /// A skill.
    Skill(RemoteSkill<C>),
}

impl<C: Channel> Remote<C> {
    /// Starts the plugin behind `channel` and connects it as what it says it is; with
    /// `expected`, refuses the other kind.
    pub fn connect(
        mut channel: C,
        expected: Option<PluginKind>,
    ) -> Result<Remote<C>, ConnectError> {
        let hello = channel.start().map_err(ConnectError::Start)?;
        Remote::accept(channel, hello, expected)
    }

    /// Connects a plugin whose channel has already started and answered `hello`.
    pub fn accept(
        channel: C,
        hello: Hello,
        expected: Option<PluginKind>,
    ) -> Result<Remote<C>, ConnectError> {
        let (link, info) = link::Link::accept(channel, &hello, expected)?;
        Ok(match link.kind() {
            PluginKind::Planner => Remote::Planner(RemotePlanner::new(link, info)?),
            PluginKind::Skill => Remote::Skill(RemoteSkill::new(link, info)?),
        })
    }

    /// Planner or skill.
    pub fn kind(&self) -> PluginKind {
        match self {
            Remote::Planner(_) => PluginKind::Planner,
            Remote::Skill(_) => PluginKind::Skill,
        }
    }
}

/// Decodes the info of a hello.
fn decode_info<T: serde::de::DeserializeOwned>(
    info: serde_json::Value,
    what: &str,
) -> Result<T, ConnectError> {
    serde_json::from_value(info)
        .map_err(|e| HandshakeError::Info(format!("malformed {what}: {e}")).into())
}

#[cfg(test)]
mod tests;
