//! `info.txt`: a task's text and its expert demonstration.
//!
//! ```text
//! Task: Take the apple out of the fridge and put it on the table.
//!
//! Subtask1: [Go to, fridge] (PixNav)
//! Analysis: The apple is in the fridge, so I go there first.
//! Feedback: None
//! Inventory: None
//!
//! Subtask2: [End]
//! ```
//!
//! Blocks are separated by blank lines (several are tolerated, as are `\r\n` line ends and
//! trailing spaces). Block 0 is the `Task:` line; each further block is `Subtask<k>: [..]
//! (Model)` followed by `Analysis:`, `Feedback:` and `Inventory:` lines; the last block is
//! `Subtask<N>: [End]` (its other lines optional). `k` counts from 1.

use super::Problem;
use homie_plugin_api::{Action, Subtask};
use std::path::Path;

/// One subtask of the expert demonstration.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExpertStep {
    /// Line of its `Subtask<k>:` line.
    pub line: usize,
    /// The subtask, names as written.
    pub subtask: Subtask,
    /// The model named after the brackets, without its parentheses.
    pub model: Option<String>,
    /// The `Analysis:` text.
    pub analysis: Option<String>,
    /// The `Feedback:` text.
    pub feedback: Option<String>,
    /// The `Inventory:` text.
    pub inventory: Option<String>,
}

/// A parsed `info.txt`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Info {
    /// The task text (after `Task:`).
    pub task: String,
    /// The expert demonstration, `[End]` included (its length is L_expert).
    pub steps: Vec<ExpertStep>,
}

/// L_expert as the authors' `plw_sr.ipynb` counts it: the number of lines containing `Subtask`
/// (anywhere, case-sensitively — an `Analysis:` line mentioning "Subtask" counts too).
pub fn reference_expert_length(text: &str) -> usize {
    text.split('\n').filter(|l| l.contains("Subtask")).count()
}

/// The task text the original's runner reads: the first line, after `Task:`. `None` when the
/// first line has no `Task:`.
pub fn task_line(text: &str) -> Option<String> {
    let first = text.lines().next()?;
    let (_, rest) = first.split_once("Task:")?;
    Some(rest.trim().to_string())
}

/// The labelled lines that follow a `Subtask<k>:` line, in order.
const LABELS: [&str; 3] = ["Analysis", "Feedback", "Inventory"];

/// Parses the text of `file`; the first malformed line is the error.
pub fn parse_info(file: &Path, text: &str) -> Result<Info, Problem> {
    let err = |line: usize, field: &str, message: String| Problem::new(file, line, field, message);
    // Blocks of (line number, trimmed text).
    let mut blocks: Vec<Vec<(usize, &str)>> = Vec::new();
    let mut current: Vec<(usize, &str)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim_end();
        if line.trim().is_empty() {
            if !current.is_empty() {
                blocks.push(std::mem::take(&mut current));
            }
        } else {
            current.push((i + 1, line));
        }
    }
    if !current.is_empty() {
        blocks.push(current);
    }
    let mut blocks = blocks.into_iter();
    let Some(head) = blocks.next() else {
        return Err(err(1, "Task", "the file is empty".to_string()));
    };
    let (task_line_no, first) = head[0];
    let Some(task) = first.strip_prefix("Task:").map(str::trim) else {
        return Err(err(
            task_line_no,
            "Task",
            format!("expected `Task: <text>`, found `{first}`"),
        ));
    };
    if task.is_empty() {
        return Err(err(
            task_line_no,
            "Task",
            "the task text is empty".to_string(),
        ));
    }
    if let Some(&(line, text)) = head.get(1) {
        return Err(err(
            line,
            "Task",
            format!("expected a blank line after the `Task:` line, found `{text}`"),
        ));
    }
    let mut steps: Vec<ExpertStep> = Vec::new();
    let mut last_line = task_line_no;
    for block in blocks {
        let (line, header) = block[0];
        last_line = block.last().map_or(line, |&(l, _)| l);
        let k = steps.len() + 1;
        let field = format!("Subtask{k}");
        if steps
            .last()
            .is_some_and(|s| s.subtask.action == Action::End)
        {
            return Err(err(
                line,
                &field,
                format!("found `{header}` after the `[End]` subtask"),
            ));
        }
        let rest = header.strip_prefix("Subtask").ok_or_else(|| {
            err(
                line,
                &field,
                format!("expected `{field}: [..]`, found `{header}`"),
            )
        })?;
        let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
        let after = rest[digits.len()..].trim_start();
        let Some(body) = after.strip_prefix(':') else {
            return Err(err(
                line,
                &field,
                format!("expected `{field}:`, found `{header}`"),
            ));
        };
        if digits.parse::<usize>().ok() != Some(k) {
            return Err(err(
                line,
                &field,
                format!("expected subtask number {k}, found `Subtask{digits}`"),
            ));
        }
        let subtask = Subtask::parse_bracket(body).map_err(|e| err(line, &field, e.to_string()))?;
        let tail = body.find(']').map_or("", |i| body[i + 1..].trim());
        let model = if tail.is_empty() {
            None
        } else {
            let inner = tail.strip_prefix('(').and_then(|t| t.strip_suffix(')'));
            match inner {
                Some(model) => Some(model.trim().to_string()),
                None => {
                    return Err(err(
                        line,
                        &field,
                        format!("expected `(Model)` after the brackets, found `{tail}`"),
                    ));
                }
            }
        };
        let mut labelled: [Option<String>; 3] = [None, None, None];
        let mut next_label = 0;
        for &(l, text) in &block[1..] {
            let (label, value) = text.split_once(':').unwrap_or((text, ""));
            let label = label.trim();
            match LABELS.iter().position(|x| *x == label) {
                Some(p) if p >= next_label => {
                    if p > next_label && subtask.action != Action::End {
                        return Err(err(
                            l,
                            LABELS[next_label],
                            format!("`{}:` line missing before `{label}:`", LABELS[next_label]),
                        ));
                    }
                    labelled[p] = Some(value.trim().to_string());
                    next_label = p + 1;
                }
                Some(_) => {
                    return Err(err(
                        l,
                        label,
                        format!(
                            "`{label}:` repeated or out of order (expected Analysis, Feedback, Inventory)"
                        ),
                    ));
                }
                None => {
                    return Err(err(
                        l,
                        label,
                        format!(
                            "unexpected line `{text}` (expected Analysis:, Feedback: or Inventory:, or a blank line)"
                        ),
                    ));
                }
            }
        }
        if subtask.action != Action::End
            && let Some(missing) = LABELS.get(next_label)
        {
            return Err(err(
                last_line,
                missing,
                format!("`{missing}:` line missing in the block of `{field}`"),
            ));
        }
        let [analysis, feedback, inventory] = labelled;
        steps.push(ExpertStep {
            line,
            subtask,
            model,
            analysis,
            feedback,
            inventory,
        });
    }
    if steps.last().map(|s| s.subtask.action) != Some(Action::End) {
        let k = steps.len() + 1;
        return Err(err(
            last_line,
            &format!("Subtask{k}"),
            "the demonstration does not end with `[End]`".to_string(),
        ));
    }
    Ok(Info {
        task: task.to_string(),
        steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "Task: Take the apple out of the fridge.\n\nSubtask1: [Go to, fridge] (PixNav)\nAnalysis: The apple is in the fridge; next Subtask is opening it.\nFeedback: None\nInventory: None\n\nSubtask2: [Open, fridge] (octo)\nAnalysis: Open it.\nFeedback: None\nInventory: None\n\n\nSubtask3: [Pick, apple] (RT-1-X)  \r\nAnalysis: Take it.\r\nFeedback: None\r\nInventory: apple\r\n\r\nSubtask4: [End]\n";

    fn parse(text: &str) -> Result<Info, Problem> {
        parse_info(Path::new("data/train/1/info.txt"), text)
    }

    #[test]
    fn good_file() {
        let info = parse(GOOD).expect("valid");
        assert_eq!(info.task, "Take the apple out of the fridge.");
        let subtasks: Vec<String> = info.steps.iter().map(|s| s.subtask.to_string()).collect();
        assert_eq!(
            subtasks,
            [
                "[Go to, fridge]",
                "[Open, fridge]",
                "[Pick, apple]",
                "[End]"
            ]
        );
        assert_eq!(info.steps[0].model.as_deref(), Some("PixNav"));
        assert_eq!(info.steps[2].inventory.as_deref(), Some("apple"));
        assert_eq!(info.steps[2].line, 14);
        assert_eq!(info.steps[3].model, None);
        // The notebooks count the Analysis line that mentions "Subtask" too.
        assert_eq!(reference_expert_length(GOOD), 5);
        assert_eq!(
            task_line(GOOD).as_deref(),
            Some("Take the apple out of the fridge.")
        );
    }

    fn expect(text: &str, line: usize, field: &str, part: &str) {
        let e = parse(text).expect_err("malformed");
        assert_eq!((e.line, e.field.as_str()), (line, field), "{e}");
        assert!(e.message.contains(part), "{e}");
        assert_eq!(e.file, Path::new("data/train/1/info.txt"));
    }

    #[test]
    fn malformed_files_name_line_and_field() {
        expect("", 1, "Task", "empty");
        expect("Tsk: x\n", 1, "Task", "expected `Task:");
        expect("Task:   \n", 1, "Task", "empty");
        expect("Task: x\nmore\n", 2, "Task", "blank line");
        let block = "Analysis: a\nFeedback: None\nInventory: None\n";
        expect(
            "Task: x\n\nStep1: [End]\n",
            3,
            "Subtask1",
            "expected `Subtask1",
        );
        expect("Task: x\n\nSubtask2: [End]\n", 3, "Subtask1", "number 1");
        expect(
            "Task: x\n\nSubtask1 [End]\n",
            3,
            "Subtask1",
            "expected `Subtask1:`",
        );
        expect(
            &format!("Task: x\n\nSubtask1: [Jump, sofa]\n{block}"),
            3,
            "Subtask1",
            "not an action",
        );
        expect(
            &format!("Task: x\n\nSubtask1: [Put, apple]\n{block}"),
            3,
            "Subtask1",
            "argument",
        );
        expect(
            &format!("Task: x\n\nSubtask1: Go to fridge\n{block}"),
            3,
            "Subtask1",
            "brackets",
        );
        expect(
            &format!("Task: x\n\nSubtask1: [Go to, fridge] PixNav\n{block}"),
            3,
            "Subtask1",
            "(Model)",
        );
        expect(
            "Task: x\n\nSubtask1: [Go to, fridge] (PixNav)\nAnalysis: a\nInventory: None\n\nSubtask2: [End]\n",
            5,
            "Feedback",
            "missing before",
        );
        expect(
            "Task: x\n\nSubtask1: [Go to, fridge] (PixNav)\nAnalysis: a\nFeedback: None\n\nSubtask2: [End]\n",
            5,
            "Inventory",
            "missing",
        );
        expect(
            "Task: x\n\nSubtask1: [Go to, fridge] (PixNav)\nFeedback: None\nAnalysis: a\nInventory: None\n\nSubtask2: [End]\n",
            4,
            "Analysis",
            "missing before",
        );
        expect(
            &format!(
                "Task: x\n\nSubtask1: [Go to, fridge] (PixNav)\n{block}Analysis: again\n\nSubtask2: [End]\n"
            ),
            7,
            "Analysis",
            "repeated",
        );
        expect(
            &format!(
                "Task: x\n\nSubtask1: [Go to, fridge] (PixNav)\n{block}Note: hi\n\nSubtask2: [End]\n"
            ),
            7,
            "Note",
            "unexpected line",
        );
        expect(
            &format!("Task: x\n\nSubtask1: [Go to, fridge] (PixNav)\n{block}"),
            6,
            "Subtask2",
            "does not end with `[End]`",
        );
        expect(
            &format!("Task: x\n\nSubtask1: [End]\n\nSubtask2: [Go to, fridge] (PixNav)\n{block}"),
            5,
            "Subtask2",
            "after the `[End]`",
        );
        expect("Task: x\n", 1, "Subtask1", "does not end");
    }
}
