//! `conversation.json`: one saved run of the original system, a JSON list with one string per
//! parsed round:
//!
//! ```text
//! USER:
//! Task: <task text>
//! Inventory: <None or held objects>
//! Historical Execution: <None or "(1) Go to, fridge(success) (2) Open, fridge(fail) ">
//! Feedback: <None or the last error sentence>
//! Now based on the instruction above, please output Analysis, Subtask and Model in the mentioned format.
//! ASSISTANT:
//! <planner output: Analysis: … Subtask: [ … ] Model: …>
//! ```
//!
//! A round is saved only when its output parsed; when generation failed five times the trial
//! ended without saving that round. The history line of round k lists rounds 1 … k-1 with their
//! outcomes, so the outcome of the last saved round is written nowhere (unless it is `[End]`).

use super::Problem;
use super::json::{Mark, marks};
use std::path::Path;

/// One round's string, verbatim.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawRound {
    /// Round number, from 1 (its position in the list).
    pub number: usize,
    /// Line of the string in the file.
    pub line: usize,
    /// The string.
    pub text: String,
}

/// Reads the text of `file`: a JSON list of strings (possibly empty).
pub fn read_conversation(file: &Path, text: &str) -> Result<Vec<RawRound>, Problem> {
    let values: Vec<String> = serde_json::from_str(text).map_err(|e| {
        Problem::new(
            file,
            e.line(),
            "conversation",
            format!("expected a JSON list of strings, one per round: {e}"),
        )
    })?;
    let mut lines = marks(text).into_iter().filter_map(|m| match m {
        Mark::Str { depth: 1, offset } => Some(super::line_of(text, offset)),
        _ => None,
    });
    Ok(values
        .into_iter()
        .enumerate()
        .map(|(i, text)| RawRound {
            number: i + 1,
            line: lines.next().unwrap_or(1),
            text,
        })
        .collect())
}

/// One round, split into its labelled lines.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Round {
    /// Round number, from 1.
    pub number: usize,
    /// Line of the round's string in the file.
    pub line: usize,
    /// After `Task:`.
    pub task: String,
    /// After `Inventory:`.
    pub inventory: String,
    /// After `Historical Execution:`.
    pub history: String,
    /// After `Feedback:`.
    pub feedback: String,
    /// Everything after the `ASSISTANT:` line.
    pub output: String,
}

/// The labelled lines of a round's instruction, in order, from the round's second line.
const LABELS: [&str; 4] = ["Task", "Inventory", "Historical Execution", "Feedback"];

/// Splits a round into its parts; the first line that does not fit is the error.
pub fn parse_round(file: &Path, raw: &RawRound) -> Result<Round, Problem> {
    let n = raw.number;
    let err = |field: &str, message: String| {
        Problem::new(file, raw.line, field, format!("round {n}: {message}"))
    };
    let lines: Vec<&str> = raw.text.split('\n').collect();
    let first = lines.first().map_or("", |l| l.trim_end());
    if first != "USER:" {
        return Err(err(
            "USER",
            format!("expected `USER:` as line 1, found `{first}`"),
        ));
    }
    let mut values: Vec<String> = Vec::new();
    for (k, label) in LABELS.iter().enumerate() {
        let line = lines.get(k + 1).copied().unwrap_or("");
        let value = line
            .strip_prefix(label)
            .and_then(|rest| rest.strip_prefix(':'))
            .ok_or_else(|| {
                err(
                    label,
                    format!("expected `{label}: …` as line {}, found `{line}`", k + 2),
                )
            })?;
        values.push(value.trim().to_string());
    }
    let assistant = lines
        .iter()
        .skip(1 + LABELS.len())
        .position(|l| l.trim_end() == "ASSISTANT:")
        .map(|p| p + 1 + LABELS.len())
        .ok_or_else(|| err("ASSISTANT", "no `ASSISTANT:` line".to_string()))?;
    let output = lines
        .get(assistant + 1..)
        .map_or(String::new(), |rest| rest.join("\n"))
        .trim()
        .to_string();
    let [task, inventory, history, feedback]: [String; 4] = values
        .try_into()
        .map_err(|_| err("USER", "internal: wrong number of labels".to_string()))?;
    Ok(Round {
        number: n,
        line: raw.line,
        task,
        inventory,
        history,
        feedback,
        output,
    })
}

/// One entry of a history line: `(3) Open, fridge(fail)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HistoryEntry {
    /// The round number written in parentheses.
    pub round: usize,
    /// The subtask text, brackets removed: `Open, fridge`.
    pub text: String,
    /// `(success)` rather than `(fail)`.
    pub success: bool,
}

/// Parses a history (with or without its `Historical Execution:` label) strictly: `None`, or
/// entries `(n) <subtask>(success|fail)` numbered 1, 2, 3, …. `line` and `round` locate errors.
pub fn parse_history(
    file: &Path,
    line: usize,
    round: usize,
    history: &str,
) -> Result<Vec<HistoryEntry>, Problem> {
    let field = "Historical Execution";
    let err =
        |message: String| Problem::new(file, line, field, format!("round {round}: {message}"));
    let text = history.trim();
    let text = text
        .strip_prefix("Historical Execution:")
        .unwrap_or(text)
        .trim();
    let mut entries = Vec::new();
    if text == "None" || text.is_empty() {
        return Ok(entries);
    }
    let mut rest = text;
    while !rest.trim().is_empty() {
        let success_at = rest.find("(success)");
        let fail_at = rest.find("(fail)");
        let (at, len, success) = match (success_at, fail_at) {
            (Some(s), Some(f)) if f < s => (f, "(fail)".len(), false),
            (Some(s), _) => (s, "(success)".len(), true),
            (None, Some(f)) => (f, "(fail)".len(), false),
            (None, None) => {
                return Err(err(format!(
                    "history entry `{}` has no `(success)` or `(fail)`",
                    rest.trim()
                )));
            }
        };
        let entry = rest[..at].trim();
        rest = &rest[at + len..];
        let expected = entries.len() + 1;
        let number = entry
            .strip_prefix('(')
            .and_then(|e| e.split_once(')'))
            .and_then(|(n, text)| Some((n.trim().parse::<usize>().ok()?, text)));
        let Some((number, subtask)) = number else {
            return Err(err(format!(
                "history entry `{entry}` does not start with its round number `({expected})`"
            )));
        };
        if number != expected {
            return Err(err(format!(
                "history entry `{entry}` is numbered {number}, expected {expected}"
            )));
        }
        let subtask = subtask
            .trim()
            .trim_start_matches('[')
            .trim_end_matches(']')
            .trim();
        if subtask.is_empty() {
            return Err(err(format!("history entry `{entry}` has no subtask")));
        }
        entries.push(HistoryEntry {
            round: number,
            text: subtask.to_string(),
            success,
        });
    }
    Ok(entries)
}

/// The subtask text a planner output contains, found the way the original's runner finds it:
/// first `Analysis: … Subtask: [<inner>] … Model: …` (the inner text returned), otherwise
/// `Analysis: … Subtask: <text> Model: …` (the text returned). `None` when neither fits.
pub fn output_subtask(output: &str) -> Option<String> {
    let analyses: Vec<usize> = output.match_indices("Analysis:").map(|(i, _)| i).collect();
    // Pattern 1, greedy `.*Analysis:`: the last Analysis for which the rest matches; `(.+?)`
    // needs at least one character before `Subtask:`.
    for &a in analyses.iter().rev() {
        let after = &output[a + "Analysis:".len()..];
        for (s, _) in after.match_indices("Subtask:").filter(|(s, _)| *s > 0) {
            let body = after[s + "Subtask:".len()..].trim_start_matches(' ');
            let Some(inner) = body.strip_prefix('[') else {
                continue;
            };
            let Some(close) = inner.find(']') else {
                continue;
            };
            if inner[close..].contains("Model:") {
                return Some(inner[..close].trim().to_string());
            }
        }
    }
    // Pattern 2: the text between the first `Subtask:` and the next `Model:`.
    for &a in analyses.iter().rev() {
        let after = &output[a + "Analysis:".len()..];
        for (s, _) in after.match_indices("Subtask:").filter(|(s, _)| *s > 0) {
            let body = &after[s + "Subtask:".len()..];
            if let Some(m) = body.find("Model:") {
                return Some(body[..m].trim().to_string());
            }
        }
    }
    None
}

/// One step of a history as the authors' notebooks parse it: action with its case kept, target
/// and place lower-cased, `"None"` for a missing one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReferenceStep {
    /// The action, verbatim (`Go to`, `go to`, `Jump`, …).
    pub action: String,
    /// The target, lower-cased, or `"None"`.
    pub target: String,
    /// The place, lower-cased, or `"None"`.
    pub place: String,
    /// Whether the entry said `(success)`.
    pub success: bool,
}

/// Python's `str.isspace` (also what `\s` and `strip()` use).
pub(crate) fn py_space(c: char) -> bool {
    c.is_whitespace() || ('\u{1c}'..='\u{1f}').contains(&c)
}

fn py_strip(s: &str) -> &str {
    s.trim_matches(py_space)
}

/// `re.sub(r'\(.*?\)', '', s, 1)`: removes the leftmost `(…)` that does not cross a newline.
fn remove_first_parenthesized(s: &str) -> String {
    for (open, _) in s.match_indices('(') {
        let after = &s[open + 1..];
        let close = after.find([')', '\n']);
        if let Some(c) = close
            && after[c..].starts_with(')')
        {
            let mut out = String::with_capacity(s.len());
            out.push_str(&s[..open]);
            out.push_str(&after[c + 1..]);
            return out;
        }
    }
    s.to_string()
}

/// The authors' `parse_execution_history`, verbatim: removes every `Historical Execution: `,
/// splits at `(fail)` / `(success)` followed by one whitespace character, removes the first
/// parenthesized group of each piece, strips whitespace, leading `[` and trailing `]`, splits at
/// commas. A last entry without the trailing space is dropped, as in the original.
pub fn reference_history(line: &str) -> Vec<ReferenceStep> {
    let text = line.replace("Historical Execution: ", "");
    let mut steps = Vec::new();
    let mut start = 0;
    let mut i = 0;
    while i < text.len() {
        let rest = &text[i..];
        let marker = ["(fail)", "(success)"]
            .into_iter()
            .find(|m| rest.starts_with(m) && rest[m.len()..].chars().next().is_some_and(py_space));
        if let Some(m) = marker {
            let space = rest[m.len()..].chars().next().map_or(1, char::len_utf8);
            steps.push(reference_step(&text[start..i], m == "(success)"));
            i += m.len() + space;
            start = i;
        } else {
            i += rest.chars().next().map_or(1, char::len_utf8);
        }
    }
    steps
}

fn reference_step(piece: &str, success: bool) -> ReferenceStep {
    let cleaned = remove_first_parenthesized(piece);
    let cleaned = py_strip(&cleaned)
        .trim_start_matches('[')
        .trim_end_matches(']');
    let parts: Vec<&str> = cleaned.split(',').collect();
    let arg = |k: usize| {
        parts
            .get(k)
            .map_or_else(|| "None".to_string(), |p| py_strip(p).to_lowercase())
    };
    ReferenceStep {
        action: parts.first().map_or("", |p| py_strip(p)).to_string(),
        target: arg(1),
        place: arg(2),
        success,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const INSTRUCTION_END: &str = "Now based on the instruction above, please output Analysis, Subtask and Model in the mentioned format.";

    fn round(history: &str, output: &str) -> String {
        format!(
            "USER:\nTask: Close the fridge.\nInventory: None\nHistorical Execution: {history}\nFeedback: None\n{INSTRUCTION_END}\nASSISTANT:\n{output}\n"
        )
    }

    fn file() -> &'static Path {
        Path::new("exp/M/3/1/conversation.json")
    }

    #[test]
    fn reads_rounds_with_their_lines() {
        let r1 = round(
            "None",
            "Analysis: go.\nSubtask: [Go to, fridge]\nModel: PixNav",
        );
        let r2 = round(
            "(1) Go to, fridge(success) ",
            "Analysis: close.\nSubtask: [Close, fridge]\nModel: octo",
        );
        let text = serde_json::to_string_pretty(&vec![r1.clone(), r2]).expect("json");
        let rounds = read_conversation(file(), &text).expect("valid");
        assert_eq!(rounds.len(), 2);
        assert_eq!((rounds[0].number, rounds[0].line), (1, 2));
        assert_eq!((rounds[1].number, rounds[1].line), (2, 3));
        assert_eq!(rounds[0].text, r1);
        let parsed = parse_round(file(), &rounds[1]).expect("round");
        assert_eq!(parsed.task, "Close the fridge.");
        assert_eq!(parsed.inventory, "None");
        assert_eq!(parsed.history, "(1) Go to, fridge(success)");
        assert_eq!(parsed.feedback, "None");
        assert_eq!(
            parsed.output,
            "Analysis: close.\nSubtask: [Close, fridge]\nModel: octo"
        );
        assert_eq!(read_conversation(file(), "[]").expect("empty"), vec![]);
    }

    #[test]
    fn malformed_json_names_the_line() {
        let e = read_conversation(file(), "[\n  \"a\",\n  \"b\"\n  \"c\"\n]").expect_err("bad");
        assert_eq!((e.line, e.field.as_str()), (4, "conversation"), "{e}");
        let e = read_conversation(file(), "[\n 1\n]").expect_err("not strings");
        assert_eq!(e.line, 2, "{e}");
        assert!(e.message.contains("list of strings"), "{e}");
        assert_eq!(e.file, file());
    }

    fn expect_round(text: &str, field: &str, part: &str) {
        let raw = RawRound {
            number: 4,
            line: 7,
            text: text.to_string(),
        };
        let e = parse_round(file(), &raw).expect_err("malformed round");
        assert_eq!((e.line, e.field.as_str()), (7, field), "{e}");
        assert!(e.message.starts_with("round 4: "), "{e}");
        assert!(e.message.contains(part), "{e}");
    }

    #[test]
    fn malformed_rounds_name_the_field() {
        let good = round("None", "Analysis: a\nSubtask: [End]\nModel: None");
        expect_round(&good.replace("USER:", "USR:"), "USER", "`USER:`");
        expect_round(&good.replace("Task:", "Tsk:"), "Task", "line 2");
        expect_round(&good.replace("Inventory:", "Inv:"), "Inventory", "line 3");
        expect_round(
            &good.replace("Historical Execution:", "History:"),
            "Historical Execution",
            "line 4",
        );
        expect_round(&good.replace("Feedback:", "Fb:"), "Feedback", "line 5");
        expect_round(
            &good.replace("ASSISTANT:", "BOT:"),
            "ASSISTANT",
            "no `ASSISTANT:`",
        );
        expect_round("USER:\nTask: x", "Inventory", "line 3");
    }

    #[test]
    fn corrected_history_parsing() {
        let entries = parse_history(
            file(),
            3,
            3,
            "Historical Execution: (1) go to, Fridge(success) (2) [Open, fridge](fail) ",
        )
        .expect("valid");
        assert_eq!(
            entries,
            vec![
                HistoryEntry {
                    round: 1,
                    text: "go to, Fridge".into(),
                    success: true
                },
                HistoryEntry {
                    round: 2,
                    text: "Open, fridge".into(),
                    success: false
                },
            ]
        );
        assert!(
            parse_history(file(), 1, 1, "None")
                .expect("none")
                .is_empty()
        );
        // The trailing space is optional here.
        let last = parse_history(file(), 1, 2, "(1) Pick, apple(fail)").expect("valid");
        assert_eq!(last.len(), 1);
    }

    #[test]
    fn malformed_histories_name_line_and_field() {
        let cases = [
            (
                "(1) Go to, fridge(success) (2) Open, fridge",
                "no `(success)`",
            ),
            ("Go to, fridge(success) ", "round number `(1)`"),
            (
                "(1) Go to, fridge(success) (3) Open, fridge(fail) ",
                "numbered 3, expected 2",
            ),
            ("(1) (success) ", "no subtask"),
        ];
        for (history, part) in cases {
            let e = parse_history(file(), 9, 5, history).expect_err(history);
            assert_eq!(
                (e.line, e.field.as_str()),
                (9, "Historical Execution"),
                "{e}"
            );
            assert!(e.message.starts_with("round 5: "), "{e}");
            assert!(e.message.contains(part), "{e}");
        }
    }

    #[test]
    fn output_subtask_follows_the_runner() {
        assert_eq!(
            output_subtask("Analysis: go.\nSubtask: [Go to, fridge]\nModel: PixNav").as_deref(),
            Some("Go to, fridge")
        );
        assert_eq!(
            output_subtask("Analysis: done.\nSubtask: [end]\nModel: None").as_deref(),
            Some("end")
        );
        assert_eq!(
            output_subtask("Analysis: x Subtask: Pick, apple Model: RT-1-X").as_deref(),
            Some("Pick, apple")
        );
        assert_eq!(
            output_subtask("noise Analysis: old Analysis: new Subtask: [Open, fridge] Model: octo")
                .as_deref(),
            Some("Open, fridge")
        );
        assert_eq!(output_subtask("Subtask: [End]"), None);
        assert_eq!(
            output_subtask("Analysis: x Subtask: [End]"),
            None,
            "no Model"
        );
    }

    #[test]
    fn reference_history_is_the_notebook_parser() {
        let steps = reference_history(
            "Historical Execution: (1) go to, Fridge(success) (2) [Put, Apple, Brown Table](fail) (3) End(success) ",
        );
        let flat: Vec<(String, String, String, bool)> = steps
            .into_iter()
            .map(|s| (s.action, s.target, s.place, s.success))
            .collect();
        assert_eq!(
            flat,
            vec![
                ("go to".into(), "fridge".into(), "None".into(), true),
                ("Put".into(), "apple".into(), "brown table".into(), false),
                ("End".into(), "None".into(), "None".into(), true),
            ]
        );
        assert!(reference_history("Historical Execution: None").is_empty());
        // Without the trailing whitespace the last entry is not split off, so it is lost.
        assert_eq!(reference_history("(1) Pick, apple(fail)").len(), 0);
        // Only the first parenthesized group goes; the round number need not be first.
        let odd = reference_history("Pick, (x) apple (1)(success) ");
        assert_eq!(odd[0].action, "Pick");
        assert_eq!(odd[0].target, "apple (1)");
        // A piece without parentheses keeps its text.
        assert_eq!(reference_history("Open, fridge(fail)\t")[0].action, "Open");
    }
}
