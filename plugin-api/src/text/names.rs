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

/// The longest name an EMMOE text may carry (a scene object, room or alias; a model), bytes.
pub const MAX_NAME_BYTES: usize = 64;

/// The characters a name may not hold: they are the syntax of EMMOE's answers (`[Pick, x]`,
/// `Subtask:`, `Model:`), so a name holding them could be read as part of an answer.
pub const RESERVED: [char; 4] = ['[', ']', ',', ':'];

/// What is wrong with `name` as a name in EMMOE text, if anything: it must have a normal form
/// ([`normalize`]), hold at most [`MAX_NAME_BYTES`] bytes, and have no control character and
/// none of [`RESERVED`].
pub fn problem(name: &str) -> Option<&'static str> {
    if name.len() > MAX_NAME_BYTES {
        Some("must be at most 64 bytes")
    } else if name
        .chars()
        .any(|c| c.is_control() || RESERVED.contains(&c))
    {
        Some("must not hold a control character or any of `[`, `]`, `,`, `:`")
    } else if normalize(name).is_empty() {
        Some("must hold a letter or a digit")
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_with_answer_syntax_or_no_words_have_problems() {
        for good in ["fridge", "coffee_table", "TV remote", "RT-1-X", "Küche"] {
            assert_eq!(problem(good), None, "{good}");
        }
        let long = "a".repeat(MAX_NAME_BYTES + 1);
        for bad in [
            "",
            "  ",
            "...",
            "[Pick, x], Subtask:",
            "a\nb",
            "x]",
            "Model: y",
            &long,
        ] {
            assert!(problem(bad).is_some(), "{bad:?}");
        }
    }

    #[test]
    fn normalization_ignores_case_spacing_and_articles() {
        assert_eq!(normalize("  The Living Room "), "living_room");
        assert_eq!(normalize("`kitchen-table`"), "kitchen_table");
        assert_eq!(normalize("Short_Can."), "short_can");
        assert_eq!(normalize("the"), "the");
    }
}
