//! The host side of the ABI: [`PluginInstance`], one instance made through a table, and the
//! calls on it.

use super::abi::{
    HOMIE_STATUS_BAD_REQUEST, HOMIE_STATUS_OK, HOMIE_STATUS_PANIC, HOMIE_STATUS_UNKNOWN_METHOD,
    HomieBytes, HomieCallFn, HomieDestroyFn, HomieFreeBytesFn, HomiePluginTable,
};
use crate::protocol::Method;
use crate::{ErrorKind, PluginError};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::ffi::c_void;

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
        if let Some(kind) = ErrorKind::from_code(status) {
            return CallError::Plugin(PluginError::new(kind, message));
        }
        match status {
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
pub(crate) unsafe fn take_bytes(bytes: HomieBytes, free: HomieFreeBytesFn) -> Vec<u8> {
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
pub(crate) fn error_message(bytes: &[u8]) -> String {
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
    /// `table`'s functions must honour the contract of the [ABI documentation](super) (as the
    /// tables of [`skill_table`](super::skill_table) and
    /// [`planner_table`](super::planner_table) do) and stay valid for the whole process.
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
    pub fn call_bytes(&mut self, method: Method, request: &[u8]) -> Result<Vec<u8>, CallError> {
        let mut response = HomieBytes::empty();
        // SAFETY: `instance` is live and used by this call only (`&mut self`); the request
        // outlives the call; `response` is a valid local. The table honours the contract.
        let status = unsafe {
            (self.call)(
                self.instance,
                method.code(),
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
        method: Method,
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
