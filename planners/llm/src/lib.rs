//! The `llm` planner of homie: an EMMOE high-level planner backed by any OpenAI-compatible
//! chat-completions endpoint (vLLM, llama.cpp server, Ollama, hosted APIs).
//!
//! Each ask becomes one `POST {base_url}/chat/completions` whose body holds the host's rendered
//! EMMOE prompt (a system and a user message, optionally rewritten by minijinja templates), the
//! view images as `image_url` parts when the experiment renders them, and the sampling settings
//! of the `[llm]` section ([`LlmSettings`]). The answer's `choices[0].message.content` is
//! returned as the planner's text; a `finish_reason` of `"length"` marks it truncated, and the
//! server's token counts, the attempts made, the wall time and (when priced) the cost go into
//! [`homie_plugin_api::Usage`].
//!
//! Transient failures (429, 408, 5xx, connection errors, time-outs, unparseable bodies) are
//! retried with exponential backoff; other client errors (400, 401, 404, …) fail the ask at once
//! with an excerpt of the server's answer.
//!
//! A [`ResponseCache`] (optional, shared between trials) records every successful answer on disk,
//! keyed by the SHA-256 of the URL, the ask index and the exact JSON body, so that a rerun of an
//! experiment answers from the cache without contacting the server and produces byte-identical
//! journals.
//!
//! ```no_run
//! use homie_llm::{LlmPlanner, LlmSettings, ResponseCache};
//! use std::sync::Arc;
//!
//! let settings = LlmSettings::new("http://127.0.0.1:8080/v1", "qwen2.5-7b-instruct");
//! let cache = Arc::new(ResponseCache::open("runs/llm-cache".as_ref())?);
//! let planner = LlmPlanner::new(settings, Some(cache))?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod cache;
mod client;
mod planner;
mod request;
mod settings;

#[cfg(test)]
mod scripted_server;

/// The planner's name in configurations (`[planner] name = "llm"`) and in its [`PlannerInfo`].
///
/// [`PlannerInfo`]: homie_plugin_api::PlannerInfo
pub const NAME: &str = "llm";

/// What the planner is, in a line (for listings).
pub const DESCRIPTION: &str =
    "asks a language model behind an OpenAI-compatible endpoint (the [llm] section)";

/// The planner's version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

pub use cache::{CacheError, ResponseCache};
pub use planner::LlmPlanner;
pub use settings::{LlmSettings, MAX_CONCURRENCY, Price, SettingsError};
