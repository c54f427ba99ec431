//! # WebAssembly component plugins for homie
//!
//! Runs skills and planners compiled to WebAssembly components (the `skill-plugin` and
//! `planner-plugin` worlds of `plugin-api/wit/homie.wit`) in wasmtime, sandboxed:
//!
//! - a guest imports nothing (no WASI): it has no file system, clock or network;
//! - every call runs under an epoch deadline ([`WasmLimits::call_deadline_ms`]) and a fuel budget
//!   ([`WasmLimits::fuel_per_call`]), and the guest's memory is capped
//!   ([`WasmLimits::memory_bytes`]);
//! - a trap (a guest panic, running out of fuel, the deadline, the memory cap) fails only that
//!   call, with its reason; the instance is dead afterwards, so the next call gets a fresh one
//!   (from a reused `InstancePre`, on the pooling allocator);
//! - compiled components are cached on disk ([`WasmConfig::cache_dir`]).
//!
//! Messages cross the boundary as JSON strings of the `homie-plugin-api` serde types, the same
//! encoding as the process protocol, and a guest's error is the JSON form of its `PluginError`
//! (`homie_plugin_api::protocol::error`). This crate supplies only the channel ([`WasmChannel`]);
//! the handshake checks, the encoding and the restart policy (a trapped instance is re-created,
//! and given the current attempt's `begin` or trial's `begin-trial` again) are the generic
//! remote's ([`homie_plugin_api::remote`]), as for every transport. Load a skill with
//! [`WasmSkill::load`], a planner with [`WasmPlanner::load`], or a component of either kind with
//! [`load_any`].

mod cache;
mod channel;
mod engine;
pub mod guest;
mod planner;
mod skill;

pub use channel::WasmChannel;

use homie_plugin_api::ApiVersion;
use homie_plugin_api::protocol::PluginKind;
use homie_plugin_api::remote::{Open, Remote, RemotePlanner, RemoteSkill};
use std::path::PathBuf;
use wasmtime::component::{Component, Linker};
use wasmtime::{Store, Trap};

/// The wasmtime release this crate is built against (pinned in the workspace).
pub const WASMTIME_VERSION: &str = "48.0.11";

/// Per-call resource limits of a component.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WasmLimits {
    /// Wall-clock deadline of one call into the guest, ms (epoch interruption, 1 ms ticks).
    pub call_deadline_ms: u64,
    /// Fuel (roughly, WebAssembly instructions) one call may consume.
    pub fuel_per_call: u64,
    /// Largest linear memory of the guest, bytes (at most [`WasmLimits::MAX_MEMORY_BYTES`]).
    pub memory_bytes: usize,
}

impl WasmLimits {
    /// The largest memory cap the shared engine's pooling allocator supports (1 GiB).
    pub const MAX_MEMORY_BYTES: usize = 1 << 30;
}

impl Default for WasmLimits {
    /// 1000 ms per call, 10 000 000 000 units of fuel per call, 256 MiB of memory.
    fn default() -> Self {
        WasmLimits {
            call_deadline_ms: 1000,
            fuel_per_call: 10_000_000_000,
            memory_bytes: 256 << 20,
        }
    }
}

/// How to load one component.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WasmConfig {
    /// The component file (`.wasm`).
    pub path: PathBuf,
    /// Per-call limits.
    pub limits: WasmLimits,
    /// Where compiled components are cached; `None` for the default (`$XDG_CACHE_HOME/homie`,
    /// else `~/.cache/homie`). Compiled code goes to its `wasm/` subdirectory.
    pub cache_dir: Option<PathBuf>,
    /// Name used in messages and logs (e.g. the `[plugins.*]` entry).
    pub name: String,
}

impl WasmConfig {
    /// A configuration with default limits and cache directory.
    pub fn new(name: impl Into<String>, path: impl Into<PathBuf>) -> Self {
        WasmConfig {
            path: path.into(),
            limits: WasmLimits::default(),
            cache_dir: None,
            name: name.into(),
        }
    }
}

/// Why a component could not be loaded or described.
#[derive(Debug, thiserror::Error)]
pub enum WasmError {
    /// The component file could not be read.
    #[error("wasm plugin `{name}`: cannot read {path}: {source}")]
    Read {
        /// Plugin name.
        name: String,
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The limits are unusable.
    #[error("wasm plugin `{name}`: bad limits: {reason}")]
    Limits {
        /// Plugin name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// The wasmtime engine could not be created.
    #[error("cannot create the wasmtime engine: {0}")]
    Engine(String),
    /// The file is not a valid component (or not one this engine can compile).
    #[error("wasm plugin `{name}`: cannot compile {path}: {reason}")]
    Compile {
        /// Plugin name.
        name: String,
        /// The file.
        path: PathBuf,
        /// The compiler's message.
        reason: String,
    },
    /// The component does not export the expected homie interface.
    #[error("wasm plugin `{name}`: {path} is not a homie {expected} component: {reason}")]
    NotAPlugin {
        /// Plugin name.
        name: String,
        /// The file.
        path: PathBuf,
        /// `skill`, `planner` or `skill or planner`.
        expected: &'static str,
        /// Why not.
        reason: String,
    },
    /// Creating the instance or asking it for its info failed (a trap or a bad answer).
    #[error("wasm plugin `{name}`: {reason}")]
    Instantiate {
        /// Plugin name.
        name: String,
        /// What failed.
        reason: String,
    },
    /// The guest was built against an API version this host does not accept.
    #[error(
        "wasm plugin `{name}` speaks API {plugin}, this host speaks {host} \
         (same major and a minor not newer needed); rebuild it against this homie-plugin-api"
    )]
    ApiMismatch {
        /// Plugin name.
        name: String,
        /// The guest's API version.
        plugin: ApiVersion,
        /// The host's API version.
        host: ApiVersion,
    },
}

/// A skill in a WebAssembly component (the `skill-plugin` world), sandboxed and limited:
/// `WasmSkill::load(&config)`. A trap fails only the call it happened in; the next call runs on
/// a fresh instance (given the current attempt's request again).
pub type WasmSkill = RemoteSkill<WasmChannel>;

/// A planner in a WebAssembly component (the `planner-plugin` world), sandboxed and limited:
/// `WasmPlanner::load(&config)`. A trap fails only the call it happened in; the next call runs
/// on a fresh instance (given the current trial's start again).
pub type WasmPlanner = RemotePlanner<WasmChannel>;

/// A component of either kind, as [`load_any`] found it.
pub type WasmPlugin = Remote<WasmChannel>;

/// Loads the component of `config` as whichever kind it is: a skill or a planner. Fails on a
/// component that is neither, or whose API version this host does not accept.
pub fn load_any(config: &WasmConfig) -> Result<WasmPlugin, WasmError> {
    connect(config, None)
}

/// Loads the component of `config` and connects it: as a `kind`, or as whichever kind it is.
pub fn connect(config: &WasmConfig, kind: Option<PluginKind>) -> Result<WasmPlugin, WasmError> {
    let channel = WasmChannel::load(config, kind)?;
    Remote::connect(channel, kind).map_err(|error| WasmChannel::refused(config, error))
}

/// A compiled component and whether it came from the on-disk cache.
pub(crate) struct Loaded {
    pub(crate) component: Component,
    pub(crate) from_cache: bool,
}

/// Reads and compiles (or fetches from the cache) the component of `config`.
pub(crate) fn load_component(config: &WasmConfig) -> Result<Loaded, WasmError> {
    check_limits(config)?;
    let engine = engine::shared()?;
    let bytes = std::fs::read(&config.path).map_err(|source| WasmError::Read {
        name: config.name.clone(),
        path: config.path.clone(),
        source,
    })?;
    let dir = cache::directory(config.cache_dir.as_deref());
    cache::load_or_compile(engine, &bytes, dir.as_deref(), &config.name).map_err(|reason| {
        WasmError::Compile {
            name: config.name.clone(),
            path: config.path.clone(),
            reason,
        }
    })
}

fn check_limits(config: &WasmConfig) -> Result<(), WasmError> {
    let limits = config.limits;
    let bad = |reason: String| WasmError::Limits {
        name: config.name.clone(),
        reason,
    };
    if limits.memory_bytes > WasmLimits::MAX_MEMORY_BYTES {
        return Err(bad(format!(
            "memory_bytes {} is above the supported maximum {}",
            limits.memory_bytes,
            WasmLimits::MAX_MEMORY_BYTES
        )));
    }
    if limits.call_deadline_ms == 0 || limits.fuel_per_call == 0 || limits.memory_bytes == 0 {
        return Err(bad(
            "call_deadline_ms, fuel_per_call and memory_bytes must be positive".into(),
        ));
    }
    Ok(())
}

/// An empty linker: guests import nothing.
pub(crate) fn linker() -> Result<Linker<StoreState>, WasmError> {
    Ok(Linker::new(engine::shared()?))
}

/// Per-store host state: the resource limiter.
pub(crate) struct StoreState {
    limits: wasmtime::StoreLimits,
    memory_cap: usize,
    /// Set when the guest tried to grow its memory past the cap.
    memory_denied: bool,
}

/// A guest's memory grew past [`WasmLimits::memory_bytes`].
#[derive(Debug, thiserror::Error)]
#[error("the guest tried to grow its memory to {desired} bytes, above the cap of {cap} bytes")]
struct MemoryCapExceeded {
    desired: usize,
    cap: usize,
}

impl wasmtime::ResourceLimiter for StoreState {
    fn memory_growing(
        &mut self,
        current: usize,
        desired: usize,
        maximum: Option<usize>,
    ) -> wasmtime::Result<bool> {
        let allowed = self.limits.memory_growing(current, desired, maximum)?;
        if !allowed && desired > self.memory_cap {
            self.memory_denied = true;
            return Err(wasmtime::Error::new(MemoryCapExceeded {
                desired,
                cap: self.memory_cap,
            }));
        }
        Ok(allowed)
    }

    fn table_growing(
        &mut self,
        current: usize,
        desired: usize,
        maximum: Option<usize>,
    ) -> wasmtime::Result<bool> {
        self.limits.table_growing(current, desired, maximum)
    }

    fn instances(&self) -> usize {
        self.limits.instances()
    }

    fn tables(&self) -> usize {
        self.limits.tables()
    }

    fn memories(&self) -> usize {
        self.limits.memories()
    }
}

/// A fresh store with the limiter installed (fuel and deadline are set per call).
pub(crate) fn new_store(limits: &WasmLimits) -> Result<Store<StoreState>, WasmError> {
    let engine = engine::shared()?;
    let state = StoreState {
        limits: wasmtime::StoreLimitsBuilder::new()
            .memory_size(limits.memory_bytes)
            .instances(16)
            .tables(16)
            .memories(4)
            .build(),
        memory_cap: limits.memory_bytes,
        memory_denied: false,
    };
    let mut store = Store::new(engine, state);
    store.limiter(|s| s);
    Ok(store)
}

/// Arms the per-call fuel budget and epoch deadline.
pub(crate) fn arm(store: &mut Store<StoreState>, limits: &WasmLimits) -> wasmtime::Result<()> {
    store.set_fuel(limits.fuel_per_call)?;
    store.set_epoch_deadline(limits.call_deadline_ms.div_ceil(engine::TICK_MS).max(1));
    store.data_mut().memory_denied = false;
    Ok(())
}

/// A live guest instance: its store and whatever the call needs besides.
pub(crate) trait Instance {
    /// The instance's store.
    fn store(&mut self) -> &mut Store<StoreState>;
}

/// Runs `f` on the live instance under fresh fuel and deadline. A trap fails the call with its
/// reason and discards the instance, so the next call starts a fresh one.
pub(crate) fn run_guarded<L: Instance, R>(
    live: &mut Option<L>,
    limits: &WasmLimits,
    plugin: &str,
    f: impl FnOnce(&mut L) -> wasmtime::Result<R>,
) -> Result<R, String> {
    let Some(instance) = live.as_mut() else {
        return Err("no instance".into());
    };
    let result = arm(instance.store(), limits).and_then(|()| f(instance));
    match result {
        Ok(value) => Ok(value),
        Err(e) => {
            let reason = trap_reason(&e, instance.store(), limits);
            tracing::warn!(plugin = %plugin, "wasm call failed, re-creating the instance: {reason}");
            *live = None;
            Err(format!("{reason}; the instance was discarded"))
        }
    }
}

/// A readable reason for a failed call: the trap, with the limit that caused it.
pub(crate) fn trap_reason(
    error: &wasmtime::Error,
    store: &Store<StoreState>,
    limits: &WasmLimits,
) -> String {
    if store.data().memory_denied || error.downcast_ref::<MemoryCapExceeded>().is_some() {
        return format!(
            "exceeded the memory cap of {} bytes ({error})",
            limits.memory_bytes
        );
    }
    match error.downcast_ref::<Trap>() {
        Some(Trap::OutOfFuel) => {
            format!("ran out of fuel (limit {} per call)", limits.fuel_per_call)
        }
        Some(Trap::Interrupt) => format!(
            "exceeded the call deadline of {} ms",
            limits.call_deadline_ms
        ),
        Some(Trap::UnreachableCodeReached) => {
            "trapped: unreachable code reached (a guest panic or abort)".to_string()
        }
        Some(Trap::StackOverflow) => "trapped: stack overflow".to_string(),
        Some(Trap::MemoryOutOfBounds) => {
            "trapped: out of bounds memory access (a guest bug, or its stack overflowing)"
                .to_string()
        }
        Some(trap) => format!("trapped: {trap}"),
        None => format!("failed: {error:#}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_are_checked() {
        let mut config = WasmConfig::new("x", "x.wasm");
        assert!(check_limits(&config).is_ok());
        config.limits.call_deadline_ms = 0;
        assert!(matches!(
            check_limits(&config),
            Err(WasmError::Limits { .. })
        ));
        config.limits = WasmLimits {
            memory_bytes: WasmLimits::MAX_MEMORY_BYTES + 1,
            ..WasmLimits::default()
        };
        assert!(check_limits(&config).is_err());
    }
}
