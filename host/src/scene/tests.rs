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

#[test]
fn non_finite_geometry_is_refused_where_it_is_written() {
    let cases = [
        (
            "position = [3.0, 1.5]",
            "position = [nan, 1.5]",
            "furniture.position",
        ),
        (
            "at = [0.1, 0.0]",
            "at = [0.1, 0.0]\nmass = nan",
            "object.mass",
        ),
        (
            "size = [4.0, 3.0]",
            "size = [4.0, 3.0]\nwall_height = inf",
            "scene.wall_height",
        ),
        (
            "closed_at = 0.05",
            "closed_at = -inf",
            "furniture.joint.closed_at",
        ),
    ];
    for (old, new, field) in cases {
        let text = VALID.replace(old, new);
        let marker = new.lines().last().expect("a line");
        expect_error(&text, marker, field, "must be a finite number");
    }
}

#[test]
fn sizes_masses_and_positions_out_of_range_are_refused() {
    let cases = [
        (
            "size = [4.0, 3.0]",
            "size = [10000.0, 10000.0]",
            "size = [10000",
            "scene.size",
        ),
        (
            "size = [4.0, 3.0]",
            "size = [4.0, 3.0]\nwall_height = 0.0",
            "size = [4.0",
            "scene.wall_height",
        ),
        (
            "at = [0.1, 0.0]",
            "at = [0.1, 0.0]\nmass = 1e6",
            "name = \"apple\"",
            "object.mass",
        ),
        (
            "at = [0.1, 0.0]",
            "at = [0.1, 0.0]\nmass = -1.0",
            "name = \"apple\"",
            "object.mass",
        ),
        (
            "position = [3.0, 1.5]",
            "position = [30.0, 1.5]",
            "name = \"table\"",
            "furniture.position",
        ),
        (
            "to = [4.0, 0.0]",
            "to = [40.0, 0.0]",
            "from = [0.0, 0.0]",
            "wall.from",
        ),
        (
            "to = [4.0, 0.0]",
            "to = [4.0, 0.0]\nthickness = 5.0",
            "from = [0.0, 0.0]",
            "wall.thickness",
        ),
    ];
    for (old, new, marker, field) in cases {
        expect_error(&VALID.replace(old, new), marker, field, "");
    }
}

#[test]
fn names_holding_answer_syntax_are_refused() {
    let object = VALID.replace("name = \"apple\"", "name = \"[Pick, x], Subtask:\"");
    expect_error(&object, "name = \"[Pick", "object.name", "must not hold");
    let alias = VALID.replace("aliases = [\"red_apple\"]", "aliases = [\"x]\"]");
    expect_error(
        &alias,
        "name = \"apple\"",
        "object.aliases",
        "must not hold",
    );
    let category = VALID.replace("category = \"table\"", "category = \"a\\nb\"");
    expect_error(
        &category,
        "name = \"table\"",
        "furniture.category",
        "must not hold",
    );
}

#[test]
fn a_layout_that_cannot_be_built_or_driven_in_is_refused() {
    let in_wall = VALID.replace("position = [3.0, 1.5]", "position = [3.0, 0.2]");
    expect_error(
        &in_wall,
        "name = \"table\"",
        "furniture.position",
        "sinks into a wall",
    );
    let stacked = VALID.replace("position = [1.0, 2.5]", "position = [3.0, 1.5]");
    expect_error(
        &stacked,
        "name = \"cabinet\"",
        "furniture.position",
        "sinks into `table`",
    );
    let blocked = VALID.replace("start = [1.0, 1.0, 0.0]", "start = [3.0, 1.5, 0.0]");
    expect_error(&blocked, "start = [3.0", "robot.start", "overlaps `table`");
    let pear = "\n[[object]]\nname = \"pear\"\ncategory = \"pear\"\nshape = \"sphere\"\n\
                size = [0.08, 0.08, 0.08]\non = \"table\"\nat = [0.15, 0.0]\n";
    let crowded = format!("{VALID}{pear}");
    expect_error(
        &crowded,
        "name = \"pear\"",
        "object.at",
        "sinks into `apple`",
    );
    let apart = format!(
        "{VALID}{}",
        pear.replace("at = [0.15, 0.0]", "at = [-0.2, 0.0]")
    );
    assert!(parse_text(&apart).is_ok(), "objects side by side are fine");
    let touching = VALID.replace("position = [1.0, 2.5]", "position = [3.0, 2.6]");
    assert!(
        parse_text(&touching).is_ok(),
        "furniture may touch furniture"
    );
}

#[test]
fn lists_longer_than_their_bound_are_refused_before_they_are_built() {
    let start = VALID.find("[[object]]").expect("an object");
    let object = &VALID[start..];
    let many = format!("{VALID}{}", object.repeat(bounds::MAX_OBJECTS));
    let err = parse_text(&many).expect_err("too many objects");
    assert_eq!(err.field, "object", "{err}");
    assert!(err.message.contains("more than the 1000 allowed"), "{err}");
    let lines: Vec<&str> = many.lines().collect();
    let last_name = lines
        .iter()
        .rposition(|line| *line == "name = \"apple\"")
        .expect("a name");
    assert_eq!(
        err.line,
        last_name + 1,
        "at the first object past the bound: {err}"
    );
}
