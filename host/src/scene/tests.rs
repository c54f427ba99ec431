use super::*;

const VALID: &str = r#"
[scene]
name = "tiny"
size = [4.0, 3.0]

[robot]
start = [1.0, 1.0, 0.0]

[[room]]
name = "kitchen"
min = [0.0, 0.0]
max = [4.0, 3.0]

[[wall]]
from = [0.0, 0.0]
to = [4.0, 0.0]

[[furniture]]
name = "table"
category = "table"
position = [3.0, 1.5]
affordances = ["receptacle"]
parts = [{ size = [0.8, 0.8, 0.75], at = [0.0, 0.0, 0.375] }]
[[furniture.surface]]
name = "top"
at = [0.0, 0.0, 0.75]
size = [0.8, 0.8]

[[furniture]]
name = "cabinet"
category = "cabinet"
position = [1.0, 2.5]
affordances = ["openable", "container"]
parts = [{ size = [0.6, 0.4, 0.02], at = [0.0, 0.0, 0.01] }]
[[furniture.surface]]
at = [0.0, 0.0, 0.02]
size = [0.5, 0.3]
inside = true
clearance = 0.5
[furniture.joint]
kind = "revolute"
anchor = [-0.3, -0.2, 0.0]
axis = [0.0, 0.0, -1.0]
range = [0.0, 1.9]
open_at = 1.2
closed_at = 0.05
handle = [0.25, -0.22, 0.3]
parts = [{ size = [0.6, 0.02, 0.6], at = [0.0, -0.21, 0.3] }]

[[object]]
name = "apple"
aliases = ["red_apple"]
category = "apple"
shape = "sphere"
size = [0.08, 0.08, 0.08]
on = "table"
at = [0.1, 0.0]
"#;

fn parse_text(text: &str) -> Result<Scene, SourceError> {
    parse(&Source::inline("tiny.toml", text))
}

#[test]
fn valid_scene_resolves_everything() {
    let scene = parse_text(VALID).expect("valid scene");
    assert_eq!(scene.rooms.len(), 1);
    assert_eq!(scene.walls.len(), 1);
    assert_eq!(scene.furniture.len(), 2);
    let cabinet = &scene.furniture[1];
    assert!(cabinet.affordances.openable && cabinet.affordances.container);
    let joint = cabinet.joint.as_ref().expect("joint");
    assert_eq!(joint.kind, JointKind::Revolute);
    assert_eq!(joint.axis, [0.0, 0.0, -1.0]);
    assert_eq!(cabinet.surfaces[0].name, "surface0");
    let apple = &scene.objects[0];
    assert_eq!((apple.furniture, apple.surface), (0, 0));
    assert_eq!(apple.shape, ObjectShape::Sphere(0.04));
    assert!(apple.affordances.graspable);
    assert_eq!(
        scene.room_at([2.0, 2.0]).map(|r| r.name.as_str()),
        Some("kitchen")
    );
    let wall = scene.walls[0];
    assert!((wall.half[0] - 2.05).abs() < 1e-9);
}

fn expect_error(text: &str, line_of: &str, field: &str, message_part: &str) {
    let err = parse_text(text).expect_err("invalid scene");
    let expected_line = text
        .lines()
        .position(|l| l.contains(line_of))
        .map(|i| i + 1)
        .expect("marker line present");
    assert_eq!(err.line, expected_line, "{err}");
    assert_eq!(err.field, field, "{err}");
    assert!(err.message.contains(message_part), "{err}");
    assert!(err.to_string().starts_with("tiny.toml:"), "{err}");
}

#[test]
fn duplicate_names_are_rejected_case_insensitively() {
    let text = VALID.replace("name = \"cabinet\"", "name = \"Table\"");
    expect_error(&text, "name = \"Table\"", "furniture.name", "already used");
}

#[test]
fn unknown_furniture_reference_names_the_object_line() {
    let text = VALID.replace("on = \"table\"", "on = \"desk\"");
    expect_error(
        &text,
        "on = \"desk\"",
        "object.on",
        "no furniture named `desk`",
    );
}

#[test]
fn bad_joint_kind_and_range_are_located() {
    let text = VALID.replace("kind = \"revolute\"", "kind = \"hinge\"");
    expect_error(
        &text,
        "kind = \"hinge\"",
        "furniture.joint.kind",
        "not a joint kind",
    );
    let text = VALID.replace("open_at = 1.2", "open_at = 2.5");
    expect_error(
        &text,
        "open_at = 2.5",
        "furniture.joint.open_at",
        "closed_at < open_at",
    );
}

#[test]
fn affordances_must_match_the_geometry() {
    let text = VALID.replace("[\"openable\", \"container\"]", "[\"container\"]");
    expect_error(
        &text,
        "affordances = [\"container\"]",
        "furniture.affordances",
        "openable",
    );
    let text = VALID.replace("[\"receptacle\"]", "[\"sittable\"]");
    expect_error(
        &text,
        "[\"sittable\"]",
        "furniture.affordances",
        "unknown affordance",
    );
}

#[test]
fn objects_must_fit_their_surface() {
    let text = VALID.replace("at = [0.1, 0.0]", "at = [0.39, 0.0]");
    expect_error(&text, "on = \"table\"", "object.at", "does not fit");
}

#[test]
fn missing_and_mistyped_fields_are_located() {
    let text = VALID.replace("category = \"apple\"\n", "");
    let err = parse_text(&text).expect_err("missing category");
    assert_eq!(err.field, "object.category", "{err}");
    let text = VALID.replace("size = [4.0, 3.0]", "size = \"big\"");
    let err = parse_text(&text).expect_err("bad size");
    assert_eq!((err.line, err.field.as_str()), (4, "scene.size"), "{err}");
}
