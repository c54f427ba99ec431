use super::mesh::Palette;
use super::views::views_with;
use super::*;
use crate::scene::{self, Scene};
use crate::world::{EntityId, World};
use homie_plugin_api::{RobotSpec, SkillCommand};
use std::path::Path;
use std::sync::Arc;

fn apartment() -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/apartment.toml");
    scene::load(&path).expect("bundled scene is valid")
}

fn world_at(start: [f64; 3]) -> World {
    World::new(Arc::new(apartment()), RobotSpec::default(), start)
}

fn id(world: &World, name: &str) -> EntityId {
    world
        .entities()
        .iter()
        .find(|e| e.name == name)
        .unwrap_or_else(|| panic!("no entity {name}"))
        .id
}

/// The pictures side by side, with a 4-pixel gap.
fn strip(pictures: &[Picture]) -> Picture {
    let gap = 4;
    let height = pictures.iter().map(|p| p.height).max().unwrap_or(0);
    let width = pictures.iter().map(|p| p.width + gap).sum::<u32>();
    let mut out = Picture::filled(width, height, [255, 255, 255]);
    let mut left = 0;
    for p in pictures {
        for y in 0..p.height {
            let from = (y * p.width * 3) as usize;
            let to = ((y * width + left) * 3) as usize;
            let n = (p.width * 3) as usize;
            out.rgb[to..to + n].copy_from_slice(&p.rgb[from..from + n]);
        }
        left += p.width + gap;
    }
    out
}

/// Writes the pictures of a few poses to /tmp/render for looking at them
/// (`cargo test -p homie --lib render::tests::write_pictures -- --ignored`).
#[test]
#[ignore = "writes files for a person to look at"]
fn write_pictures() {
    let dir = Path::new("/tmp/render");
    std::fs::create_dir_all(dir).expect("create /tmp/render");
    let names = ["front", "left", "back", "right"];
    let poses = [
        ("start", apartment().robot_start),
        ("fridge", [2.0, 4.0, std::f64::consts::PI]),
        ("counter", [1.4, 1.4, -std::f64::consts::FRAC_PI_2]),
        ("sofa", [8.2, 4.0, 0.0]),
        ("table", [2.6, 1.6, std::f64::consts::FRAC_PI_2]),
        ("wall", [4.5, 1.5, 0.0]),
    ];
    for (label, pose) in poses {
        let world = world_at(pose);
        let views = first_person_views(&world, 224);
        for (name, picture) in names.iter().zip(&views) {
            let png = picture.to_png().expect("encodes");
            std::fs::write(dir.join(format!("{label}_{name}.png")), png).expect("write");
        }
        let png = strip(&views).to_png().expect("encodes");
        std::fs::write(dir.join(format!("{label}_all.png")), png).expect("write");
    }
    let mut doorless = apartment();
    for f in &mut doorless.furniture {
        f.joint = None;
    }
    let world = World::new(
        Arc::new(doorless),
        RobotSpec::default(),
        [2.0, 4.0, std::f64::consts::PI],
    );
    let png = strip(&first_person_views(&world, 224))
        .to_png()
        .expect("encodes");
    std::fs::write(dir.join("doorless_fridge_all.png"), png).expect("write");
    for other in ["cottage", "loft", "townhouse"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../scenes/{other}.toml"));
        let scene = scene::load(&path).expect("bundled scene is valid");
        let start = scene.robot_start;
        let world = World::new(Arc::new(scene), RobotSpec::default(), start);
        let png = strip(&first_person_views(&world, 224))
            .to_png()
            .expect("encodes");
        std::fs::write(dir.join(format!("{other}_all.png")), png).expect("write");
        let png = top_down(&world, &[]).to_png().expect("encodes");
        std::fs::write(dir.join(format!("{other}_top_down.png")), png).expect("write");
    }
    let mut world = world_at(apartment().robot_start);
    drive(&mut world, 0.8, 0.0, 40);
    drive(&mut world, 0.5, 0.8, 40);
    drive(&mut world, 0.8, 0.0, 30);
    let markers = [
        Marker {
            position: [6.5, 3.0],
            number: 1,
            success: true,
        },
        Marker {
            position: [world.robot().pose[0], world.robot().pose[1]],
            number: 12,
            success: false,
        },
    ];
    let map = top_down(&world, &markers);
    std::fs::write(dir.join("top_down.png"), map.to_png().expect("encodes")).expect("write");
}

/// Hue (degrees) and saturation of a colour.
fn hue(c: [u8; 3]) -> (f32, f32) {
    let [r, g, b] = c.map(f32::from);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let chroma = max - min;
    if max <= 0.0 || chroma <= 0.0 {
        return (0.0, 0.0);
    }
    let h = if max == r {
        ((g - b) / chroma).rem_euclid(6.0)
    } else if max == g {
        (b - r) / chroma + 2.0
    } else {
        (r - g) / chroma + 4.0
    };
    (h * 60.0, chroma / max)
}

/// Share of the pixels of a region (`[x0, x1) × [y0, y1)`) whose hue is within 12° of
/// `color`'s, with some saturation.
fn hue_share(picture: &Picture, region: [u32; 4], color: [u8; 3]) -> f64 {
    let (target, _) = hue(color);
    let [x0, x1, y0, y1] = region;
    let mut matching = 0;
    for y in y0..y1 {
        for x in x0..x1 {
            let (h, s) = hue(picture.pixel(x, y).expect("inside"));
            let d = (h - target).abs();
            if s > 0.25 && d.min(360.0 - d) < 12.0 {
                matching += 1;
            }
        }
    }
    f64::from(matching) / f64::from((x1 - x0) * (y1 - y0))
}

/// Pixels that differ between two pictures of the same size by more than a rounding error.
fn differing(a: &Picture, b: &Picture) -> usize {
    assert_eq!((a.width, a.height), (b.width, b.height));
    a.rgb
        .chunks(3)
        .zip(b.rgb.chunks(3))
        .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > 2))
        .count()
}

/// Renders the views twice, the second time with `names` painted a colour nothing else has,
/// and counts per view the pixels where they show.
fn visible_pixels(world: &World, names: &[&str]) -> [usize; 4] {
    let palette = Palette::of(world);
    let mut marked = palette.clone();
    for name in names {
        marked.entities[id(world, name).0 as usize] = [255, 0, 255];
    }
    let plain = views_with(world, 96, &palette);
    let painted = views_with(world, 96, &marked);
    std::array::from_fn(|k| differing(&plain[k], &painted[k]))
}

#[test]
fn views_have_the_requested_size_and_order() {
    let world = world_at(apartment().robot_start);
    for size in [0, 1, 17, 224] {
        let views = first_person_views(&world, size);
        for v in &views {
            assert_eq!((v.width, v.height), (size, size));
            assert_eq!(v.rgb.len(), (size * size * 3) as usize);
        }
    }
    // The four views look 90° apart: from the same camera position, the left view of a robot
    // turned right by 90° is the front view before the turn, and so on.
    let turned = world_at({
        let [x, y, yaw] = apartment().robot_start;
        let offset = RobotSpec::default().head_camera[0];
        let turned = yaw - std::f64::consts::FRAC_PI_2;
        [
            x + offset * (yaw.cos() - turned.cos()),
            y + offset * (yaw.sin() - turned.sin()),
            turned,
        ]
    });
    assert!(
        world
            .camera_position()
            .iter()
            .zip(turned.camera_position())
            .all(|(a, b)| (a - b).abs() < 1e-9)
    );
    let [front, left, back, right] = first_person_views(&world, 64);
    let [t_front, t_left, t_back, t_right] = first_person_views(&turned, 64);
    for (a, b) in [(&front, &t_left), (&left, &t_back), (&back, &t_right)] {
        assert!(differing(a, b) < 64 * 64 / 100, "{}", differing(a, b));
    }
    assert!(differing(&right, &t_front) < 64 * 64 / 100);
    assert!(differing(&front, &back) > 64 * 64 / 4);
}

#[test]
fn the_front_view_of_the_sofa_is_purple_and_the_back_view_is_not() {
    // 1 m in front of the sofa (its seat front at x = 9.03), facing it (east).
    let world = world_at([8.3, 4.0, 0.0]);
    let sofa = world
        .entity_color(id(&world, "sofa"))
        .expect("furniture has a colour");
    let size = 120;
    let [front, _, back, _] = first_person_views(&world, size);
    // The middle third, from the image centre down to two thirds (the sofa is lower than the
    // camera, so the top half of the image looks over its back).
    let region = [size / 3, 2 * size / 3, size / 2, 5 * size / 6];
    let ahead = hue_share(&front, region, sofa);
    let behind = hue_share(&back, region, sofa);
    assert!(ahead > 0.8, "front: {ahead}");
    assert!(behind < 0.05, "back: {behind}");
}

#[test]
fn closed_containers_hide_their_contents() {
    // Facing the fridge door from 1.5 m.
    let fridge_view = [2.0, 4.0, std::f64::consts::PI];
    let inside = ["milk", "juice", "short_can"];
    let world = world_at(fridge_view);
    assert_eq!(world.is_open(id(&world, "fridge")), Some(false));
    let [front, ..] = visible_pixels(&world, &inside);
    assert_eq!(front, 0, "the contents show through the closed door");
    // The same fridge without its door shows them.
    let mut scene = apartment();
    let fridge = scene
        .furniture
        .iter_mut()
        .find(|f| f.name == "fridge")
        .expect("the apartment has a fridge");
    fridge.joint = None;
    let open = World::new(Arc::new(scene), RobotSpec::default(), fridge_view);
    let [front, _, back, _] = visible_pixels(&open, &inside);
    assert!(front > 20, "only {front} pixels of the contents");
    assert_eq!(back, 0);
    // So does an object on the counter.
    let world = world_at([1.4, 1.4, -std::f64::consts::FRAC_PI_2]);
    let [front, ..] = visible_pixels(&world, &["apple", "banana"]);
    assert!(front > 10, "only {front} pixels of the apple and banana");
}

#[test]
fn a_camera_in_or_next_to_a_wall_still_renders() {
    // The base stands in the kitchen/living room wall: the camera is inside it. Faces seen
    // from behind are culled, so the views show the rooms on either side.
    let world = world_at([4.5, 1.5, 0.0]);
    let views = first_person_views(&world, 64);
    let sky = super::views::SKY;
    for v in &views {
        assert_eq!(v.rgb.len(), 64 * 64 * 3);
        assert!(v.rgb.chunks(3).any(|p| p != sky));
    }
    // 26 cm from the east bedroom wall, facing it: the wall fills the whole view.
    let world = world_at([13.95 - 0.31, 4.2, 0.0]);
    let [front, ..] = first_person_views(&world, 64);
    let expected = super::mesh::WALL
        .map(|c| f32::from(c) * super::mesh::brightness(-rapier3d::prelude::Vector::X));
    for p in front.rgb.chunks(3) {
        for k in 0..3 {
            assert!(
                (f32::from(p[k]) - expected[k]).abs() < 6.0,
                "{p:?} is not the wall's {expected:?}"
            );
        }
    }
}

fn drive(world: &mut World, v: f64, w: f64, ticks: u32) {
    for _ in 0..ticks {
        world.control_step(&SkillCommand {
            base: [v, w],
            ..SkillCommand::idle()
        });
    }
}

fn near(a: [u8; 3], b: [u8; 3], tolerance: u8) -> bool {
    a.iter().zip(&b).all(|(x, y)| x.abs_diff(*y) <= tolerance)
}

/// Pixels of `color` (within a tolerance) in the square of half side `r` around `(x, y)`.
fn count_near(picture: &Picture, (x, y): (f64, f64), r: i64, color: [u8; 3]) -> usize {
    let mut n = 0;
    for dy in -r..=r {
        for dx in -r..=r {
            let (px, py) = (x.round() as i64 + dx, y.round() as i64 + dy);
            if px >= 0
                && py >= 0
                && picture
                    .pixel(px as u32, py as u32)
                    .is_some_and(|p| near(p, color, 30))
            {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn the_trail_records_the_base_path_every_two_centimetres() {
    let start = apartment().robot_start;
    let mut world = world_at(start);
    assert_eq!(world.robot().trail, vec![[start[0], start[1]]]);
    drive(&mut world, 0.0, 1.0, 30);
    assert_eq!(
        world.robot().trail.len(),
        1,
        "turning on the spot is no path"
    );
    drive(&mut world, 0.6, 0.0, 30);
    let trail = &world.robot().trail;
    assert!(trail.len() > 10, "{}", trail.len());
    for pair in trail.windows(2) {
        assert!((pair[1][0] - pair[0][0]).hypot(pair[1][1] - pair[0][1]) >= 0.02 - 1e-12);
    }
    let [x, y, _] = world.robot().pose;
    let last = trail[trail.len() - 1];
    assert!((x - last[0]).hypot(y - last[1]) < 0.02);
    let length: f64 = trail
        .windows(2)
        .map(|p| (p[1][0] - p[0][0]).hypot(p[1][1] - p[0][1]))
        .sum();
    assert!((world.robot().path_length - length).abs() < 0.03);
}

#[test]
fn the_map_shows_the_path_markers_and_rooms() {
    let start = apartment().robot_start;
    let mut world = world_at(start);
    // North 1 m, then east 1.5 m.
    drive(&mut world, 0.5, 0.0, 60);
    drive(&mut world, 0.0, -1.0, 47);
    drive(&mut world, 0.5, 0.0, 90);
    let markers = [
        Marker {
            position: [6.0, 1.0],
            number: 1,
            success: true,
        },
        Marker {
            position: [3.0, 4.0],
            number: 2,
            success: false,
        },
    ];
    let map = top_down(&world, &markers);
    // 14 m × 8 m at 50 px/m with a border.
    assert!(map.width <= 1000 && map.height <= 1000);
    assert!((700..=760).contains(&map.width), "{}", map.width);
    assert!((400..=460).contains(&map.height), "{}", map.height);
    let frame = super::top_down::MapFrame::of(&world);
    let at = |p: [f64; 2]| {
        let (x, y) = frame.at(p);
        (f64::from(x), f64::from(y))
    };
    let trail = &world.robot().trail;
    assert!(trail.len() > 50);
    let trail_color = super::top_down::TRAIL;
    for p in [
        trail[trail.len() / 4],
        trail[trail.len() / 2],
        trail[3 * trail.len() / 4],
    ] {
        assert!(
            count_near(&map, at(p), 1, trail_color) >= 3,
            "no trail at {p:?}"
        );
    }
    // Nowhere near the path: no trail colour.
    assert_eq!(count_near(&map, at([8.0, 6.5]), 6, trail_color), 0);
    let success = super::top_down::SUCCESS;
    let failure = super::top_down::FAILURE;
    assert!(count_near(&map, at(markers[0].position), 9, success) > 80);
    assert!(count_near(&map, at(markers[1].position), 9, failure) > 80);
    assert_eq!(count_near(&map, at(markers[0].position), 9, failure), 0);
    // White digits in the markers.
    assert!(count_near(&map, at(markers[0].position), 4, [255, 255, 255]) > 4);
    // Without markers, none are drawn.
    let bare = top_down(&world, &[]);
    assert_eq!(count_near(&bare, at(markers[0].position), 9, success), 0);
    // Room names are written.
    let ink = map
        .rgb
        .chunks(3)
        .filter(|p| *p == super::top_down::ROOM_TEXT.as_slice())
        .count();
    assert!(ink > 200, "{ink}");
    // PNG of the map decodes to the same picture.
    let decoded = super::picture::tests::decode(&map.to_png().expect("encodes"));
    assert_eq!(decoded, map);
}

#[test]
fn a_large_home_is_scaled_down_to_fit() {
    let mut scene = apartment();
    scene.size = [40.0, 8.0];
    let world = World::new(Arc::new(scene), RobotSpec::default(), [6.5, 2.0, 0.0]);
    let map = top_down(&world, &[]);
    assert_eq!(map.width, 1000);
    assert!(map.height < 300, "{}", map.height);
    assert_eq!(map.rgb.len(), (map.width * map.height * 3) as usize);
}
