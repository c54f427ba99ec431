//! The software renderer: the four first-person views at 224 × 224, the top-down map, and the
//! head camera's RGB-D capture at the `explore` skill's 160 × 120 (a perception observation's
//! render), in the bundled apartment at its start pose.

use criterion::{Criterion, criterion_group, criterion_main};
use homie::render::{Marker, capture, first_person_views, head_camera_model, top_down};
use homie::scene;
use homie::world::World;
use homie_plugin_api::RobotSpec;
use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

fn world() -> World {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/apartment.toml");
    let scene = scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let start = scene.robot_start;
    World::new(Arc::new(scene), RobotSpec::default(), start)
}

fn bench_render(c: &mut Criterion) {
    let world = world();
    let markers = [
        Marker {
            position: [6.5, 3.0],
            number: 1,
            success: true,
        },
        Marker {
            position: [2.6, 2.6],
            number: 2,
            success: false,
        },
    ];
    let mut group = c.benchmark_group("render");
    group.bench_function("first_person_views_224", |b| {
        b.iter(|| first_person_views(black_box(&world), 224))
    });
    group.bench_function("top_down", |b| {
        b.iter(|| top_down(black_box(&world), &markers))
    });
    let camera = head_camera_model(&world, 160, 120, 3);
    group.bench_function("head_camera_capture_160x120", |b| {
        b.iter(|| capture(black_box(&world), &camera))
    });
    group.finish();
}

criterion_group!(benches, bench_render);
criterion_main!(benches);
