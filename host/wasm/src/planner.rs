//! Planners in components of the `planner-plugin` world.

use crate::{
    Instance, Loaded, StoreState, WasmConfig, WasmError, WasmLimits, arm, check_api, guest_error,
    linker, load_component, new_store, parse_planner_info, run_guarded, trap_reason,
};
use homie_plugin_api::{PlanRequest, PlanResponse, Planner, PlannerInfo, PluginError, TrialStart};
use wasmtime::Store;

mod bindings {
    wasmtime::component::bindgen!({
        path: "../../plugin-api/wit",
        world: "planner-plugin",
    });
}

use bindings::{PlannerPlugin, PlannerPluginPre};

/// A live instance: its store and bindings.
struct Live {
    store: Store<StoreState>,
    plugin: PlannerPlugin,
}

impl Instance for Live {
    fn store(&mut self) -> &mut Store<StoreState> {
        &mut self.store
    }
}

/// Instantiates the component on demand and runs calls under the limits.
pub(crate) struct PlannerRuntime {
    name: String,
    limits: WasmLimits,
    pre: PlannerPluginPre<StoreState>,
    live: Option<Live>,
    /// The current trial's start, replayed into a re-created instance.
    trial: Option<String>,
    info: PlannerInfo,
    from_cache: bool,
}

impl PlannerRuntime {
    /// Prepares the component as a planner, instantiates it and checks its info.
    pub(crate) fn new(config: &WasmConfig, loaded: &Loaded) -> Result<PlannerRuntime, WasmError> {
        let name = config.name.clone();
        let not_planner = |e: wasmtime::Error| WasmError::NotAPlugin {
            name: name.clone(),
            path: config.path.clone(),
            expected: "planner",
            reason: format!("{e:#}"),
        };
        let instance_pre = linker()?
            .instantiate_pre(&loaded.component)
            .map_err(not_planner)?;
        let pre = PlannerPluginPre::new(instance_pre).map_err(not_planner)?;
        let mut runtime = PlannerRuntime {
            name: name.clone(),
            limits: config.limits,
            pre,
            live: None,
            trial: None,
            info: PlannerInfo {
                name: name.clone(),
                version: String::new(),
                api_version: homie_plugin_api::API_VERSION,
                privileged: false,
                goal_informed: false,
            },
            from_cache: loaded.from_cache,
        };
        let json = runtime
            .call(|plugin, store| plugin.homie_plugin_planner().call_info(store))
            .map_err(|reason| WasmError::Instantiate {
                name: name.clone(),
                reason: format!("info: {reason}"),
            })?;
        let info = parse_planner_info(&name, &json)?;
        check_api(&name, info.api_version)?;
        runtime.info = info;
        Ok(runtime)
    }

    /// Creates an instance (and replays the trial's `begin-trial`).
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
        if let Some(start) = &self.trial {
            arm(&mut store, &self.limits).map_err(|e| fail(e, &store, "begin-trial (replayed)"))?;
            match plugin
                .homie_plugin_planner()
                .call_begin_trial(&mut store, start)
            {
                Ok(Ok(())) => {}
                Ok(Err(message)) => return Err(format!("begin-trial (replayed): {message}")),
                Err(e) => return Err(fail(e, &store, "begin-trial (replayed)")),
            }
        }
        Ok(Live { store, plugin })
    }

    /// Runs one call into the guest under fresh fuel and deadline; a trap kills the instance.
    fn call<R>(
        &mut self,
        f: impl FnOnce(&PlannerPlugin, &mut Store<StoreState>) -> wasmtime::Result<R>,
    ) -> Result<R, String> {
        if self.live.is_none() {
            self.live = Some(self.instantiate()?);
        }
        run_guarded(&mut self.live, &self.limits, &self.name, |live| {
            f(&live.plugin, &mut live.store)
        })
    }

    fn internal(&self, method: &str, reason: String) -> PluginError {
        PluginError::Internal(format!("wasm plugin `{}`: {method}: {reason}", self.name))
    }
}

/// A planner in a WebAssembly component (the `planner-plugin` world), sandboxed and limited.
///
/// A trap fails only the call it happened in; the next call runs on a fresh instance, which is
/// given the current trial's start again.
pub struct WasmPlanner {
    runtime: PlannerRuntime,
}

impl std::fmt::Debug for WasmPlanner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WasmPlanner")
            .field("name", &self.runtime.name)
            .field("info", &self.runtime.info)
            .field("limits", &self.runtime.limits)
            .field("instantiated", &self.runtime.live.is_some())
            .field("loaded_from_cache", &self.runtime.from_cache)
            .finish_non_exhaustive()
    }
}

impl WasmPlanner {
    /// Loads (compiling or reading from the cache) and instantiates the component, checks that
    /// it is a planner and that its API version is accepted.
    pub fn load(config: &WasmConfig) -> Result<WasmPlanner, WasmError> {
        let loaded = load_component(config)?;
        Ok(WasmPlanner::from_runtime(PlannerRuntime::new(
            config, &loaded,
        )?))
    }

    pub(crate) fn from_runtime(runtime: PlannerRuntime) -> WasmPlanner {
        WasmPlanner { runtime }
    }

    /// Whether the compiled component came from the on-disk cache.
    pub fn loaded_from_cache(&self) -> bool {
        self.runtime.from_cache
    }
}

impl Planner for WasmPlanner {
    fn info(&self) -> PlannerInfo {
        self.runtime.info.clone()
    }

    fn begin_trial(&mut self, start: &TrialStart) -> Result<(), PluginError> {
        let json = serde_json::to_string(start).map_err(|e| {
            self.runtime
                .internal("begin-trial", format!("cannot encode trial start: {e}"))
        })?;
        self.runtime.trial = None;
        let answer = self
            .runtime
            .call(|plugin, store| plugin.homie_plugin_planner().call_begin_trial(store, &json))
            .map_err(|reason| self.runtime.internal("begin-trial", reason))?;
        match answer {
            Ok(()) => {
                self.runtime.trial = Some(json);
                Ok(())
            }
            Err(message) => Err(guest_error(&self.runtime.name, "begin-trial", &message)),
        }
    }

    fn plan(&mut self, request: &PlanRequest) -> Result<PlanResponse, PluginError> {
        let json = serde_json::to_string(request).map_err(|e| {
            self.runtime
                .internal("plan", format!("cannot encode request: {e}"))
        })?;
        let answer = self
            .runtime
            .call(|plugin, store| plugin.homie_plugin_planner().call_plan(store, &json))
            .map_err(|reason| self.runtime.internal("plan", reason))?;
        match answer {
            Ok(text) => serde_json::from_str(&text).map_err(|e| {
                self.runtime
                    .internal("plan", format!("malformed PlanResponse JSON: {e}"))
            }),
            Err(message) => Err(guest_error(&self.runtime.name, "plan", &message)),
        }
    }
}
