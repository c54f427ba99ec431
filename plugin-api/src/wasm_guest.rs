//! The guest side of WebAssembly component plugins (cargo feature `wasm-guest`): the bindings of
//! `wit/homie.wit` and two macros that make a [`Skill`] or a [`Planner`] a component, answering
//! each call through [`crate::protocol::dispatch`] as the other transports do:
//!
//! ```text
//! homie_plugin_api::export_wasm_skill!(homie_skills::Pick);          // Default + Skill
//! homie_plugin_api::export_wasm_planner!(homie_planners::OraclePlanner); // Default + Planner
//! ```
//!
//! A plugin's error crosses as the JSON form of its [`PluginError`](crate::PluginError)
//! ([`crate::protocol::error`]), so its kind survives; a request the plugin cannot read is an
//! `InvalidRequest`. A panic aborts the guest (wasm32 has no unwinding), which the host sees as
//! a trap. Build the crate for `wasm32-unknown-unknown` and componentize it
//! (`homie plugins build-wasm`).

use crate::protocol::{Dispatch, Method, PlannerCalls, SkillCalls, error_to_text};
use crate::{Planner, PluginError, Skill};
use std::cell::RefCell;
use std::marker::PhantomData;

/// Bindings of the `skill-plugin` world.
#[allow(missing_docs, unsafe_code, clippy::all)]
pub mod skill_world {
    wit_bindgen::generate!({
        world: "skill-plugin",
        path: "wit",
        pub_export_macro: true,
        export_macro_name: "__export_skill_world",
        default_bindings_module: "homie_plugin_api::wasm_guest::skill_world",
    });
}

/// Bindings of the `planner-plugin` world.
#[allow(missing_docs, unsafe_code, clippy::all)]
pub mod planner_world {
    wit_bindgen::generate!({
        world: "planner-plugin",
        path: "wit",
        pub_export_macro: true,
        export_macro_name: "__export_planner_world",
        default_bindings_module: "homie_plugin_api::wasm_guest::planner_world",
    });
}

use planner_world::exports::homie::plugin::planner::Guest as PlannerGuest;
use skill_world::exports::homie::plugin::skill::{Guest as SkillGuest, GuestInstance};

/// Runs one call, as strings: the result's JSON, or the JSON of the error.
fn call(plugin: &mut dyn Calls, method: Method, request: &str) -> Result<String, String> {
    let bytes = plugin
        .call(method, request.as_bytes())
        .map_err(|e| error_to_text(&e.into_plugin_error()))?;
    String::from_utf8(bytes).map_err(|e| {
        error_to_text(&PluginError::Internal(format!(
            "the result is not UTF-8: {e}"
        )))
    })
}

/// [`Dispatch`] without its associated constant, so it can sit behind a pointer.
trait Calls {
    fn call(
        &mut self,
        method: Method,
        request: &[u8],
    ) -> Result<Vec<u8>, crate::protocol::DispatchError>;
}

impl<D: Dispatch> Calls for D {
    fn call(
        &mut self,
        method: Method,
        request: &[u8],
    ) -> Result<Vec<u8>, crate::protocol::DispatchError> {
        self.dispatch(method, request)
    }
}

/// The component of a skill of type `S` (what [`export_wasm_skill!`](crate::export_wasm_skill)
/// exports).
pub struct SkillComponent<S>(PhantomData<S>);

/// One instance of the skill resource.
pub struct SkillInstance<S>(RefCell<SkillCalls<S>>);

impl<S: Skill + Default + 'static> SkillGuest for SkillComponent<S> {
    type Instance = SkillInstance<S>;
}

impl<S: Skill + Default + 'static> SkillInstance<S> {
    fn call(&self, method: Method, request: &str) -> Result<String, String> {
        call(&mut *self.0.borrow_mut(), method, request)
    }
}

impl<S: Skill + Default + 'static> GuestInstance for SkillInstance<S> {
    fn new() -> Self {
        SkillInstance(RefCell::new(SkillCalls(S::default())))
    }

    fn info(&self) -> String {
        self.call(Method::Info, "").unwrap_or_default()
    }

    fn begin(&self, request_json: String) -> Result<(), String> {
        self.call(Method::Begin, &request_json).map(drop)
    }

    fn step(&self, observation_json: String) -> Result<String, String> {
        self.call(Method::Step, &observation_json)
    }

    fn end(&self) {
        let _ = self.call(Method::End, "");
    }
}

std::thread_local! {
    /// The planner of this instance (a component instance is single-threaded).
    static PLANNER: RefCell<Option<Box<dyn Calls>>> = const { RefCell::new(None) };
}

/// The component of a planner of type `P` (what
/// [`export_wasm_planner!`](crate::export_wasm_planner) exports).
pub struct PlannerComponent<P>(PhantomData<P>);

impl<P: Planner + Default + 'static> PlannerComponent<P> {
    fn call(method: Method, request: &str) -> Result<String, String> {
        PLANNER.with(|slot| {
            let mut slot = slot.borrow_mut();
            let planner = slot.get_or_insert_with(|| Box::new(PlannerCalls(P::default())));
            call(planner.as_mut(), method, request)
        })
    }
}

impl<P: Planner + Default + 'static> PlannerGuest for PlannerComponent<P> {
    fn info() -> String {
        Self::call(Method::Info, "").unwrap_or_default()
    }

    fn begin_trial(start_json: String) -> Result<(), String> {
        Self::call(Method::BeginTrial, &start_json).map(drop)
    }

    fn plan(request_json: String) -> Result<String, String> {
        Self::call(Method::Plan, &request_json)
    }
}

/// Exports a skill type (`Default + Skill`) as this crate's WebAssembly component (the
/// `skill-plugin` world). Use once per guest crate, with the `wasm-guest` feature.
#[macro_export]
macro_rules! export_wasm_skill {
    ($skill:ty) => {
        #[doc(hidden)]
        type __HomieWasmSkill = $crate::wasm_guest::SkillComponent<$skill>;
        $crate::wasm_guest::skill_world::__export_skill_world!(
            __HomieWasmSkill with_types_in $crate::wasm_guest::skill_world
        );
    };
}

/// Exports a planner type (`Default + Planner`) as this crate's WebAssembly component (the
/// `planner-plugin` world). Use once per guest crate, with the `wasm-guest` feature.
#[macro_export]
macro_rules! export_wasm_planner {
    ($planner:ty) => {
        #[doc(hidden)]
        type __HomieWasmPlanner = $crate::wasm_guest::PlannerComponent<$planner>;
        $crate::wasm_guest::planner_world::__export_planner_world!(
            __HomieWasmPlanner with_types_in $crate::wasm_guest::planner_world
        );
    };
}
