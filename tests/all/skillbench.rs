//! The skill benchmark end to end: reproducible bytes, a report derived from the journals, the
//! built-in skills succeeding in EMMOE's setting, and the command line's refusals.

use crate::homie;
use homie::experiment::Experiment;
use homie::skillbench::{BenchOptions, BenchReport, EpisodeJournal, Outcome, run_bench};
use homie_plugin_api::ObservationMode;
use std::path::Path;

/// Episodes per action: enough for every action to run in several scenes, few enough to be quick.
const EPISODES: u32 = 4;

fn bench(dir: &Path) -> BenchReport {
    let experiment =
        Experiment::load(&homie_tests::root().join("config.toml")).expect("bundled config");
    let options = BenchOptions {
        per_action: EPISODES,
        ..BenchOptions::default()
    };
    run_bench(&experiment, &options, dir, &mut |_, _| {}).expect("runs")
}

/// Every file of a run directory with its bytes, by relative path.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for sub in ["", "journals"] {
        for entry in std::fs::read_dir(dir.join(sub)).expect("lists") {
            let path = entry.expect("entry").path();
            if path.is_file() {
                let name = path
                    .strip_prefix(dir)
                    .expect("inside")
                    .display()
                    .to_string();
                out.push((name, std::fs::read(&path).expect("reads")));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn the_benchmark_is_reproducible_and_its_report_comes_from_its_journals() {
    let dir = tempfile::tempdir().expect("tempdir");
    let report = bench(&dir.path().join("a"));
    bench(&dir.path().join("b"));
    let (a, b) = (files(&dir.path().join("a")), files(&dir.path().join("b")));
    assert_eq!(
        a.len(),
        3 + 5 * EPISODES as usize,
        "config, episodes, report, journals"
    );
    assert_eq!(a, b, "the same configuration and seed give the same bytes");
    let journals: Vec<EpisodeJournal> = a
        .iter()
        .filter(|(name, _)| name.starts_with("journals/"))
        .map(|(_, bytes)| serde_json::from_slice(bytes).expect("a journal"))
        .collect();
    for action in &report.actions {
        let ran: Vec<&EpisodeJournal> = journals
            .iter()
            .filter(|j| j.episode.action == action.action)
            .collect();
        let successes = ran
            .iter()
            .filter(|j| matches!(&j.outcome, Outcome::Ran { measures, .. } if measures.success))
            .count() as u64;
        let rate = action.success.expect("episodes ran");
        assert_eq!(
            (rate.successes, rate.n + action.invalid),
            (successes, ran.len() as u64)
        );
        assert!(rate.low <= rate.rate && rate.rate <= rate.high);
        // EMMOE's setting: privileged, exact, the magic grasp; the built-ins must do well.
        assert!(
            rate.successes > 0,
            "no {} succeeded: {action:?}",
            action.action
        );
    }
    let written: BenchReport =
        serde_json::from_slice(&std::fs::read(dir.path().join("a/skills.json")).expect("report"))
            .expect("json");
    assert_eq!(written, report);
}

#[test]
fn the_command_prints_a_table_and_refuses_bad_options_with_status_2() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = homie_tests::root().join("config.toml");
    let config = config.to_str().expect("utf-8 path");
    let out = dir.path().join("run");
    let out = out.to_str().expect("utf-8 path");
    let run = homie(&[
        "skills",
        "bench",
        config,
        "--episodes",
        "2",
        "--action",
        "open",
        "--quiet",
        "--out",
        out,
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let table = String::from_utf8_lossy(&run.stdout);
    assert!(table.contains("Open (open)"), "{table}");
    assert!(table.contains("95% interval"), "{table}");
    for (flag, value) in [
        ("--profile", "perfect"),
        ("--action", "fly"),
        ("--episodes", "0"),
    ] {
        let refused = homie(&[
            "skills", "bench", config, flag, value, "--quiet", "--out", out,
        ]);
        assert_eq!(refused.status.code(), Some(2), "{flag} {value}");
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert!(stderr.contains(flag.trim_start_matches('-')), "{stderr}");
    }
}

/// The bundled experiment with `action` (its `[skills]` key) bound to the Python example
/// `script` (given `args` after it) as the process plugin `plugin`, written as its own
/// configuration in `dir`.
fn reference_config(
    dir: &Path,
    action: &str,
    plugin: &str,
    script: &str,
    args: &[&str],
) -> std::path::PathBuf {
    let root = homie_tests::root();
    let text = format!(
        "[experiment]\nname = {plugin:?}\ntasks = [{tasks:?}]\nseed = 2025\noutput = {out:?}\n\n\
         [planner]\nname = \"oracle\"\n\n[skills]\n{action} = {plugin:?}\n\n\
         [plugins.{plugin}]\nkind = \"process\"\ncommand = \"python3\"\nargs = [{script:?}{args}]\n",
        tasks = root.join("scenes/tasks").display().to_string(),
        out = dir.display().to_string(),
        script = root
            .join("plugin-api/python/examples")
            .join(script)
            .display()
            .to_string(),
        args = args.iter().map(|a| format!(", {a:?}")).collect::<String>(),
    );
    let path = dir.join(format!("{plugin}.toml"));
    std::fs::write(&path, text).expect("writes");
    path
}

/// A reference policy: the process plugin `plugin` running the Python example `script` with
/// `args`.
struct Reference<'a> {
    plugin: &'a str,
    script: &'a str,
    args: &'a [&'a str],
}

/// [`reference_scores_clearly_below_skill`] against the bundled configuration's own skill.
fn reference_scores_clearly_below(
    action: homie_plugin_api::Action,
    plugin: &str,
    script: &str,
    episodes: u32,
    profile: Option<homie::world::Profile>,
) {
    let reference = Reference {
        plugin,
        script,
        args: &[],
    };
    reference_scores_clearly_below_skill(action, &reference, None, episodes, profile);
}

/// Benchmarks `action` on `episodes` episodes with the reference plugin and with the built-in
/// skill (`built_in`, or the bundled configuration's), under `profile` (the configuration's own
/// setting when `None`), and checks that the reference's interval lies wholly below the
/// built-in's; the built-in's report.
fn reference_scores_clearly_below_skill(
    action: homie_plugin_api::Action,
    reference: &Reference<'_>,
    built_in: Option<&str>,
    episodes: u32,
    profile: Option<homie::world::Profile>,
) -> homie::skillbench::ActionReport {
    let Reference {
        plugin,
        script,
        args,
    } = *reference;
    let dir = tempfile::tempdir().expect("tempdir");
    let options = BenchOptions {
        per_action: episodes,
        actions: vec![action],
    };
    let run = |config: &Path, out: &str, skill: Option<&str>| {
        let mut experiment = Experiment::load(config).expect("config");
        if let Some(profile) = profile {
            experiment.config = experiment.config.with_profile(profile);
        }
        if let Some(skill) = skill {
            experiment.config = experiment
                .config
                .with_skill(action, skill)
                .expect("built in");
        }
        let report =
            run_bench(&experiment, &options, &dir.path().join(out), &mut |_, _| {}).expect("runs");
        report.actions[0].clone()
    };
    let key = homie::skillbench::action_key(action);
    let reference = run(
        &reference_config(dir.path(), &key, plugin, script, args),
        "reference",
        None,
    );
    let built_in = run(
        &homie_tests::root().join("config.toml"),
        "built-in",
        built_in,
    );
    assert_eq!(reference.skill, plugin);
    // Both took the setting's observation (a skill that cannot is given privileged state).
    assert_eq!(reference.observation, built_in.observation);
    let (low, high) = (
        reference.success.expect("ran"),
        built_in.success.expect("ran"),
    );
    assert_eq!(low.n, high.n, "the same episodes");
    assert!(
        low.clearly_below(&high),
        "{plugin} {low:?} against the built-in {high:?}"
    );
    built_in
}

#[test]
fn a_straight_line_go_to_scores_clearly_below_the_built_in_navigation() {
    let action = homie_plugin_api::Action::GoTo;
    reference_scores_clearly_below(action, "py-go-to", "go_to_skill.py", 40, None);
}

#[test]
fn a_centroid_pick_scores_clearly_below_the_built_in_pick() {
    let action = homie_plugin_api::Action::Pick;
    reference_scores_clearly_below(action, "centroid-pick", "centroid_pick_skill.py", 100, None);
}

#[test]
fn with_fingers_too_a_centroid_pick_scores_clearly_below_the_built_in_pick() {
    let action = homie_plugin_api::Action::Pick;
    let profile = Some(homie::world::Profile::Realistic);
    reference_scores_clearly_below(
        action,
        "centroid-pick",
        "centroid_pick_skill.py",
        200,
        profile,
    );
}

#[test]
fn a_put_that_lets_go_over_the_middle_scores_clearly_below_the_built_in_put() {
    let action = homie_plugin_api::Action::Put;
    reference_scores_clearly_below(action, "drop-put", "drop_put_skill.py", 60, None);
}

#[test]
fn a_straight_pull_scores_clearly_below_the_built_in_open() {
    let action = homie_plugin_api::Action::Open;
    reference_scores_clearly_below(action, "straight-pull", "straight_pull_skill.py", 60, None);
}

#[test]
fn with_fingers_on_the_handle_too_a_straight_pull_scores_clearly_below_the_built_in_open() {
    let action = homie_plugin_api::Action::Open;
    let profile = Some(homie::world::Profile::Realistic);
    reference_scores_clearly_below(
        action,
        "straight-pull",
        "straight_pull_skill.py",
        100,
        profile,
    );
}

#[test]
fn with_fingers_on_the_handle_a_straight_push_scores_clearly_below_the_built_in_close() {
    let action = homie_plugin_api::Action::Close;
    let profile = Some(homie::world::Profile::Realistic);
    reference_scores_clearly_below(
        action,
        "straight-pull",
        "straight_pull_skill.py",
        120,
        profile,
    );
}

#[test]
fn under_perception_a_centroid_pick_scores_clearly_below_look_pick() {
    let action = homie_plugin_api::Action::Pick;
    let reference = Reference {
        plugin: "centroid-pick",
        script: "centroid_pick_skill.py",
        args: &["--perception"],
    };
    let profile = Some(homie::world::Profile::Perception);
    let built_in =
        reference_scores_clearly_below_skill(action, &reference, Some("look_pick"), 100, profile);
    assert_eq!(built_in.observation, ObservationMode::Perception);
}
