//! The hostile-plugin battery: `homie run` (a process of its own, so its memory and threads are
//! its own) with a skill that misbehaves, over every transport where the misbehaviour can be
//! contained:
//!
//! - process: `hostile_skill.py`, bound to Open, misbehaving in one way per run;
//! - wasm: the fault fixture bound to Pick, trapping, looping, allocating without bound or
//!   answering far past the host's limit by the target it is given, all in one run;
//! - native (trusted code, so only a panic is contained): the panicking pick.
//!
//! Each case asserts the reason and feedback recorded for the hostile subtask, that a trial
//! without that action is byte-identical to a clean run's, that the host's peak resident memory
//! and thread count stay bounded, and that nothing the plugin started outlives the run.

use homie_tests::{artifacts, guests::guests, root};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The host's peak resident memory may not pass this, KiB.
const MAX_RSS_KIB: u64 = 100 * 1024;
/// Threads beyond twice the workers the host may run (the main thread, a plugin's three pipe
/// threads, the wasm epoch ticker, the progress bar).
const SPARE_THREADS: u64 = 8;
/// The name the panicking native pick reports.
const NATIVE_PANIC_NAME: &str = "panicky-pick";
/// The feedback of a subtask whose skill failed.
const TOO_DIFFICULT: &str = "the subtask is too difficult to perform";

/// The fixture of the process cases.
fn hostile_script() -> String {
    root()
        .join("tests/fixtures/plugins/hostile_skill.py")
        .display()
        .to_string()
}

/// A configuration running the tasks `only` once each, one worker, six rounds (enough for
/// t001's five, and few enough that a failing subtask is not retried for long), with `bindings`
/// (a `[skills]` table and its plugins) appended.
fn config(dir: &Path, name: &str, only: &[&str], bindings: &str) -> PathBuf {
    let text = format!(
        "[experiment]\nname = {name:?}\ntasks = [{:?}]\ntrials = 1\nseed = 7\nworkers = 1\n\
         only = {only:?}\noutput = {:?}\n\n[planner]\nname = \"oracle\"\n\n\
         [limits]\nmax_rounds = 6\n\n{bindings}",
        root().join("scenes/tasks").display().to_string(),
        dir.display().to_string()
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).expect("config");
    path
}

/// Open bound to `hostile_skill.py` misbehaving as `mode`, with `options` for its entry.
fn process_open(mode: &str, options: &str) -> String {
    format!(
        "[skills]\nopen = \"hostile\"\n\n[plugins.hostile]\nkind = \"process\"\n\
         command = \"python3\"\nargs = [{:?}, {mode:?}]\n{options}\n",
        hostile_script()
    )
}

/// Pick bound to a plugin of `kind` at `path`, with `options` for its entry.
fn pick_plugin(kind: &str, path: &Path, options: &str) -> String {
    format!(
        "[skills]\npick = \"hostile\"\n\n[plugins.hostile]\nkind = {kind:?}\npath = {:?}\n\
         {options}\n",
        path.display().to_string()
    )
}

/// What a run of the host used at its peak.
#[derive(Debug, Clone, Copy, Default)]
struct Peak {
    rss_kib: u64,
    threads: u64,
}

/// A number after `key` in a `/proc/<pid>/status` text.
fn status_field(status: &str, key: &str) -> Option<u64> {
    let line = status.lines().find(|l| l.starts_with(key))?;
    line[key.len()..].split_whitespace().next()?.parse().ok()
}

/// Runs `homie run CONFIG --allow-faults` (compiled components cached under `dir`), sampling
/// its memory and threads until it exits; asserts that it succeeded within the bounds.
fn run_sampled(dir: &Path, config: &Path) -> Peak {
    let started = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_homie"))
        .arg("run")
        .arg(config)
        .arg("--allow-faults")
        .env("XDG_CACHE_HOME", dir.join("cache"))
        // A backtrace's symbolisation reads the binary's debug information (150 MB for a debug
        // build): a cost the user opts into, not one a plugin imposes.
        .env("RUST_BACKTRACE", "0")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("homie starts");
    let mut peak = Peak::default();
    let status = loop {
        if let Ok(text) = std::fs::read_to_string(format!("/proc/{}/status", child.id())) {
            peak.rss_kib = peak.rss_kib.max(status_field(&text, "VmHWM:").unwrap_or(0));
            peak.threads = peak
                .threads
                .max(status_field(&text, "Threads:").unwrap_or(0));
        }
        if let Some(status) = child.try_wait().expect("waits") {
            break status;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let took = started.elapsed().as_secs_f64();
    eprintln!("{}: {peak:?} in {took:.1} s", config.display());
    assert!(status.success(), "{config:?}: {status}");
    assert!(peak.rss_kib < MAX_RSS_KIB, "{config:?}: {peak:?}");
    assert!(peak.threads <= 2 + SPARE_THREADS, "{config:?}: {peak:?}");
    assert!(
        config.with_extension("").join("metrics.json").is_file(),
        "{config:?}: no metrics.json"
    );
    peak
}

/// The journal of `task`'s trial in run `name`.
fn journal(dir: &Path, name: &str, task: &str) -> String {
    std::fs::read_to_string(
        dir.join(name)
            .join("journals")
            .join(format!("{task}-1.jsonl")),
    )
    .expect("a journal")
}

/// Asserts that `task`'s trial in run `name` recorded `reason` and gave `feedback`.
fn assert_failed_with(dir: &Path, name: &str, task: &str, reason: &str, feedback: &str) {
    let text = journal(dir, name, task);
    assert!(
        text.contains(reason),
        "{name} {task}: `{reason}` not recorded"
    );
    assert!(
        text.contains(feedback),
        "{name} {task}: `{feedback}` not given"
    );
    assert!(
        text.contains("\"aborted\":null"),
        "{name} {task}: the trial was aborted"
    );
}

/// Pids of live processes whose command line contains `needle` (zombies have none).
fn processes_running(needle: &str) -> Vec<u32> {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter_map(|entry| entry.file_name().to_str()?.parse::<u32>().ok())
        .filter(|pid| {
            std::fs::read(format!("/proc/{pid}/cmdline"))
                .is_ok_and(|line| String::from_utf8_lossy(&line).contains(needle))
        })
        .collect()
}

/// Asserts that no process with `needle` in its command line is left (SIGKILL takes a moment).
fn assert_none_left(needle: &str) {
    let deadline = Instant::now() + Duration::from_secs(5);
    let mut left = processes_running(needle);
    while !left.is_empty() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
        left = processes_running(needle);
    }
    assert!(left.is_empty(), "{} processes outlived the run", left.len());
}

/// Asserts that `task`'s trial in run `name` is byte for byte the clean run's, but for the line
/// of the system prompt's model list that names the hostile skill (`hostile`, bound to Pick).
fn assert_same_as_clean(dir: &Path, name: &str, task: &str, hostile: &str) {
    let journal = journal(dir, name, task).replace(&format!("- {hostile}: Pick"), "- pick: Pick");
    assert!(
        journal == self::journal(dir, "clean", task),
        "{name} {task}: the trial without a Pick changed"
    );
}

/// A clean run of `only` with the built-in skills, for the byte-for-byte comparisons.
fn clean_run(dir: &Path, only: &[&str]) {
    run_sampled(dir, &config(dir, "clean", only, ""));
}

/// A directory holding a clean run of `clean` (the trials the hostile runs are compared with),
/// or `None` where the battery cannot run (it samples `/proc`, so it needs Linux).
fn prepared(clean: &[&str]) -> Option<tempfile::TempDir> {
    if !Path::new("/proc/self/status").exists() {
        eprintln!("no /proc: the battery needs Linux");
        return None;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    clean_run(dir.path(), clean);
    Some(dir)
}

#[test]
fn every_hostile_process_skill_fails_only_its_subtask_within_bounds() {
    let Some(dir) = prepared(&["t001"]) else {
        return;
    };
    let dir = dir.path();
    let cases = [
        ("crash", "", "exited"),
        ("hang", "timeout_seconds = 0.3", "no answer within 0.3 s"),
        ("garbage", "", "invalid answer"),
        ("huge_line", "", "exceeds the limit of"),
        ("huge_reason", "", "exceeds the limit of 1048576 bytes"),
        ("stderr_flood", "", "flooded"),
        ("fork", "", "exited"),
        // The bomb's processes keep the plugin's output open: its calls time out.
        (
            "fork_bomb",
            "timeout_seconds = 0.5",
            "no answer within 0.5 s",
        ),
        ("extreme", "", "extreme"),
    ];
    for (mode, options, reason) in cases {
        let name = format!("process-{mode}");
        let bindings = process_open(mode, options);
        run_sampled(dir, &config(dir, &name, &["t001", "t003"], &bindings));
        assert_none_left(&hostile_script());
        assert_eq!(
            journal(dir, &name, "t001"),
            journal(dir, "clean", "t001"),
            "{mode}: the trial without an Open changed"
        );
        assert_failed_with(dir, &name, "t003", reason, "Unable to open");
    }
}

#[test]
fn every_hostile_component_fails_only_its_subtask_within_bounds() {
    let Some(dir) = prepared(&["t008"]) else {
        return;
    };
    let dir = dir.path();
    // The fixture answers 2 MiB on `mug` (t009), traps on `remote` (t002), allocates without
    // bound on `milk` (t003) and loops forever on `banana` (t004); t008 picks nothing.
    let options = "timeout_seconds = 0.2\nmemory_mib = 32";
    let bindings = pick_plugin("wasm", &guests().fault, options);
    let only = ["t002", "t003", "t004", "t008", "t009"];
    run_sampled(dir, &config(dir, "wasm", &only, &bindings));
    assert_same_as_clean(dir, "wasm", "t008", "fault");
    for (task, reason, feedback) in [
        ("t009", "exceeds the limit of 1048576 bytes", TOO_DIFFICULT),
        ("t002", "unreachable", TOO_DIFFICULT),
        ("t003", "memory cap of 33554432 bytes", TOO_DIFFICULT),
        // Time-outs are given up on after two attempts, with E's sentence.
        ("t004", "deadline of 200 ms", "Unable to pick, time out"),
    ] {
        assert_failed_with(dir, "wasm", task, reason, feedback);
    }
}

#[test]
fn a_panicking_native_skill_fails_only_its_subtask_within_bounds() {
    let Some(dir) = prepared(&["t008"]) else {
        return;
    };
    let dir = dir.path();
    let bindings = pick_plugin("native", Path::new(artifacts::NATIVE_PANIC), "");
    run_sampled(dir, &config(dir, "native", &["t001", "t008"], &bindings));
    assert_same_as_clean(dir, "native", "t008", NATIVE_PANIC_NAME);
    let reason = "panicked in step: native pick exploded at tick 2";
    assert_failed_with(dir, "native", "t001", reason, TOO_DIFFICULT);
}
