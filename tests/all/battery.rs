//! The hostile-plugin battery: `homie run` (a process of its own, so its memory and threads are
//! its own) with a process skill that misbehaves in one way per case (`hostile_skill.py`), bound
//! to Open. Each case asserts the reason recorded for the Open subtask, that the trial without
//! an Open is byte-identical to a clean run's, and that the host's peak resident memory and
//! thread count stay bounded.

use homie_tests::root;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

/// The host's peak resident memory may not pass this, KiB.
const MAX_RSS_KIB: u64 = 100 * 1024;
/// Threads beyond twice the workers the host may run (the main thread, a plugin's three pipe
/// threads, the wasm epoch ticker, the progress bar).
const SPARE_THREADS: u64 = 8;

/// A configuration running t001 (no Open) and t003 (an Open) once, one worker, with `open`
/// bound to `skill` (the built-in when `None`); six rounds, enough for t001's five, and few
/// enough that t003's Open is not retried for long.
fn config(dir: &Path, name: &str, skill: Option<(&str, &str)>) -> PathBuf {
    let mut text = format!(
        "[experiment]\nname = {name:?}\ntasks = [{:?}]\ntrials = 1\nseed = 7\nworkers = 1\n\
         only = [\"t001\", \"t003\"]\noutput = {:?}\n\n[planner]\nname = \"oracle\"\n\n\
         [limits]\nmax_rounds = 6\n",
        root().join("scenes/tasks").display().to_string(),
        dir.display().to_string()
    );
    if let Some((mode, options)) = skill {
        text.push_str(&format!(
            "\n[skills]\nopen = \"hostile\"\n\n[plugins.hostile]\nkind = \"process\"\n\
             command = \"python3\"\nargs = [{:?}, {mode:?}]\n{options}\n",
            root()
                .join("tests/fixtures/plugins/hostile_skill.py")
                .display()
                .to_string()
        ));
    }
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).expect("config");
    path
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

/// Runs `homie run CONFIG --allow-faults`, sampling its memory and threads until it exits.
fn run_sampled(config: &Path) -> Peak {
    let mut child = Command::new(env!("CARGO_BIN_EXE_homie"))
        .arg("run")
        .arg(config)
        .arg("--allow-faults")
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
    assert!(status.success(), "{config:?}: {status}");
    peak
}

fn journal(dir: &Path, name: &str, trial: &str) -> String {
    std::fs::read_to_string(dir.join(name).join("journals").join(trial)).expect("a journal")
}

#[test]
fn every_hostile_skill_fails_only_its_subtask_within_bounded_memory_and_threads() {
    if !Path::new("/proc/self/status").exists() {
        eprintln!("no /proc: the battery needs Linux");
        return;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    run_sampled(&config(dir.path(), "clean", None));
    let clean = journal(dir.path(), "clean", "t001-1.jsonl");
    let cases = [
        ("crash", "", "exited"),
        ("hang", "timeout_seconds = 0.3", "no answer within 0.3 s"),
        ("garbage", "", "invalid answer"),
        ("huge_line", "", "exceeds the limit of"),
        ("huge_reason", "", "exceeds the limit of 1048576 bytes"),
        ("stderr_flood", "", "flooded"),
        ("fork", "", "exited"),
        ("extreme", "", "extreme"),
    ];
    for (mode, options, reason) in cases {
        let name = format!("hostile-{mode}");
        let started = std::time::Instant::now();
        let peak = run_sampled(&config(dir.path(), &name, Some((mode, options))));
        eprintln!(
            "{mode}: {peak:?} in {:.1} s",
            started.elapsed().as_secs_f64()
        );
        assert!(peak.rss_kib < MAX_RSS_KIB, "{mode}: {peak:?}");
        assert!(peak.threads <= 2 + SPARE_THREADS, "{mode}: {peak:?}");
        assert_eq!(
            journal(dir.path(), &name, "t001-1.jsonl"),
            clean,
            "{mode}: the trial without an Open changed"
        );
        let opened = journal(dir.path(), &name, "t003-1.jsonl");
        assert!(opened.contains(reason), "{mode}: `{reason}` not recorded");
        assert!(
            opened.contains("Unable to open"),
            "{mode}: the Open subtask failed with its feedback"
        );
        assert!(dir.path().join(&name).join("metrics.json").is_file());
    }
}
