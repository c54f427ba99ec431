//! Pictures: with `[images] views = true` every round's request carries the head camera's four
//! views as PNG and the run directory keeps them; every trial gets a top-down picture unless
//! `top_down = false`.

use homie::trial::{ImageSettings, TrialSpec, run_trial};
use homie_planners::OraclePlanner;
use homie_plugin_api::{
    PlanRequest, PlanResponse, Planner, PlannerInfo, PluginError, RobotSpec, TrialStart,
    ViewDirection,
};
use homie_tests::{builtin_skills, bundled_task, exact_settings, experiment_config};
use std::path::Path;

/// The width and height a PNG file declares (its IHDR chunk).
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "a PNG signature");
    let word =
        |at: usize| u32::from_be_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    (word(16), word(20))
}

/// The oracle, remembering the images of every request.
struct Watching {
    oracle: OraclePlanner,
    seen: Vec<Vec<(ViewDirection, u32, u32, String)>>,
}

impl Planner for Watching {
    fn info(&self) -> PlannerInfo {
        self.oracle.info()
    }
    fn begin_trial(&mut self, start: &TrialStart) -> Result<(), PluginError> {
        self.oracle.begin_trial(start)
    }
    fn plan(&mut self, request: &PlanRequest) -> Result<PlanResponse, PluginError> {
        self.seen.push(
            request
                .images
                .iter()
                .map(|i| (i.direction, i.width, i.height, i.png_base64.clone()))
                .collect(),
        );
        self.oracle.plan(request)
    }
}

#[test]
fn every_request_carries_the_four_views_when_enabled() {
    let mut settings = exact_settings();
    settings.images = ImageSettings {
        views: true,
        size: 64,
        top_down: true,
    };
    let spec = TrialSpec {
        task: bundled_task("t001"),
        trial: 0,
        seed: 1,
        robot: RobotSpec::default(),
        settings,
    };
    let mut planner = Watching {
        oracle: OraclePlanner::new(),
        seen: Vec::new(),
    };
    let output = run_trial(&spec, &mut planner, &mut builtin_skills());
    assert!(planner.seen.len() >= 2, "the oracle needs several rounds");
    for images in &planner.seen {
        let directions: Vec<ViewDirection> = images.iter().map(|i| i.0).collect();
        assert_eq!(directions, ViewDirection::ALL);
        for (_, width, height, png) in images {
            assert_eq!((*width, *height), (64, 64));
            assert!(png.starts_with("iVBORw0KGgo"), "base64 of a PNG file");
        }
    }
    // Four views per round and one top-down picture, all PNG.
    let names: Vec<&str> = output.pictures.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names.len(), 4 * planner.seen.len() + 1, "{names:?}");
    assert_eq!(
        names[..4],
        [
            "round-01-front.png",
            "round-01-left.png",
            "round-01-back.png",
            "round-01-right.png"
        ]
    );
    assert_eq!(names.last(), Some(&"top-down.png"));
    for picture in &output.pictures[..4] {
        assert_eq!(png_size(&picture.png), (64, 64));
    }
}

#[test]
fn requests_carry_no_images_by_default() {
    let spec = TrialSpec {
        task: bundled_task("t001"),
        trial: 0,
        seed: 1,
        robot: RobotSpec::default(),
        settings: exact_settings(),
    };
    let mut planner = Watching {
        oracle: OraclePlanner::new(),
        seen: Vec::new(),
    };
    let output = run_trial(&spec, &mut planner, &mut builtin_skills());
    assert!(planner.seen.iter().all(Vec::is_empty));
    let names: Vec<&str> = output.pictures.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["top-down.png"]);
}

fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

#[test]
fn the_run_directory_keeps_each_trials_pictures() {
    let dir = tempfile::tempdir().expect("tempdir");
    let extra = "[images]\nviews = true\nsize = 48\n";
    let experiment = experiment_config(dir.path(), "oracle", &["t001"], 1, extra).expect("loads");
    let run = dir.path().join("run");
    let summary = experiment
        .run(&run, &mut homie::experiment::Silent)
        .expect("runs");
    let rounds = summary.trials[0].record.rounds_used as usize;
    let names = files(&run.join("images/t001-1"));
    assert_eq!(names.len(), 4 * rounds + 1, "{names:?}");
    assert!(names.contains(&"top-down.png".to_string()));
    let front = std::fs::read(run.join("images/t001-1/round-01-front.png")).expect("view");
    assert_eq!(png_size(&front), (48, 48));
    let top = std::fs::read(run.join("images/t001-1/top-down.png")).expect("top-down");
    let (width, height) = png_size(&top);
    assert!(width > height && width <= 1000, "{width}×{height}");

    let quiet = dir.path().join("quiet");
    std::fs::create_dir_all(&quiet).expect("mkdir");
    let experiment = experiment_config(
        &quiet,
        "oracle",
        &["t001"],
        1,
        "[images]\ntop_down = false\n",
    )
    .expect("loads");
    experiment
        .run(&quiet.join("run"), &mut homie::experiment::Silent)
        .expect("runs");
    assert!(!quiet.join("run/images").exists(), "no pictures asked for");
}
