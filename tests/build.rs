//! Builds the native plugin examples and fixtures the end-to-end tests load, and the process
//! pick example the transport bench drives, and tells the tests where they are
//! (`HOMIE_NATIVE_PICK`, `HOMIE_NATIVE_KEYPATH`, `HOMIE_NATIVE_PANIC`, `HOMIE_NATIVE_WRONG_API`:
//! paths to the dynamic libraries; `HOMIE_PROCESS_PICK`: the executable).
//!
//! A nested `cargo build` runs on a target directory of its own (under `OUT_DIR`), so it never
//! waits on the outer build's lock; it shares the outer build's jobserver and compiler. The crates
//! it builds depend only on the plugin API, the built-in skills and planners (serde, thiserror,
//! nalgebra), never on the host or rapier.

use std::path::PathBuf;
use std::process::Command;

/// Package name → environment variable naming its library.
const PLUGINS: [(&str, &str); 4] = [
    ("homie-native-pick", "HOMIE_NATIVE_PICK"),
    ("homie-native-keypath", "HOMIE_NATIVE_KEYPATH"),
    ("homie-native-panic", "HOMIE_NATIVE_PANIC"),
    ("homie-native-wrong-api", "HOMIE_NATIVE_WRONG_API"),
];

/// The process plugin executable built alongside: package (= binary) name → variable.
const PROCESS_PICK: (&str, &str) = ("homie-process-pick", "HOMIE_PROCESS_PICK");

/// What the plugins are built from (a change rebuilds them).
const SOURCES: [&str; 10] = [
    "Cargo.lock",
    "plugin-api/src",
    "skills/src",
    "planners/src",
    "skills/native-pick",
    "skills/process-pick/src",
    "planners/native-keypath",
    "tests/fixtures/native-panic",
    "tests/fixtures/native-wrong-api",
    "tests/build.rs",
];

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let root = manifest
        .parent()
        .expect("tests/ is inside the workspace")
        .to_path_buf();
    for source in SOURCES {
        println!("cargo:rerun-if-changed={}", root.join(source).display());
    }
    let target_dir =
        PathBuf::from(std::env::var_os("OUT_DIR").expect("set by cargo")).join("native");
    let release = std::env::var("PROFILE").is_ok_and(|p| p == "release");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut command = Command::new(cargo);
    command
        .arg("build")
        .arg("--locked")
        .arg("--manifest-path")
        .arg(root.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(&target_dir);
    for (package, _) in PLUGINS {
        command.args(["-p", package]);
    }
    command.args(["-p", PROCESS_PICK.0]);
    if release {
        command.arg("--release");
    }
    // Under `cargo clippy` the outer build sets a workspace wrapper (clippy-driver); the plugins
    // are built with the plain compiler.
    command
        .env_remove("RUSTC_WORKSPACE_WRAPPER")
        .env_remove("CARGO_TARGET_DIR");
    let output = command
        .output()
        .unwrap_or_else(|e| panic!("cannot run cargo to build the native plugins: {e}"));
    if !output.status.success() {
        panic!(
            "building the native plugins failed ({}):\n{}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let profile = target_dir.join(if release { "release" } else { "debug" });
    for (package, variable) in PLUGINS {
        let file = format!(
            "{}{}{}",
            std::env::consts::DLL_PREFIX,
            package.replace('-', "_"),
            std::env::consts::DLL_SUFFIX
        );
        println!(
            "cargo:rustc-env={variable}={}",
            profile.join(file).display()
        );
    }
    println!(
        "cargo:rustc-env={}={}",
        PROCESS_PICK.1,
        profile
            .join(format!(
                "{}{}",
                PROCESS_PICK.0,
                std::env::consts::EXE_SUFFIX
            ))
            .display()
    );
}
