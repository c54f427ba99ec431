//! homie's oracle planner ([`homie_planners::OraclePlanner`], which follows the task's first
//! annotated keypath) as a WebAssembly component exporting the `homie:plugin/planner` interface
//! (`planner-plugin` world of `plugin-api/wit/homie.wit`).
//!
//! Messages cross as JSON strings of the plugin-api serde types.

use homie_planners::OraclePlanner;
use homie_plugin_api::{PlanRequest, Planner, PluginError, TrialStart};
use std::cell::RefCell;

wit_bindgen::generate!({
    world: "planner-plugin",
    path: "../../plugin-api/wit",
});

use exports::homie::plugin::planner::Guest;

std::thread_local! {
    /// The planner of this instance (a component instance is single-threaded).
    static PLANNER: RefCell<OraclePlanner> = RefCell::new(OraclePlanner::new());
}

/// The component.
struct Component;

impl Guest for Component {
    fn info() -> String {
        let info = PLANNER.with(|p| p.borrow().info());
        serde_json::to_string(&info).unwrap_or_default()
    }

    fn begin_trial(start_json: String) -> Result<(), String> {
        let start: TrialStart = serde_json::from_str(&start_json).map_err(|e| {
            encode_error(&PluginError::InvalidRequest(format!(
                "bad trial start: {e}"
            )))
        })?;
        PLANNER
            .with(|p| p.borrow_mut().begin_trial(&start))
            .map_err(|e| encode_error(&e))
    }

    fn plan(request_json: String) -> Result<String, String> {
        let request: PlanRequest = serde_json::from_str(&request_json).map_err(|e| {
            encode_error(&PluginError::InvalidRequest(format!(
                "bad plan request: {e}"
            )))
        })?;
        let response = PLANNER
            .with(|p| p.borrow_mut().plan(&request))
            .map_err(|e| encode_error(&e))?;
        serde_json::to_string(&response).map_err(|e| format!("cannot encode response: {e}"))
    }
}

/// An error as the host decodes it: a JSON `PluginError` (plain text also works).
fn encode_error(error: &PluginError) -> String {
    serde_json::to_string(error).unwrap_or_else(|_| error.to_string())
}

export!(Component);
