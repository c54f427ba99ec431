//! # homie-emmoe
//!
//! The original EMMOE-100 benchmark files: importing its tasks into homie's task format and
//! scoring runs of the original system (`docs/emmoe.md`). A dataset tool beside the runtime: it
//! depends on the plugin API and the metrics only, never on the simulator.
//!
//! The original layout:
//!
//! ```text
//! EMMOE-100/data/{train,test}/<id>/info.txt       task text and expert demonstration
//! EMMOE-100/data/{train,test}/<id>/keypath.json   keypaths
//! hab-mobile-manipulation/name_dict.txt           aliases (groups of `canonical:` / `a/b/c` / blank)
//! exp/<model>/<id>/<trial>/conversation.json      one saved run: a JSON list, one string per round
//! ```
//!
//! - [`import()`] writes homie task files and an alias table from `data/` and `name_dict.txt`.
//! - [`score()`] scores one model's runs (`exp/<model>`) in one of two [`ScoreMode`]s:
//!   [`ScoreMode::Corrected`] reads each trajectory properly and scores it with `homie-metrics`
//!   (the definitions of `docs/emmoe.md` §3); [`ScoreMode::ReferenceCompatible`] reproduces the
//!   authors' published notebooks exactly, quirks included. The module documentation of
//!   [`score`](mod@score) lists every difference.
//!
//! Nothing here panics on input: unreadable inputs are an [`EmmoeError`]; malformed or unknown
//! entries are [`Problem`]s (file, line, field, message) collected in the reports.

pub mod conversation;
mod corrected;
pub mod import;
pub mod info;
mod json;
pub mod keypath;
pub mod names;
mod reference;
pub mod score;

pub use conversation::{
    HistoryEntry, RawRound, ReferenceStep, Round, output_subtask, parse_history, parse_round,
    read_conversation, reference_history,
};
pub use corrected::{Runs, records};
pub use import::{ImportReport, import, render_import};
pub use info::{ExpertStep, Info, parse_info, reference_expert_length};
pub use keypath::{KeyNode, Keypaths, read_keypaths};
pub use names::{AliasGroup, NameDict, Resolution, SharedAlias};
pub use score::{ScoreMode, ScoreReport, SplitScore, UnknownScoreMode, render_table, score};

use serde::Serialize;
use std::fmt;
use std::path::{Path, PathBuf};

/// Something wrong in one input file, located by file, line and field. Problems are collected in
/// the reports; they never stop an import or a scoring run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, thiserror::Error)]
pub struct Problem {
    /// The file.
    pub file: PathBuf,
    /// 1-based line, 0 when the problem concerns the file (or folder) as a whole.
    pub line: usize,
    /// The field or element concerned (`Subtask3`, `Historical Execution`, `keypath`, …); empty
    /// when the whole file is at fault.
    pub field: String,
    /// What is wrong, and what was done about it.
    pub message: String,
}

impl Problem {
    /// A problem at `line` of `file`.
    pub fn new(
        file: impl Into<PathBuf>,
        line: usize,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Problem {
        Problem {
            file: file.into(),
            line,
            field: field.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if self.line > 0 {
            write!(f, ":{}", self.line)?;
        }
        if !self.field.is_empty() {
            write!(f, ": field `{}`", self.field)?;
        }
        write!(f, ": {}", self.message)
    }
}

/// Why an import or a scoring run could not be done at all.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EmmoeError {
    /// An input file or folder cannot be read.
    #[error("{}: cannot read: {message}", path.display())]
    Read {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's reason.
        message: String,
    },
    /// An output file or folder cannot be written.
    #[error("{}: cannot write: {message}", path.display())]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's reason.
        message: String,
    },
    /// The data folder has neither a `train` nor a `test` folder.
    #[error("{}: no `train` or `test` folder (expected EMMOE-100/data)", path.display())]
    NoData {
        /// The data folder given.
        path: PathBuf,
    },
}

/// `train` or `test`, EMMOE-100's two splits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Split {
    /// Tasks 1–90.
    Train,
    /// Tasks 91–100.
    Test,
}

impl Split {
    /// The folder and split name.
    pub fn as_str(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Test => "test",
        }
    }

    /// The split of a task id by the original's rule: 1–90 is train, everything else test.
    pub fn of_id(id: i64) -> Split {
        if (1..=90).contains(&id) {
            Split::Train
        } else {
            Split::Test
        }
    }
}

/// Task ids of each attribute in EMMOE-100, as listed in the authors' `plw_sr.ipynb` (their
/// "typical" is homie's `short-horizon`, their "human style" homie's `human-style`).
const ATTRIBUTE_IDS: [(&str, &[u32]); 5] = [
    (
        "short-horizon",
        &[2, 7, 9, 19, 24, 27, 28, 31, 46, 47, 49, 60, 61, 70, 91, 92],
    ),
    (
        "long-horizon",
        &[
            1, 3, 4, 5, 6, 8, 10, 11, 12, 13, 14, 15, 16, 17, 18, 20, 21, 22, 23, 25, 26, 29, 30,
            32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43, 44, 45, 48, 50, 51, 52, 53, 54, 55, 56,
            57, 58, 59, 62, 63, 64, 65, 66, 67, 68, 69, 71, 72, 73, 74, 75, 76, 77, 78, 79, 80, 81,
            82, 83, 84, 85, 86, 87, 88, 89, 90, 93, 94, 95, 96, 97, 98, 99, 100,
        ],
    ),
    ("open-ended", &[20, 22, 44, 69, 76, 77, 96, 97, 98]),
    (
        "logical",
        &[
            1, 2, 3, 4, 12, 14, 15, 17, 18, 19, 20, 23, 26, 27, 34, 37, 38, 40, 42, 43, 44, 45, 52,
            55, 56, 57, 59, 62, 64, 68, 69, 71, 72, 73, 75, 76, 77, 80, 81, 83, 84, 85, 86, 87, 88,
            94, 96, 98, 100,
        ],
    ),
    (
        "human-style",
        &[
            1, 2, 3, 4, 5, 6, 8, 11, 12, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 26, 27, 29, 33,
            34, 36, 37, 38, 40, 41, 42, 43, 44, 45, 49, 51, 52, 53, 54, 55, 56, 57, 59, 61, 62, 63,
            64, 66, 68, 69, 71, 72, 73, 75, 76, 77, 79, 80, 82, 83, 84, 85, 86, 87, 88, 91, 94, 96,
            97, 98, 100,
        ],
    ),
];

/// The homie attributes (see [`homie_metrics::ATTRIBUTES`]) of EMMOE-100 task `id`, in the order
/// of that list; empty for ids outside 1–100.
pub fn attributes_of(id: i64) -> Vec<String> {
    ATTRIBUTE_IDS
        .iter()
        .filter(|(_, ids)| u32::try_from(id).is_ok_and(|id| ids.contains(&id)))
        .map(|(name, _)| name.to_string())
        .collect()
}

/// Reads a whole file as text, or says why not.
pub(crate) fn read_text(path: &Path) -> Result<String, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    String::from_utf8(bytes).map_err(|e| format!("not UTF-8 text ({e})"))
}

/// The entries of a folder (names and paths), sorted the way ids sort: numeric names by value
/// first, then everything else by name.
pub(crate) fn sorted_entries(dir: &Path) -> Result<Vec<(String, PathBuf)>, String> {
    let mut entries: Vec<(String, PathBuf)> = std::fs::read_dir(dir)
        .map_err(|e| e.to_string())?
        .filter_map(|entry| entry.ok())
        .map(|entry| {
            (
                entry.file_name().to_string_lossy().into_owned(),
                entry.path(),
            )
        })
        .collect();
    entries.sort_by_key(|(a, _)| id_order(a));
    Ok(entries)
}

/// Sort key putting numeric names first, by value.
fn id_order(name: &str) -> (u8, i64, String) {
    match parse_id(name) {
        Some(n) => (0, n, name.to_string()),
        None => (1, 0, name.to_string()),
    }
}

/// A task or trial id as the original reads it (`int(name)`): optional sign, ASCII digits,
/// surrounding whitespace allowed.
pub(crate) fn parse_id(name: &str) -> Option<i64> {
    let trimmed = name.trim();
    let digits = trimmed
        .strip_prefix('+')
        .or_else(|| trimmed.strip_prefix('-'))
        .unwrap_or(trimmed);
    if digits.is_empty() || !digits.chars().all(|c| c.is_ascii_digit()) {
        return None;
    }
    trimmed.parse().ok()
}

/// 1-based line of a byte offset in `text`.
pub(crate) fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()
        .get(..end)
        .map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count())
        + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attribute_lists_match_the_published_counts() {
        let count = |name: &str| {
            (1..=100)
                .filter(|&id| attributes_of(id).iter().any(|a| a == name))
                .count()
        };
        assert_eq!(count("short-horizon"), 16);
        assert_eq!(count("long-horizon"), 84);
        assert_eq!(count("open-ended"), 9);
        assert_eq!(count("logical"), 49);
        assert_eq!(count("human-style"), 70);
        for id in 1..=100 {
            let attributes = attributes_of(id);
            let short = attributes.iter().any(|a| a == "short-horizon");
            let long = attributes.iter().any(|a| a == "long-horizon");
            assert!(short != long, "task {id} must be exactly one of short/long");
            for a in &attributes {
                assert!(homie_metrics::ATTRIBUTES.contains(&a.as_str()), "{a}");
            }
        }
        assert!(attributes_of(0).is_empty());
        assert!(attributes_of(101).is_empty());
        assert_eq!(attributes_of(91), ["short-horizon", "human-style"]);
    }

    #[test]
    fn ids_split_and_parse_like_the_original() {
        assert_eq!(Split::of_id(1), Split::Train);
        assert_eq!(Split::of_id(90), Split::Train);
        assert_eq!(Split::of_id(91), Split::Test);
        assert_eq!(Split::of_id(0), Split::Test);
        assert_eq!(parse_id("007"), Some(7));
        assert_eq!(parse_id(" 12 "), Some(12));
        assert_eq!(parse_id("12a"), None);
        assert_eq!(parse_id(""), None);
        assert_eq!(parse_id("-"), None);
    }

    #[test]
    fn problems_display_file_line_and_field() {
        let p = Problem::new("a/info.txt", 3, "Subtask2", "bad");
        assert_eq!(p.to_string(), "a/info.txt:3: field `Subtask2`: bad");
        let p = Problem::new("a/info.txt", 0, "", "cannot read");
        assert_eq!(p.to_string(), "a/info.txt: cannot read");
        assert_eq!(line_of("a\nb\nc", 2), 2);
        assert_eq!(line_of("a\nb\nc", 99), 3);
    }
}
