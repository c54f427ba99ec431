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
