//! The binary interface itself: the table a library's `homie_plugin_entry` returns, the
//! function types in it and the constants of the C header (`include/homie_plugin.h`, generated
//! from this file by cbindgen). The numbers of the kinds, the methods and the plugin-error
//! statuses are the protocol's ([`PluginKind::code`], [`Method::code`], [`ErrorKind::code`]);
//! the header test writes them into the header from there.

use crate::ErrorKind;
use crate::protocol::{Method, PluginKind};
use std::ffi::c_void;

/// Version of this binary interface (the table layout and calling conventions).
pub const HOMIE_ABI_VERSION: u32 = 1;

/// Name of the entry symbol every native plugin exports.
pub const HOMIE_ENTRY_SYMBOL: &str = "homie_plugin_entry";

/// `HomiePluginTable::kind` of a planner.
pub const HOMIE_KIND_PLANNER: u32 = PluginKind::Planner.code();
/// `HomiePluginTable::kind` of a skill.
pub const HOMIE_KIND_SKILL: u32 = PluginKind::Skill.code();

/// Method: describe yourself (`PlannerInfo` or `SkillInfo`).
pub const HOMIE_METHOD_INFO: u32 = Method::Info.code();
/// Method (planner): start a trial with a `TrialStart`.
pub const HOMIE_METHOD_BEGIN_TRIAL: u32 = Method::BeginTrial.code();
/// Method (planner): answer a `PlanRequest` with a `PlanResponse`.
pub const HOMIE_METHOD_PLAN: u32 = Method::Plan.code();
/// Method (skill): start an attempt with a `SkillRequest`.
pub const HOMIE_METHOD_BEGIN: u32 = Method::Begin.code();
/// Method (skill): answer a `SkillObservation` with a `SkillCommand`.
pub const HOMIE_METHOD_STEP: u32 = Method::Step.code();
/// Method (skill): end the attempt.
pub const HOMIE_METHOD_END: u32 = Method::End.code();

/// Status: success; the response is the method's JSON result.
pub const HOMIE_STATUS_OK: i32 = 0;
/// Status: the plugin rejected the request (`PluginError::InvalidRequest`).
pub const HOMIE_STATUS_INVALID_REQUEST: i32 = ErrorKind::InvalidRequest.code();
/// Status: the plugin failed (`PluginError::Internal`).
pub const HOMIE_STATUS_INTERNAL: i32 = ErrorKind::Internal.code();
/// Status: the plugin has nothing more to say (`PluginError::Exhausted`).
pub const HOMIE_STATUS_EXHAUSTED: i32 = ErrorKind::Exhausted.code();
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
