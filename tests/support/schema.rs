//! A validator for the part of JSON Schema (draft 2020-12) that the exports' committed schemas
//! use: `type`, `properties`, `required`, `additionalProperties: false`, `items`, `minItems`,
//! `maxItems`, `minimum`, `oneOf`, `const`, `$ref` into `$defs`, and the annotations `$schema`,
//! `title`, `description` and `format`. A schema using any other keyword is refused, so a schema that grows past
//! this subset fails its test instead of passing unchecked.

use serde_json::Value;

/// The keywords understood.
const KEYWORDS: [&str; 16] = [
    "$schema",
    "title",
    "description",
    "format",
    "minimum",
    "type",
    "properties",
    "required",
    "additionalProperties",
    "items",
    "minItems",
    "maxItems",
    "oneOf",
    "const",
    "$ref",
    "$defs",
];

/// Checks `value` against `schema` (a whole schema document); the first violation, with the
/// JSON pointer of the value.
pub fn validate(schema: &Value, value: &Value) -> Result<(), String> {
    check(schema, schema, value, "")
}

fn check(root: &Value, schema: &Value, value: &Value, at: &str) -> Result<(), String> {
    let schema = schema
        .as_object()
        .ok_or_else(|| format!("{at}: the schema is not an object"))?;
    if let Some(unknown) = schema.keys().find(|k| !KEYWORDS.contains(&k.as_str())) {
        return Err(format!("{at}: unsupported schema keyword `{unknown}`"));
    }
    if let Some(reference) = schema.get("$ref") {
        let name = reference
            .as_str()
            .and_then(|r| r.strip_prefix("#/$defs/"))
            .ok_or_else(|| format!("{at}: unsupported $ref {reference}"))?;
        let target = root["$defs"]
            .get(name)
            .ok_or_else(|| format!("{at}: no definition `{name}`"))?;
        check(root, target, value, at)?;
    }
    if let Some(expected) = schema.get("const")
        && value != expected
    {
        return Err(format!("{at}: {value} is not {expected}"));
    }
    if let Some(kind) = schema.get("type").and_then(Value::as_str) {
        check_type(kind, value, at)?;
    }
    if let (Some(minimum), Some(number)) = (
        schema.get("minimum").and_then(Value::as_f64),
        value.as_f64(),
    ) && number < minimum
    {
        return Err(format!("{at}: {number} is below the minimum {minimum}"));
    }
    if let Some(options) = schema.get("oneOf").and_then(Value::as_array) {
        let matching = options
            .iter()
            .filter(|option| check(root, option, value, at).is_ok())
            .count();
        if matching != 1 {
            return Err(format!(
                "{at}: {value} matches {matching} of oneOf's options"
            ));
        }
    }
    if let Some(object) = value.as_object() {
        check_object(root, schema, object, at)?;
    }
    if let Some(items) = value.as_array() {
        check_array(root, schema, items, at)?;
    }
    Ok(())
}

fn check_type(kind: &str, value: &Value, at: &str) -> Result<(), String> {
    let ok = match kind {
        "object" => value.is_object(),
        "array" => value.is_array(),
        "string" => value.is_string(),
        "integer" => value.is_i64() || value.is_u64(),
        "number" => value.is_number(),
        "boolean" => value.is_boolean(),
        "null" => value.is_null(),
        _ => return Err(format!("{at}: unsupported type `{kind}`")),
    };
    if ok {
        Ok(())
    } else {
        Err(format!("{at}: {value} is not of type {kind}"))
    }
}

fn check_object(
    root: &Value,
    schema: &serde_json::Map<String, Value>,
    object: &serde_json::Map<String, Value>,
    at: &str,
) -> Result<(), String> {
    let properties = schema.get("properties").and_then(Value::as_object);
    for name in schema
        .get("required")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .filter_map(Value::as_str)
    {
        if !object.contains_key(name) {
            return Err(format!("{at}: the field `{name}` is missing"));
        }
    }
    for (name, field) in object {
        match properties.and_then(|p| p.get(name)) {
            Some(property) => check(root, property, field, &format!("{at}/{name}"))?,
            None if schema.get("additionalProperties") == Some(&Value::Bool(false)) => {
                return Err(format!("{at}: the field `{name}` is not allowed"));
            }
            None => {}
        }
    }
    Ok(())
}

fn check_array(
    root: &Value,
    schema: &serde_json::Map<String, Value>,
    items: &[Value],
    at: &str,
) -> Result<(), String> {
    let bound = |key: &str| schema.get(key).and_then(Value::as_u64);
    if bound("minItems").is_some_and(|min| (items.len() as u64) < min)
        || bound("maxItems").is_some_and(|max| (items.len() as u64) > max)
    {
        return Err(format!("{at}: {} items is outside the bounds", items.len()));
    }
    if let Some(item) = schema.get("items") {
        for (index, value) in items.iter().enumerate() {
            check(root, item, value, &format!("{at}/{index}"))?;
        }
    }
    Ok(())
}
