//! The `homie` binary: exit statuses and error messages for bad input, and a small real run.

use crate::homie;
use std::path::Path;
use std::process::Command;

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    path.display().to_string()
}

fn repo() -> std::path::PathBuf {
    homie_tests::root()
}

#[test]
fn a_bad_config_exits_with_status_2_naming_file_line_and_field() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = write(
        dir.path(),
        "config.toml",
        "[experiment]\nname = \"x\"\ntasks = [\"t\"]\ntrials = \"three\"\n\n[planner]\nname = \"oracle\"\n",
    );
    let out = homie(&["run", &config, "--quiet"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("config.toml:4:"), "{stderr}");
}

#[test]
fn a_bad_scene_reference_exits_with_status_2() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = std::fs::read_to_string(repo().join("scenes/apartment.toml")).expect("scene");
    write(
        dir.path(),
        "scene.toml",
        &scene.replace("on = \"sofa\"", "on = \"hammock\""),
    );
    write(
        dir.path(),
        "tasks.toml",
        "scene = \"scene.toml\"\n[[task]]\nid = \"a\"\ninstruction = \"x\"\nkeypaths = [[\"[End]\"]]\n",
    );
    let config = write(
        dir.path(),
        "config.toml",
        "[experiment]\nname = \"x\"\ntasks = [\"tasks.toml\"]\n\n[planner]\nname = \"oracle\"\n",
    );
    let out = homie(&["run", &config, "--quiet"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("scene.toml:")
            && stderr.contains("object.on")
            && stderr.contains("`hammock`"),
        "{stderr}"
    );
}

#[test]
fn a_keypath_naming_nothing_is_a_task_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let tasks = write(
        dir.path(),
        "tasks.toml",
        &format!(
            "scene = \"{}\"\n[[task]]\nid = \"a\"\ninstruction = \"x\"\nkeypaths = [[\"[Go to, unicorn]\", \"[End]\"]]\n",
            repo().join("scenes/apartment.toml").display()
        ),
    );
    let config = write(
        dir.path(),
        "config.toml",
        &format!(
            "[experiment]\nname = \"x\"\ntasks = [\"{tasks}\"]\n\n[planner]\nname = \"oracle\"\n"
        ),
    );
    let out = homie(&["run", &config, "--quiet"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("tasks.toml:5:") && stderr.contains("unicorn"),
        "{stderr}"
    );
}

#[test]
fn a_run_prints_trial_lines_and_the_metrics_table() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = write(
        dir.path(),
        "config.toml",
        &format!(
            "[experiment]\nname = \"small\"\ntasks = [\"{}\"]\ntrials = 1\nonly = [\"t002\"]\noutput = \"{}\"\n\n[planner]\nname = \"oracle\"\n",
            repo().join("scenes/tasks").display(),
            dir.path().join("runs").display()
        ),
    );
    let out = homie(&["run", &config, "--quiet"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("t002") && stdout.contains("trial 1"),
        "{stdout}"
    );
    for column in ["SR %", "PLWSR %", "TP %", "SRR %", "SER %"] {
        assert!(stdout.contains(column), "{column} missing:\n{stdout}");
    }
    assert!(dir.path().join("runs/small/metrics.json").is_file());
    assert!(
        dir.path()
            .join("runs/small/journals/t002-1.jsonl")
            .is_file()
    );
}

#[test]
fn plugins_list_fails_when_a_configured_plugin_is_unavailable() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = write(
        dir.path(),
        "config.toml",
        "[experiment]\nname = \"x\"\ntasks = [\"t\"]\n\n[planner]\nname = \"gone\"\n\n\
         [plugins.gone]\nkind = \"process\"\ncommand = \"/nonexistent/planner\"\n",
    );
    let out = homie(&["plugins", "list", &config]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    let row = stdout
        .lines()
        .find(|l| l.starts_with("gone"))
        .expect("the entry is still listed");
    assert!(row.contains("unavailable: "), "{row}");
    assert!(
        stdout.contains("1 configured plugin(s) unavailable"),
        "{stdout}"
    );
}

#[test]
fn plugins_list_shows_builtins_and_configured_process_plugins() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script = repo().join("plugin-api/python/examples/keypath_planner.py");
    let config = write(
        dir.path(),
        "config.toml",
        &format!(
            "[experiment]\nname = \"x\"\ntasks = [\"t\"]\n\n[planner]\nname = \"py\"\n\n[plugins.py]\nkind = \"process\"\ncommand = \"python3\"\nargs = [\"{}\"]\n",
            script.display()
        ),
    );
    let out = homie(&["plugins", "list", &config]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for expected in [
        "oracle",
        "scripted",
        "symbolic",
        "replay",
        "interactive",
        "navigate",
        "Go to",
        "py ",
        "process",
        "planner",
    ] {
        assert!(stdout.contains(expected), "{expected} missing:\n{stdout}");
    }
}

#[test]
fn an_unsupported_plugin_kind_is_a_config_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = write(
        dir.path(),
        "config.toml",
        "[experiment]\nname = \"x\"\ntasks = [\"t\"]\n\n[planner]\nname = \"oracle\"\n\n[plugins.p]\nkind = \"carrier-pigeon\"\n",
    );
    let out = homie(&["run", &config, "--quiet"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("config.toml:9:") && stderr.contains("plugins.p.kind"),
        "{stderr}"
    );
}

fn plugin_config(dir: &Path, script: &Path) -> String {
    write(
        dir,
        "config.toml",
        &format!(
            "[experiment]\nname = \"x\"\ntasks = [\"t\"]\n\n[planner]\nname = \"oracle\"\n\n[plugins.subject]\nkind = \"process\"\ncommand = \"python3\"\nargs = [\"{}\"]\n",
            script.display()
        ),
    )
}

#[test]
fn conformance_passes_a_python_planner_and_writes_a_json_report() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = plugin_config(
        dir.path(),
        &repo().join("plugin-api/python/examples/keypath_planner.py"),
    );
    let json = dir.path().join("report.json");
    let out = homie(&[
        "conformance",
        "subject",
        "--config",
        &config,
        "--p99-ms",
        "1000",
        "--episodes",
        "5",
        "--json",
        &json.display().to_string(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("result: PASS") && stdout.contains("answer in EMMOE format"),
        "{stdout}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("report")).expect("json");
    assert_eq!(report["passed"], serde_json::Value::Bool(true));
    assert_eq!(report["kind"], "planner");
}

#[test]
fn conformance_fails_a_crashing_planner_with_status_1() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = plugin_config(
        dir.path(),
        &repo().join("tests/fixtures/plugins/crash_planner.py"),
    );
    let out = homie(&[
        "conformance",
        "subject",
        "--config",
        &config,
        "--p99-ms",
        "1000",
        "--episodes",
        "3",
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("FAIL  answers a canonical round") && stdout.contains("result: FAIL"),
        "{stdout}"
    );
}

#[test]
fn conformance_of_a_builtin_skill_passes() {
    let out = homie(&[
        "conformance",
        "navigate",
        "--episodes",
        "5",
        "--p99-ms",
        "1000",
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(
        stdout.contains("go to: fails cleanly on a walled-in target"),
        "{stdout}"
    );
}

#[test]
fn a_wasm_guest_builds_lists_and_passes_conformance_from_the_command_line() {
    let dir = tempfile::tempdir().expect("tempdir");
    let component = dir.path().join("pick.wasm");
    // The same target directory as the other tests' guest builds, so nothing is compiled twice.
    let target = Path::new(env!("CARGO_TARGET_TMPDIR")).join("homie-wasm-guests/target");
    let out = homie(&[
        "plugins",
        "build-wasm",
        &repo().join("skills/wasm-pick").display().to_string(),
        "--out",
        &component.display().to_string(),
        "--target-dir",
        &target.display().to_string(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("sha256"));

    let manifest = write(
        dir.path(),
        "plugin.toml",
        &format!(
            "name = \"pick\"\nversion = \"0.1.0\"\napi_version = \"{}\"\nrole = \"skill\"\n\
             actions = [\"Pick\"]\n\n[load]\nkind = \"wasm\"\npath = \"pick.wasm\"\n",
            homie_plugin_api::API_VERSION
        ),
    );
    let config = write(
        dir.path(),
        "config.toml",
        "[experiment]\nname = \"x\"\ntasks = [\"t\"]\n\n[planner]\nname = \"oracle\"\n\n\
         [plugins.wpick]\nmanifest = \"plugin.toml\"\n",
    );
    let out = homie(&["plugins", "list", &config]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    let row = stdout
        .lines()
        .find(|l| l.starts_with("wpick"))
        .expect("the wasm entry is listed");
    assert!(
        row.contains("wasm") && row.contains("skill") && row.ends_with("Pick"),
        "{row}"
    );

    let out = homie(&["conformance", &manifest, "--episodes", "3"]);
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn emmoe_score_prints_the_five_numbers_as_json_and_import_writes_task_files() {
    let fixture = repo().join("tests/fixtures/emmoe");
    let path = |p: &str| fixture.join(p).display().to_string();
    let out = homie(&[
        "emmoe",
        "score",
        "--exp",
        &path("exp/HomieBot"),
        "--data",
        &path("data"),
        "--names",
        &path("name_dict.txt"),
        "--reference-compatible",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    // The hand-worked reference-compatible figures of the fixture (host/tests/emmoe.rs).
    let close = |value: &serde_json::Value, expected: f64| {
        value.as_f64().is_some_and(|v| (v - expected).abs() < 1e-12)
    };
    assert!(close(&report["sr"], 3.0 / 10.0), "{report}");
    assert!(close(&report["tp"], 73.0 / 150.0), "{report}");
    assert!(close(&report["srr"], 1.0 / 3.0), "{report}");
    assert!(close(&report["train"]["sr"], 1.0 / 4.0), "{report}");
    assert!(close(&report["test"]["plwsr"], 5.0 / 12.0), "{report}");

    let out = homie(&[
        "emmoe",
        "score",
        "--exp",
        &path("exp/HomieBot"),
        "--data",
        &path("data"),
        "--names",
        &path("name_dict.txt"),
    ]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("SR"));

    let dir = tempfile::tempdir().expect("tempdir");
    let out = homie(&[
        "emmoe",
        "import",
        "--data",
        &path("data"),
        "--names",
        &path("name_dict.txt"),
        "--out",
        &dir.path().display().to_string(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(dir.path().join("tasks/train.toml").is_file());
    assert!(dir.path().join("aliases.toml").is_file());

    let out = homie(&[
        "emmoe",
        "score",
        "--exp",
        "/nonexistent/exp",
        "--data",
        &path("data"),
        "--names",
        &path("name_dict.txt"),
    ]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn validate_checks_files_and_exits_1_on_a_problem() {
    let scene = repo().join("scenes/apartment.toml").display().to_string();
    let tasks = repo()
        .join("scenes/tasks/apartment.toml")
        .display()
        .to_string();
    let out = homie(&["validate", &scene, &tasks]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(stdout.contains("0 problems"), "{stdout}");

    let dir = tempfile::tempdir().expect("tempdir");
    let suite = write(
        dir.path(),
        "suite.toml",
        &format!(
            "[suite]\nname = \"s\"\ntasks = [\"{tasks}\"]\ntasks_total = 3\nsplits = {{}}\nattributes = {{}}\n"
        ),
    );
    let out = homie(&["validate", &suite]);
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("suite.toml:4: field `suite.tasks_total`"),
        "{stdout}"
    );
}

#[test]
fn bench_reports_wall_time_trials_and_physics_rates() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = write(
        dir.path(),
        "config.toml",
        &format!(
            "[experiment]\nname = \"b\"\ntasks = [\"{}\"]\ntrials = 1\nonly = [\"t001\"]\n\n[planner]\nname = \"oracle\"\n",
            repo().join("scenes/tasks").display()
        ),
    );
    let out = homie(&["bench", &config, "--repeat", "2", "--workers", "1"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(
        stdout.contains("1 trials on 1 workers, 2 runs")
            && stdout.contains("trials/s")
            && stdout.contains("steps/s"),
        "{stdout}"
    );
}

#[test]
fn play_works_through_a_task_typed_at_the_prompt() {
    use std::io::Write;
    let dir = tempfile::tempdir().expect("tempdir");
    let config = write(
        dir.path(),
        "config.toml",
        &format!(
            "[experiment]\nname = \"p\"\ntasks = [\"{}\"]\noutput = \"{}\"\n\n[planner]\nname = \"oracle\"\n",
            repo().join("scenes/tasks").display(),
            dir.path().join("runs").display()
        ),
    );
    let mut child = Command::new(env!("CARGO_BIN_EXE_homie"))
        .args(["play", "t001", "--config", &config])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("homie play starts");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(
            b"[Go to, apple]\nPik, apple\n\nPick, apple\n[Go to, coffee_table]\n\
              [Put, apple, coffee_table]\n[End]\n",
        )
        .expect("type");
    let out = child.wait_with_output().expect("homie play ends");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stdout}{stderr}");
    // The person sees the task, each round's observation and the feedback on a mistake.
    assert!(
        stderr.contains("Bring the apple to the coffee table."),
        "{stderr}"
    );
    assert!(
        stderr.contains("-- round 2") && stderr.contains("Observation:"),
        "{stderr}"
    );
    assert!(
        stderr.contains("pik is not in the action list!"),
        "{stderr}"
    );
    assert!(
        stdout.contains("t001") && stdout.contains("success") && stdout.contains("goal met"),
        "{stdout}"
    );
    assert!(dir.path().join("runs/play/journals/t001-1.jsonl").is_file());
}

/// A configuration of tasks `only` (one trial each, one worker) with `planner`, plus `extra`.
fn small_config(dir: &Path, planner: &str, only: &[&str], extra: &str) -> String {
    let only: Vec<String> = only.iter().map(|t| format!("\"{t}\"")).collect();
    write(
        dir,
        "config.toml",
        &format!(
            "[experiment]\nname = \"s\"\ntasks = [\"{}\"]\nonly = [{}]\ntrials = 1\nworkers = 1\n\
             output = \"{}\"\n\n[planner]\nname = \"{planner}\"\n\n{extra}",
            repo().join("scenes/tasks").display(),
            only.join(", "),
            dir.join("runs").display()
        ),
    )
}

#[test]
fn a_closed_output_ends_the_printing_not_the_run() {
    use std::io::BufRead;
    let dir = tempfile::tempdir().expect("tempdir");
    let config = small_config(dir.path(), "oracle", &["t001", "t002", "t003", "t004"], "");
    let mut child = Command::new(env!("CARGO_BIN_EXE_homie"))
        .args(["run", &config, "--quiet"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("homie starts");
    let stdout = child.stdout.take().expect("stdout");
    let mut first = String::new();
    std::io::BufReader::new(stdout)
        .read_line(&mut first)
        .expect("reads a line");
    // The reader is gone (as `| head -1` leaves): every later write meets a broken pipe.
    let out = child.wait_with_output().expect("homie ends");
    assert!(first.starts_with("t001"), "{first}");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let trials = std::fs::read_to_string(dir.path().join("runs/s/trials.json")).expect("trials");
    assert_eq!(trials.matches("\"task_id\"").count(), 4);
    assert!(dir.path().join("runs/s/metrics.json").is_file());
}

#[test]
fn trials_aborted_by_plugin_faults_exit_with_status_3_unless_allowed() {
    let dir = tempfile::tempdir().expect("tempdir");
    let script = repo().join("tests/fixtures/plugins/crash_planner.py");
    let plugin = format!(
        "[plugins.crash]\nkind = \"process\"\ncommand = \"python3\"\nargs = [\"{}\"]\n",
        script.display()
    );
    let config = small_config(dir.path(), "crash", &["t001", "t002"], &plugin);
    let out = homie(&["run", &config, "--quiet"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("2 of 2 trials were aborted by plugin faults"),
        "{stderr}"
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("overall"));
    assert!(dir.path().join("runs/s/metrics.json").is_file());
    let allowed = homie(&["run", &config, "--quiet", "--allow-faults"]);
    assert_eq!(allowed.status.code(), Some(0), "{allowed:?}");
}

#[test]
fn a_named_pipe_as_a_task_file_is_refused_not_waited_on() {
    let dir = tempfile::tempdir().expect("tempdir");
    let fifo = dir.path().join("tasks.toml");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success());
    let config = write(
        dir.path(),
        "config.toml",
        &format!(
            "[experiment]\nname = \"f\"\ntasks = [\"{}\"]\n\n[planner]\nname = \"oracle\"\n",
            fifo.display()
        ),
    );
    let fifo_path = fifo.display().to_string();
    for (command, path) in [("run", &config), ("validate", &fifo_path)] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_homie"))
            .args([command, path])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("homie starts");
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
        while child.try_wait().expect("waits").is_none() {
            if std::time::Instant::now() > deadline {
                let _ = child.kill();
                panic!("homie {command} waits on the pipe");
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        let out = child.wait_with_output().expect("ends");
        let text = String::from_utf8_lossy(&out.stderr).into_owned()
            + &String::from_utf8_lossy(&out.stdout);
        assert_ne!(out.status.code(), Some(0), "{command}: {text}");
        assert!(text.contains("not a regular file"), "{command}: {text}");
    }
}
