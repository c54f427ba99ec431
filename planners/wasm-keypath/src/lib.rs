//! homie's oracle planner ([`homie_planners::OraclePlanner`], which follows the task's first
//! annotated keypath) as a WebAssembly component exporting the `homie:plugin/planner` interface
//! (`planner-plugin` world of `plugin-api/wit/homie.wit`).
//!
//! Build with `homie plugins build-wasm planners/wasm-keypath --out keypath.wasm`.

homie_plugin_api::export_wasm_planner!(homie_planners::OraclePlanner);
