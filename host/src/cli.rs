//! The `homie` command line.

use crate::experiment::{Experiment, ExperimentError, TrialReport};
use clap::{Parser, Subcommand};
use homie_metrics::{TrialScore, render_table};
use std::path::PathBuf;

/// homie: an EMMOE-style benchmark host for embodied mobile manipulation.
#[derive(Debug, Parser)]
#[command(name = "homie", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run an experiment and print its metrics.
    Run {
        /// The experiment configuration.
        #[arg(default_value = "config.toml")]
        config: PathBuf,
        /// Run directory (default: `<experiment.output>/<experiment.name>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Do not draw a progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Run the conformance battery on a plugin: a built-in one, or a `[plugins.*]` entry of
    /// `--config`. Exits with status 1 when a check fails.
    Conformance {
        /// The plugin's name.
        plugin: String,
        /// A configuration declaring the plugin.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Also write the report as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Episodes for the memory-growth check.
        #[arg(long, default_value_t = 100)]
        episodes: u32,
        /// Latency budget: largest 99th percentile of one call, ms.
        #[arg(long, default_value_t = 20.0)]
        p99_ms: f64,
    },
    /// Inspect plugins.
    Plugins {
        /// What to do with them.
        #[command(subcommand)]
        command: PluginsCommand,
    },
}

/// `homie plugins …`.
#[derive(Debug, Subcommand)]
pub enum PluginsCommand {
    /// List the built-in plugins and those a configuration declares (each process plugin is
    /// started for its handshake).
    List {
        /// A configuration whose `[plugins.*]` entries to list as well.
        config: Option<PathBuf>,
    },
}

/// One row of `homie plugins list`.
fn plugin_row(
    name: &str,
    transport: &str,
    kind: &str,
    version: &str,
    api: &str,
    actions: &str,
) -> String {
    format!("{name:<16} {transport:<9} {kind:<8} {version:<9} {api:<5} {actions}")
}

fn actions_text(actions: &[homie_plugin_api::Action]) -> String {
    actions
        .iter()
        .map(|a| a.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The table of `homie plugins list`.
pub fn plugins_table(config: Option<&std::path::Path>) -> Result<String, CliError> {
    use homie_plugin_api::Planner;
    let mut rows = vec![plugin_row(
        "name",
        "transport",
        "kind",
        "version",
        "api",
        "actions",
    )];
    let planners: Vec<Box<dyn Planner>> = vec![
        Box::new(homie_planners::OraclePlanner::new()),
        Box::new(homie_planners::ScriptedPlanner::new(Vec::new())),
    ];
    for planner in planners {
        let info = planner.info();
        let name = info.name.to_lowercase();
        rows.push(plugin_row(
            &name,
            "builtin",
            "planner",
            &info.version,
            &info.api_version.to_string(),
            "plans",
        ));
    }
    for skill in homie_skills::builtin_skills() {
        let info = skill.info();
        rows.push(plugin_row(
            &info.name,
            "builtin",
            "skill",
            &info.version,
            &info.api_version.to_string(),
            &actions_text(&info.actions),
        ));
    }
    if let Some(path) = config {
        let config =
            crate::experiment::config::load(path).map_err(|e| CliError::Input(e.to_string()))?;
        for (name, entry) in &config.file.plugins {
            let transport = entry.kind.get_ref().as_str();
            let described = match config.process_plugin(name, 10.0) {
                Some(process) => crate::plugins::process::Connection::new(process)
                    .handshake_any()
                    .map_err(|e| e.to_string()),
                None => crate::plugins::native::describe(name, entry, &config)
                    .map_err(|e| e.to_string()),
            };
            rows.push(match described {
                Ok((kind, version, api, actions)) => {
                    plugin_row(name, transport, &kind, &version, &api, &actions)
                }
                Err(error) => plugin_row(
                    name,
                    transport,
                    "?",
                    "?",
                    "?",
                    &format!("unavailable: {error}"),
                ),
            });
        }
    }
    Ok(rows.join("\n") + "\n")
}

/// How a command failed: bad input (exit status 2) or a failure while running (exit status 1).
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A configuration, scene or task file is invalid.
    #[error("{0}")]
    Input(String),
    /// Running failed.
    #[error("{0}")]
    Run(String),
    /// The command ran and its verdict is negative (e.g. a conformance check failed); the text
    /// is the full report.
    #[error("{0}")]
    Failed(String),
}

impl CliError {
    /// The process exit status.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Run(_) | CliError::Failed(_) => 1,
        }
    }
}

impl From<ExperimentError> for CliError {
    fn from(error: ExperimentError) -> Self {
        match error {
            ExperimentError::Source(_)
            | ExperimentError::Plugin(_)
            | ExperimentError::NoTasks(_) => CliError::Input(error.to_string()),
            ExperimentError::Io { .. } => CliError::Run(error.to_string()),
        }
    }
}

/// One line per trial.
pub fn trial_line(report: &TrialReport) -> String {
    let record = &report.record;
    let score = TrialScore::of(record);
    let goal = match record.goal_satisfied {
        Some(true) => "goal met",
        Some(false) => "goal not met",
        None => "no goal",
    };
    let outcome = if let Some(reason) = &record.aborted {
        format!("aborted ({reason})")
    } else if score.success {
        "success".to_string()
    } else {
        "fail".to_string()
    };
    format!(
        "{:<10} trial {}  {:<8} TP {:.2}  rounds {:>2}  {}  {:.1} s",
        record.task_id,
        record.trial + 1,
        outcome,
        score.task_progress,
        record.rounds_used,
        goal,
        report.seconds
    )
}

/// Runs the command line; returns the text to print on success.
pub fn run(cli: Cli) -> Result<String, CliError> {
    match cli.command {
        Command::Run { config, out, quiet } => {
            let experiment = Experiment::load(&config)?;
            let directory = out.unwrap_or_else(|| experiment.default_directory());
            let summary = experiment.run(&directory, !quiet, |report, bar| {
                let line = trial_line(report);
                if bar.is_hidden() {
                    println!("{line}");
                } else {
                    bar.println(line);
                }
            })?;
            Ok(format!(
                "\n{}\nrun directory: {}  ({} trials in {:.1} s)\n",
                render_table(&summary.metrics),
                summary.directory.display(),
                summary.trials.len(),
                summary.seconds
            ))
        }
        Command::Plugins {
            command: PluginsCommand::List { config },
        } => plugins_table(config.as_deref()),
        Command::Conformance {
            plugin,
            config,
            json,
            episodes,
            p99_ms,
        } => {
            let config = config
                .map(|path| crate::experiment::config::load(&path))
                .transpose()
                .map_err(|e| CliError::Input(e.to_string()))?;
            let mut subject = crate::conformance::load_subject(&plugin, config.as_ref())
                .map_err(CliError::Input)?;
            let budgets = crate::conformance::Budgets {
                episodes,
                p99_ms,
                ..crate::conformance::Budgets::default()
            };
            let report = crate::conformance::check(&mut subject, &budgets);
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
    }
}
