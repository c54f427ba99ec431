//! Durable runs: a run killed at any moment resumes to the bytes of an uninterrupted one, a run
//! directory of another setup is refused with the difference named, `--fresh` never deletes
//! committed trials without `--overwrite`, and two runs never share a directory.

use std::collections::BTreeMap;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn homie() -> Command {
    Command::new(env!("CARGO_BIN_EXE_homie"))
}

fn run(config: &Path, extra: &[&str]) -> Output {
    homie()
        .arg("run")
        .arg(config)
        .arg("--quiet")
        .args(extra)
        .output()
        .expect("homie runs")
}

/// A configuration of `tasks` tasks of the suite, 2 trials each, on 2 workers, with `seed`.
fn config(dir: &Path, tasks: &Path, count: usize, seed: u64) -> PathBuf {
    let only: Vec<String> = (1..=count).map(|k| format!("\"t{k:03}\"")).collect();
    let text = format!(
        "[experiment]\nname = \"r\"\ntasks = [\"{}\"]\nonly = [{}]\ntrials = 2\nseed = {seed}\n\
         output = \"{}\"\nworkers = 2\n\n[planner]\nname = \"oracle\"\n",
        tasks.display(),
        only.join(", "),
        dir.join("runs").display()
    );
    let path = dir.join("config.toml");
    std::fs::write(&path, text).expect("writes the config");
    path
}

fn suite_tasks() -> PathBuf {
    homie_tests::root().join("scenes/tasks")
}

/// The committed journals of a run directory, each with its inode and modification time.
fn journal_identities(run: &Path) -> BTreeMap<String, (u64, i64, i64)> {
    let Ok(listing) = std::fs::read_dir(run.join("journals")) else {
        return BTreeMap::new();
    };
    listing
        .map(|e| e.expect("entry"))
        .filter(|e| e.file_name().to_string_lossy().ends_with(".jsonl"))
        .map(|e| {
            let meta = e.metadata().expect("metadata");
            let name = e.file_name().to_string_lossy().into_owned();
            (name, (meta.ino(), meta.mtime(), meta.mtime_nsec()))
        })
        .collect()
}

/// A small deterministic generator for the kill moments.
struct Moments(u64);

impl Moments {
    fn next_below(&mut self, bound: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % bound.max(1)
    }
}

/// Runs `config` (with `extra` arguments) into `whole` uninterrupted, then into `killed` killed
/// at 20 seeded moments and resumed each time; checks that no committed journal is ever written
/// again, that no temporary file is left, and that the run directory at `directory(killed)`
/// ends byte for byte as the one at `directory(whole)`, which holds `trials` trials.
fn killed_twenty_times(
    config: &Path,
    (whole, killed): (&Path, &Path),
    extra: &[&str],
    directory: impl Fn(&Path) -> PathBuf,
    trials: usize,
) {
    let command = |out: &Path| {
        let mut command = homie();
        command.arg("run").arg(config).args(["--quiet", "--out"]);
        command.arg(out).args(extra);
        command
    };
    let started = Instant::now();
    let out = command(whole).output();
    assert!(out.expect("homie runs").status.success());
    let span = started.elapsed().as_millis() as u64;
    let mut moments = Moments(0x9e37_79b9_7f4a_7c15);
    let mut committed = BTreeMap::new();
    let mut partial = false;
    for _ in 0..20 {
        let mut child = command(killed)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("homie starts");
        // Within a third of the whole run's time: each try gets a little further.
        std::thread::sleep(Duration::from_millis(moments.next_below(span / 3)));
        let _ = child.kill();
        let _ = child.wait();
        // A journal once committed is never written again: the trial is not run twice.
        let now = journal_identities(&directory(killed));
        for (name, identity) in &committed {
            assert_eq!(now.get(name), Some(identity), "{name} was rewritten");
        }
        partial |= !now.is_empty() && now.len() < trials;
        committed = now;
    }
    assert!(partial, "no kill landed between two commits");
    let out = command(killed).output();
    assert!(out.expect("homie runs").status.success());
    let now = journal_identities(&directory(killed));
    for (name, identity) in &committed {
        assert_eq!(now.get(name), Some(identity), "{name}");
    }
    let resumed = homie_tests::run_files(&directory(killed));
    assert!(
        resumed
            .keys()
            .all(|p| !p.to_string_lossy().ends_with(".tmp")),
        "a temporary file is left: {:?}",
        resumed.keys().collect::<Vec<_>>()
    );
    homie_tests::assert_same_run_files(&directory(killed), &directory(whole));
}

#[test]
fn a_run_killed_at_twenty_moments_resumes_to_the_bytes_of_an_uninterrupted_one() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = config(dir.path(), &suite_tasks(), 6, 2025);
    let (whole, killed) = (dir.path().join("whole"), dir.path().join("killed"));
    killed_twenty_times(&config, (&whole, &killed), &[], Path::to_path_buf, 12);
}

#[test]
fn a_shard_killed_at_twenty_moments_resumes_to_the_bytes_of_an_uninterrupted_one() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = config(dir.path(), &suite_tasks(), 18, 2025);
    let (whole, killed) = (dir.path().join("whole"), dir.path().join("killed"));
    let shard = |run: &Path| run.join("shards/2-of-3");
    killed_twenty_times(&config, (&whole, &killed), &["--shard", "2/3"], shard, 12);
}

#[test]
fn resuming_with_another_setup_is_refused_naming_what_differs() {
    let dir = tempfile::tempdir().expect("tempdir");
    let tasks = dir.path().join("tasks");
    std::fs::create_dir(&tasks).expect("mkdir");
    let original = suite_tasks().join("apartment.toml");
    let text = std::fs::read_to_string(&original).expect("reads").replace(
        "scene = \"../",
        &format!(
            "scene = \"{}/",
            homie_tests::root().join("scenes").display()
        ),
    );
    std::fs::write(tasks.join("apartment.toml"), &text).expect("copies the task file");
    let config = config(dir.path(), &tasks, 1, 2025);
    assert!(run(&config, &[]).status.success());
    // The same setup from another working directory resumes: files are named from the
    // configuration's folder.
    let again = homie()
        .args(["run", "config.toml", "--quiet"])
        .current_dir(dir.path())
        .output()
        .expect("homie runs");
    assert!(again.status.success(), "{again:?}");
    assert!(String::from_utf8_lossy(&again.stdout).contains("nothing to run"));

    let reseeded = self::config(dir.path(), &tasks, 1, 7);
    let out = run(&reseeded, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("2 committed trials"), "{stderr}");
    assert!(
        stderr.contains("configuration field `experiment.seed`"),
        "{stderr}"
    );

    let config = self::config(dir.path(), &tasks, 1, 2025);
    let edited = text.replacen("instruction = \"", "instruction = \"Please: ", 1);
    std::fs::write(tasks.join("apartment.toml"), edited).expect("edits the task file");
    let out = run(&config, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("apartment.toml changed"), "{stderr}");
    // Nothing was removed by the refusals.
    assert_eq!(journal_identities(&dir.path().join("runs/r")).len(), 2);
}

#[test]
fn fresh_never_deletes_committed_trials_without_overwrite() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = config(dir.path(), &suite_tasks(), 1, 2025);
    assert!(run(&config, &[]).status.success());
    let before = journal_identities(&dir.path().join("runs/r"));
    assert_eq!(before.len(), 2);

    let out = run(&config, &["--fresh"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--overwrite"), "{stderr}");
    assert_eq!(journal_identities(&dir.path().join("runs/r")), before);

    // Resuming a finished run runs nothing and rewrites no journal.
    let out = run(&config, &[]);
    assert!(out.status.success(), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("nothing to run"));
    assert_eq!(journal_identities(&dir.path().join("runs/r")), before);

    let out = run(&config, &["--fresh", "--overwrite"]);
    assert!(out.status.success(), "{out:?}");
    let after = journal_identities(&dir.path().join("runs/r"));
    assert_eq!(after.len(), 2);
    assert!(after.iter().all(|(name, id)| before.get(name) != Some(id)));
}

#[test]
fn a_second_run_on_the_same_directory_exits_with_status_2_naming_the_first() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = config(dir.path(), &suite_tasks(), 30, 2025);
    let mut first = homie()
        .arg("run")
        .arg(&config)
        .arg("--quiet")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("homie starts");
    let lock = dir.path().join("runs/r/.lock");
    let deadline = Instant::now() + Duration::from_secs(30);
    let pid = first.id().to_string();
    let journals = dir.path().join("runs/r/journals");
    let started =
        |journals: &Path| std::fs::read_dir(journals).is_ok_and(|mut l| l.next().is_some());
    while std::fs::read_to_string(&lock).map_or(true, |t| t.trim() != pid) || !started(&journals) {
        assert!(
            Instant::now() < deadline,
            "the first run never committed a trial"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = run(&config, &[]);
    let _ = first.kill();
    let _ = first.wait();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(&format!("pid {pid}")), "{stderr}");
    // The lock ends with its process, however it ended: the next run gets past it (to be
    // refused for its other seed).
    let reseeded = self::config(dir.path(), &suite_tasks(), 30, 7);
    let out = run(&reseeded, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("experiment.seed"), "{stderr}");
}

#[test]
fn resuming_after_a_plugin_changed_is_refused_naming_the_plugin() {
    let dir = tempfile::tempdir().expect("tempdir");
    let python = homie_tests::root().join("plugin-api/python");
    let examples = dir.path().join("plugins/examples");
    std::fs::create_dir_all(&examples).expect("mkdir");
    std::fs::copy(
        python.join("homie_plugin.py"),
        dir.path().join("plugins/homie_plugin.py"),
    )
    .expect("copies the helper");
    let script = examples.join("keypath_planner.py");
    std::fs::copy(python.join("examples/keypath_planner.py"), &script).expect("copies");
    let plugin = format!(
        "[plugins.py]\nkind = \"process\"\ncommand = \"python3\"\nargs = [\"{}\"]\n",
        script.display()
    );
    let load =
        || homie_tests::experiment_config(dir.path(), "py", &["t001"], 1, &plugin).expect("loads");
    let run = dir.path().join("run");
    load()
        .run(&run, &mut homie::experiment::Silent)
        .expect("runs");
    let mut text = std::fs::read_to_string(&script).expect("reads");
    text.push_str("\n# changed\n");
    std::fs::write(&script, text).expect("changes the plugin");
    match load().run(&run, &mut homie::experiment::Silent) {
        Err(homie::experiment::ExperimentError::Refused(message)) => {
            let expected = "plugin `py`: file plugins/examples/keypath_planner.py changed";
            assert!(message.contains(expected), "{message}");
        }
        other => panic!("{:?}", other.map(|s| s.records.len())),
    }
}
