//! The built-in pick skill as a process plugin: `cargo build --release -p homie-process-pick`,
//! then declare it in a config:
//!
//! ```toml
//! [plugins.process-pick]
//! kind = "process"
//! command = "target/release/homie-process-pick"
//!
//! [skills]
//! pick = "process-pick"
//! ```

fn main() -> std::io::Result<()> {
    homie_plugin_api::serve::serve_skill(homie_skills::Pick::new())
}
