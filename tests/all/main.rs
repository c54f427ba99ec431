//! End-to-end tests over the whole workspace (one test binary, as in wasmtime's `tests/all`).

mod artifacts;
mod cli;
mod contract;
mod determinism;
mod emmoe;
mod error_kinds;
mod errors;
mod experiment;
mod faults;
mod golden;
mod header;
mod images;
mod llm;
mod native;
mod perception;
mod process;
mod process_pick;
mod replay;
mod scenarios;
mod skillbench;
mod skills;
mod symbolic;
mod transports;
mod wasm;
mod wasm_runtime;
mod world;
