//! The process protocol's requests and responses, as bytes of JSON.
//!
//! Request: `{"id": <u64>, "method": "<name>", "params": <value>}`. Response: `{"id": <same>,
//! "result": <value>}` or `{"id": <same>, "error": <error>}`, the error being a JSON
//! [`PluginError`] (protocol 0.2) or a string (0.1, read as [`PluginError::Internal`]).
//! Params and results stay untyped JSON here: the typed values are encoded and decoded by the
//! two ends, the same way for every transport.

use super::error::{error_from_json, error_to_json};
use super::method::Method;
use crate::PluginError;
use serde::{Deserialize, Deserializer};
use serde_json::Value;

/// The bytes of a request: `params` is JSON (no bytes: `null`).
pub fn encode_request(id: u64, method: Method, params: &[u8]) -> Vec<u8> {
    let params: &[u8] = if params.is_empty() { b"null" } else { params };
    let head = format!(
        "{{\"id\":{id},\"method\":\"{}\",\"params\":",
        method.wire_name()
    );
    let mut bytes = Vec::with_capacity(head.len() + params.len() + 1);
    bytes.extend_from_slice(head.as_bytes());
    bytes.extend_from_slice(params);
    bytes.push(b'}');
    bytes
}

/// Reads a JSON value that is present (`null` included) as `Some`.
fn present<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Value>, D::Error> {
    Value::deserialize(d).map(Some)
}

#[derive(Deserialize)]
struct RawRequest {
    #[serde(default)]
    id: Value,
    #[serde(default)]
    method: Option<String>,
    #[serde(default)]
    params: Value,
}

/// A request as a plugin reads it.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// The id to answer with.
    pub id: Value,
    /// The method.
    pub method: Method,
    /// Its params (`null` when absent).
    pub params: Value,
}

/// A request a plugin cannot read; it answers the error with `id` (`null` when unknown).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{reason}")]
pub struct BadRequest {
    /// The request's id, when it could be read.
    pub id: Value,
    /// What is wrong.
    pub reason: String,
}

impl Request {
    /// Parses a request's bytes.
    pub fn parse(bytes: &[u8]) -> Result<Request, BadRequest> {
        let raw: RawRequest = serde_json::from_slice(bytes).map_err(|e| BadRequest {
            id: Value::Null,
            reason: format!("invalid request: {e}"),
        })?;
        let bad = |reason: String| BadRequest {
            id: raw.id.clone(),
            reason,
        };
        let name = raw
            .method
            .as_deref()
            .ok_or_else(|| bad("invalid request: no `method`".to_string()))?;
        let method =
            Method::from_wire_name(name).ok_or_else(|| bad(format!("unknown method `{name}`")))?;
        Ok(Request {
            id: raw.id.clone(),
            method,
            params: raw.params.clone(),
        })
    }
}

/// The bytes of a response to request `id`: the result (raw JSON; no bytes: `null`) or the
/// error, typed for a peer that speaks typed errors (protocol 0.2), its text for one that does
/// not.
pub fn encode_response(id: &Value, outcome: Result<&[u8], &PluginError>, typed: bool) -> Vec<u8> {
    let head = format!("{{\"id\":{id},");
    let mut bytes = head.into_bytes();
    match outcome {
        Ok(result) => {
            bytes.extend_from_slice(b"\"result\":");
            bytes.extend_from_slice(if result.is_empty() { b"null" } else { result });
        }
        Err(error) => {
            let value = if typed {
                error_to_json(error)
            } else {
                Value::String(error.to_string())
            };
            bytes.extend_from_slice(b"\"error\":");
            bytes.extend_from_slice(value.to_string().as_bytes());
        }
    }
    bytes.push(b'}');
    bytes
}

#[derive(Deserialize)]
struct RawResponse {
    #[serde(default)]
    id: Value,
    #[serde(default, deserialize_with = "present")]
    result: Option<Value>,
    #[serde(default)]
    error: Option<Value>,
}

/// A response as the host reads it.
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    /// The id it answers.
    pub id: Value,
    /// The result, or the plugin's error.
    pub outcome: Result<Value, PluginError>,
}

impl Response {
    /// Parses a response's bytes; the error says why they are not one (with the start of the
    /// text, for the log).
    pub fn parse(bytes: &[u8]) -> Result<Response, String> {
        let raw: RawResponse = serde_json::from_slice(bytes).map_err(|e| {
            let text = String::from_utf8_lossy(bytes);
            let shown: String = text.chars().take(120).collect();
            format!("invalid answer ({e}): {shown:?}")
        })?;
        let outcome = match (raw.error, raw.result) {
            (Some(error), _) => Err(error_from_json(&error)),
            (None, Some(result)) => Ok(result),
            (None, None) => return Err("answer has neither result nor error".to_string()),
        };
        Ok(Response {
            id: raw.id,
            outcome,
        })
    }

    /// Fails unless the response answers request `id`.
    pub fn expect_id(&self, id: u64) -> Result<(), String> {
        if self.id.as_u64() == Some(id) {
            Ok(())
        } else {
            Err(format!("answer has id {}, expected {id}", self.id))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn requests_round_trip() {
        let bytes = encode_request(7, Method::Step, br#"{"tick":3}"#);
        let request = Request::parse(&bytes).expect("parses");
        assert_eq!(request.id, json!(7));
        assert_eq!(request.method, Method::Step);
        assert_eq!(request.params, json!({"tick": 3}));
        let value: Value = serde_json::from_slice(&bytes).expect("json");
        assert_eq!(
            value,
            json!({"id": 7, "method": "step", "params": {"tick": 3}})
        );
        let end = encode_request(8, Method::End, b"");
        assert_eq!(Request::parse(&end).expect("parses").params, Value::Null);
        let bare = Request::parse(br#"{"id": 1, "method": "hello"}"#).expect("parses");
        assert_eq!((bare.method, bare.params), (Method::Info, Value::Null));
    }

    #[test]
    fn bad_requests_keep_their_id_when_they_can() {
        let error = Request::parse(br#"{"id": 4, "method": "fly"}"#).expect_err("unknown");
        assert_eq!(
            (error.id, error.reason.as_str()),
            (json!(4), "unknown method `fly`")
        );
        let error = Request::parse(br#"{"id": 5}"#).expect_err("no method");
        assert_eq!(error.id, json!(5));
        for garbage in [
            &b"{not json"[..],
            b"",
            b"[]",
            b"\xff\xfe",
            b"{\"method\": 3}",
        ] {
            assert!(Request::parse(garbage).is_err(), "{garbage:?}");
        }
    }

    #[test]
    fn responses_round_trip_with_both_error_forms() {
        let ok = encode_response(&json!(3), Ok(br#"{"text":"hi"}"#), true);
        let response = Response::parse(&ok).expect("parses");
        assert_eq!(response.outcome, Ok(json!({"text": "hi"})));
        assert_eq!(response.expect_id(3), Ok(()));
        assert!(response.expect_id(4).is_err());
        let null = encode_response(&json!(3), Ok(b""), true);
        assert_eq!(
            Response::parse(&null).expect("parses").outcome,
            Ok(Value::Null)
        );
        let error = PluginError::Exhausted("no more".into());
        let typed = encode_response(&json!(3), Err(&error), true);
        assert_eq!(
            Response::parse(&typed).expect("parses").outcome,
            Err(error.clone())
        );
        let text = encode_response(&json!(3), Err(&error), false);
        assert_eq!(
            serde_json::from_slice::<Value>(&text).expect("json"),
            json!({"id": 3, "error": "exhausted: no more"})
        );
        assert_eq!(
            Response::parse(&text).expect("parses").outcome,
            Err(PluginError::Internal("exhausted: no more".into()))
        );
    }

    #[test]
    fn the_old_error_form_is_accepted() {
        let old = br#"{"id": 2, "error": "ValueError: nope"}"#;
        assert_eq!(
            Response::parse(old).expect("parses").outcome,
            Err(PluginError::Internal("ValueError: nope".into()))
        );
    }

    #[test]
    fn malformed_responses_are_errors_not_panics() {
        for garbage in [
            &b"this is not JSON {"[..],
            b"",
            b"{\"id\": 1}",
            b"[1]",
            b"{\"id\": 1, \"result\": }",
            b"\x00\x01",
        ] {
            assert!(Response::parse(garbage).is_err(), "{garbage:?}");
        }
        let long = vec![b'x'; 10_000];
        let message = Response::parse(&long).expect_err("garbage");
        assert!(message.len() < 400, "the shown text is cut: {message}");
    }
}
