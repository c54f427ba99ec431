//! The `homie` binary.

use clap::Parser;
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
    let cli = homie::cli::Cli::parse();
    match homie::cli::run(cli) {
        Ok(text) => print!("{text}"),
        Err(homie::cli::CliError::Failed(report)) => {
            print!("{report}");
            std::process::exit(1);
        }
        Err(error) => {
            eprintln!("error: {error}");
            std::process::exit(error.exit_code());
        }
    }
}
