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
    let component = |dir: &str, extra: &[&str], name: &str| -> PathBuf {
        homie_wasm::guest::build_component(
            &root.join(dir),
            extra,
            Some(&target),
            Some(&out.join(name)),
        )
        .unwrap_or_else(|e| panic!("{e}"))
    };
    Guests {
        pick: component("skills/wasm-pick", &[], "pick.wasm"),
        keypath: component("planners/wasm-keypath", &[], "keypath.wasm"),
        fault: component("host/wasm/fixtures", &[], "fault.wasm"),
        wrong_api: component(
            "host/wasm/fixtures",
            &["--features", "wrong-api"],
            "wrong-api.wasm",
        ),
    }
}
