//! The normal form in which names are compared: the host grounds the names a planner writes by
//! it, and a plugin that compares names the same way agrees with the host.

/// Canonical form of a name for comparison: trimmed of quotes, backticks, dots and asterisks,
/// lower-cased, words split at spaces, `_` and `-` and joined by `_`, a leading "the" dropped
/// (`"  The Living Room "` → `living_room`).
pub fn normalize(name: &str) -> String {
    let trimmed = name
        .trim()
        .trim_matches(|c: char| matches!(c, '"' | '\'' | '`' | '.' | '*'))
        .trim()
        .to_lowercase();
    let words: Vec<&str> = trimmed
        .split(|c: char| c.is_whitespace() || c == '_' || c == '-')
        .filter(|w| !w.is_empty())
        .collect();
    let words = match words.split_first() {
        Some((&"the", rest)) if !rest.is_empty() => rest,
        _ => &words[..],
    };
    words.join("_")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalization_ignores_case_spacing_and_articles() {
        assert_eq!(normalize("  The Living Room "), "living_room");
        assert_eq!(normalize("`kitchen-table`"), "kitchen_table");
        assert_eq!(normalize("Short_Can."), "short_can");
        assert_eq!(normalize("the"), "the");
    }
}
