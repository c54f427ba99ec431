//! Components of the `planner-plugin` world: a store with the guest's planner.

use crate::{
    Instance, Loaded, StoreState, WasmConfig, WasmError, WasmLimits, arm, linker, new_store,
    run_guarded, trap_reason,
};
use homie_plugin_api::protocol::Method;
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

/// A component prepared as a planner, instantiated on [`PlannerRuntime::start`].
pub(crate) struct PlannerRuntime {
    name: String,
    limits: WasmLimits,
    pre: PlannerPluginPre<StoreState>,
    live: Option<Live>,
}

impl PlannerRuntime {
    /// Prepares the component as a planner; fails when it does not export the planner world.
    pub(crate) fn prepare(
        config: &WasmConfig,
        loaded: &Loaded,
    ) -> Result<PlannerRuntime, WasmError> {
        let not_planner = |e: wasmtime::Error| WasmError::NotAPlugin {
            name: config.name.clone(),
            path: config.path.clone(),
            expected: "planner",
            reason: format!("{e:#}"),
        };
        let instance_pre = linker()?
            .instantiate_pre(&loaded.component)
            .map_err(not_planner)?;
        let pre = PlannerPluginPre::new(instance_pre).map_err(not_planner)?;
        Ok(PlannerRuntime {
            name: config.name.clone(),
            limits: config.limits,
            pre,
            live: None,
        })
    }

    /// Whether an instance is alive.
    pub(crate) fn is_live(&self) -> bool {
        self.live.is_some()
    }

    /// Creates an instance.
    fn instantiate(&self) -> Result<Live, String> {
        let mut store = new_store(&self.limits).map_err(|e| e.to_string())?;
        arm(&mut store, &self.limits)
            .map_err(|e| format!("instantiate: {}", trap_reason(&e, &store, &self.limits)))?;
        match self.pre.instantiate(&mut store) {
            Ok(plugin) => Ok(Live { store, plugin }),
            Err(e) => Err(format!(
                "instantiate: {}",
                trap_reason(&e, &store, &self.limits)
            )),
        }
    }

    /// Replaces the instance with a fresh one and asks it for its info (JSON).
    pub(crate) fn start(&mut self) -> Result<String, String> {
        self.live = None;
        self.live = Some(self.instantiate()?);
        self.call(Method::Info, "")
            .map_err(|trap| format!("info: {trap}"))?
            .map_err(|message| format!("info: {message}"))
    }

    /// Runs `method` under fresh fuel and deadline: the guest's answer (its result's JSON or its
    /// error string) inside, a trap (which discards the instance) outside.
    pub(crate) fn call(
        &mut self,
        method: Method,
        request: &str,
    ) -> Result<Result<String, String>, String> {
        run_guarded(&mut self.live, &self.limits, &self.name, |live| {
            let planner = live.plugin.homie_plugin_planner();
            let store = &mut live.store;
            Ok(match method {
                Method::Info => Ok(planner.call_info(store)?),
                Method::BeginTrial => planner
                    .call_begin_trial(store, request)?
                    .map(|()| "null".to_string()),
                Method::Plan => planner.call_plan(store, request)?,
                Method::Begin | Method::Step | Method::End => {
                    Err(format!("a planner has no method {method}"))
                }
            })
        })
    }
}
