//! The native transport: a planner or skill compiled into a dynamic library (a Rust `cdylib`
//! built with `homie_plugin_api::export_skill!` / `export_planner!`, or C/C++ against
//! `plugin-api/include/homie_plugin.h`) and loaded in-process with libloading.
//!
//! Loading checks, in order: the file's sha256 when the configuration pins one, the entry
//! symbol `homie_plugin_entry`, the ABI version, the plugin API version and the kind (planner or
//! skill). A library is never unloaded (its `Library` handle is leaked), so the table and code
//! it hands out stay valid for the life of the process.
//!
//! A plugin's error or panic fails the call with its message (the ABI turns panics into error
//! statuses; see `homie_plugin_api::ffi`); after a panic the instance is replaced by a fresh one
//! at the next trial (planner) or attempt (skill). A crash — a segmentation fault, an abort —
//! **cannot be contained in-process** and takes the host down: run untrusted code through the
//! process transport instead.

#![allow(unsafe_code)]

use crate::plugins::{PluginError, file_sha256};
use homie_plugin_api::ffi::{
    CallError, HOMIE_ABI_VERSION, HOMIE_ENTRY_SYMBOL, HOMIE_KIND_PLANNER, HOMIE_KIND_SKILL,
    HOMIE_METHOD_BEGIN, HOMIE_METHOD_BEGIN_TRIAL, HOMIE_METHOD_END, HOMIE_METHOD_INFO,
    HOMIE_METHOD_PLAN, HOMIE_METHOD_STEP, HomiePluginEntry, HomiePluginTable, PluginInstance,
};
use homie_plugin_api::{
    API_VERSION, ApiVersion, PlanRequest, PlanResponse, Planner, PlannerInfo, Skill, SkillCommand,
    SkillInfo, SkillObservation, SkillRequest, TrialStart,
};
use serde::Serialize;
use serde::de::DeserializeOwned;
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
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NativeKind {
    /// `HOMIE_KIND_PLANNER`.
    Planner,
    /// `HOMIE_KIND_SKILL`.
    Skill,
}

impl NativeKind {
    /// `planner` or `skill`.
    pub fn as_str(self) -> &'static str {
        match self {
            NativeKind::Planner => "planner",
            NativeKind::Skill => "skill",
        }
    }
}

/// A loaded library: its validated table.
#[derive(Debug, Clone)]
pub struct NativeLibrary {
    config: NativeConfig,
    table: &'static HomiePluginTable,
    kind: NativeKind,
}

impl NativeLibrary {
    fn error(config: &NativeConfig, message: impl Into<String>) -> PluginError {
        PluginError::Native {
            name: config.name.clone(),
            path: config.path.clone(),
            message: message.into(),
        }
    }

    /// Verifies the pinned sha256, loads the library (never to be unloaded), and checks its
    /// table: ABI version, plugin API version, kind and functions.
    pub fn open(config: &NativeConfig) -> Result<NativeLibrary, PluginError> {
        let error = |message: String| NativeLibrary::error(config, message);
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
        // SAFETY: loading a library runs its initialisers; that is what a native plugin is
        // (trusted code, see the module documentation). The sha256 above pins which code.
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
        let table: &'static HomiePluginTable = unsafe { &*pointer };
        let api = ApiVersion {
            major: table.api_major,
            minor: table.api_minor,
        };
        if !API_VERSION.accepts(api) {
            return Err(error(format!(
                "built against plugin API {api}, this host speaks {API_VERSION}"
            )));
        }
        let kind = match table.kind {
            HOMIE_KIND_PLANNER => NativeKind::Planner,
            HOMIE_KIND_SKILL => NativeKind::Skill,
            other => {
                return Err(error(format!(
                    "unknown kind {other} (expected {HOMIE_KIND_PLANNER} planner or {HOMIE_KIND_SKILL} skill)"
                )));
            }
        };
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

    /// Fails unless the library is a `kind`.
    fn expect_kind(&self, kind: NativeKind) -> Result<(), PluginError> {
        if self.kind == kind {
            Ok(())
        } else {
            Err(NativeLibrary::error(
                &self.config,
                format!("is a {}, expected a {}", self.kind.as_str(), kind.as_str()),
            ))
        }
    }

    /// A fresh instance.
    fn instance(&self) -> Result<PluginInstance, PluginError> {
        // SAFETY: the table passed `open`'s checks and lives forever; its functions are the
        // plugin's, trusted to honour the ABI (see the module documentation).
        unsafe { PluginInstance::new(self.table) }
            .map_err(|e| NativeLibrary::error(&self.config, format!("cannot create: {e}")))
    }
}

/// An instance and what is needed to replace it after a panic.
struct Slot {
    library: NativeLibrary,
    instance: PluginInstance,
    /// The last call panicked: the instance's state is suspect and is replaced before the next
    /// trial or attempt.
    poisoned: bool,
}

impl Slot {
    fn new(library: NativeLibrary) -> Result<Slot, PluginError> {
        let instance = library.instance()?;
        Ok(Slot {
            library,
            instance,
            poisoned: false,
        })
    }

    fn name(&self) -> &str {
        &self.library.config.name
    }

    /// Replaces a poisoned instance with a fresh one.
    fn refresh(&mut self) -> Result<(), homie_plugin_api::PluginError> {
        if self.poisoned {
            self.instance = self
                .library
                .instance()
                .map_err(|e| homie_plugin_api::PluginError::Internal(e.to_string()))?;
            self.poisoned = false;
        }
        Ok(())
    }

    /// One call; a plugin error comes back as itself, anything else with the plugin's name and
    /// the method.
    fn call<Req: Serialize, Resp: DeserializeOwned>(
        &mut self,
        method: u32,
        what: &str,
        request: Option<&Req>,
    ) -> Result<Resp, homie_plugin_api::PluginError> {
        self.instance
            .call(method, request)
            .map_err(|error| match error {
                CallError::Plugin(error) => error,
                CallError::Panic(message) => {
                    self.poisoned = true;
                    homie_plugin_api::PluginError::Internal(format!(
                        "plugin `{}` panicked in {what}: {message}",
                        self.library.config.name
                    ))
                }
                other => homie_plugin_api::PluginError::Internal(format!(
                    "plugin `{}`: {what}: {other}",
                    self.library.config.name
                )),
            })
    }

    fn info<T: DeserializeOwned>(&mut self) -> Result<T, PluginError> {
        self.call::<(), T>(HOMIE_METHOD_INFO, "info", None)
            .map_err(|e| NativeLibrary::error(&self.library.config, e.to_string()))
    }
}

/// Fails unless the plugin's own info names an API version this host accepts.
fn check_info_api(library: &NativeLibrary, api: ApiVersion) -> Result<(), PluginError> {
    if API_VERSION.accepts(api) {
        Ok(())
    } else {
        Err(NativeLibrary::error(
            library.config(),
            format!("its info says plugin API {api}, this host speaks {API_VERSION}"),
        ))
    }
}

/// A planner in a native library.
pub struct NativePlanner {
    slot: Slot,
    info: PlannerInfo,
}

impl NativePlanner {
    /// Loads the library, checks it is a planner and reads its info.
    pub fn load(config: &NativeConfig) -> Result<NativePlanner, PluginError> {
        NativePlanner::from_library(NativeLibrary::open(config)?)
    }

    /// A planner from an opened library.
    pub fn from_library(library: NativeLibrary) -> Result<NativePlanner, PluginError> {
        library.expect_kind(NativeKind::Planner)?;
        let mut slot = Slot::new(library)?;
        let info: PlannerInfo = slot.info()?;
        check_info_api(&slot.library, info.api_version)?;
        Ok(NativePlanner { slot, info })
    }
}

impl Planner for NativePlanner {
    fn info(&self) -> PlannerInfo {
        self.info.clone()
    }

    fn begin_trial(&mut self, start: &TrialStart) -> Result<(), homie_plugin_api::PluginError> {
        self.slot.refresh()?;
        self.slot
            .call(HOMIE_METHOD_BEGIN_TRIAL, "begin_trial", Some(start))
    }

    fn plan(
        &mut self,
        request: &PlanRequest,
    ) -> Result<PlanResponse, homie_plugin_api::PluginError> {
        self.slot.call(HOMIE_METHOD_PLAN, "plan", Some(request))
    }
}

/// A skill in a native library.
pub struct NativeSkill {
    slot: Slot,
    info: SkillInfo,
}

impl NativeSkill {
    /// Loads the library, checks it is a skill and reads its info.
    pub fn load(config: &NativeConfig) -> Result<NativeSkill, PluginError> {
        NativeSkill::from_library(NativeLibrary::open(config)?)
    }

    /// A skill from an opened library.
    pub fn from_library(library: NativeLibrary) -> Result<NativeSkill, PluginError> {
        library.expect_kind(NativeKind::Skill)?;
        let mut slot = Slot::new(library)?;
        let info: SkillInfo = slot.info()?;
        check_info_api(&slot.library, info.api_version)?;
        Ok(NativeSkill { slot, info })
    }
}

impl Skill for NativeSkill {
    fn info(&self) -> SkillInfo {
        self.info.clone()
    }

    fn begin(&mut self, request: &SkillRequest) -> Result<(), homie_plugin_api::PluginError> {
        self.slot.refresh()?;
        self.slot.call(HOMIE_METHOD_BEGIN, "begin", Some(request))
    }

    fn step(
        &mut self,
        observation: &SkillObservation,
    ) -> Result<SkillCommand, homie_plugin_api::PluginError> {
        self.slot.call(HOMIE_METHOD_STEP, "step", Some(observation))
    }

    fn end(&mut self) {
        if self.slot.poisoned {
            return;
        }
        if let Err(error) = self.slot.call::<(), ()>(HOMIE_METHOD_END, "end", None) {
            tracing::warn!(plugin = %self.slot.name(), "{error}");
        }
    }
}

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
