//! Bounds on the text plugins put into a journal. A planner's answer, a skill's failure reason,
//! an error or panic message and a plugin's name are the plugin's to choose, so each is cut to
//! a documented size before it is recorded, and the cut is recorded with it: one hostile plugin
//! cannot grow a journal (or the host's memory) without bound.

/// The longest planner answer recorded, bytes; a longer one is cut (and the cut recorded in
/// the ask's `response_cut`) before it is parsed, so the journal holds exactly what was parsed.
pub const MAX_ANSWER_BYTES: usize = 16 * 1024;

/// The longest reason recorded (a skill's failure, a plugin's error or panic), bytes.
pub const MAX_REASON_BYTES: usize = 4 * 1024;

/// The longest plugin name or version recorded, bytes.
pub const MAX_NAME_BYTES: usize = 128;

/// Cuts `text` to at most `limit` bytes, at a character boundary; returns how many bytes were
/// cut (0 when it fit).
pub fn cut(text: &mut String, limit: usize) -> usize {
    if text.len() <= limit {
        return 0;
    }
    let mut end = limit;
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let removed = text.len() - end;
    text.truncate(end);
    removed
}

/// `text` within `limit` bytes, ending with `… [N bytes cut]` when it had to be cut.
pub fn noted(mut text: String, limit: usize) -> String {
    const ROOM: usize = 32;
    if text.len() <= limit {
        return text;
    }
    let removed = cut(&mut text, limit.saturating_sub(ROOM));
    text.push_str(&format!("… [{removed} bytes cut]"));
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuts_fall_on_character_boundaries() {
        let mut text = "ééé".to_string();
        assert_eq!(cut(&mut text, 3), 4);
        assert_eq!(text, "é");
        let mut short = "ok".to_string();
        assert_eq!(cut(&mut short, 3), 0);
        assert_eq!(short, "ok");
    }

    #[test]
    fn a_noted_cut_stays_within_its_limit_and_says_so() {
        assert_eq!(noted("fine".to_string(), 10), "fine");
        let long = noted("x".repeat(10_000_000), MAX_REASON_BYTES);
        assert!(long.len() <= MAX_REASON_BYTES, "{}", long.len());
        assert!(long.ends_with(&format!(
            "… [{} bytes cut]",
            10_000_000 - (MAX_REASON_BYTES - 32)
        )));
    }
}
