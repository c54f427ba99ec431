//! `keypath.json`: a JSON list of keypaths, each a list of bracket strings such as
//! `"[Put, short_can, kitchen_drawer]"`, each ending in `"[End]"`.
//!
//! [`read_keypaths`] checks the JSON shape and keeps every string verbatim with its line (the
//! reference-compatible scorer needs the raw text); [`Keypaths::parse_path`] reads one keypath
//! into [`Subtask`]s (actions case-insensitive, names as written).

use super::Problem;
use super::json::{Mark, marks};
use homie_plugin_api::{Action, Subtask};
use std::path::{Path, PathBuf};

/// One node of a keypath, verbatim.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyNode {
    /// The string as written, e.g. `[Go to, fridge]`.
    pub raw: String,
    /// Line of the string in the file.
    pub line: usize,
}

/// A read `keypath.json`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Keypaths {
    /// The file.
    pub file: PathBuf,
    /// The keypaths, verbatim.
    pub paths: Vec<Vec<KeyNode>>,
    /// Line where each keypath's `[` is.
    pub lines: Vec<usize>,
}

/// Reads the text of `file`: a non-empty JSON list of non-empty lists of strings.
pub fn read_keypaths(file: &Path, text: &str) -> Result<Keypaths, Problem> {
    let keypaths = read_keypaths_lenient(file, text)?;
    if keypaths.paths.is_empty() {
        return Err(Problem::new(
            file,
            1,
            "keypath",
            "the list of keypaths is empty",
        ));
    }
    if let Some(i) = keypaths.paths.iter().position(Vec::is_empty) {
        return Err(Problem::new(
            file,
            keypaths.lines.get(i).copied().unwrap_or(1),
            format!("keypath[{i}]"),
            "the keypath is empty",
        ));
    }
    Ok(keypaths)
}

/// Like [`read_keypaths`], but empty lists are accepted (the reference notebooks score them as
/// task progress 0 rather than failing).
pub(crate) fn read_keypaths_lenient(file: &Path, text: &str) -> Result<Keypaths, Problem> {
    let values: Vec<Vec<String>> = serde_json::from_str(text).map_err(|e| {
        Problem::new(
            file,
            e.line(),
            "keypath",
            format!("expected a JSON list of lists of strings: {e}"),
        )
    })?;
    let mut lines: Vec<usize> = Vec::new();
    let mut string_lines: Vec<usize> = Vec::new();
    for mark in marks(text) {
        match mark {
            Mark::Array { depth: 2, offset } => lines.push(super::line_of(text, offset)),
            Mark::Str { offset, .. } => string_lines.push(super::line_of(text, offset)),
            Mark::Array { .. } => {}
        }
    }
    let mut strings = string_lines.into_iter();
    let mut paths = Vec::new();
    for (i, path) in values.into_iter().enumerate() {
        let start = lines.get(i).copied().unwrap_or(1);
        paths.push(
            path.into_iter()
                .map(|raw| KeyNode {
                    raw,
                    line: strings.next().unwrap_or(start),
                })
                .collect(),
        );
    }
    Ok(Keypaths {
        file: file.to_path_buf(),
        paths,
        lines,
    })
}

impl Keypaths {
    /// Every keypath that parses, each subtask passed through `resolve`, which reports what it
    /// notices through the callback it is given (located here at that node); a keypath that
    /// does not parse is reported with `; {dropped}` appended and left out.
    pub(crate) fn resolved(
        &self,
        problems: &mut Vec<Problem>,
        dropped: &str,
        mut resolve: impl FnMut(&Subtask, &mut dyn FnMut(String)) -> Subtask,
    ) -> Vec<Vec<Subtask>> {
        let mut keypaths = Vec::new();
        for i in 0..self.paths.len() {
            match self.parse_path(i) {
                Ok(path) => {
                    let nodes = self.paths.get(i).map_or(&[][..], Vec::as_slice);
                    let resolved = path
                        .iter()
                        .enumerate()
                        .map(|(j, subtask)| {
                            let line = nodes.get(j).map_or(0, |n| n.line);
                            resolve(subtask, &mut |message| {
                                problems.push(Problem::new(
                                    &self.file,
                                    line,
                                    format!("keypath[{i}][{j}]"),
                                    message,
                                ));
                            })
                        })
                        .collect();
                    keypaths.push(resolved);
                }
                Err(problem) => problems.push(Problem {
                    message: format!("{}; {dropped}", problem.message),
                    ..problem
                }),
            }
        }
        keypaths
    }

    /// Keypath `i` as subtasks, names as written. Every node must be bracket notation with a
    /// known action (any letter case) and the right number of arguments; `[End]` must come last
    /// and only there.
    pub fn parse_path(&self, i: usize) -> Result<Vec<Subtask>, Problem> {
        let Some(nodes) = self.paths.get(i) else {
            return Err(Problem::new(
                &self.file,
                0,
                format!("keypath[{i}]"),
                "no such keypath",
            ));
        };
        let mut out: Vec<Subtask> = Vec::new();
        for (j, node) in nodes.iter().enumerate() {
            let field = format!("keypath[{i}][{j}]");
            let subtask = Subtask::parse_bracket(&node.raw).map_err(|e| {
                Problem::new(
                    &self.file,
                    node.line,
                    &field,
                    format!("`{}`: {e}", node.raw),
                )
            })?;
            if subtask.action == Action::End && j + 1 != nodes.len() {
                return Err(Problem::new(
                    &self.file,
                    node.line,
                    &field,
                    "`[End]` before the end of the keypath",
                ));
            }
            out.push(subtask);
        }
        if out.last().map(|s| s.action) != Some(Action::End) {
            let line = nodes.last().map_or(0, |n| n.line);
            return Err(Problem::new(
                &self.file,
                line,
                format!("keypath[{i}]"),
                "the keypath does not end with `[End]`",
            ));
        }
        Ok(out)
    }

    /// Every keypath that parses, with a problem for each one that does not.
    pub fn parsed(&self) -> (Vec<Vec<Subtask>>, Vec<Problem>) {
        let mut good = Vec::new();
        let mut bad = Vec::new();
        for i in 0..self.paths.len() {
            match self.parse_path(i) {
                Ok(path) => good.push(path),
                Err(problem) => bad.push(problem),
            }
        }
        (good, bad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "[\n  [\"[Go to, fridge]\", \"[open, fridge]\",\n   \"[End]\"],\n  [\"[Put, short_can, kitchen_drawer]\", \"[End]\"]\n]\n";

    fn read(text: &str) -> Result<Keypaths, Problem> {
        read_keypaths(Path::new("keypath.json"), text)
    }

    #[test]
    fn good_file_keeps_raw_text_and_lines() {
        let k = read(GOOD).expect("valid");
        assert_eq!(k.paths.len(), 2);
        assert_eq!(k.paths[0][1].raw, "[open, fridge]");
        assert_eq!(
            k.paths[0].iter().map(|n| n.line).collect::<Vec<_>>(),
            [2, 2, 3]
        );
        assert_eq!(k.paths[1][0].line, 4);
        assert_eq!(k.lines, [2, 4]);
        let (good, bad) = k.parsed();
        assert!(bad.is_empty());
        assert_eq!(
            good[0],
            [
                Subtask::new(Action::GoTo, "fridge"),
                Subtask::new(Action::Open, "fridge"),
                Subtask::end()
            ]
        );
        assert_eq!(good[1][0], Subtask::put("short_can", "kitchen_drawer"));
    }

    fn expect_read(text: &str, line: usize, field: &str, part: &str) {
        let e = read(text).expect_err("malformed");
        assert_eq!((e.line, e.field.as_str()), (line, field), "{e}");
        assert!(e.message.contains(part), "{e}");
        assert_eq!(e.file, Path::new("keypath.json"));
    }

    fn expect_path(text: &str, i: usize, line: usize, field: &str, part: &str) {
        let k = read(text).expect("shape is fine");
        let e = k.parse_path(i).expect_err("malformed keypath");
        assert_eq!((e.line, e.field.as_str()), (line, field), "{e}");
        assert!(e.message.contains(part), "{e}");
    }

    #[test]
    fn malformed_files_name_line_and_field() {
        expect_read("[\n [\"[End]\"],\n]\n", 3, "keypath", "JSON");
        expect_read("{\"a\": 1}", 1, "keypath", "list of lists");
        expect_read("[\n [\"[End]\", 3]\n]", 2, "keypath", "list of lists");
        expect_read("[]", 1, "keypath", "empty");
        expect_read("[\n [\"[End]\"],\n []\n]", 3, "keypath[1]", "empty");
        expect_path(
            "[\n [\"[Go to, fridge]\",\n  \"[Jump, sofa]\", \"[End]\"]\n]",
            0,
            3,
            "keypath[0][1]",
            "not an action",
        );
        expect_path(
            "[[\"[Go to, fridge]\"],\n [\"[Put, apple]\", \"[End]\"]]",
            1,
            2,
            "keypath[1][0]",
            "argument",
        );
        expect_path(
            "[[\"Go to, fridge\", \"[End]\"]]",
            0,
            1,
            "keypath[0][0]",
            "brackets",
        );
        expect_path(
            "[[\"[Go to, fridge]\",\n \"[Pick, apple]\"]]",
            0,
            2,
            "keypath[0]",
            "does not end",
        );
        expect_path(
            "[[\"[End]\",\n \"[Pick, apple]\", \"[End]\"]]",
            0,
            1,
            "keypath[0][0]",
            "before the end",
        );
    }

    #[test]
    fn parsed_keeps_the_good_keypaths() {
        let k = read("[[\"[Go to, fridge]\"],\n [\"[Go to, sofa]\", \"[End]\"]]").expect("shape");
        let (good, bad) = k.parsed();
        assert_eq!(good.len(), 1);
        assert_eq!(bad.len(), 1);
        assert_eq!(bad[0].field, "keypath[0]");
    }
}
