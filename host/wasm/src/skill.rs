//! Skills in components of the `skill-plugin` world.

use crate::{
    Instance, Loaded, StoreState, WasmConfig, WasmError, WasmLimits, arm, check_api, guest_error,
    linker, load_component, new_store, parse_skill_info, run_guarded, trap_reason,
};
use homie_plugin_api::{
    PluginError, Skill, SkillCommand, SkillInfo, SkillObservation, SkillRequest,
};
use wasmtime::Store;
use wasmtime::component::ResourceAny;

mod bindings {
    wasmtime::component::bindgen!({
        path: "../../plugin-api/wit",
        world: "skill-plugin",
    });
}

use bindings::{SkillPlugin, SkillPluginPre};

/// A live instance: its store, bindings and the guest's skill resource.
struct Live {
    store: Store<StoreState>,
    plugin: SkillPlugin,
    instance: ResourceAny,
}

impl Instance for Live {
    fn store(&mut self) -> &mut Store<StoreState> {
        &mut self.store
    }
}

/// Instantiates the component on demand and runs calls under the limits.
pub(crate) struct SkillRuntime {
    name: String,
    limits: WasmLimits,
    pre: SkillPluginPre<StoreState>,
    live: Option<Live>,
    /// The request of the attempt in progress, replayed into a re-created instance.
    attempt: Option<String>,
    info: SkillInfo,
    from_cache: bool,
}

impl SkillRuntime {
    /// Prepares the component as a skill, instantiates it and checks its info.
    pub(crate) fn new(config: &WasmConfig, loaded: &Loaded) -> Result<SkillRuntime, WasmError> {
        let name = config.name.clone();
        let instance_pre =
            linker()?
                .instantiate_pre(&loaded.component)
                .map_err(|e| WasmError::NotAPlugin {
                    name: name.clone(),
                    path: config.path.clone(),
                    expected: "skill",
                    reason: format!("{e:#}"),
                })?;
        let pre = SkillPluginPre::new(instance_pre).map_err(|e| WasmError::NotAPlugin {
            name: name.clone(),
            path: config.path.clone(),
            expected: "skill",
            reason: format!("{e:#}"),
        })?;
        let mut runtime = SkillRuntime {
            name: name.clone(),
            limits: config.limits,
            pre,
            live: None,
            attempt: None,
            info: SkillInfo {
                name: name.clone(),
                version: String::new(),
                api_version: homie_plugin_api::API_VERSION,
                actions: Vec::new(),
            },
            from_cache: loaded.from_cache,
        };
        let json = runtime
            .call(|plugin, store, instance| {
                plugin
                    .homie_plugin_skill()
                    .instance()
                    .call_info(store, instance)
            })
            .map_err(|reason| WasmError::Instantiate {
                name: name.clone(),
                reason: format!("info: {reason}"),
            })?;
        let info = parse_skill_info(&name, &json)?;
        check_api(&name, info.api_version)?;
        runtime.info = info;
        Ok(runtime)
    }

    /// Creates an instance (store, guest resource; replays the attempt's `begin`).
    fn instantiate(&self) -> Result<Live, String> {
        let mut store = new_store(&self.limits).map_err(|e| e.to_string())?;
        let fail = |e: wasmtime::Error, store: &Store<StoreState>, what: &str| {
            format!("{what}: {}", trap_reason(&e, store, &self.limits))
        };
        arm(&mut store, &self.limits).map_err(|e| fail(e, &store, "instantiate"))?;
        let plugin = match self.pre.instantiate(&mut store) {
            Ok(plugin) => plugin,
            Err(e) => return Err(fail(e, &store, "instantiate")),
        };
        arm(&mut store, &self.limits).map_err(|e| fail(e, &store, "constructor"))?;
        let instance = match plugin
            .homie_plugin_skill()
            .instance()
            .call_constructor(&mut store)
        {
            Ok(instance) => instance,
            Err(e) => return Err(fail(e, &store, "constructor")),
        };
        if let Some(request) = &self.attempt {
            arm(&mut store, &self.limits).map_err(|e| fail(e, &store, "begin (replayed)"))?;
            match plugin
                .homie_plugin_skill()
                .instance()
                .call_begin(&mut store, instance, request)
            {
                Ok(Ok(())) => {}
                Ok(Err(message)) => return Err(format!("begin (replayed): {message}")),
                Err(e) => return Err(fail(e, &store, "begin (replayed)")),
            }
        }
        Ok(Live {
            store,
            plugin,
            instance,
        })
    }

    /// Runs one call into the guest under fresh fuel and deadline; a trap kills the instance.
    fn call<R>(
        &mut self,
        f: impl FnOnce(&SkillPlugin, &mut Store<StoreState>, ResourceAny) -> wasmtime::Result<R>,
    ) -> Result<R, String> {
        if self.live.is_none() {
            self.live = Some(self.instantiate()?);
        }
        run_guarded(&mut self.live, &self.limits, &self.name, |live| {
            f(&live.plugin, &mut live.store, live.instance)
        })
    }

    fn internal(&self, method: &str, reason: String) -> PluginError {
        PluginError::Internal(format!("wasm plugin `{}`: {method}: {reason}", self.name))
    }
}

/// A skill in a WebAssembly component (the `skill-plugin` world), sandboxed and limited.
///
/// A trap fails only the call it happened in; the next call runs on a fresh instance (which is
/// given the current attempt's request again, when an attempt is in progress).
pub struct WasmSkill {
    runtime: SkillRuntime,
}

impl std::fmt::Debug for WasmSkill {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WasmSkill")
            .field("name", &self.runtime.name)
            .field("info", &self.runtime.info)
            .field("limits", &self.runtime.limits)
            .field("instantiated", &self.runtime.live.is_some())
            .field("loaded_from_cache", &self.runtime.from_cache)
            .finish_non_exhaustive()
    }
}

impl WasmSkill {
    /// Loads (compiling or reading from the cache) and instantiates the component, checks that
    /// it is a skill and that its API version is accepted.
    pub fn load(config: &WasmConfig) -> Result<WasmSkill, WasmError> {
        let loaded = load_component(config)?;
        Ok(WasmSkill::from_runtime(SkillRuntime::new(config, &loaded)?))
    }

    pub(crate) fn from_runtime(runtime: SkillRuntime) -> WasmSkill {
        WasmSkill { runtime }
    }

    /// Whether the compiled component came from the on-disk cache.
    pub fn loaded_from_cache(&self) -> bool {
        self.runtime.from_cache
    }

    /// Whether an instance is alive now (false after a trap, until the next call).
    pub fn is_instantiated(&self) -> bool {
        self.runtime.live.is_some()
    }
}

impl Skill for WasmSkill {
    fn info(&self) -> SkillInfo {
        self.runtime.info.clone()
    }

    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
        let json = serde_json::to_string(request).map_err(|e| {
            self.runtime
                .internal("begin", format!("cannot encode request: {e}"))
        })?;
        // A fresh instance created for this call must not replay the previous attempt.
        self.runtime.attempt = None;
        let answer = self
            .runtime
            .call(|plugin, store, instance| {
                plugin
                    .homie_plugin_skill()
                    .instance()
                    .call_begin(store, instance, &json)
            })
            .map_err(|reason| self.runtime.internal("begin", reason))?;
        match answer {
            Ok(()) => {
                self.runtime.attempt = Some(json);
                Ok(())
            }
            Err(message) => Err(guest_error(&self.runtime.name, "begin", &message)),
        }
    }

    fn step(&mut self, observation: &SkillObservation) -> Result<SkillCommand, PluginError> {
        let json = serde_json::to_string(observation).map_err(|e| {
            self.runtime
                .internal("step", format!("cannot encode observation: {e}"))
        })?;
        let answer = self
            .runtime
            .call(|plugin, store, instance| {
                plugin
                    .homie_plugin_skill()
                    .instance()
                    .call_step(store, instance, &json)
            })
            .map_err(|reason| self.runtime.internal("step", reason))?;
        match answer {
            Ok(text) => serde_json::from_str(&text).map_err(|e| {
                self.runtime
                    .internal("step", format!("malformed SkillCommand JSON: {e}"))
            }),
            Err(message) => Err(guest_error(&self.runtime.name, "step", &message)),
        }
    }

    fn end(&mut self) {
        self.runtime.attempt = None;
        if self.runtime.live.is_none() {
            return;
        }
        if let Err(reason) = self.runtime.call(|plugin, store, instance| {
            plugin
                .homie_plugin_skill()
                .instance()
                .call_end(store, instance)
        }) {
            tracing::warn!(plugin = %self.runtime.name, "end: {reason}");
        }
    }
}
