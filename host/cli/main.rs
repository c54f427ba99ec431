//! The `homie` command line: runs experiments, checks plugins, scenes and suites, and scores the
//! original EMMOE-100 runs. Everything it does is in the `homie` and `homie-emmoe` libraries;
//! this binary parses arguments, draws progress and maps failures to exit statuses (2: bad input,
//! 1: a failure while running or a negative verdict).

mod args;
mod check;
mod compare;
mod emmoe;
mod error;
mod experiment;
mod export;
mod plugins;
mod progress;
mod report;
mod shards;
mod skills;

use args::{Cli, Command, PluginsCommand, SkillsCommand};
use clap::Parser;
use error::CliError;
use homie::experiment::StartMode;
use tracing_subscriber::EnvFilter;

fn main() {
    tracing_subscriber::fmt()
        .with_env_filter(
            EnvFilter::try_from_env("HOMIE_LOG").unwrap_or_else(|_| EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    // Plugin panics are contained and recorded by the host; keep them out of the terminal.
    std::panic::set_hook(Box::new(|info| tracing::warn!("panic: {info}")));
    match dispatch(Cli::parse()) {
        Ok(text) => print_quietly(&text),
        Err(CliError::Failed(report)) => {
            print_quietly(&report);
            std::process::exit(1);
        }
        Err(CliError::Faulted { report, message }) => {
            print_quietly(&report);
            eprintln!("error: {message}");
            std::process::exit(3);
        }
        Err(error) => {
            eprintln!("error: {error}");
            std::process::exit(error.exit_code());
        }
    }
}

/// Prints `text` on standard output; a closed output (`homie run | head -2`) is no error: the
/// command's work is done and its files are written.
fn print_quietly(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|()| out.flush());
}

/// Runs the command; returns the text to print on success.
fn dispatch(cli: Cli) -> Result<String, CliError> {
    match cli.command {
        Command::Run {
            config,
            out,
            fresh,
            overwrite,
            shard,
            allow_faults,
            quiet,
            no_cache,
        } => {
            let start = match (fresh, overwrite) {
                (false, _) => StartMode::Resume,
                (true, false) => StartMode::Fresh,
                (true, true) => StartMode::Overwrite,
            };
            let options = experiment::RunOptions {
                start,
                shard,
                allow_faults,
                quiet,
                no_cache,
            };
            experiment::run(&config, out, options)
        }
        Command::Merge {
            dirs,
            out,
            allow_missing,
        } => shards::merge(&dirs, out, allow_missing),
        Command::Status { dir, json } => shards::status(&dir, json),
        Command::Compare { runs, json } => compare::compare_runs(&runs, json),
        Command::Export {
            format,
            run,
            out,
            style,
        } => export::export_run(&format, &run, &out, style.as_deref()),
        Command::Report { runs, out } => report::report_runs(&runs, out.as_deref()),
        Command::Emmoe { command } => emmoe::emmoe(command),
        Command::Play { task, config, out } => experiment::play(task, &config, out),
        Command::Bench {
            config,
            repeat,
            workers,
        } => experiment::bench(&config, repeat, workers),
        Command::Validate {
            paths,
            solve,
            out,
            seed,
            quiet,
        } => check::validate(paths, solve, &out, seed, quiet),
        Command::Skills {
            command: SkillsCommand::Bench(args),
        } => skills::bench(args),
        Command::Plugins {
            command: PluginsCommand::List { config },
        } => plugins::plugins_table(config.as_deref()),
        Command::Plugins {
            command:
                PluginsCommand::BuildWasm {
                    crate_dir,
                    out,
                    target_dir,
                },
        } => plugins::build_wasm(&crate_dir, out, target_dir),
        Command::Conformance {
            plugin,
            config,
            json,
            episodes,
            p99_ms,
        } => check::conformance(&plugin, config, json, episodes, p99_ms),
    }
}
