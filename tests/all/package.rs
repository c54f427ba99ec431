//! `homie-plugin-api` stands alone: `cargo package` packs it, and a planner built against the
//! packed crate, outside the workspace, runs a trial in the host.

use homie_tests::root;
use std::path::Path;
use std::process::Command;

/// Runs `command`, failing the test with its output when it fails.
fn succeed(command: &mut Command, what: &str) -> String {
    let out = command
        .output()
        .unwrap_or_else(|e| panic!("{what}: cannot run: {e}"));
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{what} failed:\n{text}");
    text
}

const PLANNER: &str = r#"//! A planner that ends every task at once, against the packaged homie-plugin-api.
use homie_plugin_api::{
    API_VERSION, PlanRequest, PlanResponse, Planner, PlannerInfo, PluginError, TrialStart,
};

struct Ender;

impl Planner for Ender {
    fn info(&self) -> PlannerInfo {
        PlannerInfo {
            name: "outside-ender".to_string(),
            version: "1.0.0".to_string(),
            api_version: API_VERSION,
            privileged: false,
            goal_informed: false,
        }
    }
    fn begin_trial(&mut self, _: &TrialStart) -> Result<(), PluginError> {
        Ok(())
    }
    fn plan(&mut self, _: &PlanRequest) -> Result<PlanResponse, PluginError> {
        Ok(PlanResponse::text("Analysis: nothing to do.\nSubtask: [End]\nModel: None"))
    }
}

fn main() -> std::io::Result<()> {
    homie_plugin_api::serve::serve_planner(Ender)
}
"#;

/// The plugin crate, depending on the unpacked crate in `api`.
fn write_plugin(dir: &Path, api: &Path) {
    std::fs::create_dir_all(dir.join("src")).expect("plugin dir");
    let manifest = format!(
        "[package]\nname = \"outside-ender\"\nversion = \"1.0.0\"\nedition = \"2024\"\n\n\
         [dependencies]\nhomie-plugin-api = {{ path = {:?} }}\n\n[workspace]\n",
        api.display().to_string()
    );
    std::fs::write(dir.join("Cargo.toml"), manifest).expect("manifest");
    std::fs::write(dir.join("src/main.rs"), PLANNER).expect("main.rs");
}

#[test]
fn the_packaged_plugin_api_builds_a_plugin_outside_the_workspace() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let dir = tempfile::tempdir().expect("tempdir");
    let packed = dir.path().join("packed");
    succeed(
        Command::new(&cargo)
            .current_dir(root())
            .args([
                "package",
                "-p",
                "homie-plugin-api",
                "--allow-dirty",
                "--no-verify",
            ])
            .args(["--offline", "--target-dir"])
            .arg(&packed),
        "cargo package",
    );
    let name = format!("homie-plugin-api-{}", env!("CARGO_PKG_VERSION"));
    let archive = packed.join("package").join(format!("{name}.crate"));
    succeed(
        Command::new("tar")
            .arg("xzf")
            .arg(&archive)
            .arg("-C")
            .arg(dir.path()),
        "unpacking the crate",
    );
    let plugin = dir.path().join("plugin");
    write_plugin(&plugin, &dir.path().join(&name));
    succeed(
        Command::new(&cargo)
            .args(["build", "--offline", "--quiet", "--manifest-path"])
            .arg(plugin.join("Cargo.toml"))
            .arg("--target-dir")
            .arg(dir.path().join("plugin-target")),
        "building the plugin outside the workspace",
    );
    let binary = dir.path().join("plugin-target/debug/outside-ender");
    let config = format!(
        "[experiment]\nname = \"outside\"\ntasks = [{:?}]\ntrials = 1\nonly = [\"t001\"]\n\
         output = {:?}\n\n[planner]\nname = \"ender\"\n\n\
         [plugins.ender]\nkind = \"process\"\ncommand = {:?}\n",
        root().join("scenes/tasks").display().to_string(),
        dir.path().join("runs").display().to_string(),
        binary.display().to_string()
    );
    let config_path = dir.path().join("config.toml");
    std::fs::write(&config_path, config).expect("config");
    succeed(
        Command::new(env!("CARGO_BIN_EXE_homie"))
            .arg("run")
            .arg(&config_path),
        "a run with the outside planner",
    );
    let journal = std::fs::read_to_string(dir.path().join("runs/outside/journals/t001-1.jsonl"))
        .expect("the trial's journal");
    assert!(journal.contains("\"name\":\"outside-ender\""), "{journal}");
}
