//! Builds the guest components the tests load: `cargo build --target wasm32-unknown-unknown
//! --release` of each guest crate into a target directory of its own (under the test target's
//! temporary directory, so the outer build's lock is not contended), then componentizes the
//! core modules with `wit-component`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// Paths of the built components.
pub struct Guests {
    /// `skills/wasm-pick`.
    pub pick: PathBuf,
    /// `planners/wasm-keypath`.
    pub keypath: PathBuf,
    /// `host/wasm/fixtures`.
    pub fault: PathBuf,
    /// `host/wasm/fixtures` with the `wrong-api` feature.
    pub wrong_api: PathBuf,
}

static GUESTS: OnceLock<Guests> = OnceLock::new();

/// The guest components, built once per test binary.
pub fn guests() -> &'static Guests {
    GUESTS.get_or_init(build_all)
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn build_all() -> Guests {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("homie-wasm-guests");
    let target = out.join("target");
    let root = root();
    let pick = build(
        &root.join("skills/wasm-pick"),
        &[],
        &target,
        "homie_wasm_pick",
    );
    let keypath = build(
        &root.join("planners/wasm-keypath"),
        &[],
        &target,
        "homie_wasm_keypath",
    );
    let fault = build(
        &root.join("host/wasm/fixtures"),
        &[],
        &target,
        "homie_wasm_fixtures",
    );
    let wrong = build(
        &root.join("host/wasm/fixtures"),
        &["--features", "wrong-api"],
        &target,
        "homie_wasm_fixtures",
    );
    Guests {
        pick: componentize(&pick, &out.join("pick.wasm")),
        keypath: componentize(&keypath, &out.join("keypath.wasm")),
        fault: componentize(&fault, &out.join("fault.wasm")),
        wrong_api: componentize(&wrong, &out.join("wrong-api.wasm")),
    }
}

/// Builds one guest crate and returns its core module's bytes.
fn build(dir: &Path, extra: &[&str], target: &Path, artifact: &str) -> Vec<u8> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut command = Command::new(cargo);
    command
        .arg("build")
        .arg("--quiet")
        .arg("--manifest-path")
        .arg(dir.join("Cargo.toml"))
        .args(["--target", "wasm32-unknown-unknown", "--release"])
        .args(extra)
        .arg("--target-dir")
        .arg(target);
    // Nothing of the outer build's configuration applies to the guests.
    for (key, _) in std::env::vars_os() {
        let key = key.to_string_lossy().into_owned();
        if (key.starts_with("CARGO_") && key != "CARGO_HOME")
            || key.starts_with("RUSTFLAGS")
            || key == "CARGO_ENCODED_RUSTFLAGS"
        {
            command.env_remove(&key);
        }
    }
    let status = command.status().expect("run cargo for a guest");
    assert!(
        status.success(),
        "building the guest {} failed (is the target installed? \
         `rustup target add wasm32-unknown-unknown`)",
        dir.display()
    );
    let module = target
        .join("wasm32-unknown-unknown/release")
        .join(format!("{artifact}.wasm"));
    std::fs::read(&module).expect("read the guest module")
}

/// Turns a core module with its component-type section into a component at `to`.
fn componentize(module: &[u8], to: &Path) -> PathBuf {
    let component = wit_component::ComponentEncoder::default()
        .module(module)
        .expect("component type section")
        .validate(true)
        .encode()
        .expect("componentize");
    std::fs::write(to, component).expect("write the component");
    to.to_path_buf()
}
