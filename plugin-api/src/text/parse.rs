//! Parsing planner answers: the `Analysis`, `Subtask` and `Model` labels found with or without
//! markdown decoration, the subtask read from its brackets.

use crate::{Action, Subtask};
use serde::{Deserialize, Serialize};

/// A planner answer, parsed.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ParsedResponse {
    /// The text after the `Analysis` label, trimmed; `None` when absent or empty.
    pub analysis: Option<String>,
    /// The action as written, trimmed (`go to`, `Pick`, `Jump`).
    pub action_text: String,
    /// The arguments as written: trimmed, quotes and backticks stripped.
    pub args: Vec<String>,
    /// The action, when `action_text` is one of the six (matched case-insensitively); `None`
    /// means the host reports F1.
    pub action: Option<Action>,
    /// The first line after the `Model` label, trimmed of decoration; `None` when absent.
    pub model: Option<String>,
}

impl ParsedResponse {
    /// The subtask, when the action is one of the six.
    pub fn subtask(&self) -> Option<Subtask> {
        let action = self.action?;
        if self.args.len() != action.arity() {
            return None;
        }
        Some(Subtask {
            action,
            target: self.args.first().cloned(),
            place: self.args.get(1).cloned(),
        })
    }

    /// The subtask as written, without brackets: `action_text` and `args` joined by `", "`
    /// (`go to, living room`). This is what the history shows.
    pub fn inner_text(&self) -> String {
        let mut text = self.action_text.clone();
        for arg in &self.args {
            text.push_str(", ");
            text.push_str(arg);
        }
        text
    }

    /// The lower-cased action as written, the `{action}` of the feedback sentences.
    pub fn action_lower(&self) -> String {
        self.action_text.to_lowercase()
    }
}

/// Why an answer could not be parsed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ResponseErrorKind {
    /// No `Subtask` label anywhere in the text.
    #[error("the answer has no `Subtask:` label")]
    NoSubtaskLabel,
    /// The text after the `Subtask` label has no `[`.
    #[error(
        "the `Subtask:` label is not followed by a subtask in brackets like `[Pick, apple]` (found `{0}`)"
    )]
    NoBrackets(String),
    /// A `[` after the `Subtask` label is never closed.
    #[error("the `[` after the `Subtask:` label is never closed by `]` (found `{0}`)")]
    UnclosedBracket(String),
    /// The brackets contain nothing.
    #[error("the subtask brackets are empty")]
    EmptyBrackets,
    /// A known action with the wrong number of arguments.
    #[error("`{action}` takes {expected} argument(s), found {found}")]
    Arity {
        /// The action.
        action: Action,
        /// Arguments the action takes.
        expected: usize,
        /// Arguments found.
        found: usize,
    },
}

/// A planner answer that could not be parsed, with the reason.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{kind}")]
pub struct ResponseError {
    /// Why it did not parse.
    pub kind: ResponseErrorKind,
    /// The lower-cased action as written, when one was found (inside the brackets, or before
    /// the first comma of a bracket-less subtask when that is one of the six actions).
    pub action_hint: Option<String>,
}

impl ResponseError {
    fn new(kind: ResponseErrorKind, action_hint: Option<String>) -> Self {
        ResponseError { kind, action_hint }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Label {
    Analysis,
    Subtask,
    Model,
}

const LABELS: [(Label, &str); 3] = [
    (Label::Analysis, "analysis"),
    (Label::Subtask, "subtask"),
    (Label::Model, "model"),
];

/// A label occurrence: `region_end` is where the preceding label's content ends (the label's
/// line start, or the start of its inline decoration), `content` where its own content starts.
#[derive(Debug, Clone, Copy)]
struct Found {
    label: Label,
    region_end: usize,
    content: usize,
}

/// Markdown decoration around a label: emphasis, code, quotes, horizontal space.
fn is_decoration(c: char) -> bool {
    matches!(c, '*' | '_' | '`' | '"' | '\'' | ' ' | '\t' | '\r')
}

/// What may precede a label on its line: decoration, headings, bullets, list numbers.
fn is_line_prefix(c: char) -> bool {
    is_decoration(c)
        || matches!(c, '#' | '-' | '+' | '>' | '.' | ')' | '(' | '•' | '|')
        || c.is_ascii_digit()
}

fn line_end(text: &str, at: usize) -> usize {
    text[at..].find('\n').map_or(text.len(), |k| at + k)
}

/// The line around a position that only moves forward, with how far the line's leading run of
/// [`is_line_prefix`] characters reaches: each line is measured once, so finding the labels of
/// an answer stays linear in its length however many labels share a line.
struct LineCursor<'t> {
    text: &'t str,
    start: usize,
    end: usize,
    prefix_end: usize,
}

impl<'t> LineCursor<'t> {
    fn new(text: &'t str) -> LineCursor<'t> {
        let mut cursor = LineCursor {
            text,
            start: 0,
            end: 0,
            prefix_end: 0,
        };
        cursor.enter(0);
        cursor
    }

    /// Measures the line starting at `start`.
    fn enter(&mut self, start: usize) {
        self.start = start;
        self.end = line_end(self.text, start);
        let line = &self.text[start..self.end];
        self.prefix_end = start
            + line
                .char_indices()
                .find(|&(_, c)| !is_line_prefix(c))
                .map_or(line.len(), |(k, _)| k);
    }

    /// Moves to the line holding `at` (no earlier than the current line's start).
    fn move_to(&mut self, at: usize) {
        while at > self.end {
            self.enter(self.end + 1);
        }
    }

    /// Whether everything between the line's start and `at` may precede a label.
    fn prefix_only(&self, at: usize) -> bool {
        at <= self.prefix_end
    }
}

/// Where the content of a label found at `start..after` (on the cursor's line) begins, if it is
/// a label.
fn label_content(text: &str, line: &LineCursor, start: usize, after: usize) -> Option<usize> {
    let skipped: usize = text[after..]
        .chars()
        .take_while(|&c| is_decoration(c))
        .map(char::len_utf8)
        .sum();
    let pos = after + skipped;
    match text[pos..].chars().next() {
        Some(c @ (':' | '：')) => return Some(pos + c.len_utf8()),
        Some(c) if c.is_alphanumeric() => return None,
        _ => {}
    }
    // A label alone on its (decorated) line, like `### Subtask` or `**Model**`.
    let rest = &text[pos..];
    let tail = rest
        .find(|c: char| !(is_decoration(c) || c == '#'))
        .unwrap_or(rest.len());
    let tail_ok = rest[tail..].starts_with('\n') || tail == rest.len();
    (tail_ok && line.prefix_only(start)).then_some(pos + tail)
}

/// Where the content preceding a label found at `start` (on the cursor's line) ends.
fn region_end(text: &str, line: &LineCursor, start: usize) -> usize {
    if line.prefix_only(start) {
        return line.start;
    }
    let back: usize = text[..start]
        .chars()
        .rev()
        .take_while(|&c| is_decoration(c))
        .map(char::len_utf8)
        .sum();
    start - back
}

fn find_labels(text: &str) -> Vec<Found> {
    let bytes = text.as_bytes();
    let mut found = Vec::new();
    let mut line = LineCursor::new(text);
    let mut i = 0;
    while i < bytes.len() {
        let matched = LABELS.iter().find(|(_, word)| {
            bytes
                .get(i..i + word.len())
                .is_some_and(|b| b.eq_ignore_ascii_case(word.as_bytes()))
        });
        if let Some(&(label, word)) = matched {
            line.move_to(i);
            // `i` is a char boundary: the byte there is an ASCII letter.
            let prev_ok = text[..i]
                .chars()
                .next_back()
                .is_none_or(|c| !c.is_alphanumeric());
            if prev_ok && let Some(content) = label_content(text, &line, i, i + word.len()) {
                found.push(Found {
                    label,
                    region_end: region_end(text, &line, i),
                    content,
                });
                i = content;
                continue;
            }
        }
        i += 1;
    }
    found
}

fn is_fence(line: &str) -> bool {
    line.trim_start().starts_with("```")
}

fn trim_decoration(text: &str) -> &str {
    text.trim_matches(|c: char| is_decoration(c) || c.is_whitespace())
}

fn clean_analysis(region: &str) -> Option<String> {
    let lines: Vec<&str> = region.lines().filter(|l| !is_fence(l)).collect();
    let text = trim_decoration(&lines.join("\n")).to_string();
    (!text.is_empty()).then_some(text)
}

fn clean_model(region: &str) -> Option<String> {
    region
        .lines()
        .filter(|l| !is_fence(l))
        .map(|l| {
            l.trim_matches(|c: char| {
                is_decoration(c)
                    || c.is_whitespace()
                    || matches!(c, '.' | ',' | '<' | '>' | '[' | ']')
            })
        })
        .find(|l| !l.is_empty())
        .map(str::to_string)
}

fn first_line(text: &str) -> String {
    text.lines()
        .map(trim_decoration)
        .find(|l| !l.is_empty() && !l.starts_with("```"))
        .unwrap_or("")
        .to_string()
}

/// Parses a planner answer (see the [module documentation](self)).
///
/// Takes the first `Subtask` label that is followed by a bracket (or, when none is, the first
/// `Subtask` label, to report the error) and the first bracket pair after it (when brackets nest, the
/// innermost one); the parts are split with [`Subtask::split_parts`] and the action matched with
/// [`Action::parse`]. `Analysis` and `Model` are optional: the first of each is used.
pub fn parse_response(text: &str) -> Result<ParsedResponse, ResponseError> {
    let text = text.replace("\r\n", "\n");
    let labels = find_labels(&text);
    let region = |k: usize| -> &str {
        let start = labels[k].content;
        let end = labels
            .get(k + 1)
            .map_or(text.len(), |next| next.region_end)
            .max(start);
        &text[start..end]
    };
    let first = |label: Label| labels.iter().position(|f| f.label == label);

    // The first `Subtask` label followed by brackets (prose like "the next subtask: open it"
    // may come earlier), else the first one, to report what is wrong with it.
    let subtask_at = labels
        .iter()
        .enumerate()
        .position(|(k, f)| f.label == Label::Subtask && region(k).contains('['))
        .or_else(|| first(Label::Subtask))
        .ok_or_else(|| ResponseError::new(ResponseErrorKind::NoSubtaskLabel, None))?;
    let subtask = region(subtask_at);

    let Some(open) = subtask.find('[') else {
        let found = first_line(subtask);
        let hint = found
            .split(',')
            .next()
            .map(str::trim)
            .filter(|a| Action::parse(a).is_some())
            .map(str::to_lowercase);
        return Err(ResponseError::new(
            ResponseErrorKind::NoBrackets(found),
            hint,
        ));
    };
    let Some(close) = subtask[open..].find(']').map(|k| open + k) else {
        let found = first_line(&subtask[open..]);
        let hint = Subtask::split_parts(&subtask[open + 1..])
            .first()
            .map(|a| a.to_lowercase());
        return Err(ResponseError::new(
            ResponseErrorKind::UnclosedBracket(found),
            hint,
        ));
    };
    let inner_start = subtask[..close].rfind('[').map_or(open + 1, |k| k + 1);
    let parts: Vec<String> = Subtask::split_parts(&subtask[inner_start..close])
        .into_iter()
        .map(|p| {
            p.trim_matches(|c: char| c == '*' || c.is_whitespace())
                .to_string()
        })
        .filter(|p| !p.is_empty())
        .collect();
    let Some((action_text, args)) = parts.split_first() else {
        return Err(ResponseError::new(ResponseErrorKind::EmptyBrackets, None));
    };
    let action = Action::parse(action_text);
    if let Some(action) = action
        && args.len() != action.arity()
    {
        return Err(ResponseError::new(
            ResponseErrorKind::Arity {
                action,
                expected: action.arity(),
                found: args.len(),
            },
            Some(action_text.to_lowercase()),
        ));
    }

    Ok(ParsedResponse {
        analysis: first(Label::Analysis).and_then(|k| clean_analysis(region(k))),
        action_text: action_text.clone(),
        args: args.to_vec(),
        action,
        model: first(Label::Model).and_then(|k| clean_model(region(k))),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ok(text: &str) -> ParsedResponse {
        match parse_response(text) {
            Ok(parsed) => parsed,
            Err(e) => panic!("failed to parse {text:?}: {e}"),
        }
    }

    fn err(text: &str) -> ResponseError {
        match parse_response(text) {
            Ok(parsed) => panic!("unexpectedly parsed {text:?}: {parsed:?}"),
            Err(e) => e,
        }
    }

    fn args(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn plain_three_lines() {
        let p = ok("Analysis: I need the fridge.\nSubtask: [Go to, fridge]\nModel: NoMaD");
        assert_eq!(p.analysis.as_deref(), Some("I need the fridge."));
        assert_eq!(p.action_text, "Go to");
        assert_eq!(p.args, args(&["fridge"]));
        assert_eq!(p.action, Some(Action::GoTo));
        assert_eq!(p.model.as_deref(), Some("NoMaD"));
        assert_eq!(p.subtask(), Some(Subtask::new(Action::GoTo, "fridge")));
        assert_eq!(p.inner_text(), "Go to, fridge");
    }

    #[test]
    fn bold_markdown_labels_with_prose_around() {
        let text = "Sure! Here is my plan.\n\n**Analysis:** The apple is on the table and my hand is \
                    empty.\n\n**Subtask:** [Pick, apple]\n\n**Model:** RT-1-X\n\nLet me know if you \
                    need anything else.";
        let p = ok(text);
        assert_eq!(
            p.analysis.as_deref(),
            Some("The apple is on the table and my hand is empty.")
        );
        assert_eq!(p.subtask(), Some(Subtask::new(Action::Pick, "apple")));
        assert_eq!(p.model.as_deref(), Some("RT-1-X"));
    }

    #[test]
    fn bold_label_including_colon() {
        let p = ok("**Analysis**: go.\n**Subtask**: [Open, fridge]\n**Model**: `RT-1-X`");
        assert_eq!(p.analysis.as_deref(), Some("go."));
        assert_eq!(p.subtask(), Some(Subtask::new(Action::Open, "fridge")));
        assert_eq!(p.model.as_deref(), Some("RT-1-X"));
    }

    #[test]
    fn heading_labels_with_content_on_next_line() {
        let text = "### Analysis\nThe drawer is closed.\nIt must be opened.\n\n### Subtask\n\
                    [Open, kitchen_drawer]\n\n### Model\nRT-1-X\n";
        let p = ok(text);
        assert_eq!(
            p.analysis.as_deref(),
            Some("The drawer is closed.\nIt must be opened.")
        );
        assert_eq!(
            p.subtask(),
            Some(Subtask::new(Action::Open, "kitchen_drawer"))
        );
        assert_eq!(p.model.as_deref(), Some("RT-1-X"));
    }

    #[test]
    fn bullets_and_numbered_lists() {
        let p = ok("- Analysis: a\n- Subtask: [Close, fridge]\n- Model: RT-1-X");
        assert_eq!(p.analysis.as_deref(), Some("a"));
        assert_eq!(p.action, Some(Action::Close));
        assert_eq!(p.model.as_deref(), Some("RT-1-X"));
        let p = ok("1. **Analysis**: b\n2. **Subtask**: [Close, fridge]\n3. **Model**: RT-1-X");
        assert_eq!(p.analysis.as_deref(), Some("b"));
        assert_eq!(p.args, args(&["fridge"]));
        assert_eq!(p.model.as_deref(), Some("RT-1-X"));
    }

    #[test]
    fn code_fence_and_backticks() {
        let text = "```\nAnalysis: fence\nSubtask: `[Go to, sofa]`\nModel: NoMaD\n```\n";
        let p = ok(text);
        assert_eq!(p.analysis.as_deref(), Some("fence"));
        assert_eq!(p.subtask(), Some(Subtask::new(Action::GoTo, "sofa")));
        assert_eq!(p.model.as_deref(), Some("NoMaD"));
        let p = ok("```text\nSubtask:\n[Pick, `cup`]\nModel:\n```\nRT-1-X\n```");
        assert_eq!(p.args, args(&["cup"]));
        assert_eq!(p.model.as_deref(), Some("RT-1-X"));
    }

    #[test]
    fn lower_case_labels_and_actions() {
        let p = ok("analysis: x\nsubtask: [go to, fridge]\nmodel: nomad");
        assert_eq!(p.action, Some(Action::GoTo));
        assert_eq!(p.action_text, "go to");
        assert_eq!(p.inner_text(), "go to, fridge");
        assert_eq!(p.model.as_deref(), Some("nomad"));
        let p = ok("SUBTASK: [PICK, Apple]");
        assert_eq!(p.action, Some(Action::Pick));
        assert_eq!(p.args, args(&["Apple"]));
    }

    #[test]
    fn labels_on_one_line() {
        let p = ok("Analysis: go there. Subtask: [Go to, fridge] Model: NoMaD");
        assert_eq!(p.analysis.as_deref(), Some("go there."));
        assert_eq!(p.subtask(), Some(Subtask::new(Action::GoTo, "fridge")));
        assert_eq!(p.model.as_deref(), Some("NoMaD"));
        let p = ok("Analysis: hmm **Subtask:** [End] **Model:** NoMaD");
        assert_eq!(p.analysis.as_deref(), Some("hmm"));
        assert_eq!(p.action, Some(Action::End));
        assert_eq!(p.model.as_deref(), Some("NoMaD"));
    }

    #[test]
    fn missing_analysis_and_model_are_allowed() {
        let p = ok("Subtask: [Go to, fridge]\nModel: NoMaD");
        assert_eq!(p.analysis, None);
        assert_eq!(p.model.as_deref(), Some("NoMaD"));
        let p = ok("Subtask: [Go to, fridge]");
        assert_eq!(p.model, None);
        let p = ok("Analysis:\nSubtask: [Go to, fridge]\nModel:");
        assert_eq!(p.analysis, None);
        assert_eq!(p.model, None);
    }

    #[test]
    fn put_with_two_arguments() {
        let p = ok("Analysis: place it\nSubtask: [Put, apple, kitchen_table]\nModel: RT-1-X");
        assert_eq!(p.subtask(), Some(Subtask::put("apple", "kitchen_table")));
        assert_eq!(p.inner_text(), "Put, apple, kitchen_table");
        let p = ok("Subtask: [put, \"apple\", 'fridge']");
        assert_eq!(p.args, args(&["apple", "fridge"]));
        assert_eq!(p.subtask(), Some(Subtask::put("apple", "fridge")));
    }

    #[test]
    fn end_in_any_case() {
        for text in [
            "Subtask: [End]",
            "Subtask: [end]",
            "subtask: [ END ]",
            "Subtask: [End, ]",
        ] {
            let p = ok(text);
            assert_eq!(p.action, Some(Action::End), "{text}");
            assert!(p.args.is_empty());
            assert_eq!(p.subtask(), Some(Subtask::end()));
        }
        assert_eq!(ok("Subtask: [end]").inner_text(), "end");
    }

    #[test]
    fn spaces_inside_names_are_kept() {
        let p = ok("Subtask: [Go to, living room]\nModel: NoMaD");
        assert_eq!(p.args, args(&["living room"]));
        assert_eq!(p.subtask(), Some(Subtask::new(Action::GoTo, "living room")));
        let p = ok("Subtask: [Put,  red apple ,  kitchen counter top ]");
        assert_eq!(p.args, args(&["red apple", "kitchen counter top"]));
    }

    #[test]
    fn thousands_of_labels_on_one_line_still_find_the_subtask() {
        // Each label used to rescan its whole line: this answer took quadratic time.
        let noise = "Subtask] Model] ".repeat(4000);
        let text = format!("Analysis: {noise}\n### Subtask\n[Pick, apple]\n**Model**\npick");
        let parsed = parse_response(&text).expect("parses");
        assert_eq!(parsed.subtask(), Some(Subtask::new(Action::Pick, "apple")));
        assert_eq!(parsed.model.as_deref(), Some("pick"));
        let inline = format!("{noise}Subtask: [Go to, sofa] Model: navigate");
        let parsed = parse_response(&inline).expect("parses");
        assert_eq!(parsed.subtask(), Some(Subtask::new(Action::GoTo, "sofa")));
    }

    #[test]
    fn crlf_line_endings() {
        let p = ok("Analysis: a\r\nSubtask: [Open, fridge]\r\nModel: RT-1-X\r\n");
        assert_eq!(p.analysis.as_deref(), Some("a"));
        assert_eq!(p.subtask(), Some(Subtask::new(Action::Open, "fridge")));
        assert_eq!(p.model.as_deref(), Some("RT-1-X"));
        let p = ok("### Subtask\r\n[End]\r\n### Model\r\nNoMaD\r\n");
        assert_eq!(p.action, Some(Action::End));
        assert_eq!(p.model.as_deref(), Some("NoMaD"));
    }

    #[test]
    fn first_subtask_label_wins() {
        let p = ok("Subtask: [Go to, fridge]\nModel: NoMaD\nSubtask: [Pick, apple]\nModel: RT-1-X");
        assert_eq!(p.subtask(), Some(Subtask::new(Action::GoTo, "fridge")));
        assert_eq!(p.model.as_deref(), Some("NoMaD"));
    }

    #[test]
    fn prose_subtask_label_before_the_real_one() {
        let p = ok(
            "Analysis: The fridge is closed.\nThe next subtask: open the fridge.\n\
                    Subtask: [Open, fridge]\nModel: RT-1-X",
        );
        assert_eq!(p.subtask(), Some(Subtask::new(Action::Open, "fridge")));
        assert_eq!(
            p.analysis.as_deref(),
            Some("The fridge is closed.\nThe next")
        );
    }

    #[test]
    fn more_decorations() {
        for text in [
            "**Subtask:** `[Go to, fridge]`",
            "Subtask: **[Go to, fridge]**",
            "> **Subtask**: [Go to, fridge]",
            "* Subtask - ignored\nSubtask : [Go to, fridge]",
            "__Subtask__: [Go to, fridge]",
            "Subtask:\n\n```\n[Go to, fridge]\n```",
            "**Subtask**\n[Go to, fridge]",
            "Subtask: [Go to,\n fridge]",
            "Subtask: [**Go to**, fridge]",
        ] {
            let p = ok(text);
            assert_eq!(
                p.subtask(),
                Some(Subtask::new(Action::GoTo, "fridge")),
                "{text:?}"
            );
        }
    }

    #[test]
    fn unknown_action_parses_without_action() {
        let p = ok("Analysis: jump!\nSubtask: [Jump, table]\nModel: NoMaD");
        assert_eq!(p.action, None);
        assert_eq!(p.action_text, "Jump");
        assert_eq!(p.action_lower(), "jump");
        assert_eq!(p.args, args(&["table"]));
        assert_eq!(p.subtask(), None);
        assert_eq!(p.inner_text(), "Jump, table");
        let p = ok("Subtask: [Pick up, apple]");
        assert_eq!(p.action, None);
        assert_eq!(p.action_lower(), "pick up");
    }

    #[test]
    fn words_containing_labels_are_not_labels() {
        let p = ok(
            "Analysis: my submodel says the subtasks are easy.\nSubtask: [Pick, apple]\n\
                    Model: RT-1-X",
        );
        assert_eq!(
            p.analysis.as_deref(),
            Some("my submodel says the subtasks are easy.")
        );
        assert_eq!(p.model.as_deref(), Some("RT-1-X"));
        // A prose line ending with a label word is not a heading.
        let p = ok("Here is my analysis\nSubtask: [Pick, apple]");
        assert_eq!(p.analysis, None);
    }

    #[test]
    fn json_like_answer() {
        let p = ok(r#"{"analysis": "near", "subtask": "[Pick, apple]", "model": "RT-1-X"}"#);
        assert!(p.analysis.as_deref().is_some_and(|a| a.starts_with("near")));
        assert_eq!(p.subtask(), Some(Subtask::new(Action::Pick, "apple")));
        assert!(p.model.is_some_and(|m| m.starts_with("RT-1-X")));
    }

    #[test]
    fn nested_brackets_use_the_innermost_pair() {
        let p = ok("Subtask: [[Go to, fridge]]");
        assert_eq!(p.subtask(), Some(Subtask::new(Action::GoTo, "fridge")));
    }

    #[test]
    fn model_decoration_is_trimmed() {
        assert_eq!(
            ok("Subtask: [End]\nModel: **NoMaD**.").model.as_deref(),
            Some("NoMaD")
        );
        assert_eq!(
            ok("Subtask: [End]\nModel: <NoMaD>").model.as_deref(),
            Some("NoMaD")
        );
        assert_eq!(
            ok("Subtask: [End]\nModel: [NoMaD]").model.as_deref(),
            Some("NoMaD")
        );
    }

    #[test]
    fn full_width_colon_is_accepted() {
        assert_eq!(ok("Subtask： [End]").action, Some(Action::End));
    }

    #[test]
    fn failures_say_why() {
        let e = err("I think we should go to the fridge.");
        assert_eq!(e.kind, ResponseErrorKind::NoSubtaskLabel);
        assert_eq!(e.action_hint, None);
        assert_eq!(err("").kind, ResponseErrorKind::NoSubtaskLabel);
        assert_eq!(
            err("[Go to, fridge]").kind,
            ResponseErrorKind::NoSubtaskLabel
        );

        let e = err("Analysis: x\nSubtask: Go to, fridge\nModel: NoMaD");
        assert_eq!(
            e.kind,
            ResponseErrorKind::NoBrackets("Go to, fridge".into())
        );
        assert_eq!(e.action_hint.as_deref(), Some("go to"));
        let e = err("Subtask: walk over there");
        assert!(matches!(e.kind, ResponseErrorKind::NoBrackets(_)));
        assert_eq!(e.action_hint, None);

        let e = err("Subtask: [Pick, apple\nModel: RT-1-X");
        assert_eq!(
            e.kind,
            ResponseErrorKind::UnclosedBracket("[Pick, apple".into())
        );
        assert_eq!(e.action_hint.as_deref(), Some("pick"));

        let e = err("Subtask: []\nModel: NoMaD");
        assert_eq!(e.kind, ResponseErrorKind::EmptyBrackets);
        assert_eq!(err("Subtask: [ , ]").kind, ResponseErrorKind::EmptyBrackets);

        let e = err("Subtask: [Put, apple]\nModel: RT-1-X");
        assert_eq!(
            e.kind,
            ResponseErrorKind::Arity {
                action: Action::Put,
                expected: 2,
                found: 1
            }
        );
        assert_eq!(e.action_hint.as_deref(), Some("put"));
        assert_eq!(e.to_string(), "`Put` takes 2 argument(s), found 1");

        let e = err("Subtask: [GO TO]");
        assert_eq!(e.action_hint.as_deref(), Some("go to"));
        assert!(matches!(
            e.kind,
            ResponseErrorKind::Arity {
                expected: 1,
                found: 0,
                ..
            }
        ));
        assert!(matches!(
            err("Subtask: [End, now]").kind,
            ResponseErrorKind::Arity { found: 1, .. }
        ));
    }

    #[test]
    fn formatted_response_round_trips() {
        let subtask = Subtask::put("apple", "kitchen table");
        let response = crate::PlanResponse::format("because", &subtask, "RT-1-X");
        let p = ok(&response.text);
        assert_eq!(p.analysis.as_deref(), Some("because"));
        assert_eq!(p.subtask(), Some(subtask));
        assert_eq!(p.model.as_deref(), Some("RT-1-X"));
    }
}
