//! The `llm` planner: renders the request, consults the cache, asks the endpoint.

use crate::cache::ResponseCache;
use crate::client::Client;
use crate::request::{Templates, build_body, canonical_json};
use crate::settings::{LlmSettings, SettingsError};
use homie_plugin_api::{
    API_VERSION, PlanRequest, PlanResponse, Planner, PlannerInfo, PluginError, TrialStart, Usage,
};
use std::sync::Arc;

/// An EMMOE high-level planner backed by an OpenAI-compatible chat-completions endpoint.
///
/// Each [`Planner::plan`] sends one chat-completions request (retried on transient failures)
/// or answers from the [`ResponseCache`] when the same request was answered before.
pub struct LlmPlanner {
    settings: LlmSettings,
    templates: Templates,
    client: Client,
    cache: Option<Arc<ResponseCache>>,
    /// The current trial's seed, sent when `settings.seed` is not set.
    trial_seed: Option<u64>,
}

impl std::fmt::Debug for LlmPlanner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // Never the API key.
        f.debug_struct("LlmPlanner")
            .field("url", &self.client.url())
            .field("model", &self.settings.model)
            .field("cache", &self.cache.as_ref().map(|c| c.dir().to_path_buf()))
            .field("trial_seed", &self.trial_seed)
            .finish()
    }
}

impl LlmPlanner {
    /// A planner for `settings` (validated first: see [`LlmSettings::validate`]), recording its
    /// answers in `cache` when given. The API key is read from the environment now.
    pub fn new(
        settings: LlmSettings,
        cache: Option<Arc<ResponseCache>>,
    ) -> Result<LlmPlanner, SettingsError> {
        Self::with_env(settings, cache, &|name| std::env::var(name).ok())
    }

    /// [`LlmPlanner::new`] reading environment variables through `env`.
    pub(crate) fn with_env(
        settings: LlmSettings,
        cache: Option<Arc<ResponseCache>>,
        env: &dyn Fn(&str) -> Option<String>,
    ) -> Result<LlmPlanner, SettingsError> {
        let (api_key, templates) = settings.validate_with(env)?;
        let client = Client::new(&settings, api_key);
        Ok(LlmPlanner {
            settings,
            templates,
            client,
            cache,
            trial_seed: None,
        })
    }

    /// The settings it was made with.
    pub fn settings(&self) -> &LlmSettings {
        &self.settings
    }

    /// The URL requests go to (`{base_url}/chat/completions`).
    pub fn url(&self) -> &str {
        self.client.url()
    }
}

impl Planner for LlmPlanner {
    fn info(&self) -> PlannerInfo {
        PlannerInfo {
            name: crate::NAME.to_string(),
            version: crate::VERSION.to_string(),
            api_version: API_VERSION,
            privileged: false,
            goal_informed: false,
        }
    }

    fn begin_trial(&mut self, start: &TrialStart) -> Result<(), PluginError> {
        self.trial_seed = Some(start.seed);
        Ok(())
    }

    fn plan(&mut self, request: &PlanRequest) -> Result<PlanResponse, PluginError> {
        let (system, user) = self.templates.render(request)?;
        let seed = self.settings.seed.or(self.trial_seed);
        let body = build_body(&self.settings, &system, &user, &request.images, seed);
        let body = canonical_json(&body)?;
        let key = ResponseCache::key(self.client.url(), request.reask, &body);
        if let Some(cache) = &self.cache
            && let Some(response) = cache.get(&key)
        {
            return Ok(response);
        }
        let completion = self.client.complete(&body)?;
        let response = PlanResponse {
            text: completion.text,
            truncated: completion.truncated,
            usage: Some(Usage {
                prompt_tokens: completion.prompt_tokens,
                completion_tokens: completion.completion_tokens,
                requests: completion.requests,
                latency_ms: completion.latency_ms,
                cost: self
                    .settings
                    .price
                    .map(|p| p.cost(completion.prompt_tokens, completion.completion_tokens)),
            }),
        };
        if let Some(cache) = &self.cache
            && let Err(e) = cache.put(&key, self.client.url(), &response, &completion.raw)
        {
            tracing::warn!(
                "response cache: cannot record an answer in {}: {e}",
                cache.dir().display()
            );
        }
        Ok(response)
    }
}

#[cfg(test)]
mod tests;
