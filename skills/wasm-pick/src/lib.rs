//! homie's built-in pick skill ([`homie_skills::Pick`]) as a WebAssembly component exporting the
//! `homie:plugin/skill` interface (`skill-plugin` world of `plugin-api/wit/homie.wit`), so it
//! scores like the built-in.
//!
//! Build with `homie plugins build-wasm skills/wasm-pick --out pick.wasm`.

homie_plugin_api::export_wasm_skill!(homie_skills::Pick);
