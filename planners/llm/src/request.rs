//! The request body: the messages (the host's prompt or the configured templates), the images
//! and the sampling settings, serialized canonically so that the cache key is stable.

use crate::settings::{LlmSettings, SettingsError};
use homie_plugin_api::{HistoryEntry, ModelInfo, Observation, PlanRequest, PluginError, ViewImage};
use minijinja::{AutoEscape, Environment, UndefinedBehavior, value::Value as TemplateValue};
use serde::{Serialize, Serializer, ser::SerializeMap};
use serde_json::{Map, Value, json};
use std::path::Path;

/// The compiled system and user templates, when configured.
pub(crate) struct Templates {
    env: Environment<'static>,
    /// Names (file paths) of the system and user templates.
    system: Option<String>,
    user: Option<String>,
}

/// What a template sees.
#[derive(Serialize)]
struct TemplateContext<'a> {
    round: u32,
    reask: u32,
    task: &'a str,
    inventory: &'a [String],
    history: &'a [HistoryEntry],
    feedback: Option<&'a str>,
    observation: &'a Observation,
    models: &'a [ModelInfo],
    system: &'a str,
    user: &'a str,
}

/// Describes a minijinja error with its template file and line.
fn describe(error: &minijinja::Error, fallback_name: &str) -> String {
    let name = error.name().unwrap_or(fallback_name);
    let mut text = match error.line() {
        Some(line) => format!("template {name}, line {line}: {}", error.kind()),
        None => format!("template {name}: {}", error.kind()),
    };
    if let Some(detail) = error.detail() {
        text.push_str(": ");
        text.push_str(detail);
    }
    let mut source = std::error::Error::source(error);
    while let Some(cause) = source {
        text.push_str(&format!(" (caused by: {cause})"));
        source = cause.source();
    }
    text
}

impl Templates {
    /// Reads and compiles the templates `settings` names.
    pub(crate) fn load(settings: &LlmSettings) -> Result<Templates, SettingsError> {
        let mut env = Environment::new();
        env.set_undefined_behavior(UndefinedBehavior::SemiStrict);
        env.set_auto_escape_callback(|_| AutoEscape::None);
        let mut add = |field: &str, path: &Option<std::path::PathBuf>| {
            let Some(path) = path else {
                return Ok(None);
            };
            let name = path.display().to_string();
            let source = read(path).map_err(|message| SettingsError::new(field, message))?;
            env.add_template_owned(name.clone(), source)
                .map_err(|e| SettingsError::new(field, describe(&e, &name)))?;
            Ok(Some(name))
        };
        let system = add("system_template", &settings.system_template)?;
        let user = add("user_template", &settings.user_template)?;
        Ok(Templates { env, system, user })
    }

    /// The system and user messages for `request`: the host's texts, or the templates' output.
    pub(crate) fn render(&self, request: &PlanRequest) -> Result<(String, String), PluginError> {
        let context = TemplateContext {
            round: request.round,
            reask: request.reask,
            task: &request.task,
            inventory: &request.inventory,
            history: &request.history,
            feedback: request.feedback.as_deref(),
            observation: &request.observation,
            models: &request.models,
            system: &request.prompt.system,
            user: &request.prompt.user,
        };
        let context = TemplateValue::from(minijinja::value::Serde(&context));
        let render = |name: &Option<String>, default: &str| -> Result<String, PluginError> {
            let Some(name) = name else {
                return Ok(default.to_string());
            };
            self.env
                .get_template(name)
                .and_then(|template| template.render(context.clone()))
                .map_err(|e| PluginError::Internal(describe(&e, name)))
        };
        Ok((
            render(&self.system, &request.prompt.system)?,
            render(&self.user, &request.prompt.user)?,
        ))
    }
}

/// The template file's text, or what went wrong reading it.
fn read(path: &Path) -> Result<String, String> {
    std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read the template {}: {e}", path.display()))
}

/// The chat-completions body for one ask.
pub(crate) fn build_body(
    settings: &LlmSettings,
    system: &str,
    user: &str,
    images: &[ViewImage],
    seed: Option<u64>,
) -> Value {
    let user_content = if images.is_empty() {
        Value::String(user.to_string())
    } else {
        let mut parts = vec![json!({"type": "text", "text": user})];
        for image in images {
            parts.push(
                json!({"type": "text", "text": format!("{} view:", image.direction.as_str())}),
            );
            parts.push(json!({
                "type": "image_url",
                "image_url": {"url": format!("data:image/png;base64,{}", image.png_base64)},
            }));
        }
        Value::Array(parts)
    };
    let mut body = Map::new();
    body.insert("model".into(), json!(settings.model));
    body.insert(
        "messages".into(),
        json!([
            {"role": "system", "content": system},
            {"role": "user", "content": user_content},
        ]),
    );
    body.insert("temperature".into(), json!(settings.temperature));
    body.insert("max_tokens".into(), json!(settings.max_tokens));
    if let Some(seed) = seed {
        body.insert("seed".into(), json!(seed));
    }
    if !settings.stop.is_empty() {
        body.insert("stop".into(), json!(settings.stop));
    }
    for (key, value) in &settings.extra {
        if key != "model" && key != "messages" {
            body.insert(key.clone(), value.clone());
        }
    }
    Value::Object(body)
}

/// A JSON value serialized with every object's keys in sorted order, whatever map type
/// `serde_json` was built with.
struct Canonical<'a>(&'a Value);

impl Serialize for Canonical<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self.0 {
            Value::Object(map) => {
                let mut entries: Vec<(&String, &Value)> = map.iter().collect();
                entries.sort_by(|a, b| a.0.cmp(b.0));
                let mut out = serializer.serialize_map(Some(entries.len()))?;
                for (key, value) in entries {
                    out.serialize_entry(key, &Canonical(value))?;
                }
                out.end()
            }
            Value::Array(items) => serializer.collect_seq(items.iter().map(Canonical)),
            other => other.serialize(serializer),
        }
    }
}

/// The compact JSON text of `value` with sorted object keys: the exact bytes sent and hashed.
pub(crate) fn canonical_json(value: &Value) -> Result<String, PluginError> {
    serde_json::to_string(&Canonical(value))
        .map_err(|e| PluginError::Internal(format!("cannot serialize the request body: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scripted_server::sample_request as request;
    use homie_plugin_api::ViewDirection;

    #[test]
    fn body_fields_and_order() {
        let mut settings = LlmSettings::new("http://h/v1", "m");
        settings.extra.insert("top_p".into(), json!(0.5));
        settings.extra.insert("max_tokens".into(), json!(9));
        let body = build_body(&settings, "S", "U", &[], None);
        let text = canonical_json(&body).expect("serializes");
        assert_eq!(
            text,
            r#"{"max_tokens":9,"messages":[{"content":"S","role":"system"},{"content":"U","role":"user"}],"model":"m","temperature":0.0,"top_p":0.5}"#
        );
        // Same input, same bytes.
        assert_eq!(
            canonical_json(&build_body(&settings, "S", "U", &[], None)).expect("ok"),
            text
        );
        settings.stop = vec!["\n\n".into()];
        let body = build_body(&settings, "S", "U", &[], Some(4));
        assert_eq!(body["seed"], json!(4));
        assert_eq!(body["stop"], json!(["\n\n"]));
    }

    #[test]
    fn images_become_parts() {
        let settings = LlmSettings::new("http://h/v1", "m");
        let images = [ViewDirection::Front, ViewDirection::Left].map(|direction| ViewImage {
            direction,
            width: 2,
            height: 2,
            png_base64: format!("QUJD{}", direction.as_str()),
        });
        let body = build_body(&settings, "S", "U", &images, None);
        let parts = body["messages"][1]["content"].as_array().expect("parts");
        assert_eq!(parts.len(), 5);
        assert_eq!(parts[0], json!({"type": "text", "text": "U"}));
        assert_eq!(parts[1], json!({"type": "text", "text": "front view:"}));
        assert_eq!(
            parts[2],
            json!({"type": "image_url", "image_url": {"url": "data:image/png;base64,QUJDfront"}})
        );
        assert_eq!(parts[3]["text"], json!("left view:"));
        assert_eq!(
            parts[4]["image_url"]["url"],
            json!("data:image/png;base64,QUJDleft")
        );
    }

    fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, text).expect("write template");
        path
    }

    #[test]
    fn templates_wrap_and_replace_the_prompt() {
        let dir = tempfile::tempdir().expect("tempdir");
        let mut settings = LlmSettings::new("http://h/v1", "m");
        settings.system_template =
            Some(write(dir.path(), "system.j2", "{{ system }}\nBe brief.\n"));
        settings.user_template = Some(write(
            dir.path(),
            "user.html",
            "Round {{ round }} <{{ task }}> holding {{ inventory | join(', ') }}\n\
             {% for h in history %}{{ h.round }}:{{ h.text }}{% endfor %}\n\
             {% if feedback %}FB {{ feedback }}{% endif %} in {{ observation.room }}\n{{ user }}",
        ));
        let templates = Templates::load(&settings).expect("compiles");
        let (system, user) = templates.render(&request("DEFAULT USER")).expect("renders");
        assert_eq!(system, "SYSTEM\nBe brief.");
        assert_eq!(
            user,
            "Round 3 <Put the apple in the fridge> holding apple\n1:Go to, apple\n\
             FB Unable to pick, the hand is full in kitchen\nDEFAULT USER"
        );
        // Without templates the host's texts pass unchanged.
        let plain = Templates::load(&LlmSettings::new("http://h/v1", "m")).expect("no templates");
        assert_eq!(
            plain.render(&request("U")).expect("renders"),
            ("SYSTEM".to_string(), "U".to_string())
        );
    }

    #[test]
    fn bad_templates_name_file_and_line() {
        let dir = tempfile::tempdir().expect("tempdir");
        let mut settings = LlmSettings::new("http://h/v1", "m");
        let path = write(
            dir.path(),
            "user.j2",
            "line one\n{{ user }}\n{% if round %}never closed\n",
        );
        settings.user_template = Some(path.clone());
        let error = settings.validate().expect_err("syntax error");
        assert_eq!(error.field, "user_template");
        assert!(
            error.message.contains(&path.display().to_string()),
            "{error}"
        );
        assert!(error.message.contains("line 3"), "{error}");

        let path = write(dir.path(), "sys.j2", "ok\n{{ user ) }}\n");
        let mut settings = LlmSettings::new("http://h/v1", "m");
        settings.system_template = Some(path.clone());
        let error = settings.validate().expect_err("syntax error");
        assert_eq!(error.field, "system_template");
        assert!(error.message.contains("sys.j2, line 2"), "{error}");

        settings.system_template = Some(dir.path().join("missing.j2"));
        let error = settings.validate().expect_err("missing file");
        assert!(error.message.contains("missing.j2"), "{error}");

        // An undefined name fails when rendering, naming the file and line.
        settings.system_template = Some(write(dir.path(), "typo.j2", "a\nb {{ tsak }}\n"));
        let templates = Templates::load(&settings).expect("compiles");
        let error = templates.render(&request("U")).expect_err("undefined");
        let text = error.to_string();
        assert!(
            text.contains("typo.j2, line 2") && text.contains("undefined"),
            "{text}"
        );
    }
}
