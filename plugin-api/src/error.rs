//! The error a plugin returns when it cannot answer.

use serde::{Deserialize, Serialize};

/// A plugin's own failure (as opposed to a failed subtask, which is a normal outcome).
///
/// The host records the message with the subtask or trial it interrupted and carries on.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, thiserror::Error)]
pub enum PluginError {
    /// The request was not usable by this plugin (e.g. an action it does not implement).
    #[error("invalid request: {0}")]
    InvalidRequest(String),
    /// The plugin failed internally.
    #[error("plugin failure: {0}")]
    Internal(String),
    /// The plugin has nothing more to say (e.g. a scripted planner ran out of responses).
    #[error("exhausted: {0}")]
    Exhausted(String),
}
