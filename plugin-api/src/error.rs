//! The error a plugin returns when it cannot answer.

use serde::{Deserialize, Serialize};

/// A plugin's own failure (as opposed to a failed subtask, which is a normal outcome).
///
/// The host records the message with the subtask or trial it interrupted and carries on. Every
/// transport carries the kind and the message unchanged (see [`crate::protocol`]).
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

/// Which [`PluginError`] a failure is, without its message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// [`PluginError::InvalidRequest`].
    InvalidRequest,
    /// [`PluginError::Internal`].
    Internal,
    /// [`PluginError::Exhausted`].
    Exhausted,
}

impl ErrorKind {
    /// Every kind, in code order.
    pub const ALL: [ErrorKind; 3] = [
        ErrorKind::InvalidRequest,
        ErrorKind::Internal,
        ErrorKind::Exhausted,
    ];

    /// Its status in the C ABI (`HOMIE_STATUS_INVALID_REQUEST` = 1, `HOMIE_STATUS_INTERNAL` = 2,
    /// `HOMIE_STATUS_EXHAUSTED` = 3).
    pub const fn code(self) -> i32 {
        match self {
            ErrorKind::InvalidRequest => 1,
            ErrorKind::Internal => 2,
            ErrorKind::Exhausted => 3,
        }
    }

    /// The kind whose status is `code`, if any.
    pub const fn from_code(code: i32) -> Option<ErrorKind> {
        match code {
            1 => Some(ErrorKind::InvalidRequest),
            2 => Some(ErrorKind::Internal),
            3 => Some(ErrorKind::Exhausted),
            _ => None,
        }
    }

    /// Its name, as the variant is spelled in JSON (`InvalidRequest`, `Internal`, `Exhausted`).
    pub const fn name(self) -> &'static str {
        match self {
            ErrorKind::InvalidRequest => "InvalidRequest",
            ErrorKind::Internal => "Internal",
            ErrorKind::Exhausted => "Exhausted",
        }
    }
}

impl PluginError {
    /// An error of `kind` with `message`.
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> PluginError {
        let message = message.into();
        match kind {
            ErrorKind::InvalidRequest => PluginError::InvalidRequest(message),
            ErrorKind::Internal => PluginError::Internal(message),
            ErrorKind::Exhausted => PluginError::Exhausted(message),
        }
    }

    /// Its kind.
    pub fn kind(&self) -> ErrorKind {
        match self {
            PluginError::InvalidRequest(_) => ErrorKind::InvalidRequest,
            PluginError::Internal(_) => ErrorKind::Internal,
            PluginError::Exhausted(_) => ErrorKind::Exhausted,
        }
    }

    /// Its message (without the kind's prefix that `Display` adds).
    pub fn message(&self) -> &str {
        match self {
            PluginError::InvalidRequest(m)
            | PluginError::Internal(m)
            | PluginError::Exhausted(m) => m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_and_codes_round_trip() {
        for kind in ErrorKind::ALL {
            let error = PluginError::new(kind, "m");
            assert_eq!(error.kind(), kind);
            assert_eq!(error.message(), "m");
            assert_eq!(ErrorKind::from_code(kind.code()), Some(kind));
            let json = serde_json::to_value(&error).expect("json");
            assert_eq!(json[kind.name()], "m");
        }
        assert_eq!(ErrorKind::from_code(0), None);
        assert_eq!(ErrorKind::from_code(4), None);
    }
}
