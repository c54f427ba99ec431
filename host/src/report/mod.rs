//! `homie report`: one self-contained HTML file from one or more run directories' committed
//! journals (the one source of truth; `metrics.json` is not read, the metrics are scored
//! again).
//!
//! The page holds, per run, the configuration and manifest, the metric table with its
//! intervals, SR by attribute and by split, skill SR per action, the error tables, histograms
//! of rounds used and of task progress; a task table across the runs (sortable, filterable),
//! whose outcomes open each trial's journal rendering and link to its top-down picture; and,
//! with several runs, each later run compared with the first (`homie compare`'s figures).
//!
//! Nothing is fetched at view time: the CSS, the script and the SVG charts are inline, the
//! journal renderings are embedded gzip-compressed (the browser inflates them), and pictures
//! are linked relative to the report, so a report next to its runs can be moved with them.
//! The same runs give the same bytes.

mod archive;
pub mod charts;
mod journal_view;
mod links;
mod run;
mod view;

use crate::experiment::merge::MergeError;
use crate::experiment::records::inside_journals;
use crate::export::writer::{Whole, WriteError};
use archive::JournalArchive;
use minijinja::value::Serde;
use minijinja::{Environment, Value, context};
use run::RunData;
use std::path::{Path, PathBuf};

/// The most run directories one report shows side by side (they are lettered A to Z).
pub const MAX_REPORT_RUNS: usize = 26;

/// The report's file name when none is given: `report.html` in the first run directory.
pub const DEFAULT_REPORT_NAME: &str = "report.html";

/// The page template.
const PAGE: &str = "report.html";

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// No run directory, or more than [`MAX_REPORT_RUNS`].
    #[error("a report shows 1 to {MAX_REPORT_RUNS} run directories, not {0}")]
    RunCount(usize),
    /// A journal could not be read.
    #[error(transparent)]
    Read(#[from] MergeError),
    /// A run's file is missing or not what homie writes.
    #[error("{}: {message}", path.display())]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The report would be written where it must not be.
    #[error("{}: {message}", path.display())]
    Output {
        /// The report's path.
        path: PathBuf,
        /// Why not there.
        message: String,
    },
    /// A page could not be rendered (a defect of homie's templates).
    #[error("cannot render the report: {0}")]
    Template(String),
    /// A chart could not be drawn.
    #[error(transparent)]
    Chart(#[from] charts::ChartError),
    /// The report could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// What a report holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReportSummary {
    /// The file written.
    pub out: PathBuf,
    /// Runs shown.
    pub runs: usize,
    /// Trials read.
    pub trials: usize,
    /// The file's size.
    pub bytes: usize,
}

/// The letter of the `index`-th run of a report (A, B, …).
pub(crate) fn run_letter(index: usize) -> String {
    let letter = u8::try_from(index % MAX_REPORT_RUNS).unwrap_or(0);
    char::from(b'A' + letter).to_string()
}

/// The templates, the page's styles and script.
fn environment() -> Result<Environment<'static>, ReportError> {
    let mut env = Environment::new();
    env.add_template(PAGE, include_str!("templates/report.html"))
        .and_then(|()| {
            env.add_template(
                journal_view::TEMPLATE,
                include_str!("templates/journal.html"),
            )
        })
        .map_err(journal_view::template_error)?;
    Ok(env)
}

/// The folder a report at `out` is written into, canonical; it must exist.
fn report_folder(out: &Path) -> Result<PathBuf, ReportError> {
    let folder = match out.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    folder.canonicalize().map_err(|e| ReportError::Output {
        path: out.to_path_buf(),
        message: format!("its folder cannot be used: {e}"),
    })
}

/// The HTML of the report of `runs`, written into the folder `report_dir` (canonical; the
/// pictures are linked from there).
pub fn render(runs: &[PathBuf], report_dir: &Path) -> Result<(String, usize), ReportError> {
    if runs.is_empty() || runs.len() > MAX_REPORT_RUNS {
        return Err(ReportError::RunCount(runs.len()));
    }
    let env = environment()?;
    let mut archive = JournalArchive::new();
    let data = runs
        .iter()
        .enumerate()
        .map(|(index, path)| RunData::read(path, index, report_dir, &env, &mut archive))
        .collect::<Result<Vec<_>, _>>()?;
    let views = data
        .iter()
        .enumerate()
        .map(|(index, run)| view::RunView::of(run, index))
        .collect::<Result<Vec<_>, _>>()?;
    let trials: usize = data.iter().map(|run| run.records.len()).sum();
    let page = env
        .get_template(PAGE)
        .map_err(journal_view::template_error)?;
    let html = page
        .render(context! {
            version => env!("CARGO_PKG_VERSION"),
            runs => Value::from(Serde(&views)),
            total_trials => trials,
            comparisons => Value::from(Serde(view::comparisons(&data))),
            tasks => Value::from(Serde(view::task_rows(&data))),
            journals => archive.finish(),
            css => include_str!("templates/report.css"),
            js => include_str!("templates/report.js"),
        })
        .map_err(journal_view::template_error)?;
    Ok((html, trials))
}

/// Writes the report of the run directories `runs` to `out` (whole: a temporary file renamed
/// into place). `out` must not lie in a run's `journals/` folder.
pub fn write_report(runs: &[PathBuf], out: &Path) -> Result<ReportSummary, ReportError> {
    let folder = report_folder(out)?;
    if runs.iter().any(|run| inside_journals(run, out)) {
        return Err(ReportError::Output {
            path: out.to_path_buf(),
            message: "inside a run's journals/ folder, which holds journals only".to_string(),
        });
    }
    let (html, trials) = render(runs, &folder)?;
    let mut file = Whole::create(out)?;
    file.bytes(html.as_bytes())?;
    file.finish()?;
    Ok(ReportSummary {
        out: out.to_path_buf(),
        runs: runs.len(),
        trials,
        bytes: html.len(),
    })
}
