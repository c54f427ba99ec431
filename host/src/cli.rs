//! The `homie` command line.

use crate::experiment::{Experiment, ExperimentError, RunObserver, TrialReport};
use clap::{Parser, Subcommand};
use homie_metrics::{TrialScore, render_table};
use indicatif::{ProgressBar, ProgressStyle};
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
        /// Neither read nor write the `llm` planner's response cache: every ask goes to the
        /// endpoint.
        #[arg(long)]
        no_cache: bool,
    },
    /// Run the conformance battery on a plugin: a built-in one, a `[plugins.*]` entry of
    /// `--config`, or a plugin's own `plugin.toml`. Exits with status 1 when a check fails.
    Conformance {
        /// The plugin's name, or the path of its `plugin.toml`.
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
    /// Play a task yourself: you are the planner. Each round shows what the robot observes, the
    /// feedback and the inventory, and reads one subtask typed at the prompt (`[Pick, apple]`);
    /// the skills execute it. Prompts go to standard error; the trial's result to standard output.
    Play {
        /// The task id (default: the configuration's first task).
        task: Option<String>,
        /// The configuration whose tasks, skills and limits to use.
        #[arg(long, default_value = "config.toml")]
        config: PathBuf,
        /// Run directory (default: `<experiment.output>/play`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Measure an experiment's speed: run it `--repeat` times (journals go to a temporary
    /// directory) and report the median wall time, trials per second and physics steps per
    /// second.
    Bench {
        /// The experiment configuration.
        #[arg(default_value = "config.toml")]
        config: PathBuf,
        /// Runs to take the median of.
        #[arg(long, default_value_t = 3)]
        repeat: u32,
        /// Trials at once (default: the configuration's `workers`).
        #[arg(long)]
        workers: Option<u32>,
    },
    /// Check scenes, task files, suite declarations and configurations: names resolve, keypaths
    /// and expert paths are executable and reach the goals, counts match the suite. Exits with
    /// status 1 when a problem is found.
    Validate {
        /// Files or task directories (default: the bundled suite, scenes/suite.toml).
        paths: Vec<PathBuf>,
        /// Also run the oracle planner with the built-in skills on every task (3 trials each)
        /// and list the tasks it finishes in fewer than 2.
        #[arg(long)]
        solve: bool,
        /// Run directory of the `--solve` run.
        #[arg(long, default_value = "runs/validate")]
        out: PathBuf,
        /// Seed of the `--solve` run.
        #[arg(long, default_value_t = 2025)]
        seed: u64,
        /// Do not draw a progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Work with the original EMMOE-100 benchmark's files.
    Emmoe {
        /// What to do.
        #[command(subcommand)]
        command: EmmoeCommand,
    },
    /// Inspect plugins.
    Plugins {
        /// What to do with them.
        #[command(subcommand)]
        command: PluginsCommand,
    },
}

/// `homie emmoe …`.
#[derive(Debug, Subcommand)]
pub enum EmmoeCommand {
    /// Turn EMMOE-100's `info.txt` + `keypath.json` files into homie task files, and its alias
    /// file into an alias table. Problems are listed with file and line; none is dropped silently.
    Import {
        /// The `EMMOE-100/data` folder (holding `train/` and `test/`).
        #[arg(long)]
        data: PathBuf,
        /// The original alias file (`name_dict.txt`).
        #[arg(long)]
        names: PathBuf,
        /// Where to write `tasks/train.toml`, `tasks/test.toml` and `aliases.toml`.
        #[arg(long)]
        out: PathBuf,
    },
    /// Score the original system's runs (`exp/<MODEL>/<task>/<trial>/conversation.json`).
    Score {
        /// One model's run folder, `exp/<MODEL>`.
        #[arg(long)]
        exp: PathBuf,
        /// The `EMMOE-100/data` folder.
        #[arg(long)]
        data: PathBuf,
        /// The original alias file (`name_dict.txt`).
        #[arg(long)]
        names: PathBuf,
        /// Reproduce the authors' published notebooks exactly, quirks included (default: the
        /// corrected definitions).
        #[arg(long)]
        reference_compatible: bool,
        /// Print the report as one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
}

fn play(
    task: Option<String>,
    config: &std::path::Path,
    out: Option<PathBuf>,
) -> Result<String, CliError> {
    let mut experiment = Experiment::load(config)?;
    let chosen = match &task {
        Some(id) => experiment
            .tasks
            .iter()
            .find(|t| &t.id == id)
            .cloned()
            .ok_or_else(|| {
                CliError::Input(format!(
                    "no task `{id}` in the tasks of {}",
                    config.display()
                ))
            })?,
        None => experiment
            .tasks
            .first()
            .cloned()
            .ok_or_else(|| CliError::Input("the configuration has no tasks".to_string()))?,
    };
    experiment.tasks = vec![chosen];
    experiment.config = experiment
        .config
        .with_planner(homie_planners::interactive::NAME, Default::default())
        .with_trials(1)
        .with_workers(1);
    let directory = out.unwrap_or_else(|| experiment.config.output().join("play"));
    let summary = experiment.run(&directory, &mut crate::experiment::Silent)?;
    let lines: Vec<String> = summary.trials.iter().map(trial_line).collect();
    Ok(format!(
        "\n{}\nrun directory: {}\n",
        lines.join("\n"),
        summary.directory.display()
    ))
}

fn bench(config: &std::path::Path, repeat: u32, workers: Option<u32>) -> Result<String, CliError> {
    let mut experiment = Experiment::load(config)?;
    if let Some(workers) = workers {
        experiment.config = experiment.config.with_workers(workers);
    }
    let mut runs = Vec::new();
    for run in 0..repeat.max(1) {
        let directory =
            std::env::temp_dir().join(format!("homie-bench-{}-{run}", std::process::id()));
        let summary = experiment.run(&directory, &mut crate::experiment::Silent);
        let _ = std::fs::remove_dir_all(&directory);
        let summary = summary?;
        let steps: u64 = summary.trials.iter().map(|t| t.physics_steps).sum();
        let physics: f64 = summary.trials.iter().map(|t| t.physics_seconds).sum();
        let busy: f64 = summary.trials.iter().map(|t| t.seconds).sum();
        runs.push((
            summary.seconds,
            summary.trials.len(),
            steps,
            physics / busy.max(1e-9),
        ));
    }
    runs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (seconds, trials, steps, physics_share) = runs[runs.len() / 2];
    let seconds_max = runs.last().map_or(seconds, |r| r.0);
    Ok(format!(
        "{trials} trials on {} workers, {} runs\n\
         wall time      median {seconds:.2} s (min {:.2} s, max {seconds_max:.2} s)\n\
         trials/s       {:.1}\n\
         physics steps  {steps} ({:.0} steps/s; physics stepping {:.0} % of trial time)\n",
        experiment.workers().min(trials.max(1)),
        runs.len(),
        runs[0].0,
        trials as f64 / seconds.max(1e-9),
        steps as f64 / seconds.max(1e-9),
        physics_share * 100.0
    ))
}

fn validate(
    paths: Vec<PathBuf>,
    solve: bool,
    out: &std::path::Path,
    seed: u64,
    quiet: bool,
) -> Result<String, CliError> {
    use crate::validate::solve::{NEEDED, TRIALS};
    let paths = if paths.is_empty() {
        vec![PathBuf::from("scenes/suite.toml")]
    } else {
        paths
    };
    let report = crate::validate::validate(&paths);
    let mut text = report.render();
    let mut passed = report.passed();
    if solve && passed {
        let mut progress = Progress::new(!quiet);
        progress.print_trials = false;
        let results =
            crate::validate::solve::solve(report.loaded.clone(), seed, out, &mut progress)?;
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

fn emmoe(command: EmmoeCommand) -> Result<String, CliError> {
    use homie_emmoe::{EmmoeError, ScoreMode};
    let failure = |error: EmmoeError| match error {
        EmmoeError::Write { .. } => CliError::Run(error.to_string()),
        _ => CliError::Input(error.to_string()),
    };
    match command {
        EmmoeCommand::Import { data, names, out } => homie_emmoe::import(&data, &names, &out)
            .map(|report| homie_emmoe::render_import(&report))
            .map_err(failure),
        EmmoeCommand::Score {
            exp,
            data,
            names,
            reference_compatible,
            json,
        } => {
            let mode = if reference_compatible {
                ScoreMode::ReferenceCompatible
            } else {
                ScoreMode::Corrected
            };
            let report = homie_emmoe::score(&exp, &data, &names, mode).map_err(failure)?;
            if json {
                serde_json::to_string_pretty(&report)
                    .map(|text| text + "\n")
                    .map_err(|e| CliError::Run(format!("cannot encode the report: {e}")))
            } else {
                Ok(homie_emmoe::render_table(&report))
            }
        }
    }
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
    /// Build a WebAssembly guest crate (`cargo build --release --target
    /// wasm32-unknown-unknown`) and turn it into a component ready for `kind = "wasm"`.
    BuildWasm {
        /// The guest crate's directory (holding its Cargo.toml).
        crate_dir: PathBuf,
        /// Where to write the component (default: `<crate name>.wasm` in the current directory).
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// Cargo target directory for the guest build (default: the guest crate's own).
        #[arg(long)]
        target_dir: Option<PathBuf>,
    },
}

/// `homie plugins build-wasm`.
#[cfg(feature = "wasm")]
fn build_wasm(
    crate_dir: &std::path::Path,
    out: Option<PathBuf>,
    target_dir: Option<PathBuf>,
) -> Result<String, CliError> {
    let out =
        homie_wasm::guest::build_component(crate_dir, &[], target_dir.as_deref(), out.as_deref())
            .map_err(|e| CliError::Run(e.to_string()))?;
    Ok(format!(
        "component {} ({} bytes, sha256 {})\n",
        out.display(),
        std::fs::metadata(&out).map_or(0, |m| m.len()),
        crate::plugins::file_sha256(&out).unwrap_or_default()
    ))
}

/// `homie plugins build-wasm` without WebAssembly support.
#[cfg(not(feature = "wasm"))]
fn build_wasm(
    _crate_dir: &std::path::Path,
    _out: Option<PathBuf>,
    _target_dir: Option<PathBuf>,
) -> Result<String, CliError> {
    Err(CliError::Input(
        "this homie was built without WebAssembly support (cargo feature `wasm`)".to_string(),
    ))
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
    let mut rows = vec![plugin_row(
        "name",
        "transport",
        "kind",
        "version",
        "api",
        "actions",
    )];
    for planner in crate::plugins::builtin_planners() {
        rows.push(plugin_row(
            planner.name,
            "builtin",
            "planner",
            planner.version,
            &homie_plugin_api::API_VERSION.to_string(),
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
        for (name, spec) in config.plugins() {
            let transport = spec.transport.kind();
            let described = spec
                .open(None)
                .map_err(|e| e.to_string())
                .and_then(|plugin| plugin.describe());
            rows.push(match described {
                Ok(found) => plugin_row(
                    name,
                    transport,
                    found.role.as_str(),
                    &found.version,
                    &found.api_version.to_string(),
                    &found.actions_text(),
                ),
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
            ExperimentError::RunDir(_)
            | ExperimentError::Cache { .. }
            | ExperimentError::Worker(_) => CliError::Run(error.to_string()),
        }
    }
}

/// Progress on the terminal: a bar (when drawn) and one line per finished trial.
struct Progress {
    bar: ProgressBar,
    /// Print a line per trial (above the bar when one is drawn).
    print_trials: bool,
}

impl Progress {
    /// Progress with a bar when `bar` is set (else a line per trial only).
    fn new(bar: bool) -> Progress {
        let bar = if bar {
            ProgressBar::new(0)
        } else {
            ProgressBar::hidden()
        };
        bar.set_style(
            ProgressStyle::with_template(
                "{bar:30} {pos}/{len} trials  {elapsed_precise} (eta {eta})  {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Progress {
            bar,
            print_trials: true,
        }
    }
}

impl RunObserver for Progress {
    fn started(&mut self, trials: usize) {
        self.bar.set_length(trials as u64);
    }

    fn trial_finished(&mut self, report: &TrialReport) {
        let record = &report.record;
        self.bar
            .set_message(format!("{} #{}", record.task_id, record.trial + 1));
        if self.print_trials {
            let line = trial_line(report);
            if self.bar.is_hidden() {
                println!("{line}");
            } else {
                self.bar.println(line);
            }
        }
        self.bar.inc(1);
    }

    fn finished(&mut self) {
        self.bar.finish_and_clear();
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
    let usage = record.usage.map_or(String::new(), |u| {
        format!(
            "  {} tokens  planner {:.1} s",
            u.prompt_tokens + u.completion_tokens,
            u.latency_ms / 1000.0
        )
    });
    format!(
        "{:<10} trial {}  {:<8} TP {:.2}  rounds {:>2}  {}  {:.1} s{usage}",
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
        Command::Run {
            config,
            out,
            quiet,
            no_cache,
        } => {
            let mut experiment = Experiment::load(&config)?;
            experiment.response_cache = !no_cache;
            let directory = out.unwrap_or_else(|| experiment.default_directory());
            let summary = experiment.run(&directory, &mut Progress::new(!quiet))?;
            let steps: u64 = summary.trials.iter().map(|t| t.physics_steps).sum();
            let seconds = summary.seconds.max(1e-9);
            let cache = summary.llm_cache.map_or(String::new(), |c| {
                format!(
                    "response cache: {} of {} asks answered from {}\n",
                    c.hits,
                    c.hits + c.misses,
                    experiment.llm_cache_dir().display()
                )
            });
            Ok(format!(
                "\n{}\n{cache}run directory: {}  ({} trials in {:.1} s on {} workers: {:.1} trials/s, \
                 {:.0} physics steps/s)\n",
                render_table(&summary.metrics),
                summary.directory.display(),
                summary.trials.len(),
                summary.seconds,
                experiment.workers().min(summary.trials.len().max(1)),
                summary.trials.len() as f64 / seconds,
                steps as f64 / seconds
            ))
        }
        Command::Emmoe { command } => emmoe(command),
        Command::Play { task, config, out } => play(task, &config, out),
        Command::Bench {
            config,
            repeat,
            workers,
        } => bench(&config, repeat, workers),
        Command::Validate {
            paths,
            solve,
            out,
            seed,
            quiet,
        } => validate(paths, solve, &out, seed, quiet),
        Command::Plugins {
            command: PluginsCommand::List { config },
        } => plugins_table(config.as_deref()),
        Command::Plugins {
            command:
                PluginsCommand::BuildWasm {
                    crate_dir,
                    out,
                    target_dir,
                },
        } => build_wasm(&crate_dir, out, target_dir),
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
