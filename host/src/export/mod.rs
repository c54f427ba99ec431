//! Training data from a run's committed journals (EMMOE.md §4): supervised fine-tuning samples,
//! one per successful subtask ([`sft`]), and preference pairs, a failed round and its successful
//! re-plan ([`dpo`]), written as JSON lines in the layout a trainer reads.
//!
//! Every export reads the journals (the one source of truth) one at a time, in journal-name
//! order, so the same run gives the same bytes; and it counts every round it leaves out, by
//! reason, so nothing is dropped silently.

pub mod dpo;
pub mod emmoe;
pub mod records;
pub mod sft;
mod turns;
pub(crate) mod writer;

use crate::experiment::merge::MergeError;
use crate::experiment::records::{inside_journals, journal_lines, journal_paths};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::str::FromStr;
pub use turns::{Trial, Turn};

/// What to export.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// One sample per successful subtask.
    Sft,
    /// One pair per failed round whose re-plan succeeded.
    Dpo,
    /// The run in EMMOE-100's original layout ([`emmoe`]), for its scorers.
    Emmoe,
}

/// How the records are laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Chat `messages` with `system`, `user` and `assistant` roles (OpenAI's fine-tuning format;
    /// for DPO, TRL's conversational form).
    OpenAi,
    /// LLaMA-Factory's ShareGPT layout (`conversations` of `human` and `gpt` turns, a `system`
    /// field), with a `dataset_info.json` entry beside the file (SFT only).
    ShareGpt,
    /// The original benchmark's folders and files (EMMOE only).
    Original,
    /// TRL's standard preference form: `prompt`, `chosen`, `rejected` as plain text (DPO only).
    Trl,
    /// EMMOE's own SFT sample (LLaVA style): `id`, the round's four first-person views as
    /// `image` (paths relative to the run directory, front, left, back, right) and the
    /// `conversations`; rounds the run rendered no views for are left out (SFT only).
    Llava,
}

/// A format or style name that is not one of homie's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} `{name}` (expected one of: {expected})")]
pub struct UnknownName {
    what: &'static str,
    name: String,
    expected: &'static str,
}

impl FromStr for Format {
    type Err = UnknownName;
    fn from_str(name: &str) -> Result<Format, UnknownName> {
        match name {
            "sft" => Ok(Format::Sft),
            "dpo" => Ok(Format::Dpo),
            "emmoe" => Ok(Format::Emmoe),
            _ => Err(UnknownName {
                what: "export format",
                name: name.to_string(),
                expected: "sft, dpo, emmoe",
            }),
        }
    }
}

impl FromStr for Style {
    type Err = UnknownName;
    fn from_str(name: &str) -> Result<Style, UnknownName> {
        match name {
            "openai" => Ok(Style::OpenAi),
            "sharegpt" => Ok(Style::ShareGpt),
            "trl" => Ok(Style::Trl),
            "llava" => Ok(Style::Llava),
            "original" => Ok(Style::Original),
            _ => Err(UnknownName {
                what: "export style",
                name: name.to_string(),
                expected: "openai, sharegpt, llava, trl, original",
            }),
        }
    }
}

impl Format {
    /// The style used when none is asked for.
    pub fn default_style(self) -> Style {
        match self {
            Format::Sft => Style::OpenAi,
            Format::Dpo => Style::Trl,
            Format::Emmoe => Style::Original,
        }
    }
}

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The run directory or a journal could not be read.
    #[error(transparent)]
    Read(#[from] MergeError),
    /// The style does not apply to the format.
    #[error(
        "the style {style:?} does not apply to {format:?} (sft: openai, sharegpt, llava; dpo: trl, \
         openai; emmoe: original)"
    )]
    Style {
        /// The format asked for.
        format: Format,
        /// The style asked for.
        style: Style,
    },
    /// The output could not be written.
    #[error(transparent)]
    Write(#[from] writer::WriteError),
    /// The output would lie among the run's journals.
    #[error("{}: inside the run's journals/ folder, which holds journals only", .0.display())]
    IntoJournals(PathBuf),
    /// The output folder holds something already.
    #[error("{}: exists and is not an empty folder; choose another --out", .0.display())]
    Occupied(PathBuf),
}

/// What an export wrote and what it left out.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportReport {
    /// The file written.
    pub out: PathBuf,
    /// Records written.
    pub records: usize,
    /// Journals read.
    pub trials: usize,
    /// Rounds left out, by reason.
    pub skipped: BTreeMap<String, usize>,
    /// Other files written (LLaMA-Factory's `dataset_info.json`).
    pub also: Vec<PathBuf>,
}

/// Exports `run`'s committed journals as `format` in `style` to `out`.
pub fn export(
    run: &Path,
    format: Format,
    style: Style,
    out: &Path,
) -> Result<ExportReport, ExportError> {
    let valid = matches!(
        (format, style),
        (Format::Sft, Style::OpenAi | Style::ShareGpt | Style::Llava)
            | (Format::Dpo, Style::Trl | Style::OpenAi)
            | (Format::Emmoe, Style::Original)
    );
    if !valid {
        return Err(ExportError::Style { format, style });
    }
    if inside_journals(run, out) {
        return Err(ExportError::IntoJournals(out.to_path_buf()));
    }
    if format == Format::Emmoe {
        return emmoe::export(run, out);
    }
    let paths = journal_paths(run)?;
    let mut file = writer::Whole::create(out)?;
    let mut skipped = BTreeMap::new();
    let mut records = 0;
    for path in &paths {
        let lines = journal_lines(path)?;
        let trial = Trial::of(&lines).map_err(|message| MergeError::Unreadable {
            path: path.clone(),
            message: message.to_string(),
        })?;
        for (reason, count) in &trial.skipped {
            *skipped.entry(reason.to_string()).or_insert(0) += count;
        }
        let lines = match format {
            Format::Sft => sft::records(&trial, style, run, &mut skipped),
            Format::Dpo => dpo::records(&trial, style, &mut skipped),
            Format::Emmoe => Vec::new(),
        };
        for line in lines {
            file.line(&line)?;
            records += 1;
        }
    }
    file.finish()?;
    let mut also = Vec::new();
    if (format, style) == (Format::Sft, Style::ShareGpt) {
        also.push(sft::write_dataset_info(out)?);
    }
    Ok(ExportReport {
        out: out.to_path_buf(),
        records,
        trials: paths.len(),
        skipped,
        also,
    })
}
