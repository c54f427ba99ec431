//! The native transport: a planner or skill compiled into a dynamic library (a Rust `cdylib`
//! built with `homie_plugin_api::export_skill!` / `export_planner!`, or C/C++ against
//! `plugin-api/include/homie_plugin.h`) and loaded in-process with libloading.
//!
//! Opening a library checks, in order: the file's sha256 when the configuration pins one, the
//! entry symbol `homie_plugin_entry`, the ABI version and the table's functions. A library is
//! never unloaded (its `Library` handle is leaked), so the table and code it hands out stay
//! valid for the life of the process. The handshake (the kind and the plugin API version, both
//! the table's and the info's) is the remote's, as for every transport
//! ([`homie_plugin_api::remote`]).
//!
//! This module is only the channel: an instance made through the table and one call on it. A
//! plugin's error fails the call with its kind and message; a panic (which the ABI turns into a
//! status) fails it too and the instance is replaced by a fresh one at the next call. A crash —
//! a segmentation fault, an abort — **cannot be contained in-process** and takes the host down:
//! run untrusted code through the process transport instead.

#![allow(unsafe_code)]

use crate::plugins::{PluginError, file_sha256};
use homie_plugin_api::ApiVersion;
use homie_plugin_api::ffi::{
    CallError, HOMIE_ABI_VERSION, HOMIE_ENTRY_SYMBOL, HomiePluginEntry, HomiePluginTable,
    PluginInstance,
};
use homie_plugin_api::protocol::{Hello, Method, PluginKind};
use homie_plugin_api::remote::{
    Channel, ChannelError, ConnectError, Open, RemotePlanner, RemoteSkill,
};
use std::path::PathBuf;

/// How to load a native plugin.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NativeConfig {
    /// Name of the plugin (its configuration entry), for messages.
    pub name: String,
    /// The dynamic library.
    pub path: PathBuf,
    /// The sha256 the file must have (lower-case hex), when pinned.
    pub sha256: Option<String>,
}

/// Planner or skill, as a library's table says.
pub type NativeKind = PluginKind;

/// A loaded library: its validated table.
#[derive(Debug, Clone)]
pub struct NativeLibrary {
    config: NativeConfig,
    table: &'static HomiePluginTable,
    kind: NativeKind,
}

/// The host's error about the library of `config`.
fn native_error(config: &NativeConfig, message: impl Into<String>) -> PluginError {
    PluginError::Native {
        name: config.name.clone(),
        path: config.path.clone(),
        message: message.into(),
    }
}

impl NativeLibrary {
    /// Verifies the pinned sha256, loads the library (never to be unloaded), and checks its
    /// table: ABI version, kind and functions.
    pub fn open(config: &NativeConfig) -> Result<NativeLibrary, PluginError> {
        let error = |message: String| native_error(config, message);
        if let Some(expected) = &config.sha256 {
            let actual =
                file_sha256(&config.path).map_err(|e| error(format!("cannot read it: {e}")))?;
            if !actual.eq_ignore_ascii_case(expected.trim()) {
                return Err(error(format!(
                    "sha256 mismatch: the file has {actual}, the configuration expects {}",
                    expected.trim()
                )));
            }
        }
        let table = load_table(config)?;
        let kind = PluginKind::from_code(table.kind).ok_or_else(|| {
            error(format!(
                "unknown kind {} (expected {} planner or {} skill)",
                table.kind,
                PluginKind::Planner.code(),
                PluginKind::Skill.code()
            ))
        })?;
        for (present, what) in [
            (table.create.is_some(), "create"),
            (table.destroy.is_some(), "destroy"),
            (table.call.is_some(), "call"),
            (table.free_bytes.is_some(), "free_bytes"),
        ] {
            if !present {
                return Err(error(format!("its table has no `{what}` function")));
            }
        }
        Ok(NativeLibrary {
            config: config.clone(),
            table,
            kind,
        })
    }

    /// The configuration it was loaded from.
    pub fn config(&self) -> &NativeConfig {
        &self.config
    }

    /// Planner or skill.
    pub fn kind(&self) -> NativeKind {
        self.kind
    }

    /// The plugin API version it was built against.
    pub fn api_version(&self) -> ApiVersion {
        ApiVersion {
            major: self.table.api_major,
            minor: self.table.api_minor,
        }
    }

    /// A fresh instance.
    fn instance(&self) -> Result<PluginInstance, String> {
        // SAFETY: the table passed `open`'s checks and lives forever; its functions are the
        // plugin's, trusted to honour the ABI (see the module documentation).
        unsafe { PluginInstance::new(self.table) }.map_err(|e| format!("cannot create: {e}"))
    }
}

/// Loads the library (never to be unloaded) and returns its table of ABI version 1.
fn load_table(config: &NativeConfig) -> Result<&'static HomiePluginTable, PluginError> {
    let error = |message: String| native_error(config, message);
    // SAFETY: loading a library runs its initialisers; that is what a native plugin is
    // (trusted code, see the module documentation). The sha256 checked before pins which code.
    let library = unsafe { libloading::Library::new(&config.path) }
        .map_err(|e| error(format!("cannot load it: {e}")))?;
    // SAFETY: the symbol is declared by the ABI with exactly this signature.
    let entry: HomiePluginEntry = unsafe {
        *library
            .get::<HomiePluginEntry>(HOMIE_ENTRY_SYMBOL.as_bytes())
            .map_err(|e| {
                error(format!(
                    "no `{HOMIE_ENTRY_SYMBOL}` symbol (is it a homie plugin?): {e}"
                ))
            })?
    };
    // Never unloaded: the table and every function it points to live as long as the process.
    std::mem::forget(library);
    // SAFETY: the library stays loaded forever; the entry takes no arguments.
    let pointer = unsafe { entry() };
    if pointer.is_null() {
        return Err(error(format!("`{HOMIE_ENTRY_SYMBOL}` returned no table")));
    }
    // SAFETY: the first field of every ABI version's table is the `u32` ABI version, so it
    // can be read before the layout is known.
    let abi = unsafe { pointer.cast::<u32>().read() };
    if abi != HOMIE_ABI_VERSION {
        return Err(error(format!(
            "speaks native ABI {abi}, this host speaks {HOMIE_ABI_VERSION}"
        )));
    }
    // SAFETY: ABI version 1 means the pointer is to a static `HomiePluginTable` that is never
    // freed (the library is never unloaded).
    Ok(unsafe { &*pointer })
}

/// The channel to a native plugin: one instance made through its table.
#[derive(Debug)]
pub struct NativeChannel {
    library: NativeLibrary,
    instance: Option<PluginInstance>,
    label: String,
}

impl NativeChannel {
    /// A channel to `library`'s plugin (an instance is made when it starts).
    pub fn new(library: NativeLibrary) -> NativeChannel {
        let label = format!("plugin `{}`", library.config.name);
        NativeChannel {
            library,
            instance: None,
            label,
        }
    }

    /// The library.
    pub fn library(&self) -> &NativeLibrary {
        &self.library
    }
}

impl Channel for NativeChannel {
    fn start(&mut self) -> Result<Hello, String> {
        self.instance = None;
        let mut instance = self.library.instance()?;
        let info = instance
            .call_bytes(Method::Info, &[])
            .map_err(|e| format!("info: {e}"))?;
        let info =
            serde_json::from_slice(&info).map_err(|e| format!("info: malformed JSON: {e}"))?;
        self.instance = Some(instance);
        let api = self.library.api_version();
        Ok(Hello::local(self.library.kind, info, Some(api)))
    }

    fn call(&mut self, method: Method, request: &[u8]) -> Result<Vec<u8>, ChannelError> {
        let name = &self.library.config.name;
        let Some(instance) = self.instance.as_mut() else {
            return Err(ChannelError::Fault(format!(
                "plugin `{name}`: {method}: no instance"
            )));
        };
        instance
            .call_bytes(method, request)
            .map_err(|error| match error {
                CallError::Plugin(error) => ChannelError::Plugin(error),
                CallError::Panic(message) => {
                    ChannelError::Fault(format!("plugin `{name}` panicked in {method}: {message}"))
                }
                other => ChannelError::Failed(format!("plugin `{name}`: {method}: {other}")),
            })
    }

    fn label(&self) -> &str {
        &self.label
    }

    fn report(&self, message: &str) {
        tracing::warn!(plugin = %self.library.config.name, "{message}");
    }
}

impl Open for NativeChannel {
    type Config = NativeConfig;
    type Error = PluginError;

    fn open(config: &NativeConfig, _kind: PluginKind) -> Result<NativeChannel, PluginError> {
        NativeLibrary::open(config).map(NativeChannel::new)
    }

    fn refused(config: &NativeConfig, error: ConnectError) -> PluginError {
        native_error(config, error.to_string())
    }
}

/// A planner in a native library (`NativePlanner::load(&config)`).
pub type NativePlanner = RemotePlanner<NativeChannel>;

/// A skill in a native library (`NativeSkill::load(&config)`).
pub type NativeSkill = RemoteSkill<NativeChannel>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_library_is_named_in_the_error() {
        let config = NativeConfig {
            name: "ghost".into(),
            path: PathBuf::from("/nonexistent/libghost.so"),
            sha256: None,
        };
        let error = NativeLibrary::open(&config).expect_err("no such file");
        let text = error.to_string();
        assert!(
            text.contains("ghost") && text.contains("/nonexistent/libghost.so"),
            "{text}"
        );
    }

    #[test]
    fn a_pinned_hash_is_checked_before_loading() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("libfake.so");
        std::fs::write(&path, b"not a library").expect("write");
        let digest = file_sha256(&path).expect("hash");
        assert_eq!(digest.len(), 64);
        let config = NativeConfig {
            name: "fake".into(),
            path: path.clone(),
            sha256: Some("0".repeat(64)),
        };
        let text = NativeLibrary::open(&config)
            .expect_err("mismatch")
            .to_string();
        assert!(
            text.contains("sha256 mismatch") && text.contains(&digest) && text.contains("libfake"),
            "{text}"
        );
        let config = NativeConfig {
            sha256: Some(digest.to_uppercase()),
            ..config
        };
        let text = NativeLibrary::open(&config)
            .expect_err("not a library")
            .to_string();
        assert!(text.contains("cannot load it"), "{text}");
    }
}
