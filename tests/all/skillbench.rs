//! The skill benchmark end to end: reproducible bytes, a report derived from the journals, the
//! built-in skills succeeding in EMMOE's setting, and the command line's refusals.

use homie::experiment::Experiment;
use homie::skillbench::{BenchOptions, BenchReport, EpisodeJournal, Outcome, run_bench};
use std::path::Path;
use std::process::Command;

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

fn homie(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_homie"))
        .args(args)
        .output()
        .expect("homie runs")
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

/// The bundled experiment with Go to bound to the Python example `go_to_skill.py`, which drives
/// straight at the target without a map, as its own configuration in `dir`.
fn straight_line_config(dir: &Path) -> std::path::PathBuf {
    let root = homie_tests::root();
    let text = format!(
        "[experiment]\nname = \"straight\"\ntasks = [{tasks:?}]\nseed = 2025\noutput = {out:?}\n\n\
         [planner]\nname = \"oracle\"\n\n[skills]\ngo_to = \"py-go-to\"\n\n\
         [plugins.py-go-to]\nkind = \"process\"\ncommand = \"python3\"\nargs = [{script:?}]\n",
        tasks = root.join("scenes/tasks").display().to_string(),
        out = dir.display().to_string(),
        script = root
            .join("plugin-api/python/examples/go_to_skill.py")
            .display()
            .to_string(),
    );
    let path = dir.join("straight.toml");
    std::fs::write(&path, text).expect("writes");
    path
}

#[test]
fn a_straight_line_process_skill_scores_clearly_below_the_built_in_navigation() {
    let dir = tempfile::tempdir().expect("tempdir");
    let options = BenchOptions {
        per_action: 40,
        actions: vec![homie_plugin_api::Action::GoTo],
    };
    let go_to = |config: &Path, out: &str| {
        let experiment = Experiment::load(config).expect("config");
        let report =
            run_bench(&experiment, &options, &dir.path().join(out), &mut |_, _| {}).expect("runs");
        report.actions[0].clone()
    };
    let straight = go_to(&straight_line_config(dir.path()), "straight");
    let built_in = go_to(&homie_tests::root().join("config.toml"), "built-in");
    assert_eq!(straight.skill, "py-go-to");
    let (low, high) = (
        straight.success.expect("ran"),
        built_in.success.expect("ran"),
    );
    assert_eq!(low.n, high.n, "the same episodes");
    assert!(
        low.clearly_below(&high),
        "straight line {low:?} against the planner {high:?}"
    );
}
