//! Builds the guest components the tests load with `homie_wasm::guest` (what `homie wasm build`
//! runs): `cargo build --target wasm32-unknown-unknown --release` of each guest crate into a
//! target directory of its own (under the test target's temporary directory, so the outer
//! build's lock is not contended), then componentizes the core modules. Every test binary of the workspace shares the same
//! target directory (`CARGO_TARGET_TMPDIR` is workspace-wide), so the guests are compiled once.

use std::path::{Path, PathBuf};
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

/// The workspace root: the nearest ancestor of the testing crate holding the WIT package (this
/// file also serves the end-to-end tests in `tests/`).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .find(|dir| dir.join("plugin-api/wit/homie.wit").is_file())
        .expect("the testing crate lies inside the homie workspace")
        .to_path_buf()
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
    let module =
        homie_wasm::guest::build(dir, extra, Some(target)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        module.file_stem().and_then(|s| s.to_str()),
        Some(artifact),
        "the guest {} built {}",
        dir.display(),
        module.display()
    );
    std::fs::read(&module).expect("read the guest module")
}

/// Turns a core module with its component-type section into a component at `to`.
fn componentize(module: &[u8], to: &Path) -> PathBuf {
    let component = homie_wasm::guest::componentize(module, to).unwrap_or_else(|e| panic!("{e}"));
    std::fs::write(to, component).expect("write the component");
    to.to_path_buf()
}
