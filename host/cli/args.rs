//! The command line's arguments (clap).

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// homie: an EMMOE-style benchmark host for embodied mobile manipulation.
#[derive(Debug, Parser)]
#[command(name = "homie", version, about)]
pub(crate) struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub(crate) enum Command {
    /// Run an experiment and print its metrics. A run directory that holds trials of the same
    /// setup (its fingerprint in `manifest.json`) is resumed: only the trials not yet committed
    /// run, and the run is scored from every committed journal; another setup is refused.
    Run {
        /// The experiment configuration.
        #[arg(default_value = "config.toml")]
        config: PathBuf,
        /// Run directory (default: `<experiment.output>/<experiment.name>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Start afresh instead of resuming; refused while committed trials are there, unless
        /// `--overwrite` is given too.
        #[arg(long)]
        fresh: bool,
        /// With `--fresh`: remove the committed trials of the run directory first.
        #[arg(long, requires = "fresh")]
        overwrite: bool,
        /// Run only the K-th of N interleaved slices of the (task, trial) pairs (K from 1),
        /// into `<run directory>/shards/K-of-N/`; `auto/N` takes K from the scheduler
        /// (`SLURM_ARRAY_TASK_ID`, `JOB_COMPLETION_INDEX` or `HQ_TASK_ID`, counted from 0).
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Exit with status 0 even when plugin faults aborted trials (status 3 otherwise), as a
        /// sweep over untrusted plugins may want.
        #[arg(long)]
        allow_faults: bool,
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
    /// Merge the shards of one experiment (`homie run --shard K/N`) into its run directory:
    /// the same bytes an unsharded run writes. Refuses shards of different setups, a trial
    /// committed twice with different bytes, and (exit status 2) missing trials, each listed.
    Merge {
        /// Shard directories, or one run directory whose `shards/` to merge.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The merged run directory (default: the run directory the shards are in).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Score the trials there are when some are missing, and list the missing ones in
        /// `metrics.json`.
        #[arg(long)]
        allow_missing: bool,
    },
    /// Compare runs of the same tasks and trials (each after the first against the first), from
    /// their committed journals: per metric the difference with a paired bootstrap interval by
    /// task, McNemar's exact test of SR, and the tasks that flip. Refuses runs that do not hold
    /// the same trials, naming the mismatch (exit status 2).
    Compare {
        /// Run directories: the baseline first.
        #[arg(required = true, num_args = 2..)]
        runs: Vec<PathBuf>,
        /// Print the comparisons as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Export a run's committed journals as training data: `sft`, one sample per successful
    /// subtask (styles `openai`, the default; `sharegpt` for LLaMA-Factory, with its
    /// dataset_info.json entry; `llava`, EMMOE's sample with the round's four views);
    /// `dpo`, one pair per failed round whose re-plan succeeded
    /// (styles `trl`, the default, and `openai`, TRL's conversational form); `emmoe`, the
    /// original benchmark's layout (exp/, data/, name_dict.txt) for `homie emmoe score` and
    /// the authors' notebooks. Says how many rounds it left out and why.
    Export {
        /// `sft`, `dpo` or `emmoe`.
        format: String,
        /// The run directory.
        run: PathBuf,
        /// The JSON-lines file to write (`emmoe`: the folder, new or empty).
        #[arg(long)]
        out: PathBuf,
        /// The layout: `openai`, `sharegpt`, `llava` (sft); `trl`, `openai` (dpo); `original`
        /// (emmoe).
        #[arg(long)]
        style: Option<String>,
    },
    /// Write one self-contained HTML report of one or more run directories, from their
    /// committed journals: configuration and manifest, the metric tables with their intervals,
    /// charts, error tables, a sortable and filterable task table whose outcomes open each
    /// trial's journal, and with several runs the comparison of each with the first.
    Report {
        /// Run directories (at most 26), shown side by side; the first is the baseline.
        #[arg(required = true, num_args = 1..)]
        runs: Vec<PathBuf>,
        /// The HTML file to write (default: report.html in the first run directory).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Show a run directory's progress: trials committed, missing and aborted per task, the
    /// shards found with their progress, and the run's fingerprint.
    Status {
        /// The run directory.
        dir: PathBuf,
        /// Print the status as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Work with the original EMMOE-100 benchmark's files.
    Emmoe {
        /// What to do.
        #[command(subcommand)]
        command: EmmoeCommand,
    },
    /// Benchmark skills apart from the planner loop.
    Skills {
        /// What to do.
        #[command(subcommand)]
        command: SkillsCommand,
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
pub(crate) enum EmmoeCommand {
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

/// `homie skills …`.
#[derive(Debug, Subcommand)]
pub(crate) enum SkillsCommand {
    /// Run each bound skill on a generated, versioned episode set per action drawn from the
    /// configuration's scenes, under its `[world]` setting and limits, and report success rates
    /// with 95 % Wilson intervals, SPL, time to success, collisions, contact impulses, limit
    /// violations and drops, per action, stratum and scene. Journals go to the run directory.
    Bench(BenchArgs),
}

/// The arguments of `homie skills bench`.
#[derive(Debug, Args)]
pub(crate) struct BenchArgs {
    /// The configuration whose skills, scenes, setting and seed to use.
    #[arg(default_value = "config.toml")]
    pub config: PathBuf,
    /// Episodes per action.
    #[arg(long, default_value_t = homie::skillbench::DEFAULT_EPISODES,
          value_parser = clap::value_parser!(u32).range(1..=i64::from(homie::skillbench::MAX_EPISODES)))]
    pub episodes: u32,
    /// Only these actions (`go_to`, `pick`, `put`, `open`, `close`; repeatable; default all).
    #[arg(long = "action")]
    pub actions: Vec<String>,
    /// The execution profile instead of the configuration's (`emmoe`, `realistic`,
    /// `perception`).
    #[arg(long)]
    pub profile: Option<String>,
    /// Bind an action to another skill than the configuration's, as `ACTION=SKILL` (a built-in
    /// skill or a `[plugins.*]` entry; repeatable), e.g. `go_to=explore`.
    #[arg(long = "skill", value_name = "ACTION=SKILL")]
    pub skills: Vec<String>,
    /// Run directory (default: `<experiment.output>/<experiment.name>-skills`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the report as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Do not draw a progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// `homie plugins …`.
#[derive(Debug, Subcommand)]
pub(crate) enum PluginsCommand {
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
