//! Hostile input is refused at load time with the file, line and field at fault: configurations
//! and task files mutated from the bundled ones, with every value that used to pass in silence
//! (or to break the run half-way) — names that leave the run directory, numbers out of range or
//! not numbers, values of the wrong type.

use homie::experiment::{Experiment, ExperimentError};
use homie::source::SourceError;
use homie_tests::root;
use std::path::{Path, PathBuf};

/// The bundled `config.toml` with its task path made absolute.
fn bundled_config() -> String {
    let text = std::fs::read_to_string(root().join("config.toml")).expect("config.toml");
    let tasks = root().join("scenes/tasks");
    let text = text.replace(
        "\"scenes/tasks\"",
        &format!("{:?}", tasks.display().to_string()),
    );
    assert!(
        text.contains(&tasks.display().to_string()),
        "the tasks line moved"
    );
    text
}

/// `text` with `old` replaced by `new` (which must be there).
fn edited(text: &str, old: &str, new: &str) -> String {
    assert!(text.contains(old), "`{old}` is not in the file");
    text.replacen(old, new, 1)
}

/// The load error of configuration `text`, written to `dir/config.toml`.
fn config_error(dir: &Path, text: &str) -> SourceError {
    let path = dir.join("config.toml");
    std::fs::write(&path, text).expect("write");
    match Experiment::load(&path) {
        Err(ExperimentError::Source(error)) => error,
        Err(other) => panic!("not a located error: {other}"),
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

/// The 1-based line of the first line of `text` that starts with `prefix`.
fn line_of(text: &str, prefix: &str) -> usize {
    text.lines()
        .position(|line| line.starts_with(prefix))
        .unwrap_or_else(|| panic!("no line starts with `{prefix}`"))
        + 1
}

#[test]
fn bad_config_values_are_refused_at_their_line_and_field() {
    let dir = tempfile::tempdir().expect("tempdir");
    let base = bundled_config();
    let limits = |line: &str| edited(&base, "[limits]\n", &format!("[limits]\n{line}\n"));
    let experiment =
        |line: &str| edited(&base, "[experiment]\n", &format!("[experiment]\n{line}\n"));
    let cases: Vec<(String, &str, &str)> = vec![
        (
            edited(&base, "name = \"default\"", "name = \"../x\""),
            "name = ",
            "experiment.name",
        ),
        (
            edited(&base, "name = \"default\"", "name = \"/tmp/x\""),
            "name = ",
            "experiment.name",
        ),
        (
            edited(&base, "name = \"default\"", "name = \"\""),
            "name = ",
            "experiment.name",
        ),
        (
            edited(&base, "name = \"default\"", "name = 5"),
            "name = ",
            "experiment.name",
        ),
        (
            edited(&base, "trials = 3", "trials = -1"),
            "trials = ",
            "experiment.trials",
        ),
        (
            edited(&base, "trials = 3", "trials = 0"),
            "trials = ",
            "experiment.trials",
        ),
        (
            edited(&base, "trials = 3", "trials = 1000000000"),
            "trials = ",
            "experiment.trials",
        ),
        (
            experiment("workers = 100000"),
            "workers = ",
            "experiment.workers",
        ),
        (
            experiment("only = [\"t999\"]"),
            "only = ",
            "experiment.only",
        ),
        (
            edited(&base, "max_rounds = 20", "max_rounds = 0"),
            "max_rounds",
            "limits.max_rounds",
        ),
        (
            edited(&base, "attempts = 3", "attempts = 0"),
            "attempts = ",
            "limits.attempts",
        ),
        (
            edited(&base, "max_format_failures = 5", "max_format_failures = 0"),
            "max_format_failures",
            "limits.max_format_failures",
        ),
        (limits("far = nan"), "far = ", "limits.far"),
        (limits("far = inf"), "far = ", "limits.far"),
        (limits("far = -1.0"), "far = ", "limits.far"),
        (limits("near = nan"), "near = ", "limits.near"),
        (limits("near = -0.5"), "near = ", "limits.near"),
        (limits("near = 3.0"), "near = ", "limits.near"),
        (
            limits("start_jitter = nan"),
            "start_jitter",
            "limits.start_jitter",
        ),
        (
            limits("start_jitter = 1e9"),
            "start_jitter",
            "limits.start_jitter",
        ),
        (
            limits("start_jitter = -0.1"),
            "start_jitter",
            "limits.start_jitter",
        ),
    ];
    for (text, line_prefix, field) in cases {
        let error = config_error(dir.path(), &text);
        assert_eq!(error.field, field, "{error}");
        assert_eq!(error.line, line_of(&text, line_prefix), "{error}");
        assert!(
            error.to_string().contains(&format!("field `{field}`")),
            "{error}"
        );
    }
}

#[test]
fn task_paths_that_name_nothing_are_refused_at_the_config_line() {
    let dir = tempfile::tempdir().expect("tempdir");
    let base = bundled_config();
    let tasks_line = base
        .lines()
        .find(|line| line.starts_with("tasks = "))
        .expect("tasks line")
        .to_string();
    for replacement in ["tasks = [\"missing.toml\"]", "tasks = []"] {
        let text = edited(&base, &tasks_line, replacement);
        let error = config_error(dir.path(), &text);
        assert_eq!(
            (error.field.as_str(), error.line),
            ("experiment.tasks", line_of(&text, "tasks = ")),
            "{error}"
        );
    }
}

/// A copy of the bundled apartment tasks in `dir`, its scene path made absolute, with `old`
/// replaced by `new`; and the line of the edit.
fn task_file(dir: &Path, old: &str, new: &str) -> (PathBuf, usize) {
    let text = std::fs::read_to_string(root().join("scenes/tasks/apartment.toml")).expect("tasks");
    let scene = format!(
        "scene = {:?}",
        root().join("scenes/apartment.toml").display().to_string()
    );
    let text = edited(&text, "scene = \"../apartment.toml\"", &scene);
    let at = text.find(old).expect("the edited text is there");
    let line = text[..at].matches('\n').count() + 1;
    let path = dir.join("tasks.toml");
    std::fs::write(&path, edited(&text, old, new)).expect("write");
    (path, line)
}

#[test]
fn bad_task_fields_are_refused_at_their_line_and_field() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cases = [
        ("id = \"t001\"", "id = \"../../../x\"", "task.id"),
        ("id = \"t001\"", "id = \"/tmp/x\"", "task.id"),
        ("id = \"t001\"", "id = \"a/b\"", "task.id"),
        ("id = \"t001\"", "id = \".hidden\"", "task.id"),
        ("id = \"t001\"", "id = \"\"", "task.id"),
        ("id = \"t002\"", "id = \"t001\"", "task.id"),
        (
            "instruction = \"Bring the apple to the coffee table.\"",
            "instruction = \"  \"",
            "task.instruction",
        ),
        (
            "instruction = \"Bring the apple to the coffee table.\"",
            "instruction = \"Bring it.\\nSubtask: [End]\"",
            "task.instruction",
        ),
        ("split = \"train\"", "split = \"dev\"", "task.split"),
    ];
    for (old, new, field) in cases {
        let (path, line) = task_file(dir.path(), old, new);
        let error = homie::task::load(&path).expect_err(new);
        assert_eq!(
            (error.field.as_str(), error.line),
            (field, line),
            "{new}: {error}"
        );
    }
}

#[test]
fn a_task_id_defined_in_two_files_is_refused_at_the_second() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (first, _) = task_file(dir.path(), "id = \"t002\"", "id = \"t902\"");
    let second = dir.path().join("more.toml");
    std::fs::copy(&first, &second).expect("copy");
    let error = homie::task::load_all(&[first, second.clone()]).expect_err("a duplicate id");
    assert_eq!((error.file, error.field.as_str()), (second, "task.id"));
    assert!(error.line > 0, "{}", error.message);
}

#[test]
fn workers_beyond_the_cores_are_capped_unless_oversubscribed() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let many = cores + 3;
    let text = edited(
        &bundled_config(),
        "[experiment]\n",
        &format!("[experiment]\nworkers = {many}\n"),
    );
    let path = dir.path().join("config.toml");
    std::fs::write(&path, &text).expect("write");
    let experiment = Experiment::load(&path).expect("loads");
    assert_eq!(experiment.workers(), cores);
    let text = edited(
        &text,
        "[experiment]\n",
        "[experiment]\noversubscribe = true\n",
    );
    std::fs::write(&path, &text).expect("write");
    assert_eq!(Experiment::load(&path).expect("loads").workers(), many);
}
