//! `homie skills bench`: the skill benchmark, with a progress bar, as a table or JSON.

use crate::args::BenchArgs;
use crate::error::CliError;
use homie::experiment::Experiment;
use homie::skillbench::{BENCH_ACTIONS, BenchOptions, action_key, render, run_bench};
use homie::world::Profile;
use homie_plugin_api::{GraspModel, ObservationMode};
use indicatif::{ProgressBar, ProgressStyle};

/// The benchmarked action called `name` (`go_to`, …), or an error naming `option`.
fn bench_action(option: &str, name: &str) -> Result<homie_plugin_api::Action, CliError> {
    BENCH_ACTIONS
        .into_iter()
        .find(|a| action_key(*a) == name)
        .ok_or_else(|| {
            let known: Vec<String> = BENCH_ACTIONS.into_iter().map(action_key).collect();
            CliError::Input(format!(
                "{option}: unknown action (known: {})",
                known.join(", ")
            ))
        })
}

/// Runs the benchmark and returns the report to print.
pub(crate) fn bench(args: BenchArgs) -> Result<String, CliError> {
    let mut experiment = Experiment::load(&args.config)?;
    if let Some(name) = &args.profile {
        let profile = Profile::named(name).ok_or_else(|| {
            CliError::Input(format!(
                "--profile: unknown profile (known: {})",
                Profile::names()
            ))
        })?;
        experiment.config = experiment.config.with_profile(profile);
    }
    for binding in &args.skills {
        let (action, skill) = binding.split_once('=').ok_or_else(|| {
            CliError::Input("--skill: must be ACTION=SKILL, e.g. go_to=explore".to_string())
        })?;
        let action = bench_action("--skill", action)?;
        experiment.config = experiment.config.with_skill(action, skill).ok_or_else(|| {
            CliError::Input(format!(
                "--skill: unknown skill (built-in skills: {}; or name a [plugins.*] entry)",
                homie_skills::SKILL_NAMES.join(", ")
            ))
        })?;
    }
    let mut actions = Vec::new();
    for name in &args.actions {
        let action = bench_action("--action", name)?;
        if !actions.contains(&action) {
            actions.push(action);
        }
    }
    let options = BenchOptions {
        per_action: args.episodes,
        actions: if actions.is_empty() {
            BENCH_ACTIONS.to_vec()
        } else {
            actions
        },
    };
    let directory = args.out.unwrap_or_else(|| {
        let name = format!("{}-skills", experiment.config.name());
        experiment.config.output().join(name)
    });
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(0)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {pos}/{len} episodes  {elapsed_precise} (eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let started = std::time::Instant::now();
    let report = run_bench(&experiment, &options, &directory, &mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();
    let report = report?;
    if args.json {
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| CliError::Run(format!("cannot encode the report: {e}")))?;
        return Ok(format!("{text}\n"));
    }
    let episodes: u64 = report.actions.iter().map(|a| a.episodes).sum();
    let seconds = started.elapsed().as_secs_f64();
    let grasp = match report.world.grasp {
        GraspModel::Magic => "magic",
        GraspModel::Physical => "physical",
    };
    let noise = if report.world.noise.is_none() {
        "no noise"
    } else {
        "noise"
    };
    let observation = report.world.observation.name();
    let mut notes = String::new();
    if report.world.observation == ObservationMode::Perception {
        for action in &report.actions {
            if action.observation == ObservationMode::Privileged {
                notes.push_str(&format!(
                    "note: {} does not take the perception observation: it ran on privileged \
                     state\n",
                    action.skill
                ));
            }
        }
    }
    Ok(format!(
        "\nskill benchmark: episode set v{}, {} episodes per action, seed {}, {observation}, \
         {grasp} grasp, {noise}\n\n{}{notes}\nrun directory: {}  ({episodes} episodes in {seconds:.1} s: {:.1} \
         episodes/s)\n",
        report.version,
        report.per_action,
        report.seed,
        render(&report.actions),
        directory.display(),
        episodes as f64 / seconds.max(1e-9),
    ))
}
