//! homie's built-in pick skill ([`homie_skills::Pick`]) as a WebAssembly component exporting the
//! `homie:plugin/skill` interface (`skill-plugin` world of `plugin-api/wit/homie.wit`).
//!
//! Messages cross as JSON strings of the plugin-api serde types.

use homie_plugin_api::{PluginError, Skill, SkillObservation, SkillRequest};
use homie_skills::Pick;
use std::cell::RefCell;

wit_bindgen::generate!({
    world: "skill-plugin",
    path: "../../plugin-api/wit",
});

use exports::homie::plugin::skill::{Guest, GuestInstance};

/// The component.
struct Component;

impl Guest for Component {
    type Instance = PickInstance;
}

/// One skill instance: the built-in pick algorithm.
struct PickInstance {
    pick: RefCell<Pick>,
}

impl GuestInstance for PickInstance {
    fn new() -> Self {
        PickInstance {
            pick: RefCell::new(Pick::new()),
        }
    }

    fn info(&self) -> String {
        let info = self.pick.borrow().info();
        serde_json::to_string(&info).unwrap_or_else(|_| String::new())
    }

    fn begin(&self, request_json: String) -> Result<(), String> {
        let request: SkillRequest = serde_json::from_str(&request_json)
            .map_err(|e| encode_error(&PluginError::InvalidRequest(format!("bad request: {e}"))))?;
        self.pick
            .borrow_mut()
            .begin(&request)
            .map_err(|e| encode_error(&e))
    }

    fn step(&self, observation_json: String) -> Result<String, String> {
        let observation: SkillObservation =
            serde_json::from_str(&observation_json).map_err(|e| {
                encode_error(&PluginError::InvalidRequest(format!(
                    "bad observation: {e}"
                )))
            })?;
        let command = self
            .pick
            .borrow_mut()
            .step(&observation)
            .map_err(|e| encode_error(&e))?;
        serde_json::to_string(&command).map_err(|e| format!("cannot encode command: {e}"))
    }

    fn end(&self) {
        self.pick.borrow_mut().end();
    }
}

/// An error as the host decodes it: a JSON `PluginError` (plain text also works).
fn encode_error(error: &PluginError) -> String {
    serde_json::to_string(error).unwrap_or_else(|_| error.to_string())
}

export!(Component);
