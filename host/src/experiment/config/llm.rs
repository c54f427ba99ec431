//! The `[llm]` section: the `llm` planner's own settings ([`LlmSettings`], which validate
//! themselves), located in the file when they are wrong.

use super::raw::ConfigFile;
use crate::source::{Source, SourceError};
use homie_llm::LlmSettings;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use toml::Spanned;

/// The spans of the `[llm]` section's fields, to locate the errors found by validating it.
#[derive(Deserialize)]
struct LlmSpans {
    #[serde(default)]
    llm: Option<Spanned<BTreeMap<String, Spanned<toml::Value>>>>,
}

/// Whether `planner` names the built-in `llm` planner (and no `[plugins.*]` entry of that name
/// shadows it): the one place that decides it.
pub(super) fn is_llm(planner: &str, file: &ConfigFile) -> bool {
    planner.eq_ignore_ascii_case(homie_llm::NAME) && !file.plugins.contains_key(planner)
}

/// The `[llm]` section with its template paths resolved against `base`, validated (an error
/// names the line of the field concerned); `None` when there is none. The `llm` planner
/// requires one.
pub(super) fn resolve(
    source: &Source,
    file: &ConfigFile,
    base: &Path,
) -> Result<Option<LlmSettings>, SourceError> {
    let Some(settings) = &file.llm else {
        if is_llm(file.planner.name.get_ref(), file) {
            return Err(source.error(
                &file.planner.name,
                "planner.name",
                "the `llm` planner needs an [llm] section naming at least `base_url` and `model`",
            ));
        }
        return Ok(None);
    };
    let mut settings = settings.clone();
    for template in [&mut settings.system_template, &mut settings.user_template]
        .into_iter()
        .flatten()
    {
        *template = base.join(&*template);
    }
    if let Err(error) = settings.validate() {
        let spans: LlmSpans = source.parse()?;
        let span = spans.llm.map_or(0..0, |table| {
            let key = error.field.split('.').next().unwrap_or_default();
            table
                .get_ref()
                .get(key)
                .map_or_else(|| table.span(), Spanned::span)
        });
        return Err(source.error_at(span, &format!("llm.{}", error.field), error.message));
    }
    Ok(Some(settings))
}
