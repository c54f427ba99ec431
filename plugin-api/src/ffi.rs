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
//! (`docs/plugins.md`); `call` names the method by number:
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
//!         #     actions: vec![Action::GoTo] }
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
//! A C or C++ plugin includes `plugin-api/include/homie_plugin.h` (generated from this module with
//! cbindgen) and defines `homie_plugin_entry` itself.

#![allow(unsafe_code)]

use crate::{
    API_VERSION, PlanRequest, Planner, PluginError, Skill, SkillObservation, SkillRequest,
    TrialStart,
};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::ffi::c_void;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Version of this binary interface (the table layout and calling conventions).
pub const HOMIE_ABI_VERSION: u32 = 1;

/// Name of the entry symbol every native plugin exports.
pub const HOMIE_ENTRY_SYMBOL: &str = "homie_plugin_entry";

/// `HomiePluginTable::kind` of a planner.
pub const HOMIE_KIND_PLANNER: u32 = 1;
/// `HomiePluginTable::kind` of a skill.
pub const HOMIE_KIND_SKILL: u32 = 2;

/// Method: describe yourself (`PlannerInfo` or `SkillInfo`).
pub const HOMIE_METHOD_INFO: u32 = 1;
/// Method (planner): start a trial with a `TrialStart`.
pub const HOMIE_METHOD_BEGIN_TRIAL: u32 = 2;
/// Method (planner): answer a `PlanRequest` with a `PlanResponse`.
pub const HOMIE_METHOD_PLAN: u32 = 3;
/// Method (skill): start an attempt with a `SkillRequest`.
pub const HOMIE_METHOD_BEGIN: u32 = 4;
/// Method (skill): answer a `SkillObservation` with a `SkillCommand`.
pub const HOMIE_METHOD_STEP: u32 = 5;
/// Method (skill): end the attempt.
pub const HOMIE_METHOD_END: u32 = 6;

/// Status: success; the response is the method's JSON result.
pub const HOMIE_STATUS_OK: i32 = 0;
/// Status: the plugin rejected the request (`PluginError::InvalidRequest`).
pub const HOMIE_STATUS_INVALID_REQUEST: i32 = 1;
/// Status: the plugin failed (`PluginError::Internal`).
pub const HOMIE_STATUS_INTERNAL: i32 = 2;
/// Status: the plugin has nothing more to say (`PluginError::Exhausted`).
pub const HOMIE_STATUS_EXHAUSTED: i32 = 3;
/// Status: the plugin panicked; the response is the panic message.
pub const HOMIE_STATUS_PANIC: i32 = 4;
/// Status: the request bytes were not a valid message for the method.
pub const HOMIE_STATUS_BAD_REQUEST: i32 = 5;
/// Status: no such method for this kind of plugin.
pub const HOMIE_STATUS_UNKNOWN_METHOD: i32 = 6;

/// A byte buffer allocated by the plugin and freed by its `HomiePluginTable::free_bytes`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct HomieBytes {
    /// First byte, or null for no bytes.
    pub ptr: *mut u8,
    /// Number of bytes.
    pub len: usize,
}

impl HomieBytes {
    /// No bytes.
    pub const fn empty() -> HomieBytes {
        HomieBytes {
            ptr: std::ptr::null_mut(),
            len: 0,
        }
    }
}

/// Makes one instance: stores it in `*instance` and returns `HOMIE_STATUS_OK`, or returns
/// another status with a JSON error message in `*error`.
pub type HomieCreateFn =
    unsafe extern "C" fn(instance: *mut *mut c_void, error: *mut HomieBytes) -> i32;

/// Frees an instance made by the same table's `create`.
pub type HomieDestroyFn = unsafe extern "C" fn(instance: *mut c_void);

/// Runs `method` on `instance` with `request_len` bytes of JSON at `request`, storing the
/// response bytes in `*response`; returns a `HOMIE_STATUS_*` code.
pub type HomieCallFn = unsafe extern "C" fn(
    instance: *mut c_void,
    method: u32,
    request: *const u8,
    request_len: usize,
    response: *mut HomieBytes,
) -> i32;

/// Frees bytes the plugin returned from `create` or `call`.
pub type HomieFreeBytesFn = unsafe extern "C" fn(bytes: HomieBytes);

/// The signature of `homie_plugin_entry`, the one symbol a native plugin library exports.
pub type HomiePluginEntry = unsafe extern "C" fn() -> *const HomiePluginTable;

/// The table `homie_plugin_entry` returns: static, immutable and valid for the whole process
/// (the host never unloads a library). Every function pointer must be set; the host refuses a
/// table with a null one. Ownership rules: see `docs/plugins.md` ("Native plugins").
///
/// (The function types are spelled out here, not through the `Homie*Fn` aliases, so that
/// cbindgen writes them into the C header.)
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct HomiePluginTable {
    /// `HOMIE_ABI_VERSION`; the first field in every ABI version.
    pub abi_version: u32,
    /// Major version of the plugin API the plugin was built against.
    pub api_major: u32,
    /// Minor version of the plugin API the plugin was built against.
    pub api_minor: u32,
    /// `HOMIE_KIND_PLANNER` or `HOMIE_KIND_SKILL`.
    pub kind: u32,
    /// Makes one instance: stores it in `*instance` and returns `HOMIE_STATUS_OK`, or returns
    /// another status with a JSON error message in `*error` (freed with `free_bytes`).
    pub create:
        Option<unsafe extern "C" fn(instance: *mut *mut c_void, error: *mut HomieBytes) -> i32>,
    /// Frees an instance made by `create`; no call is made on it afterwards.
    pub destroy: Option<unsafe extern "C" fn(instance: *mut c_void)>,
    /// Runs `method` (`HOMIE_METHOD_*`) on `instance` with `request_len` bytes of JSON at
    /// `request` (host-owned, valid during the call only), storing plugin-owned response bytes in
    /// `*response`; returns a `HOMIE_STATUS_*` code.
    pub call: Option<
        unsafe extern "C" fn(
            instance: *mut c_void,
            method: u32,
            request: *const u8,
            request_len: usize,
            response: *mut HomieBytes,
        ) -> i32,
    >,
    /// Frees bytes returned by `create` or `call`, exactly once each.
    pub free_bytes: Option<unsafe extern "C" fn(bytes: HomieBytes)>,
}

// ---------------------------------------------------------------------------------------------
// Plugin side: the functions `export_skill!` and `export_planner!` put in the table.
// ---------------------------------------------------------------------------------------------

/// The table of a skill of type `S` (what [`export_skill!`](crate::export_skill) exports).
pub const fn skill_table<S: Skill + Default + 'static>() -> HomiePluginTable {
    HomiePluginTable {
        abi_version: HOMIE_ABI_VERSION,
        api_major: API_VERSION.major,
        api_minor: API_VERSION.minor,
        kind: HOMIE_KIND_SKILL,
        create: Some(create::<S>),
        destroy: Some(destroy::<S>),
        call: Some(call_skill::<S>),
        free_bytes: Some(free_bytes),
    }
}

/// The table of a planner of type `P` (what [`export_planner!`](crate::export_planner)
/// exports).
pub const fn planner_table<P: Planner + Default + 'static>() -> HomiePluginTable {
    HomiePluginTable {
        abi_version: HOMIE_ABI_VERSION,
        api_major: API_VERSION.major,
        api_minor: API_VERSION.minor,
        kind: HOMIE_KIND_PLANNER,
        create: Some(create::<P>),
        destroy: Some(destroy::<P>),
        call: Some(call_planner::<P>),
        free_bytes: Some(free_bytes),
    }
}

/// Exports a skill type (`Default + Skill`) as this library's native plugin: generates the
/// `homie_plugin_entry` symbol returning [`skill_table`]. Use once per `cdylib`.
#[macro_export]
macro_rules! export_skill {
    ($skill:ty) => {
        /// The homie native plugin entry point (generated by `homie_plugin_api::export_skill!`).
        #[allow(unsafe_code)]
        #[unsafe(no_mangle)]
        pub extern "C" fn homie_plugin_entry() -> *const $crate::ffi::HomiePluginTable {
            static TABLE: $crate::ffi::HomiePluginTable = $crate::ffi::skill_table::<$skill>();
            &TABLE
        }
    };
}

/// Exports a planner type (`Default + Planner`) as this library's native plugin: generates the
/// `homie_plugin_entry` symbol returning [`planner_table`]. Use once per `cdylib`.
#[macro_export]
macro_rules! export_planner {
    ($planner:ty) => {
        /// The homie native plugin entry point (generated by `homie_plugin_api::export_planner!`).
        #[allow(unsafe_code)]
        #[unsafe(no_mangle)]
        pub extern "C" fn homie_plugin_entry() -> *const $crate::ffi::HomiePluginTable {
            static TABLE: $crate::ffi::HomiePluginTable = $crate::ffi::planner_table::<$planner>();
            &TABLE
        }
    };
}

/// The message of a panic payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic payload".to_string())
}

/// A failed call: a status and its message.
type Failure = (i32, String);

fn plugin_failure(error: PluginError) -> Failure {
    match error {
        PluginError::InvalidRequest(m) => (HOMIE_STATUS_INVALID_REQUEST, m),
        PluginError::Internal(m) => (HOMIE_STATUS_INTERNAL, m),
        PluginError::Exhausted(m) => (HOMIE_STATUS_EXHAUSTED, m),
    }
}

/// Hands `bytes` to the caller as a plugin-owned buffer (freed by [`free_bytes`]).
fn into_raw(bytes: Vec<u8>) -> HomieBytes {
    if bytes.is_empty() {
        return HomieBytes::empty();
    }
    let boxed: Box<[u8]> = bytes.into_boxed_slice();
    let len = boxed.len();
    HomieBytes {
        ptr: Box::into_raw(boxed).cast::<u8>(),
        len,
    }
}

/// Frees a buffer made by [`into_raw`].
///
/// # Safety
/// `bytes` must come from this module's `create` or `call` and not have been freed.
unsafe extern "C" fn free_bytes(bytes: HomieBytes) {
    if bytes.ptr.is_null() {
        return;
    }
    // SAFETY: `into_raw` made `{ptr, len}` from a `Box<[u8]>` of exactly `len` bytes, and the
    // caller frees each buffer once; rebuilding the box releases it with the allocator that made
    // it (this library's).
    drop(unsafe { Box::from_raw(std::ptr::slice_from_raw_parts_mut(bytes.ptr, bytes.len)) });
}

/// Stores the outcome of a call in `*out` and returns its status.
///
/// # Safety
/// `out` must be null or valid for a write of one [`HomieBytes`].
unsafe fn finish(outcome: Result<Vec<u8>, Failure>, out: *mut HomieBytes) -> i32 {
    let (status, bytes) = match outcome {
        Ok(bytes) => (HOMIE_STATUS_OK, bytes),
        Err((status, message)) => (
            status,
            serde_json::to_vec(&message).unwrap_or_else(|_| b"\"?\"".to_vec()),
        ),
    };
    if !out.is_null() {
        // SAFETY: `out` is non-null and, by the caller's contract, valid for writes.
        unsafe { out.write(into_raw(bytes)) };
    }
    status
}

/// Runs `body` with panics contained, then stores its outcome in `*out`.
///
/// # Safety
/// `out` must be null or valid for a write of one [`HomieBytes`].
unsafe fn contained(out: *mut HomieBytes, body: impl FnOnce() -> Result<Vec<u8>, Failure>) -> i32 {
    let outcome = catch_unwind(AssertUnwindSafe(body))
        .unwrap_or_else(|payload| Err((HOMIE_STATUS_PANIC, panic_message(payload.as_ref()))));
    // SAFETY: forwarded from the caller.
    unsafe { finish(outcome, out) }
}

/// # Safety
/// `instance` and `error` must be null or valid for a write.
unsafe extern "C" fn create<T: Default + 'static>(
    instance: *mut *mut c_void,
    error: *mut HomieBytes,
) -> i32 {
    if instance.is_null() {
        // SAFETY: forwarded from the caller.
        return unsafe {
            finish(
                Err((HOMIE_STATUS_BAD_REQUEST, "null instance pointer".into())),
                error,
            )
        };
    }
    let mut made: *mut c_void = std::ptr::null_mut();
    // SAFETY: `error` is forwarded from the caller.
    let status = unsafe {
        contained(error, || {
            made = Box::into_raw(Box::<T>::default()).cast::<c_void>();
            Ok(Vec::new())
        })
    };
    // SAFETY: `instance` is non-null and, by the caller's contract, valid for writes.
    unsafe { instance.write(made) };
    status
}

/// # Safety
/// `instance` must be null or come from `create::<T>` and not have been destroyed.
unsafe extern "C" fn destroy<T: 'static>(instance: *mut c_void) {
    if instance.is_null() {
        return;
    }
    // SAFETY: `create::<T>` made `instance` with `Box::<T>::into_raw`; it is destroyed once.
    let _ = catch_unwind(AssertUnwindSafe(|| unsafe {
        drop(Box::from_raw(instance.cast::<T>()));
    }));
}

/// Decodes a request.
fn decode<T: DeserializeOwned>(request: &[u8]) -> Result<T, Failure> {
    serde_json::from_slice(request).map_err(|e| {
        (
            HOMIE_STATUS_BAD_REQUEST,
            format!("cannot decode the request: {e}"),
        )
    })
}

/// Encodes a result.
fn encode<T: Serialize>(value: &T) -> Result<Vec<u8>, Failure> {
    serde_json::to_vec(value).map_err(|e| {
        (
            HOMIE_STATUS_INTERNAL,
            format!("cannot encode the result: {e}"),
        )
    })
}

/// The request bytes of a call.
///
/// # Safety
/// `ptr` must be null or valid for reads of `len` bytes for the returned lifetime.
unsafe fn request_bytes<'a>(ptr: *const u8, len: usize) -> &'a [u8] {
    if ptr.is_null() || len == 0 {
        &[]
    } else {
        // SAFETY: non-null and, by the caller's contract, valid for `len` bytes.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }
}

fn dispatch_skill<S: Skill>(
    skill: &mut S,
    method: u32,
    request: &[u8],
) -> Result<Vec<u8>, Failure> {
    match method {
        HOMIE_METHOD_INFO => encode(&skill.info()),
        HOMIE_METHOD_BEGIN => {
            let request: SkillRequest = decode(request)?;
            skill.begin(&request).map_err(plugin_failure)?;
            encode(&())
        }
        HOMIE_METHOD_STEP => {
            let observation: SkillObservation = decode(request)?;
            let command = skill.step(&observation).map_err(plugin_failure)?;
            encode(&command)
        }
        HOMIE_METHOD_END => {
            skill.end();
            encode(&())
        }
        other => Err((
            HOMIE_STATUS_UNKNOWN_METHOD,
            format!("a skill has no method {other}"),
        )),
    }
}

fn dispatch_planner<P: Planner>(
    planner: &mut P,
    method: u32,
    request: &[u8],
) -> Result<Vec<u8>, Failure> {
    match method {
        HOMIE_METHOD_INFO => encode(&planner.info()),
        HOMIE_METHOD_BEGIN_TRIAL => {
            let start: TrialStart = decode(request)?;
            planner.begin_trial(&start).map_err(plugin_failure)?;
            encode(&())
        }
        HOMIE_METHOD_PLAN => {
            let request: PlanRequest = decode(request)?;
            let response = planner.plan(&request).map_err(plugin_failure)?;
            encode(&response)
        }
        other => Err((
            HOMIE_STATUS_UNKNOWN_METHOD,
            format!("a planner has no method {other}"),
        )),
    }
}

/// # Safety
/// `instance` must come from `create::<S>`, not be destroyed nor in use by another call;
/// `request` must be null or valid for `request_len` bytes; `response` null or valid for a write.
unsafe extern "C" fn call_skill<S: Skill + 'static>(
    instance: *mut c_void,
    method: u32,
    request: *const u8,
    request_len: usize,
    response: *mut HomieBytes,
) -> i32 {
    let body = || {
        if instance.is_null() {
            return Err((HOMIE_STATUS_BAD_REQUEST, "null instance".into()));
        }
        // SAFETY: `instance` is a live `Box<S>` from `create::<S>` that no other call uses.
        let skill = unsafe { &mut *instance.cast::<S>() };
        // SAFETY: the caller keeps the request valid for the call.
        let request = unsafe { request_bytes(request, request_len) };
        dispatch_skill(skill, method, request)
    };
    // SAFETY: `response` is forwarded from the caller.
    unsafe { contained(response, body) }
}

/// # Safety
/// As for [`call_skill`], with an instance from `create::<P>`.
unsafe extern "C" fn call_planner<P: Planner + 'static>(
    instance: *mut c_void,
    method: u32,
    request: *const u8,
    request_len: usize,
    response: *mut HomieBytes,
) -> i32 {
    let body = || {
        if instance.is_null() {
            return Err((HOMIE_STATUS_BAD_REQUEST, "null instance".into()));
        }
        // SAFETY: `instance` is a live `Box<P>` from `create::<P>` that no other call uses.
        let planner = unsafe { &mut *instance.cast::<P>() };
        // SAFETY: the caller keeps the request valid for the call.
        let request = unsafe { request_bytes(request, request_len) };
        dispatch_planner(planner, method, request)
    };
    // SAFETY: `response` is forwarded from the caller.
    unsafe { contained(response, body) }
}

// ---------------------------------------------------------------------------------------------
// Host side: driving a table.
// ---------------------------------------------------------------------------------------------

/// Why a call through the table failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CallError {
    /// The plugin returned an error (statuses 1–3).
    #[error(transparent)]
    Plugin(PluginError),
    /// The plugin panicked; the panic's message.
    #[error("panicked: {0}")]
    Panic(String),
    /// The plugin could not decode the request.
    #[error("bad request: {0}")]
    BadRequest(String),
    /// The plugin has no such method.
    #[error("unknown method: {0}")]
    UnknownMethod(String),
    /// The plugin broke the ABI contract (an unknown status, an unreadable response, a missing
    /// function).
    #[error("{0}")]
    Protocol(String),
}

impl CallError {
    fn from_status(status: i32, message: String) -> CallError {
        match status {
            HOMIE_STATUS_INVALID_REQUEST => CallError::Plugin(PluginError::InvalidRequest(message)),
            HOMIE_STATUS_INTERNAL => CallError::Plugin(PluginError::Internal(message)),
            HOMIE_STATUS_EXHAUSTED => CallError::Plugin(PluginError::Exhausted(message)),
            HOMIE_STATUS_PANIC => CallError::Panic(message),
            HOMIE_STATUS_BAD_REQUEST => CallError::BadRequest(message),
            HOMIE_STATUS_UNKNOWN_METHOD => CallError::UnknownMethod(message),
            other => CallError::Protocol(format!("unknown status {other}: {message}")),
        }
    }
}

/// Copies a plugin's buffer out and frees it with the table's `free_bytes`.
///
/// # Safety
/// `bytes` must be a buffer the plugin behind `free` returned and not yet freed.
unsafe fn take_bytes(bytes: HomieBytes, free: HomieFreeBytesFn) -> Vec<u8> {
    if bytes.ptr.is_null() {
        return Vec::new();
    }
    // SAFETY: the plugin returned `len` readable bytes at `ptr`, valid until freed.
    let copy = unsafe { std::slice::from_raw_parts(bytes.ptr, bytes.len) }.to_vec();
    // SAFETY: freed once, by the library that allocated it, with the pointer it returned.
    unsafe { free(bytes) };
    copy
}

/// The error message carried by a failed call's response (a JSON string; other bytes are shown
/// as text).
fn error_message(bytes: &[u8]) -> String {
    serde_json::from_slice::<String>(bytes)
        .unwrap_or_else(|_| String::from_utf8_lossy(bytes).into_owned())
}

/// One plugin instance made through a table, destroyed on drop.
#[derive(Debug)]
pub struct PluginInstance {
    table: &'static HomiePluginTable,
    call: HomieCallFn,
    free: HomieFreeBytesFn,
    destroy: HomieDestroyFn,
    instance: *mut c_void,
}

// SAFETY: the ABI requires an instance to be movable between threads (Rust plugins are
// `Skill: Send` / `Planner: Send`); `PluginInstance` makes calls only through `&mut self`, so
// never concurrently.
unsafe impl Send for PluginInstance {}

impl PluginInstance {
    /// Makes an instance through `table`.
    ///
    /// # Safety
    /// `table`'s functions must honour the contract of the [module documentation](self) (as the
    /// tables of [`skill_table`] and [`planner_table`] do) and stay valid for the whole process.
    pub unsafe fn new(table: &'static HomiePluginTable) -> Result<PluginInstance, CallError> {
        let missing = |what: &str| CallError::Protocol(format!("the table has no `{what}`"));
        let create = table.create.ok_or_else(|| missing("create"))?;
        let destroy = table.destroy.ok_or_else(|| missing("destroy"))?;
        let call = table.call.ok_or_else(|| missing("call"))?;
        let free = table.free_bytes.ok_or_else(|| missing("free_bytes"))?;
        let mut instance: *mut c_void = std::ptr::null_mut();
        let mut error = HomieBytes::empty();
        // SAFETY: both out-pointers are valid locals; the table honours the contract.
        let status = unsafe { create(&mut instance, &mut error) };
        // SAFETY: `error` is what the plugin stored (or the empty buffer we set).
        let message = unsafe { take_bytes(error, free) };
        if status != HOMIE_STATUS_OK {
            return Err(CallError::from_status(status, error_message(&message)));
        }
        if instance.is_null() {
            return Err(CallError::Protocol("create returned no instance".into()));
        }
        Ok(PluginInstance {
            table,
            call,
            free,
            destroy,
            instance,
        })
    }

    /// The table this instance was made through.
    pub fn table(&self) -> &'static HomiePluginTable {
        self.table
    }

    /// Runs `method` with raw request bytes; the response bytes on success.
    pub fn call_bytes(&mut self, method: u32, request: &[u8]) -> Result<Vec<u8>, CallError> {
        let mut response = HomieBytes::empty();
        // SAFETY: `instance` is live and used by this call only (`&mut self`); the request
        // outlives the call; `response` is a valid local. The table honours the contract.
        let status = unsafe {
            (self.call)(
                self.instance,
                method,
                request.as_ptr(),
                request.len(),
                &mut response,
            )
        };
        // SAFETY: `response` is what the plugin stored (or the empty buffer we set).
        let bytes = unsafe { take_bytes(response, self.free) };
        if status == HOMIE_STATUS_OK {
            Ok(bytes)
        } else {
            Err(CallError::from_status(status, error_message(&bytes)))
        }
    }

    /// Runs `method` with `request` encoded as JSON (`None`: an empty request) and decodes the
    /// JSON response (no bytes read as `null`).
    pub fn call<Req: Serialize, Resp: DeserializeOwned>(
        &mut self,
        method: u32,
        request: Option<&Req>,
    ) -> Result<Resp, CallError> {
        let request = match request {
            Some(request) => serde_json::to_vec(request)
                .map_err(|e| CallError::Protocol(format!("cannot encode the request: {e}")))?,
            None => Vec::new(),
        };
        let bytes = self.call_bytes(method, &request)?;
        let bytes: &[u8] = if bytes.is_empty() { b"null" } else { &bytes };
        serde_json::from_slice(bytes).map_err(|e| {
            let text = String::from_utf8_lossy(bytes);
            let shown: String = text.chars().take(120).collect();
            CallError::Protocol(format!("malformed response ({e}): {shown:?}"))
        })
    }
}

impl Drop for PluginInstance {
    fn drop(&mut self) {
        // SAFETY: `instance` came from this table's `create` and is destroyed exactly once.
        unsafe { (self.destroy)(self.instance) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        API_VERSION, Action, ApiVersion, PlanResponse, PlannerInfo, SkillCommand, SkillInfo,
        SkillStatus,
    };

    /// Panics in `step` at tick 1, fails with `Exhausted` at tick 2, else echoes the tick.
    #[derive(Default)]
    struct Echo {
        begun: bool,
    }

    impl Skill for Echo {
        fn info(&self) -> SkillInfo {
            SkillInfo {
                name: "echo".into(),
                version: "1.2.3".into(),
                api_version: API_VERSION,
                actions: vec![Action::Pick, Action::GoTo],
            }
        }
        fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
            if request.attempt > 5 {
                return Err(PluginError::InvalidRequest("too many attempts".into()));
            }
            self.begun = true;
            Ok(())
        }
        fn step(&mut self, observation: &SkillObservation) -> Result<SkillCommand, PluginError> {
            match observation.tick {
                1 => panic!("echo exploded at tick {}", observation.tick),
                2 => Err(PluginError::Exhausted("tired".into())),
                tick => Ok(SkillCommand {
                    base: [f64::from(tick), -0.5],
                    status: if self.begun {
                        SkillStatus::Failed(format!("tick {tick} ✓"))
                    } else {
                        SkillStatus::Running
                    },
                    ..SkillCommand::idle()
                }),
            }
        }
    }

    #[derive(Default)]
    struct Constant;

    impl Planner for Constant {
        fn info(&self) -> PlannerInfo {
            PlannerInfo {
                name: "constant".into(),
                version: "0".into(),
                api_version: API_VERSION,
                privileged: true,
                goal_informed: false,
            }
        }
        fn begin_trial(&mut self, start: &TrialStart) -> Result<(), PluginError> {
            if start.seed == 13 {
                panic!("unlucky seed");
            }
            Ok(())
        }
        fn plan(&mut self, request: &PlanRequest) -> Result<PlanResponse, PluginError> {
            Ok(PlanResponse::text(format!(
                "round {}: {}",
                request.round, request.task
            )))
        }
    }

    #[derive(Default)]
    struct Fragile;

    impl Skill for Fragile {
        fn info(&self) -> SkillInfo {
            panic!("no info today")
        }
        fn begin(&mut self, _: &SkillRequest) -> Result<(), PluginError> {
            Ok(())
        }
        fn step(&mut self, _: &SkillObservation) -> Result<SkillCommand, PluginError> {
            Ok(SkillCommand::idle())
        }
    }

    static ECHO: HomiePluginTable = skill_table::<Echo>();
    static CONSTANT: HomiePluginTable = planner_table::<Constant>();
    static FRAGILE: HomiePluginTable = skill_table::<Fragile>();

    fn instance(table: &'static HomiePluginTable) -> PluginInstance {
        // SAFETY: the tables come from `skill_table` / `planner_table`.
        unsafe { PluginInstance::new(table) }.expect("instance")
    }

    fn observation(tick: u32) -> SkillObservation {
        let arm = vec![0.0; crate::kinematics::ARM_DOF];
        let json = serde_json::json!({
            "tick": tick, "base": [0.0, 0.0, 0.0], "base_velocity": [0.0, 0.0],
            "arm": arm, "grasp_point": [0.0, 0.0, 1.0],
            "gripper": {"closed": false, "holding": null, "handle": null},
            "target": {"position": [1.0, 2.0, 0.5], "yaw": 0.0, "joint_position": null, "handle": null},
            "place": null,
            "lidar": {"angle_min": 0.0, "angle_increment": 0.1, "max_range": 5.0, "ranges": [1.0, 2.5]}
        });
        serde_json::from_value(json).expect("observation")
    }

    #[test]
    fn tables_describe_their_kind_and_versions() {
        assert_eq!(ECHO.abi_version, HOMIE_ABI_VERSION);
        assert_eq!(ECHO.kind, HOMIE_KIND_SKILL);
        assert_eq!(CONSTANT.kind, HOMIE_KIND_PLANNER);
        assert_eq!(
            ApiVersion {
                major: ECHO.api_major,
                minor: ECHO.api_minor
            },
            API_VERSION
        );
    }

    #[test]
    fn skill_messages_round_trip_as_json() {
        let mut echo = instance(&ECHO);
        let info: SkillInfo = echo.call::<(), _>(HOMIE_METHOD_INFO, None).expect("info");
        assert_eq!(info, Echo::default().info());
        let command: SkillCommand = echo
            .call(HOMIE_METHOD_STEP, Some(&observation(7)))
            .expect("step");
        assert_eq!(command.base, [7.0, -0.5]);
        assert_eq!(command.status, SkillStatus::Running);
        let raw = echo
            .call_bytes(
                HOMIE_METHOD_STEP,
                &serde_json::to_vec(&observation(3)).expect("json"),
            )
            .expect("step");
        let text = String::from_utf8(raw).expect("utf-8");
        assert!(text.contains(r#""status":{"status":"running"}"#), "{text}");
        echo.call::<(), ()>(HOMIE_METHOD_END, None).expect("end");
    }

    #[test]
    fn planner_messages_round_trip_as_json() {
        let mut planner = instance(&CONSTANT);
        let info: PlannerInfo = planner
            .call::<(), _>(HOMIE_METHOD_INFO, None)
            .expect("info");
        assert!(info.privileged);
        let request: PlanRequest = serde_json::from_value(serde_json::json!({
            "round": 4, "reask": 0, "task": "tidy up ünïcode", "inventory": [], "history": [],
            "feedback": null, "observation": {"room": null, "views": [], "inventory": []},
            "models": [], "prompt": {"system": "s", "user": "u"}
        }))
        .expect("request");
        let response: PlanResponse = planner
            .call(HOMIE_METHOD_PLAN, Some(&request))
            .expect("plan");
        assert_eq!(response.text, "round 4: tidy up ünïcode");
    }

    #[test]
    fn panics_become_errors_and_the_instance_stays_callable() {
        let mut echo = instance(&ECHO);
        let error = echo
            .call::<_, SkillCommand>(HOMIE_METHOD_STEP, Some(&observation(1)))
            .expect_err("panics");
        assert_eq!(error, CallError::Panic("echo exploded at tick 1".into()));
        let command: SkillCommand = echo
            .call(HOMIE_METHOD_STEP, Some(&observation(0)))
            .expect("still callable");
        assert_eq!(command.base[0], 0.0);

        let mut planner = instance(&CONSTANT);
        let start: TrialStart = serde_json::from_value(serde_json::json!({
            "task_id": "t", "instruction": "i", "trial": 0, "seed": 13, "models": [], "keypaths": []
        }))
        .expect("start");
        let error = planner
            .call::<_, ()>(HOMIE_METHOD_BEGIN_TRIAL, Some(&start))
            .expect_err("panics");
        assert_eq!(error, CallError::Panic("unlucky seed".into()));

        let mut fragile = instance(&FRAGILE);
        let error = fragile
            .call::<(), SkillInfo>(HOMIE_METHOD_INFO, None)
            .expect_err("panics");
        assert_eq!(error, CallError::Panic("no info today".into()));
    }

    #[test]
    fn plugin_errors_keep_their_kind() {
        let mut echo = instance(&ECHO);
        let error = echo
            .call::<_, SkillCommand>(HOMIE_METHOD_STEP, Some(&observation(2)))
            .expect_err("exhausted");
        assert_eq!(
            error,
            CallError::Plugin(PluginError::Exhausted("tired".into()))
        );
        assert_eq!(error.to_string(), "exhausted: tired");
    }

    #[test]
    fn bad_requests_and_unknown_methods_are_reported() {
        let mut echo = instance(&ECHO);
        let error = echo
            .call_bytes(HOMIE_METHOD_STEP, b"{not json")
            .expect_err("bad request");
        assert!(
            matches!(&error, CallError::BadRequest(m) if m.contains("cannot decode")),
            "{error}"
        );
        let error = echo
            .call_bytes(HOMIE_METHOD_PLAN, b"")
            .expect_err("not a skill method");
        assert!(matches!(error, CallError::UnknownMethod(_)), "{error}");
        let mut planner = instance(&CONSTANT);
        let error = planner
            .call_bytes(HOMIE_METHOD_STEP, b"")
            .expect_err("not a planner method");
        assert!(matches!(error, CallError::UnknownMethod(_)), "{error}");
    }

    #[test]
    fn null_pointers_are_refused_not_dereferenced() {
        let call = ECHO.call.expect("call");
        let mut response = HomieBytes::empty();
        // SAFETY: a null instance is part of the contract's checked inputs; `response` is valid.
        let status = unsafe {
            call(
                std::ptr::null_mut(),
                HOMIE_METHOD_INFO,
                std::ptr::null(),
                0,
                &mut response,
            )
        };
        assert_eq!(status, HOMIE_STATUS_BAD_REQUEST);
        let free = ECHO.free_bytes.expect("free");
        // SAFETY: `response` was just returned by this table.
        let message = unsafe { take_bytes(response, free) };
        assert_eq!(error_message(&message), "null instance");
        let create = ECHO.create.expect("create");
        // SAFETY: null out-pointers are checked by `create`.
        let status = unsafe { create(std::ptr::null_mut(), std::ptr::null_mut()) };
        assert_eq!(status, HOMIE_STATUS_BAD_REQUEST);
    }

    #[test]
    fn tables_with_missing_functions_are_refused() {
        static BROKEN: HomiePluginTable = HomiePluginTable {
            call: None,
            ..skill_table::<Echo>()
        };
        // SAFETY: the table's other functions come from `skill_table`.
        let error = unsafe { PluginInstance::new(&BROKEN) }.expect_err("no call");
        assert_eq!(error, CallError::Protocol("the table has no `call`".into()));
    }
}
