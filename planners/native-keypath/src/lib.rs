//! The built-in oracle planner (`homie_planners::OraclePlanner`, which follows the task's first
//! annotated keypath) as a native plugin behind the C ABI of `homie_plugin_api::ffi`.
//!
//! Build with `cargo build --release -p homie-native-keypath` and name a `[plugins.*]` entry with
//! `kind = "native"` as the `[planner]` (see `README.md`).

homie_plugin_api::export_planner!(homie_planners::OraclePlanner);
