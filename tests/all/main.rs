//! End-to-end tests over the whole workspace (one test binary, as in wasmtime's `tests/all`).

mod determinism;
mod emmoe;
mod error_kinds;
mod errors;
mod experiment;
mod faults;
mod golden;
mod images;
mod llm;
mod native;
mod process;
mod replay;
mod skills;
mod symbolic;
mod wasm;

/// Builds the WebAssembly guest components (shared with homie-wasm's own tests).
#[path = "../../host/wasm/tests/support/mod.rs"]
mod wasm_guests;
