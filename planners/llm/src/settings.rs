//! The `[llm]` section of an experiment configuration and its validation.

use crate::request::Templates;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Body fields the planner always sets itself, which `extra` may not replace.
const RESERVED_EXTRA: [&str; 2] = ["model", "messages"];

/// The `[llm]` section of an experiment config: where the model is served and how to ask it.
///
/// Only `base_url` and `model` are required; every other field has the default shown on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LlmSettings {
    /// The OpenAI-compatible API root, e.g. `"http://127.0.0.1:8080/v1"`; requests go to
    /// `{base_url}/chat/completions` (a trailing `/` is ignored).
    pub base_url: String,
    /// The model name sent in every request.
    pub model: String,
    /// Name of the environment variable holding the API key, sent as
    /// `Authorization: Bearer <key>`; none (the default): no `Authorization` header.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub api_key_env: Option<String>,
    /// Sampling temperature, in [0, 2] (default 0.0).
    #[serde(default)]
    pub temperature: f64,
    /// Most tokens of one answer (default 256); an answer stopped by this limit is truncated.
    #[serde(default = "default_max_tokens")]
    pub max_tokens: u32,
    /// Sent as `seed`; none (the default): the trial's seed (`TrialStart::seed`) is sent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Stop sequences (default none; the field is left out of the body when empty).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stop: Vec<String>,
    /// Time limit of one request, from connecting to the end of the answer, s (default 120).
    #[serde(default = "default_timeout_seconds")]
    pub timeout_seconds: f64,
    /// Retries after a 429, 408 or 5xx status, a connection error, a time-out or an unparseable
    /// body (default 5); other statuses fail at once.
    #[serde(default = "default_retries")]
    pub retries: u32,
    /// The first wait before a retry, s (default 1.0), doubled for each further retry and capped
    /// at 30 s; a `Retry-After: <seconds>` header replaces it (capped at 60 s).
    #[serde(default = "default_backoff_seconds")]
    pub backoff_seconds: f64,
    /// A minijinja template file rendering the system message instead of the host's EMMOE system
    /// prompt (resolved by the host against the config file's directory). Its context: `round`,
    /// `reask`, `task`, `inventory`, `history`, `feedback`, `observation`, `models` (the
    /// `PlanRequest` fields) and `system`, `user` (the host's default texts).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub system_template: Option<PathBuf>,
    /// A minijinja template file rendering the user message instead of the host's round
    /// instruction; same context as `system_template`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub user_template: Option<PathBuf>,
    /// Token prices; when set, each answer's `Usage::cost` is computed from them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub price: Option<Price>,
    /// Trials the host runs at once against the endpoint (default 4, at least 1).
    #[serde(default = "default_concurrency")]
    pub concurrency: u32,
    /// Extra body fields merged into every request (`top_p`, `presence_penalty`, …), replacing
    /// the planner's own field of the same name; `model` and `messages` may not be set here.
    #[serde(default, skip_serializing_if = "serde_json::Map::is_empty")]
    pub extra: serde_json::Map<String, serde_json::Value>,
}

/// Token prices, in the experiment's currency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Price {
    /// Price of one million prompt tokens.
    pub input_per_million: f64,
    /// Price of one million completion tokens.
    pub output_per_million: f64,
}

impl Price {
    /// The price of `prompt_tokens` prompt tokens and `completion_tokens` completion tokens.
    pub fn cost(&self, prompt_tokens: u64, completion_tokens: u64) -> f64 {
        (prompt_tokens as f64 * self.input_per_million
            + completion_tokens as f64 * self.output_per_million)
            / 1e6
    }
}

/// A setting that cannot work, with the field it concerns.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct SettingsError {
    /// The field of the `[llm]` section (`base_url`, `user_template`, …).
    pub field: String,
    /// What is wrong with it.
    pub message: String,
}

impl SettingsError {
    /// An error about `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        SettingsError {
            field: field.into(),
            message: message.into(),
        }
    }
}

fn default_max_tokens() -> u32 {
    256
}

fn default_timeout_seconds() -> f64 {
    120.0
}

fn default_retries() -> u32 {
    5
}

fn default_backoff_seconds() -> f64 {
    1.0
}

/// The most requests in flight at once (`concurrency`), each with a trial worker of its own.
pub const MAX_CONCURRENCY: u32 = 256;

fn default_concurrency() -> u32 {
    4
}

impl LlmSettings {
    /// Settings for `model` served at `base_url`, every other field at its default.
    pub fn new(base_url: impl Into<String>, model: impl Into<String>) -> Self {
        LlmSettings {
            base_url: base_url.into(),
            model: model.into(),
            api_key_env: None,
            temperature: 0.0,
            max_tokens: default_max_tokens(),
            seed: None,
            stop: Vec::new(),
            timeout_seconds: default_timeout_seconds(),
            retries: default_retries(),
            backoff_seconds: default_backoff_seconds(),
            system_template: None,
            user_template: None,
            price: None,
            concurrency: default_concurrency(),
            extra: serde_json::Map::new(),
        }
    }

    /// The URL requests are sent to: `{base_url}/chat/completions`.
    pub fn completions_url(&self) -> String {
        format!("{}/chat/completions", self.base_url.trim_end_matches('/'))
    }

    /// Checks every field: the URL's scheme, a model name, the numeric ranges, that the template
    /// files can be read and compile (the error names the file and line) and that the API key's
    /// environment variable is set and non-empty.
    pub fn validate(&self) -> Result<(), SettingsError> {
        self.validate_with(&|name| std::env::var(name).ok())
            .map(|_| ())
    }

    /// [`LlmSettings::validate`] reading environment variables through `env`; returns the API
    /// key and the compiled templates.
    pub(crate) fn validate_with(
        &self,
        env: &dyn Fn(&str) -> Option<String>,
    ) -> Result<(Option<String>, Templates), SettingsError> {
        self.validate_fields()?;
        let api_key = self.api_key(env)?;
        let templates = Templates::load(self)?;
        Ok((api_key, templates))
    }

    /// The checks that need neither files nor the environment.
    fn validate_fields(&self) -> Result<(), SettingsError> {
        let url = self.base_url.trim();
        let lower = url.to_ascii_lowercase();
        let rest = lower
            .strip_prefix("http://")
            .or_else(|| lower.strip_prefix("https://"));
        match rest {
            None => {
                return Err(SettingsError::new(
                    "base_url",
                    format!(
                        "{:?} is not an http:// or https:// URL (e.g. \"http://127.0.0.1:8080/v1\")",
                        self.base_url
                    ),
                ));
            }
            Some(rest) if rest.is_empty() || rest.starts_with('/') => {
                return Err(SettingsError::new(
                    "base_url",
                    format!("{:?} names no host", self.base_url),
                ));
            }
            Some(_) => {}
        }
        if url != self.base_url || url.chars().any(char::is_whitespace) {
            return Err(SettingsError::new(
                "base_url",
                format!("{:?} contains white space", self.base_url),
            ));
        }
        if self.model.trim().is_empty() {
            return Err(SettingsError::new("model", "must name the model to ask"));
        }
        if !(self.temperature.is_finite() && (0.0..=2.0).contains(&self.temperature)) {
            return Err(SettingsError::new(
                "temperature",
                format!("{} is outside [0, 2]", self.temperature),
            ));
        }
        if self.max_tokens < 1 {
            return Err(SettingsError::new("max_tokens", "must be at least 1"));
        }
        if !(self.timeout_seconds.is_finite() && self.timeout_seconds > 0.0) {
            return Err(SettingsError::new(
                "timeout_seconds",
                format!(
                    "{} is not a positive number of seconds",
                    self.timeout_seconds
                ),
            ));
        }
        if !(self.backoff_seconds.is_finite() && self.backoff_seconds >= 0.0) {
            return Err(SettingsError::new(
                "backoff_seconds",
                format!(
                    "{} is not a non-negative number of seconds",
                    self.backoff_seconds
                ),
            ));
        }
        if !(1..=MAX_CONCURRENCY).contains(&self.concurrency) {
            return Err(SettingsError::new(
                "concurrency",
                format!("must be in [1, {MAX_CONCURRENCY}]"),
            ));
        }
        if let Some(price) = &self.price {
            for (name, value) in [
                ("price.input_per_million", price.input_per_million),
                ("price.output_per_million", price.output_per_million),
            ] {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(SettingsError::new(
                        name,
                        format!("{value} is not a non-negative price"),
                    ));
                }
            }
        }
        if let Some(key) = RESERVED_EXTRA.iter().find(|k| self.extra.contains_key(**k)) {
            return Err(SettingsError::new(
                "extra",
                format!("may not set {key:?}: the planner sets it (use the `{key}` setting)"),
            ));
        }
        Ok(())
    }

    /// The API key from the environment, when `api_key_env` names a variable.
    fn api_key(
        &self,
        env: &dyn Fn(&str) -> Option<String>,
    ) -> Result<Option<String>, SettingsError> {
        let Some(name) = &self.api_key_env else {
            return Ok(None);
        };
        if name.trim().is_empty() {
            return Err(SettingsError::new(
                "api_key_env",
                "must name an environment variable (or be left out for no authentication)",
            ));
        }
        match env(name) {
            None => Err(SettingsError::new(
                "api_key_env",
                format!("the environment variable {name} is not set (or not valid UTF-8)"),
            )),
            Some(key) if key.trim().is_empty() => Err(SettingsError::new(
                "api_key_env",
                format!("the environment variable {name} is empty"),
            )),
            Some(key) if key.chars().any(char::is_control) => Err(SettingsError::new(
                "api_key_env",
                format!("the environment variable {name} contains control characters"),
            )),
            Some(key) => Ok(Some(key)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> LlmSettings {
        LlmSettings::new("http://127.0.0.1:8080/v1", "m")
    }

    fn field_of(settings: &LlmSettings) -> String {
        settings.validate().expect_err("invalid").field
    }

    #[test]
    fn toml_defaults_and_unknown_fields() {
        let settings: LlmSettings =
            toml::from_str("base_url = \"http://h:1/v1\"\nmodel = \"m\"\n").expect("parses");
        assert_eq!(settings, LlmSettings::new("http://h:1/v1", "m"));
        assert_eq!(settings.temperature, 0.0);
        assert_eq!(settings.max_tokens, 256);
        assert_eq!(settings.timeout_seconds, 120.0);
        assert_eq!(settings.retries, 5);
        assert_eq!(settings.backoff_seconds, 1.0);
        assert_eq!(settings.concurrency, 4);
        assert!(settings.stop.is_empty() && settings.extra.is_empty());
        settings.validate().expect("valid");

        let full: LlmSettings = toml::from_str(
            "base_url = \"https://api.example.invalid/v1/\"\nmodel = \"m\"\ntemperature = 0.7\n\
             max_tokens = 64\nseed = 9\nstop = [\"\\n\\n\"]\nprice = { input_per_million = 2.5, \
             output_per_million = 10.0 }\n[extra]\ntop_p = 0.9\n",
        )
        .expect("parses");
        assert_eq!(full.seed, Some(9));
        assert_eq!(full.extra["top_p"], serde_json::json!(0.9));
        assert_eq!(
            full.completions_url(),
            "https://api.example.invalid/v1/chat/completions"
        );
        // Serialize and read back.
        let text = toml::to_string(&full).expect("serializes");
        assert_eq!(
            toml::from_str::<LlmSettings>(&text).expect("reparses"),
            full
        );

        let unknown = toml::from_str::<LlmSettings>(
            "base_url = \"http://h/v1\"\nmodel = \"m\"\ntemprature = 1.0\n",
        )
        .expect_err("unknown field");
        assert!(unknown.to_string().contains("temprature"), "{unknown}");
        assert!(toml::from_str::<LlmSettings>("model = \"m\"\n").is_err());
    }

    #[test]
    fn each_check_names_its_field() {
        /// Breaks one field.
        type Change = fn(&mut LlmSettings);
        let cases: Vec<(&str, Change)> = vec![
            ("base_url", |s| s.base_url = "ftp://h/v1".into()),
            ("base_url", |s| s.base_url = "127.0.0.1:8080".into()),
            ("base_url", |s| s.base_url = "http://".into()),
            ("base_url", |s| s.base_url = "http://h /v1".into()),
            ("model", |s| s.model = "  ".into()),
            ("temperature", |s| s.temperature = 2.5),
            ("temperature", |s| s.temperature = -0.1),
            ("temperature", |s| s.temperature = f64::NAN),
            ("max_tokens", |s| s.max_tokens = 0),
            ("timeout_seconds", |s| s.timeout_seconds = 0.0),
            ("timeout_seconds", |s| s.timeout_seconds = f64::INFINITY),
            ("backoff_seconds", |s| s.backoff_seconds = -1.0),
            ("concurrency", |s| s.concurrency = 0),
            ("concurrency", |s| s.concurrency = 100_000),
            ("price.output_per_million", |s| {
                s.price = Some(Price {
                    input_per_million: 1.0,
                    output_per_million: -2.0,
                })
            }),
            ("extra", |s| {
                s.extra.insert("model".into(), serde_json::json!("other"));
            }),
            ("api_key_env", |s| s.api_key_env = Some(String::new())),
        ];
        for (field, change) in cases {
            let mut settings = base();
            change(&mut settings);
            assert_eq!(field_of(&settings), field, "{settings:?}");
        }
        let mut ok = base();
        ok.base_url = "HTTPS://host:443".into();
        ok.temperature = 2.0;
        ok.backoff_seconds = 0.0;
        ok.validate().expect("valid");
    }

    #[test]
    fn api_key_variable_must_be_set_and_non_empty() {
        let mut settings = base();
        settings.api_key_env = Some("HOMIE_LLM_TEST_KEY".into());
        let env_with = |value: Option<&'static str>| {
            move |name: &str| {
                (name == "HOMIE_LLM_TEST_KEY")
                    .then_some(value)
                    .flatten()
                    .map(String::from)
            }
        };
        let unset = settings
            .validate_with(&env_with(None))
            .err()
            .expect("unset");
        assert_eq!(unset.field, "api_key_env");
        assert!(
            unset.message.contains("HOMIE_LLM_TEST_KEY is not set"),
            "{unset}"
        );
        let empty = settings
            .validate_with(&env_with(Some(" ")))
            .err()
            .expect("empty");
        assert!(
            empty.message.contains("HOMIE_LLM_TEST_KEY is empty"),
            "{empty}"
        );
        let (key, _) = settings
            .validate_with(&env_with(Some("sk-1")))
            .expect("set");
        assert_eq!(key.as_deref(), Some("sk-1"));
        // The real environment: a variable no one sets.
        settings.api_key_env = Some("HOMIE_LLM_SURELY_UNSET_VARIABLE_7F3A".into());
        let real = settings.validate().expect_err("unset");
        assert!(
            real.message
                .contains("HOMIE_LLM_SURELY_UNSET_VARIABLE_7F3A"),
            "{real}"
        );
    }

    #[test]
    fn price_cost() {
        let price = Price {
            input_per_million: 2.0,
            output_per_million: 8.0,
        };
        assert_eq!(price.cost(1_000_000, 0), 2.0);
        assert!((price.cost(1000, 500) - 0.006).abs() < 1e-12);
    }
}
