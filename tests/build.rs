//! Builds every plugin the integration tests (`tests/all`) and the transport bench load, and
//! writes `artifacts.rs` (included by `support/artifacts.rs`): one constant per artifact with its
//! path, and [`ARTIFACTS`]' names in `ALL`, which a test checks are all used.
//!
//! - native plugins (`cdylib`s of the workspace): one nested `cargo build` on a target directory
//!   of its own under `OUT_DIR`, so it never waits on the outer build's lock (it shares the outer
//!   build's jobserver and compiler);
//! - the process pick example (an executable of the workspace), in the same build;
//! - WebAssembly guests (crates outside the workspace, each with its own lock file): `cargo build
//!   --release --target wasm32-unknown-unknown`, one after another on one target directory so
//!   their dependencies build once, giving core modules the support library turns into
//!   components.
//!
//! The crates built here depend only on the plugin API and the built-in skills and planners, never
//! on the host, rapier or wasmtime. Under `cargo clippy` nothing is built: linting the tests needs
//! the artifacts' names only.

use std::path::{Path, PathBuf};
use std::process::Command;

/// How an artifact is built.
#[derive(Clone, Copy)]
enum Kind {
    /// A `cdylib` of the workspace.
    Native,
    /// An executable of the workspace.
    Executable,
    /// A guest crate outside the workspace, for wasm32 (with these features).
    Wasm(&'static str),
}

/// One artifact: the constant naming it, its package, how it is built and (guests) its crate's
/// directory.
struct Artifact {
    constant: &'static str,
    package: &'static str,
    kind: Kind,
    dir: &'static str,
}

/// Every artifact the tests load.
const ARTIFACTS: [Artifact; 9] = [
    native("NATIVE_PICK", "homie-native-pick"),
    native("NATIVE_KEYPATH", "homie-native-keypath"),
    native("NATIVE_PANIC", "homie-native-panic"),
    native("NATIVE_WRONG_API", "homie-native-wrong-api"),
    Artifact {
        constant: "PROCESS_PICK",
        package: "homie-process-pick",
        kind: Kind::Executable,
        dir: "",
    },
    wasm("WASM_PICK", "homie-wasm-pick", "skills/wasm-pick", ""),
    wasm(
        "WASM_KEYPATH",
        "homie-wasm-keypath",
        "planners/wasm-keypath",
        "",
    ),
    wasm(
        "WASM_FAULTS",
        "homie-wasm-fixtures",
        "tests/fixtures/wasm-faults",
        "",
    ),
    wasm(
        "WASM_WRONG_API",
        "homie-wasm-fixtures",
        "tests/fixtures/wasm-faults",
        "wrong-api",
    ),
];

const fn native(constant: &'static str, package: &'static str) -> Artifact {
    Artifact {
        constant,
        package,
        kind: Kind::Native,
        dir: "",
    }
}

const fn wasm(
    constant: &'static str,
    package: &'static str,
    dir: &'static str,
    features: &'static str,
) -> Artifact {
    Artifact {
        constant,
        package,
        kind: Kind::Wasm(features),
        dir,
    }
}

/// The nested debug build's settings for the native plugins: no optimisation, no debug info.
const NATIVE_DEV_SETTINGS: [&str; 4] = [
    "profile.dev.opt-level=0",
    "profile.dev.debug=false",
    "profile.dev.package.\"*\".opt-level=0",
    "profile.dev.package.\"*\".debug=false",
];

/// What the artifacts are built from (a change rebuilds them).
const SOURCES: [&str; 14] = [
    "Cargo.lock",
    "Cargo.toml",
    "plugin-api/src",
    "plugin-api/wit",
    "skills/src",
    "planners/src",
    "skills/native-pick",
    "skills/process-pick/src",
    "skills/wasm-pick",
    "planners/native-keypath",
    "planners/wasm-keypath",
    "tests/fixtures/native-panic",
    "tests/fixtures/native-wrong-api",
    "tests/fixtures/wasm-faults",
];

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let root = manifest
        .parent()
        .expect("tests/ is inside the workspace")
        .to_path_buf();
    println!("cargo:rerun-if-changed=build.rs");
    for source in SOURCES {
        println!("cargo:rerun-if-changed={}", root.join(source).display());
    }
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("set by cargo"));
    let mut constants = String::new();
    for (artifact, path) in build_workspace_plugins(&root, &out.join("native"))
        .into_iter()
        .chain(build_guests(&root, &out.join("wasm")))
    {
        constants.push_str(&format!(
            "/// `{}`{}.\npub const {}: &str = {:?};\n",
            artifact.package,
            match artifact.kind {
                Kind::Wasm(features) if !features.is_empty() =>
                    format!(" (core module, features `{features}`)"),
                Kind::Wasm(_) => " (core module)".to_string(),
                Kind::Native => " (library)".to_string(),
                Kind::Executable => " (executable)".to_string(),
            },
            artifact.constant,
            path.display().to_string()
        ));
    }
    let names: Vec<String> = ARTIFACTS
        .iter()
        .map(|a| format!("{:?}", a.constant))
        .collect();
    constants.push_str(&format!(
        "/// The name of every constant above.\npub const ALL: [&str; {}] = [{}];\n",
        names.len(),
        names.join(", ")
    ));
    let file = out.join("artifacts.rs");
    std::fs::write(&file, constants)
        .unwrap_or_else(|e| panic!("cannot write {}: {e}", file.display()));
}

/// A `cargo build` that takes nothing from the enclosing build but its jobserver: under `cargo
/// clippy` the outer build sets a wrapper (clippy-driver), and its target directory and flags
/// are not the nested build's.
fn cargo() -> Command {
    let mut command = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    command.arg("build").arg("--locked");
    for (key, _) in std::env::vars_os() {
        let key = key.to_string_lossy().into_owned();
        if key == "RUSTC_WORKSPACE_WRAPPER"
            || key == "CARGO_TARGET_DIR"
            || key.starts_with("CARGO_ENCODED_RUSTFLAGS")
            || key.starts_with("RUSTFLAGS")
        {
            command.env_remove(&key);
        }
    }
    command
}

/// Whether this is a `cargo clippy` build, which only checks the tests' code: it needs the
/// artifacts' names, not the artifacts.
fn linting() -> bool {
    std::env::var_os("RUSTC_WORKSPACE_WRAPPER")
        .is_some_and(|wrapper| wrapper.to_string_lossy().contains("clippy-driver"))
}

/// Runs a nested build (not while linting), panicking with cargo's complaint when it fails.
fn run(mut command: Command, what: &str) {
    if linting() {
        return;
    }
    let output = command
        .output()
        .unwrap_or_else(|e| panic!("cannot run cargo to build {what}: {e}"));
    if !output.status.success() {
        panic!(
            "building {what} failed ({}):\n{}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        );
    }
}

/// Builds the native plugins and the process example in one build; returns each with its path.
fn build_workspace_plugins(root: &Path, target_dir: &Path) -> Vec<(&'static Artifact, PathBuf)> {
    let release = std::env::var("PROFILE").is_ok_and(|p| p == "release");
    let mut command = cargo();
    command
        .arg("--manifest-path")
        .arg(root.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(target_dir);
    let plugins: Vec<&Artifact> = ARTIFACTS
        .iter()
        .filter(|a| !matches!(a.kind, Kind::Wasm(_)))
        .collect();
    for artifact in &plugins {
        command.args(["-p", artifact.package]);
    }
    if release {
        command.arg("--release");
    } else {
        // The plugins' own work is a few operations per tick: unoptimised code serves the tests
        // and builds in a fraction of the time (the benches build them optimised).
        command.args(NATIVE_DEV_SETTINGS.iter().flat_map(|s| ["--config", s]));
    }
    run(command, "the native plugins");
    let profile = target_dir.join(if release { "release" } else { "debug" });
    plugins
        .into_iter()
        .map(|artifact| {
            let file = match artifact.kind {
                Kind::Executable => {
                    format!("{}{}", artifact.package, std::env::consts::EXE_SUFFIX)
                }
                _ => format!(
                    "{}{}{}",
                    std::env::consts::DLL_PREFIX,
                    artifact.package.replace('-', "_"),
                    std::env::consts::DLL_SUFFIX
                ),
            };
            (artifact, profile.join(file))
        })
        .collect()
}

/// Builds every WebAssembly guest (`rustup target add wasm32-unknown-unknown` first), one after
/// another on one target directory (so their dependencies build once), copying each module out
/// under its constant's name before the next build can overwrite it (two artifacts are one crate
/// with other features); returns each with its module's path.
fn build_guests(root: &Path, target_dir: &Path) -> Vec<(&'static Artifact, PathBuf)> {
    let modules = target_dir.join("modules");
    if !linting() {
        std::fs::create_dir_all(&modules)
            .unwrap_or_else(|e| panic!("cannot create {}: {e}", modules.display()));
    }
    ARTIFACTS
        .iter()
        .filter_map(|artifact| match artifact.kind {
            Kind::Wasm(features) => Some((artifact, features)),
            _ => None,
        })
        .map(|(artifact, features)| {
            let mut command = cargo();
            command
                .arg("--manifest-path")
                .arg(root.join(artifact.dir).join("Cargo.toml"))
                .args(["--target", "wasm32-unknown-unknown", "--release"])
                .arg("--target-dir")
                .arg(target_dir);
            if !features.is_empty() {
                command.args(["--features", features]);
            }
            run(command, &format!("the guest {}", artifact.dir));
            let built = target_dir
                .join("wasm32-unknown-unknown/release")
                .join(format!("{}.wasm", artifact.package.replace('-', "_")));
            let module = modules.join(format!("{}.wasm", artifact.constant.to_lowercase()));
            if !linting() {
                std::fs::copy(&built, &module).unwrap_or_else(|e| {
                    panic!(
                        "cannot copy {} to {}: {e}",
                        built.display(),
                        module.display()
                    )
                });
            }
            (artifact, module)
        })
        .collect()
}
