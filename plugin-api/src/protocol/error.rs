//! One encoding of [`PluginError`] for every wire.
//!
//! Where an error travels as JSON (the process protocol's `"error"`, a component's error string)
//! it is the serde form of [`PluginError`]: `{"InvalidRequest": "…"}`, `{"Internal": "…"}` or
//! `{"Exhausted": "…"}`, so its kind survives. The C ABI passes the kind as the call's status
//! ([`ErrorKind::code`]) and the message as a JSON string. A bare string, the process protocol
//! 0.1's error and what a component may return, is read as [`PluginError::Internal`].

use crate::{ErrorKind, PluginError};
use serde_json::Value;

/// The JSON form of `error`.
pub fn error_to_json(error: &PluginError) -> Value {
    let mut object = serde_json::Map::new();
    object.insert(
        error.kind().name().to_string(),
        Value::String(error.message().to_string()),
    );
    Value::Object(object)
}

/// The JSON form of `error`, as text (a component's error string).
pub fn error_to_text(error: &PluginError) -> String {
    error_to_json(error).to_string()
}

/// The error a JSON value carries: the serde form keeps its kind; a string (protocol 0.1) is
/// [`PluginError::Internal`] with that message; anything else is [`PluginError::Internal`] with
/// the value's JSON text.
pub fn error_from_json(value: &Value) -> PluginError {
    if let Some(text) = value.as_str() {
        return PluginError::Internal(text.to_string());
    }
    typed_error(value).unwrap_or_else(|| PluginError::Internal(value.to_string()))
}

/// The error an error string carries when it is the JSON form of a [`PluginError`]; otherwise
/// the text itself, for the caller to report as it sees fit.
pub fn error_from_text(text: &str) -> Result<PluginError, &str> {
    serde_json::from_str::<Value>(text)
        .ok()
        .as_ref()
        .and_then(typed_error)
        .ok_or(text)
}

/// The error of an object of exactly one known kind holding a string.
fn typed_error(value: &Value) -> Option<PluginError> {
    let object = value.as_object()?;
    let mut entries = object.iter();
    let (name, message) = entries.next()?;
    if entries.next().is_some() {
        return None;
    }
    let kind = ErrorKind::ALL.into_iter().find(|k| k.name() == name)?;
    Some(PluginError::new(kind, message.as_str()?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn every_kind_round_trips_as_json_and_text() {
        for kind in ErrorKind::ALL {
            let error = PluginError::new(kind, "no \"luck\" ✓");
            assert_eq!(error_from_json(&error_to_json(&error)), error);
            assert_eq!(error_from_text(&error_to_text(&error)), Ok(error.clone()));
            assert_eq!(
                error_to_json(&error),
                serde_json::to_value(&error).expect("serde form")
            );
        }
    }

    #[test]
    fn the_old_string_form_is_an_internal_error() {
        assert_eq!(
            error_from_json(&json!("ValueError: bad")),
            PluginError::Internal("ValueError: bad".into())
        );
        assert_eq!(error_from_text("plain text"), Err("plain text"));
        assert_eq!(error_from_text("\"quoted\""), Err("\"quoted\""));
    }

    #[test]
    fn malformed_errors_are_internal_not_a_panic() {
        for value in [
            json!({"Exhausted": 3}),
            json!({"Bogus": "x"}),
            json!({"Internal": "a", "Exhausted": "b"}),
            json!({}),
            json!([1, 2]),
            json!(null),
            json!(7),
        ] {
            assert!(
                matches!(error_from_json(&value), PluginError::Internal(_)),
                "{value}"
            );
        }
        assert!(error_from_text("{\"Internal\": ").is_err());
    }
}
