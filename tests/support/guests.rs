//! The WebAssembly guests as components: the build script compiles each guest crate to a core
//! module ([`crate::artifacts`]); here each is turned into a component (what `homie plugins
//! build-wasm` does after compiling) once per test run, beside the modules.

use crate::artifacts;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Paths of the components.
#[derive(Debug)]
pub struct Guests {
    /// `skills/wasm-pick`.
    pub pick: PathBuf,
    /// `planners/wasm-keypath`.
    pub keypath: PathBuf,
    /// `tests/fixtures/wasm-faults`: a skill that traps, loops or allocates without bound.
    pub fault: PathBuf,
    /// The same with the `wrong-api` feature: it reports API version 99.0.
    pub wrong_api: PathBuf,
}

static GUESTS: OnceLock<Guests> = OnceLock::new();

/// The guest components, componentized once.
pub fn guests() -> &'static Guests {
    GUESTS.get_or_init(|| Guests {
        pick: component(artifacts::WASM_PICK, "pick"),
        keypath: component(artifacts::WASM_KEYPATH, "keypath"),
        fault: component(artifacts::WASM_FAULTS, "fault"),
        wrong_api: component(artifacts::WASM_WRONG_API, "wrong-api"),
    })
}

/// The component of core module `module`, written as `<name>.component.wasm` beside it.
fn component(module: &str, name: &str) -> PathBuf {
    let module = Path::new(module);
    let bytes = std::fs::read(module)
        .unwrap_or_else(|e| panic!("cannot read the guest module {}: {e}", module.display()));
    let component = homie_wasm::guest::componentize(&bytes, module)
        .unwrap_or_else(|e| panic!("cannot componentize {}: {e}", module.display()));
    let path = module.with_file_name(format!("{name}.component.wasm"));
    std::fs::write(&path, component)
        .unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    path
}
