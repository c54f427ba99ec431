//! Components of the `skill-plugin` world: a store with the guest's skill resource.

use crate::{
    Instance, Loaded, StoreState, WasmConfig, WasmError, WasmLimits, arm, linker, new_store,
    run_guarded, trap_reason,
};
use homie_plugin_api::protocol::Method;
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

/// A component prepared as a skill, instantiated on [`SkillRuntime::start`].
pub(crate) struct SkillRuntime {
    name: String,
    limits: WasmLimits,
    pre: SkillPluginPre<StoreState>,
    live: Option<Live>,
}

impl SkillRuntime {
    /// Prepares the component as a skill; fails when it does not export the skill world.
    pub(crate) fn prepare(config: &WasmConfig, loaded: &Loaded) -> Result<SkillRuntime, WasmError> {
        let not_skill = |e: wasmtime::Error| WasmError::NotAPlugin {
            name: config.name.clone(),
            path: config.path.clone(),
            expected: "skill",
            reason: format!("{e:#}"),
        };
        let instance_pre = linker()?
            .instantiate_pre(&loaded.component)
            .map_err(not_skill)?;
        let pre = SkillPluginPre::new(instance_pre).map_err(not_skill)?;
        Ok(SkillRuntime {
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

    /// Creates an instance: its store and the guest's skill resource.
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
        Ok(Live {
            store,
            plugin,
            instance,
        })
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
            let skill = live.plugin.homie_plugin_skill().instance();
            let (store, instance) = (&mut live.store, live.instance);
            Ok(match method {
                Method::Info => Ok(skill.call_info(store, instance)?),
                Method::Begin => skill
                    .call_begin(store, instance, request)?
                    .map(|()| "null".to_string()),
                Method::Step => skill.call_step(store, instance, request)?,
                Method::End => {
                    skill.call_end(store, instance)?;
                    Ok("null".to_string())
                }
                Method::BeginTrial | Method::Plan => Err(format!("a skill has no method {method}")),
            })
        })
    }
}
