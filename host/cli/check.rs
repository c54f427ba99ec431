//! The commands that check things: `validate` (scenes, tasks, suites, configurations) and
//! `conformance` (plugins).

use crate::error::CliError;
use crate::progress::Progress;
use std::path::{Path, PathBuf};

/// `homie validate`: checks files; with `--solve` the oracle runs every task.
pub(crate) fn validate(
    paths: Vec<PathBuf>,
    solve: bool,
    out: &Path,
    seed: u64,
    quiet: bool,
) -> Result<String, CliError> {
    use homie::validate::solve::{NEEDED, TRIALS};
    let paths = if paths.is_empty() {
        vec![PathBuf::from("scenes/suite.toml")]
    } else {
        paths
    };
    let report = homie::validate::validate(&paths);
    let mut text = report.render();
    let mut passed = report.passed();
    if solve && passed {
        let mut progress = Progress::new(!quiet);
        progress.print_trials = false;
        let results =
            homie::validate::solve::solve(report.loaded.clone(), seed, out, &mut progress)?;
        let unsolved: Vec<String> = results
            .iter()
            .filter(|r| r.successes < NEEDED)
            .map(|r| format!("{} ({}/{})", r.task, r.successes, r.trials))
            .collect();
        let imperfect = results.iter().filter(|r| r.successes < r.trials).count();
        text.push_str(&format!(
            "oracle: {} of {} tasks solved in at least {NEEDED} of {TRIALS} trials ({imperfect} below {TRIALS}/{TRIALS}); run directory {}\n",
            results.len() - unsolved.len(),
            results.len(),
            out.display()
        ));
        if !unsolved.is_empty() {
            text.push_str(&format!("unsolved: {}\n", unsolved.join(", ")));
            passed = false;
        }
    }
    if passed {
        Ok(text)
    } else {
        Err(CliError::Failed(text))
    }
}

/// `homie conformance`: the battery on one plugin, a table (and a JSON report).
pub(crate) fn conformance(
    plugin: &str,
    config: Option<PathBuf>,
    json: Option<PathBuf>,
    episodes: u32,
    p99_ms: f64,
) -> Result<String, CliError> {
    let config = config
        .map(|path| homie::experiment::config::load(&path))
        .transpose()
        .map_err(|e| CliError::Input(e.to_string()))?;
    let mut subject =
        homie::conformance::load_subject(plugin, config.as_ref()).map_err(CliError::Input)?;
    let budgets = homie::conformance::Budgets {
        episodes,
        p99_ms,
        ..homie::conformance::Budgets::default()
    };
    let report = homie::conformance::check(&mut subject, &budgets);
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&report).unwrap_or_default();
        std::fs::write(&path, text + "\n")
            .map_err(|e| CliError::Run(format!("cannot write {}: {e}", path.display())))?;
    }
    if report.passed {
        Ok(report.table())
    } else {
        Err(CliError::Failed(report.table()))
    }
}
