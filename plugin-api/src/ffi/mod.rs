//! The native plugin ABI: a planner or skill compiled into a dynamic library (`cdylib`) that the
//! host loads in-process.
//!
//! # The entry symbol and its table
//!
//! A library exports exactly one C function, `homie_plugin_entry`, which takes no argument and
//! returns a pointer to a static, immutable [`HomiePluginTable`]:
//!
//! | field | type | meaning |
//! |---|---|---|
//! | `abi_version` | `u32` | [`HOMIE_ABI_VERSION`] (1). Always the first field, in every ABI version: the host reads it before anything else and refuses a version it does not speak. |
//! | `api_major`, `api_minor` | `u32` | the plugin API ([`crate::API_VERSION`]) the plugin was built against; the host accepts the same major and a minor not newer than its own. |
//! | `kind` | `u32` | [`HOMIE_KIND_PLANNER`] (1) or [`HOMIE_KIND_SKILL`] (2). |
//! | `create` | fn | makes one opaque instance. |
//! | `destroy` | fn | frees an instance. |
//! | `call` | fn | runs one method on an instance. |
//! | `free_bytes` | fn | frees a byte buffer the plugin returned. |
//!
//! The table and the code it points to must stay valid for as long as the process runs: the host
//! never unloads a library.
//!
//! # Methods and their encoding
//!
//! Every message is UTF-8 JSON of the same serde types the process protocol uses
//! (`docs/plugins.md`); `call` names the method by its number, [`Method::code`](crate::protocol::Method::code)
//! (the methods and their numbers are the protocol's, [`crate::protocol::Method`]):
//!
//! | method | kind | request | response |
//! |---|---|---|---|
//! | [`HOMIE_METHOD_INFO`] (1) | both | empty | `PlannerInfo` or `SkillInfo` |
//! | [`HOMIE_METHOD_BEGIN_TRIAL`] (2) | planner | `TrialStart` | `null` |
//! | [`HOMIE_METHOD_PLAN`] (3) | planner | `PlanRequest` | `PlanResponse` |
//! | [`HOMIE_METHOD_BEGIN`] (4) | skill | `SkillRequest` | `null` |
//! | [`HOMIE_METHOD_STEP`] (5) | skill | `SkillObservation` | `SkillCommand` |
//! | [`HOMIE_METHOD_END`] (6) | skill | empty | `null` |
//!
//! `call` returns a status. On [`HOMIE_STATUS_OK`] (0) the response bytes are the method's JSON
//! result; on any other status they are a JSON string holding the error message:
//!
//! | status | meaning | host-side error |
//! |---|---|---|
//! | 0 `OK` | success | — |
//! | 1 `INVALID_REQUEST` | the plugin returned `PluginError::InvalidRequest` | the same |
//! | 2 `INTERNAL` | the plugin returned `PluginError::Internal` | the same |
//! | 3 `EXHAUSTED` | the plugin returned `PluginError::Exhausted` | the same |
//! | 4 `PANIC` | the plugin panicked; the message is the panic's | the call fails |
//! | 5 `BAD_REQUEST` | the request bytes could not be decoded | the call fails |
//! | 6 `UNKNOWN_METHOD` | the method does not exist for this kind | the call fails |
//!
//! # Ownership
//!
//! - **Request bytes** belong to the host. They are valid only for the duration of the `call`;
//!   the plugin must not keep or free them. An empty request may be passed as a null pointer with
//!   length 0.
//! - **Response bytes** belong to the plugin. Before each call the host sets `*response` to
//!   `{ptr: NULL, len: 0}`; the plugin may store a buffer it allocated there (with its own
//!   allocator). The host copies the bytes out and then calls the *same table's* `free_bytes`
//!   exactly once with the unchanged `{ptr, len}`, whatever the status. A null `ptr` means no
//!   bytes (read as JSON `null`) and is never freed.
//! - **`create`** stores a new instance in `*instance` and returns 0, or returns a non-zero
//!   status with an error message in `*error` (freed as above). An instance is freed by exactly
//!   one `destroy`; the host makes no call on it afterwards.
//! - **Threads**: the host may move an instance between threads but never calls into one
//!   instance concurrently. Different instances may be called concurrently.
//!
//! # Panics and crashes
//!
//! Every function generated here runs the plugin's code under
//! [`std::panic::catch_unwind`]: a panic becomes [`HOMIE_STATUS_PANIC`] with the panic's message,
//! never an unwind across the C boundary. A crash (a segmentation fault, an abort) cannot be
//! contained in-process and takes the host down with it: use the process transport for code you
//! do not trust.
//!
//! # Writing a Rust plugin
//!
//! In a crate with `[lib] crate-type = ["cdylib"]`, one line exports a `Default + Skill` type
//! (or, with [`export_planner!`](crate::export_planner), a `Default + Planner`):
//!
//! ```
//! use homie_plugin_api::{Skill, SkillCommand, SkillInfo, SkillObservation, SkillRequest};
//! # use homie_plugin_api::{API_VERSION, Action, PluginError};
//!
//! #[derive(Default)]
//! struct StandStill;
//!
//! impl Skill for StandStill {
//!     fn info(&self) -> SkillInfo {
//!         # SkillInfo { name: "still".into(), version: "1".into(), api_version: API_VERSION,
//!         #     actions: vec![Action::GoTo], perception: false, camera: None, profiles: vec![] }
//!         // …
//!     }
//!     fn begin(&mut self, _: &SkillRequest) -> Result<(), PluginError> {
//!         Ok(())
//!     }
//!     fn step(&mut self, _: &SkillObservation) -> Result<SkillCommand, PluginError> {
//!         Ok(SkillCommand::done())
//!     }
//! }
//!
//! homie_plugin_api::export_skill!(StandStill);
//!
//! // What the host sees:
//! // SAFETY: the table is static and valid for the whole process.
//! let table = unsafe { &*homie_plugin_entry() };
//! assert_eq!(table.abi_version, homie_plugin_api::ffi::HOMIE_ABI_VERSION);
//! assert_eq!(table.kind, homie_plugin_api::ffi::HOMIE_KIND_SKILL);
//! ```
//!
//! A C or C++ plugin includes `plugin-api/include/homie_plugin.h` (generated from [`abi`] with
//! cbindgen) and defines `homie_plugin_entry` itself.
//!
//! # Layout
//!
//! - [`abi`]: the table, its function types and its constants (what the C header declares);
//!   the method, kind and error numbers are the protocol's ([`crate::protocol`]);
//! - [`guest`]: the plugin side, the tables [`skill_table`] and [`planner_table`] that
//!   [`export_skill!`](crate::export_skill) and [`export_planner!`](crate::export_planner)
//!   export, answering through [`crate::protocol::dispatch`];
//! - [`host`]: the host side, [`PluginInstance`] driving a table.

#![allow(unsafe_code)]

pub mod abi;
pub mod guest;
pub mod host;

pub use abi::*;
pub use guest::{planner_table, skill_table};
pub use host::{CallError, PluginInstance};

#[cfg(test)]
mod tests;
