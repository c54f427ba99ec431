//! The connection under a remote plugin: calls, their encoding, and the restart policy.

use super::{Channel, ChannelError, ConnectError};
use crate::PluginError;
use crate::protocol::{Hello, Method, PluginKind};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;

/// A channel and what the restart policy needs to remember.
#[derive(Debug)]
pub(crate) struct Link<C> {
    channel: C,
    kind: PluginKind,
    /// The last call faulted: the instance is gone; the next call starts a fresh one.
    dead: bool,
    /// The call that began the current trial or attempt, given again to a fresh instance.
    session: Option<(Method, Vec<u8>)>,
}

impl<C: Channel> Link<C> {
    /// Checks `hello` and keeps the channel; returns the plugin's info as JSON.
    pub(crate) fn accept(
        channel: C,
        hello: &Hello,
        expected: Option<PluginKind>,
    ) -> Result<(Link<C>, Value), ConnectError> {
        let kind = hello.accept(expected)?;
        let link = Link {
            channel,
            kind,
            dead: false,
            session: None,
        };
        Ok((link, hello.info.clone()))
    }

    /// Planner or skill.
    pub(crate) fn kind(&self) -> PluginKind {
        self.kind
    }

    /// The channel.
    pub(crate) fn channel(&self) -> &C {
        &self.channel
    }

    /// The channel, to change.
    pub(crate) fn channel_mut(&mut self) -> &mut C {
        &mut self.channel
    }

    fn failure(&self, method: Method, reason: impl std::fmt::Display) -> PluginError {
        PluginError::Internal(format!("{}: {method}: {reason}", self.channel.label()))
    }

    /// One call on a live instance, starting a fresh one first when the last call faulted.
    fn exchange(&mut self, method: Method, request: &[u8]) -> Result<Vec<u8>, PluginError> {
        if self.dead {
            self.revive(method)?;
        }
        self.channel
            .call(method, request)
            .map_err(|error| match error {
                ChannelError::Plugin(error) => error,
                ChannelError::Failed(message) => PluginError::Internal(message),
                ChannelError::Fault(message) => {
                    self.dead = true;
                    PluginError::Internal(message)
                }
            })
    }

    /// Starts a fresh instance, checks its hello, and gives it the current session's first
    /// request again (unless `method` starts a session itself).
    fn revive(&mut self, method: Method) -> Result<(), PluginError> {
        let hello = self
            .channel
            .start()
            .map_err(|reason| self.failure(method, reason))?;
        hello
            .accept(Some(self.kind))
            .map_err(|reason| self.failure(method, reason))?;
        self.dead = false;
        if method.starts_session() {
            return Ok(());
        }
        let Some((begun, request)) = self.session.clone() else {
            return Ok(());
        };
        self.exchange(begun, &request).map(drop).map_err(|error| {
            self.failure(method, format!("{begun} (replayed): {}", error.message()))
        })
    }

    /// Encodes `request`, runs `method` and decodes its result.
    pub(crate) fn call<Req: Serialize + ?Sized, Resp: DeserializeOwned>(
        &mut self,
        method: Method,
        request: &Req,
    ) -> Result<Resp, PluginError> {
        let bytes = serde_json::to_vec(request)
            .map_err(|e| self.failure(method, format!("cannot encode the request: {e}")))?;
        if method.starts_session() {
            // A fresh instance made for this call must not be given the previous session.
            self.session = None;
        }
        let answer = self.exchange(method, &bytes)?;
        let answer: &[u8] = if answer.is_empty() { b"null" } else { &answer };
        let result = serde_json::from_slice(answer)
            .map_err(|e| self.failure(method, format!("malformed result: {e}")))?;
        if method.starts_session() {
            self.session = Some((method, bytes));
        }
        Ok(result)
    }

    /// Ends the session: calls `method` unless the instance is gone (a fresh one has nothing to
    /// end); a failure is reported to the channel.
    pub(crate) fn end(&mut self, method: Method) {
        self.session = None;
        if self.dead {
            return;
        }
        if let Err(error) = self.exchange(method, &[]) {
            self.channel.report(&format!("{method}: {error}"));
        }
    }
}
