//! End-to-end tests over the whole workspace (one test binary, as in wasmtime's `tests/all`).

mod determinism;
mod errors;
mod experiment;
mod faults;
mod native;
mod process;
mod skills;
