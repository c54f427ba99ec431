//! The built-in `pick` skill (`homie_skills::Pick`) as a native plugin: the same algorithm behind
//! the C ABI of `homie_plugin_api::ffi`, so it scores like the built-in.
//!
//! Build with `cargo build --release -p homie-native-pick` and point a `[plugins.*]` entry with
//! `kind = "native"` at the library (see `README.md`).

homie_plugin_api::export_skill!(homie_skills::Pick);
