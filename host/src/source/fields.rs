//! Fields of a TOML document found by position: the dotted path of the key or value at a
//! byte span (errors name fields, not values), and the first non-finite float.

use std::ops::Range;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// The dotted path of the field a toml error is about: the key or value at its span (the
/// innermost one containing it), and for a missing field the table's path and the field toml
/// names. Empty when the document does not parse (a syntax error has no field).
pub(super) fn field_of(text: &str, span: &Range<usize>, message: &str) -> String {
    let Ok(document) = DeTable::parse(text) else {
        return String::new();
    };
    let mut best: Option<(usize, String)> = None;
    visit_table(document.get_ref(), "", span, &mut best);
    let at = best.map(|(_, path)| path);
    match (
        message.strip_prefix("missing field "),
        super::backticked(message),
    ) {
        (Some(_), Some(missing)) => match at {
            Some(table) => format!("{table}.{missing}"),
            None => missing,
        },
        _ => at.unwrap_or_default(),
    }
}

/// Records in `best` the innermost key or value of `table` (under `prefix`) whose span holds
/// `target`.
fn visit_table(
    table: &DeTable<'_>,
    prefix: &str,
    target: &Range<usize>,
    best: &mut Option<(usize, String)>,
) {
    for (key, value) in table {
        let path = if prefix.is_empty() {
            key.get_ref().to_string()
        } else {
            format!("{prefix}.{}", key.get_ref())
        };
        consider(key.span(), &path, target, best);
        visit_value(value, &path, target, best);
    }
}

fn visit_value(
    value: &Spanned<DeValue<'_>>,
    path: &str,
    target: &Range<usize>,
    best: &mut Option<(usize, String)>,
) {
    consider(value.span(), path, target, best);
    match value.get_ref() {
        DeValue::Table(table) => visit_table(table, path, target, best),
        DeValue::Array(items) => {
            for item in items {
                visit_value(item, path, target, best);
            }
        }
        _ => {}
    }
}

fn consider(
    span: Range<usize>,
    path: &str,
    target: &Range<usize>,
    best: &mut Option<(usize, String)>,
) {
    let holds = span.start <= target.start
        && target.end <= span.end
        && span.start < span.end
        && target.start < target.end;
    if holds && best.as_ref().is_none_or(|(len, _)| span.len() <= *len) {
        *best = Some((span.len(), path.to_string()));
    }
}

/// The span and dotted path of the first float in `text` that is not finite (`nan`, `inf`).
pub(super) fn first_non_finite(text: &str) -> Option<(Range<usize>, String)> {
    let document = DeTable::parse(text).ok()?;
    non_finite_in_table(document.get_ref(), "")
}

fn non_finite_in_table(table: &DeTable<'_>, prefix: &str) -> Option<(Range<usize>, String)> {
    table.iter().find_map(|(key, value)| {
        let path = if prefix.is_empty() {
            key.get_ref().to_string()
        } else {
            format!("{prefix}.{}", key.get_ref())
        };
        non_finite_in_value(value, &path)
    })
}

fn non_finite_in_value(value: &Spanned<DeValue<'_>>, path: &str) -> Option<(Range<usize>, String)> {
    match value.get_ref() {
        DeValue::Float(float) => {
            let digits = float.as_str().replace('_', "");
            let finite = digits.parse::<f64>().is_ok_and(f64::is_finite);
            (!finite).then(|| (value.span(), path.to_string()))
        }
        DeValue::Table(table) => non_finite_in_table(table, path),
        DeValue::Array(items) => items
            .iter()
            .find_map(|item| non_finite_in_value(item, path)),
        _ => None,
    }
}
