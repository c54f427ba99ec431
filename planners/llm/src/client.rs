//! The HTTP side: one chat-completions call with retries and backoff, and reading its answer.

use crate::settings::LlmSettings;
use homie_plugin_api::PluginError;
use serde_json::Value;
use std::time::{Duration, Instant};

/// Longest wait between two attempts computed from `backoff_seconds`, s.
const MAX_BACKOFF_SECONDS: f64 = 30.0;
/// Longest wait a `Retry-After` header may ask for, s.
const MAX_RETRY_AFTER_SECONDS: f64 = 60.0;
/// Characters of a response body quoted in an error.
const EXCERPT_CHARS: usize = 200;
/// Largest response body read, bytes.
const BODY_LIMIT: u64 = 16 * 1024 * 1024;

/// A chat-completions endpoint.
pub(crate) struct Client {
    agent: ureq::Agent,
    url: String,
    /// The `Authorization` header value, when a key is configured.
    authorization: Option<String>,
    timeout_seconds: f64,
    retries: u32,
    backoff_seconds: f64,
}

/// A successful answer.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Completion {
    /// `choices[0].message.content` (empty when null or missing).
    pub text: String,
    /// `choices[0].finish_reason` was `"length"`.
    pub truncated: bool,
    /// `usage.prompt_tokens` (0 when missing).
    pub prompt_tokens: u64,
    /// `usage.completion_tokens` (0 when missing).
    pub completion_tokens: u64,
    /// Attempts made.
    pub requests: u32,
    /// Wall time from the first attempt to the answer, ms.
    pub latency_ms: f64,
    /// The server's answer as it came.
    pub raw: Value,
}

/// Why one attempt failed.
#[derive(Debug)]
enum Failure {
    /// Worth another attempt, after `retry_after` when the server said so.
    Transient {
        reason: String,
        retry_after: Option<Duration>,
    },
    /// Will fail again.
    Permanent(String),
}

impl Failure {
    fn transient(reason: impl Into<String>) -> Failure {
        Failure::Transient {
            reason: reason.into(),
            retry_after: None,
        }
    }
}

impl Client {
    /// A client for `settings`' endpoint, sending `api_key` as a bearer token when given.
    pub(crate) fn new(settings: &LlmSettings, api_key: Option<String>) -> Client {
        let timeout = Duration::try_from_secs_f64(settings.timeout_seconds)
            .unwrap_or(Duration::from_secs(120));
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .timeout_global(Some(timeout))
            .http_status_as_error(false)
            .max_redirects(0)
            .user_agent(format!("homie-llm/{}", env!("CARGO_PKG_VERSION")))
            .build()
            .into();
        Client {
            agent,
            url: settings.completions_url(),
            authorization: api_key.map(|key| format!("Bearer {key}")),
            timeout_seconds: settings.timeout_seconds,
            retries: settings.retries,
            backoff_seconds: settings.backoff_seconds,
        }
    }

    /// The URL requests go to.
    pub(crate) fn url(&self) -> &str {
        &self.url
    }

    /// Sends `body` until it is answered or the retries are spent.
    pub(crate) fn complete(&self, body: &str) -> Result<Completion, PluginError> {
        let start = Instant::now();
        let mut attempts: u32 = 0;
        loop {
            attempts += 1;
            match self.attempt(body) {
                Ok(mut completion) => {
                    completion.requests = attempts;
                    completion.latency_ms = elapsed_ms(start);
                    return Ok(completion);
                }
                Err(Failure::Permanent(reason)) => {
                    return Err(PluginError::Internal(format!(
                        "POST {}: {reason}{}",
                        self.url,
                        attempts_note(attempts)
                    )));
                }
                Err(Failure::Transient {
                    reason,
                    retry_after,
                }) => {
                    if attempts > self.retries {
                        return Err(PluginError::Internal(format!(
                            "POST {}: {reason} (gave up after {attempts} attempt{})",
                            self.url,
                            if attempts == 1 { "" } else { "s" }
                        )));
                    }
                    let wait =
                        retry_after.unwrap_or_else(|| backoff(self.backoff_seconds, attempts));
                    tracing::warn!(
                        url = %self.url,
                        attempt = attempts,
                        retries = self.retries,
                        wait_s = wait.as_secs_f64(),
                        "LLM request failed, retrying: {reason}"
                    );
                    std::thread::sleep(wait);
                }
            }
        }
    }

    /// One request and its answer.
    fn attempt(&self, body: &str) -> Result<Completion, Failure> {
        let mut request = self
            .agent
            .post(&self.url)
            .header("Content-Type", "application/json")
            .header("Accept", "application/json");
        if let Some(authorization) = &self.authorization {
            request = request.header("Authorization", authorization);
        }
        let mut response = request
            .send(body.as_bytes())
            .map_err(|e| self.classify(e))?;
        let status = response.status().as_u16();
        let retry_after = response
            .headers()
            .get("retry-after")
            .and_then(|v| v.to_str().ok())
            .and_then(parse_retry_after);
        let location = response
            .headers()
            .get("location")
            .and_then(|v| v.to_str().ok())
            .map(str::to_string);
        let bytes = response
            .body_mut()
            .with_config()
            .limit(BODY_LIMIT)
            .read_to_vec()
            .map_err(|e| match self.classify(e) {
                Failure::Permanent(reason) | Failure::Transient { reason, .. } => {
                    Failure::Transient {
                        reason: format!("HTTP {status}, reading the body: {reason}"),
                        retry_after,
                    }
                }
            })?;
        let text = String::from_utf8_lossy(&bytes);
        if status == 429 || status == 408 || (500..600).contains(&status) {
            return Err(Failure::Transient {
                reason: format!("HTTP {status}: {}", excerpt(&text)),
                retry_after,
            });
        }
        if !(200..300).contains(&status) {
            let moved = location
                .map(|l| format!(" (redirected to {l}; is base_url right?)"))
                .unwrap_or_default();
            return Err(Failure::Permanent(format!(
                "HTTP {status}{moved}: {}",
                excerpt(&text)
            )));
        }
        parse_completion(&text).map_err(|reason| {
            Failure::transient(format!(
                "HTTP {status} with an unusable body ({reason}): {}",
                excerpt(&text)
            ))
        })
    }

    /// Sorts a transport error into transient and permanent.
    fn classify(&self, error: ureq::Error) -> Failure {
        match error {
            ureq::Error::Timeout(which) => Failure::transient(format!(
                "timed out after {} s (timeout_seconds; {which})",
                self.timeout_seconds
            )),
            ureq::Error::Io(e) => Failure::transient(format!("connection error: {e}")),
            ureq::Error::ConnectionFailed => Failure::transient("connection failed"),
            ureq::Error::HostNotFound => Failure::transient("host not found"),
            ureq::Error::Protocol(e) => Failure::transient(format!("HTTP protocol error: {e}")),
            ureq::Error::BodyStalled => Failure::transient("the response body stalled"),
            ureq::Error::Decompress(what, e) => {
                Failure::transient(format!("cannot decompress the {what} body: {e}"))
            }
            ureq::Error::BodyExceedsLimit(limit) => {
                Failure::Permanent(format!("the response body exceeds {limit} bytes"))
            }
            other => Failure::Permanent(other.to_string()),
        }
    }
}

/// " (after N attempts)" when there were several.
fn attempts_note(attempts: u32) -> String {
    if attempts > 1 {
        format!(" (after {attempts} attempts)")
    } else {
        String::new()
    }
}

fn elapsed_ms(start: Instant) -> f64 {
    // Whole microseconds, so the value is a short decimal in journals.
    start.elapsed().as_micros() as f64 / 1000.0
}

/// The wait before retry number `attempt` (1 for the first retry).
fn backoff(first_seconds: f64, attempt: u32) -> Duration {
    let exponent = i32::try_from(attempt.saturating_sub(1))
        .unwrap_or(i32::MAX)
        .min(64);
    let seconds = (first_seconds * 2f64.powi(exponent)).min(MAX_BACKOFF_SECONDS);
    Duration::try_from_secs_f64(seconds).unwrap_or(Duration::ZERO)
}

/// A `Retry-After` value in seconds (the HTTP-date form is ignored), capped.
fn parse_retry_after(value: &str) -> Option<Duration> {
    let seconds: f64 = value.trim().parse().ok()?;
    if !(seconds.is_finite() && seconds >= 0.0) {
        return None;
    }
    Duration::try_from_secs_f64(seconds.min(MAX_RETRY_AFTER_SECONDS)).ok()
}

/// The first characters of a body, quoted, for error messages.
pub(crate) fn excerpt(text: &str) -> String {
    let trimmed = text.trim();
    if trimmed.is_empty() {
        return "(empty body)".to_string();
    }
    let mut cut: String = trimmed.chars().take(EXCERPT_CHARS).collect();
    if cut.len() < trimmed.len() {
        cut.push('…');
    }
    format!("body {cut:?}")
}

/// Reads a chat-completions answer; `Err` says what is missing.
fn parse_completion(text: &str) -> Result<Completion, String> {
    let raw: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let choice = raw
        .get("choices")
        .and_then(Value::as_array)
        .and_then(|choices| choices.first())
        .ok_or_else(|| match raw.get("error") {
            Some(error) => format!("the server reported an error: {error}"),
            None => "no choices[0]".to_string(),
        })?;
    let content = choice.get("message").and_then(|m| m.get("content"));
    let text = match content {
        None | Some(Value::Null) => String::new(),
        Some(Value::String(s)) => s.clone(),
        // Some servers answer with content parts; keep their text.
        Some(Value::Array(parts)) => parts
            .iter()
            .filter_map(|part| part.get("text").and_then(Value::as_str))
            .collect(),
        Some(other) => return Err(format!("choices[0].message.content is {other}")),
    };
    let truncated = choice.get("finish_reason").and_then(Value::as_str) == Some("length");
    let tokens = |name: &str| {
        raw.get("usage")
            .and_then(|u| u.get(name))
            .and_then(Value::as_u64)
            .unwrap_or(0)
    };
    Ok(Completion {
        text,
        truncated,
        prompt_tokens: tokens("prompt_tokens"),
        completion_tokens: tokens("completion_tokens"),
        requests: 1,
        latency_ms: 0.0,
        raw,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backoff_doubles_and_caps() {
        assert_eq!(backoff(1.0, 1), Duration::from_secs(1));
        assert_eq!(backoff(1.0, 2), Duration::from_secs(2));
        assert_eq!(backoff(1.0, 3), Duration::from_secs(4));
        assert_eq!(backoff(1.0, 10), Duration::from_secs(30));
        assert_eq!(backoff(1.0, u32::MAX), Duration::from_secs(30));
        assert_eq!(backoff(0.0, 3), Duration::ZERO);
    }

    #[test]
    fn retry_after_seconds_only() {
        assert_eq!(parse_retry_after("0"), Some(Duration::ZERO));
        assert_eq!(
            parse_retry_after(" 2.5 "),
            Some(Duration::from_millis(2500))
        );
        assert_eq!(parse_retry_after("3600"), Some(Duration::from_secs(60)));
        assert_eq!(parse_retry_after("Wed, 21 Oct 2015 07:28:00 GMT"), None);
        assert_eq!(parse_retry_after("-1"), None);
        assert_eq!(parse_retry_after("NaN"), None);
    }

    #[test]
    fn excerpts_are_short() {
        let long = "é".repeat(500);
        let cut = excerpt(&long);
        assert_eq!(cut.chars().filter(|c| *c == 'é').count(), 200);
        assert!(cut.ends_with("…\""));
        assert_eq!(excerpt("  "), "(empty body)");
        assert_eq!(excerpt("oops"), "body \"oops\"");
    }

    #[test]
    fn completion_shapes() {
        let c = parse_completion(
            r#"{"choices":[{"message":{"content":"hi"},"finish_reason":"stop"}],"usage":{"prompt_tokens":3,"completion_tokens":1}}"#,
        )
        .expect("ok");
        assert_eq!(
            (
                c.text.as_str(),
                c.truncated,
                c.prompt_tokens,
                c.completion_tokens
            ),
            ("hi", false, 3, 1)
        );
        let c = parse_completion(
            r#"{"choices":[{"message":{"content":null},"finish_reason":"length"}]}"#,
        )
        .expect("ok");
        assert_eq!(
            (c.text.as_str(), c.truncated, c.prompt_tokens),
            ("", true, 0)
        );
        let c = parse_completion(r#"{"choices":[{}]}"#).expect("ok");
        assert_eq!(c.text, "");
        let c = parse_completion(r#"{"choices":[{"message":{"content":[{"type":"text","text":"a"},{"type":"text","text":"b"}]}}]}"#)
            .expect("ok");
        assert_eq!(c.text, "ab");
        for bad in [
            "",
            "[]",
            "{}",
            r#"{"choices":[]}"#,
            r#"{"choices":"x"}"#,
            r#"{"choices":[{"message":{"content":5}}]}"#,
        ] {
            assert!(parse_completion(bad).is_err(), "{bad}");
        }
        let error = parse_completion(r#"{"error":{"message":"overloaded"}}"#).expect_err("error");
        assert!(error.contains("overloaded"), "{error}");
    }
}
