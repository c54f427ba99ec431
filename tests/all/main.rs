//! End-to-end tests over the whole workspace (one test binary, as in wasmtime's `tests/all`).

mod artifacts;
mod battery;
mod cli;
mod compare;
mod contract;
mod determinism;
mod emmoe;
mod error_kinds;
mod errors;
mod experiment;
mod export;
mod faults;
mod fuzz;
mod golden;
mod header;
mod hostile_input;
mod images;
mod llm;
mod native;
mod package;
mod perception;
mod plugin_text;
mod process;
mod process_pick;
mod replay;
mod report;
mod resume;
mod scenarios;
mod shards;
mod skillbench;
mod skills;
mod slurm;
mod symbolic;
mod transports;
mod wasm;
mod wasm_runtime;
mod world;

/// Runs the `homie` binary with `args`.
fn homie(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_homie"))
        .args(args)
        .output()
        .expect("homie runs")
}

/// Runs the `homie` binary with `args`, asserting that it succeeds; its standard output.
fn homie_ok(args: &[&str]) -> String {
    let out = homie(args);
    assert!(
        out.status.success(),
        "homie {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Runs `planner` on the bundled tasks `only` (one trial each, seed 7, one worker) into
/// `dir/<name>`, drawing top-down pictures when `pictures`; returns the run directory.
fn small_run(
    dir: &std::path::Path,
    name: &str,
    planner: &str,
    only: &[&str],
    pictures: bool,
) -> std::path::PathBuf {
    let config = dir.join(format!("{name}.toml"));
    let text = format!(
        "[experiment]\nname = {name:?}\ntasks = [{:?}]\nonly = {only:?}\ntrials = 1\nseed = 7\nworkers = 1\n\
         output = {:?}\n\n[planner]\nname = {planner:?}\n\n[images]\ntop_down = {pictures}\n",
        homie_tests::root()
            .join("scenes/tasks")
            .display()
            .to_string(),
        dir.display().to_string()
    );
    std::fs::write(&config, text).expect("config");
    homie_ok(&["run", &config.display().to_string(), "--quiet"]);
    dir.join(name)
}
