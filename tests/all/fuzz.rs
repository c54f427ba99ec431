//! Property tests over everything homie reads from outside, with generators derived from the
//! real formats: planner answers (mutations of valid answers, EMMOE syntax inside names,
//! unicode, huge and empty), configurations, scenes and task files (mutations of the bundled
//! ones: numbers replaced by NaN, infinities, negative and huge values, keys dropped and
//! duplicated, types swapped), process-protocol byte streams, and skill commands. The
//! properties: no panic and no hang; every rejection of a well-formed TOML document names its
//! line and field; every accepted configuration's resolved copy is accepted again.
//!
//! A corpus of interesting cases (`tests/fixtures/fuzz/`) is replayed through the same
//! properties on every run; add a file there for whatever a long run finds.
//!
//! CI runs `HOMIE_FUZZ_CASES` cases per target (default 64). A long run, for example a million
//! cases per target:
//!
//! ```text
//! HOMIE_FUZZ_CASES=1000000 cargo test --test all -- fuzz:: --test-threads 2
//! ```
//!
//! (the test profile optimises dependencies, so this reuses the test build). On a 2-core machine
//! the scenes target takes about 20 minutes for a million cases, the others a few; the
//! hostile-command target runs a tenth of the count, each case building a physics world
//! (`HOMIE_FUZZ_CASES=10000000 cargo test --test all -- fuzz::hostile_skill` for a million of
//! those: about an hour of one core's time, 62 CPU minutes when last run).

use homie::source::{Source, SourceError};
use homie_plugin_api::protocol::Framing;
use homie_plugin_api::stream::FrameReader;
use homie_plugin_api::text::parse_response;
use homie_plugin_api::{ArmCommand, GripperCommand, SkillCommand, SkillStatus};
use homie_tests::root;
use proptest::prelude::*;
use std::path::Path;

/// The cases per target: `HOMIE_FUZZ_CASES`, else 64.
fn cases() -> ProptestConfig {
    let cases = std::env::var("HOMIE_FUZZ_CASES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(64);
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Answers that parse, and the pieces hostile answers are made of.
const ANSWERS: [&str; 4] = [
    "Analysis: the apple is on the table.\nSubtask: [Go to, apple]\nModel: navigate",
    "Analysis: pick it.\nSubtask: [Pick, apple]\nModel: pick",
    "Analysis: done.\nSubtask: [Put, apple, coffee_table]\nModel: put",
    "Subtask: [End]\nModel: None",
];
const PIECES: [&str; 12] = [
    "[Pick, x], Subtask:",
    "Subtask: [Go to, [fridge]]",
    "Model: ",
    "\n",
    "]]]][[[",
    ", , ,",
    "Küche ☕ 冰箱",
    "\u{0}\u{7f}\u{202e}",
    "Analysis:",
    "[Open, fridge]\nSubtask: [Close, fridge]",
    "",
    "Subtask: [",
];

/// An answer: a valid one, cut, with pieces inserted, or repeated to a huge size.
fn answer() -> impl Strategy<Value = String> {
    let valid = prop::sample::select(ANSWERS.to_vec());
    let piece = prop::sample::select(PIECES.to_vec());
    (
        valid,
        piece,
        any::<prop::sample::Index>(),
        0u8..5,
        ".{0,40}",
    )
        .prop_map(|(valid, piece, at, how, noise)| {
            let cut = at.index(valid.len() + 1);
            let cut = (0..=cut)
                .rev()
                .find(|&i| valid.is_char_boundary(i))
                .unwrap_or(0);
            match how {
                0 => valid[..cut].to_string(),
                1 => format!("{}{piece}{}", &valid[..cut], &valid[cut..]),
                2 => format!("{valid}{noise}"),
                3 => piece.repeat(100_000 / piece.len().max(1)),
                _ => format!("{noise}{piece}{noise}"),
            }
        })
}

/// The property of planner answers: parsing never panics. Whether the answer parsed to a
/// subtask (its names are checked later, by grounding against the scene).
fn check_answer(text: &str) -> bool {
    parse_response(text).is_ok_and(|parsed| parsed.subtask().is_some())
}

proptest! {
    #![proptest_config(cases())]

    #[test]
    fn planner_answers_never_panic_the_parser(text in answer()) {
        check_answer(&text);
    }
}

/// What a mutation writes in place of a value.
const VALUES: [&str; 14] = [
    "nan",
    "inf",
    "-inf",
    "-1",
    "-1e9",
    "1e9",
    "1e400",
    "0",
    "9223372036854775807",
    "\"x\"",
    "true",
    "[]",
    "{}",
    "\"../../x\"",
];

/// A mutation of a TOML document, by line.
#[derive(Debug, Clone)]
enum Mutation {
    /// The value of line `line` (if it has one) replaced by `VALUES[value]`.
    Value { line: usize, value: usize },
    /// Line `line` dropped.
    Drop { line: usize },
    /// Line `line` written twice.
    Duplicate { line: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let line = any::<prop::sample::Index>();
    prop_oneof![
        4 => (line.clone(), 0..VALUES.len())
            .prop_map(|(line, value)| Mutation::Value { line: line.index(1 << 16), value }),
        1 => line.clone().prop_map(|line| Mutation::Drop { line: line.index(1 << 16) }),
        1 => line.prop_map(|line| Mutation::Duplicate { line: line.index(1 << 16) }),
    ]
}

/// `text` with `mutations` applied.
fn mutate(text: &str, mutations: &[Mutation]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for mutation in mutations {
        if lines.is_empty() {
            break;
        }
        match *mutation {
            Mutation::Value { line, value } => {
                let count = lines.len();
                let line = &mut lines[line % count];
                if let Some((key, _)) = line.split_once(" = ") {
                    *line = format!("{key} = {}", VALUES[value]);
                }
            }
            Mutation::Drop { line } => {
                let at = line % lines.len();
                lines.remove(at);
            }
            Mutation::Duplicate { line } => {
                let at = line % lines.len();
                let copy = lines[at].clone();
                lines.insert(at, copy);
            }
        }
    }
    lines.join("\n") + "\n"
}

/// A rejection of a document that is well-formed TOML names a line and a field.
fn assert_located(text: &str, error: &SourceError) {
    let well_formed = toml::de::DeTable::parse(text).is_ok();
    assert!(error.line >= 1 || !well_formed, "no line: {error}\n{text}");
    if well_formed {
        assert!(!error.field.is_empty(), "no field: {error}\n{text}");
    }
}

fn bundled(path: &str) -> String {
    std::fs::read_to_string(root().join(path)).expect("a bundled file")
}

/// The property of configurations (`"scenes/tasks"` in them names the bundled suite): a
/// refusal names its line and field; an accepted one's resolved copy is accepted again. Whether
/// it was accepted.
fn check_config(text: &str) -> bool {
    let tasks = root().join("scenes/tasks").display().to_string();
    let text = text.replace("\"scenes/tasks\"", &format!("{tasks:?}"));
    let source = Source::inline("config.toml", &text);
    match homie::experiment::config::from_source(&source, Path::new("config.toml")) {
        Err(error) => {
            assert_located(&text, &error);
            false
        }
        Ok(config) => {
            let resolved = config.resolved_toml().expect("the resolved copy");
            let again = Source::inline("resolved.toml", &resolved);
            let reread = homie::experiment::config::from_source(&again, Path::new("config.toml"));
            assert!(reread.is_ok(), "{reread:?}\n{resolved}");
            true
        }
    }
}

/// The property of scenes: a refusal names its line and field. Whether it was accepted.
fn check_scene(text: &str) -> bool {
    let parsed = homie::scene::parse(&Source::inline("scene.toml", text));
    if let Err(error) = &parsed {
        assert_located(text, error);
    }
    parsed.is_ok()
}

/// The property of task files (over the bundled apartment): a refusal names its line and field.
/// Whether they were accepted.
fn check_tasks(text: &str) -> bool {
    static SCENE: std::sync::OnceLock<std::sync::Arc<homie::scene::Scene>> =
        std::sync::OnceLock::new();
    let scene = SCENE.get_or_init(|| {
        std::sync::Arc::new(
            homie::scene::load(&root().join("scenes/apartment.toml")).expect("the scene"),
        )
    });
    let source = Source::inline("tasks.toml", text);
    let parsed = homie::task::parse_with_scene(&source, scene);
    if let Err(error) = &parsed {
        assert_located(text, error);
    }
    parsed.is_ok()
}

/// The property of protocol byte streams: the frame reader never panics, and no frame is longer
/// than what was read.
fn check_frames(bytes: &[u8], framing: Framing) {
    let mut reader = FrameReader::new(bytes, framing);
    for _ in 0..bytes.len() + 1 {
        match reader.read_frame() {
            Ok(Some(frame)) => assert!(frame.len() <= bytes.len()),
            Ok(None) | Err(_) => break,
        }
    }
}

proptest! {
    #![proptest_config(cases())]

    #[test]
    fn mutated_configurations_are_refused_at_a_field_or_accepted_twice(
        mutations in prop::collection::vec(mutation(), 1..4)
    ) {
        check_config(&mutate(&bundled("config.toml"), &mutations));
    }

    #[test]
    fn mutated_scenes_are_refused_at_a_field_or_accepted(
        mutations in prop::collection::vec(mutation(), 1..4)
    ) {
        check_scene(&mutate(&bundled("scenes/apartment.toml"), &mutations));
    }

    #[test]
    fn mutated_task_files_are_refused_at_a_field_or_accepted(
        mutations in prop::collection::vec(mutation(), 1..4)
    ) {
        check_tasks(&mutate(&bundled("scenes/tasks/apartment.toml"), &mutations));
    }

    #[test]
    fn protocol_byte_streams_never_panic_the_frame_reader(
        bytes in prop::collection::vec(any::<u8>(), 0..4096),
        length in any::<bool>()
    ) {
        check_frames(&bytes, if length { Framing::Length } else { Framing::Lines });
    }
}

/// Numbers a command may hold.
fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        -3.0..3.0f64,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e308),
        Just(-1e308),
    ]
}

fn command() -> impl Strategy<Value = SkillCommand> {
    let arm = prop_oneof![
        Just(ArmCommand::Hold),
        prop::array::uniform5(number()).prop_map(ArmCommand::Velocity),
        prop::array::uniform5(number()).prop_map(ArmCommand::Position),
    ];
    let gripper = prop::sample::select(vec![
        GripperCommand::Keep,
        GripperCommand::Open,
        GripperCommand::Close,
    ]);
    (prop::array::uniform2(number()), arm, gripper).prop_map(|(base, arm, gripper)| SkillCommand {
        base,
        arm,
        gripper,
        status: SkillStatus::Running,
    })
}

proptest! {
    // Each case builds a world: a tenth of the cases of the other targets.
    #![proptest_config(ProptestConfig { cases: cases().cases.div_ceil(10), ..cases() })]

    #[test]
    fn hostile_skill_commands_keep_the_world_finite(
        commands in prop::collection::vec(command(), 1..20)
    ) {
        static TASK: std::sync::OnceLock<std::sync::Arc<homie::task::Task>> =
            std::sync::OnceLock::new();
        let task = TASK.get_or_init(|| homie_tests::bundled_task("t001"));
        let mut world = homie::world::World::new(
            std::sync::Arc::clone(&task.scene),
            homie_plugin_api::RobotSpec::default(),
            task.scene.robot_start,
        );
        for command in &commands {
            world.control_step(command);
        }
        let robot = world.robot();
        prop_assert!(robot.pose.iter().all(|v| v.is_finite()), "{:?}", robot.pose);
        prop_assert!(robot.arm.iter().all(|v| v.is_finite()), "{:?}", robot.arm);
    }
}

/// A property over one input text: whether the input was accepted.
type Property = fn(&str) -> bool;

/// The committed corpus (`tests/fixtures/fuzz/<target>/`): inputs that once broke homie, sit on
/// a bound, or stress a parser (deep nesting, CRLF, a byte-order mark, NUL, bidirectional
/// controls), replayed through the properties on every run. A file named `accepted-*` must be
/// accepted, `refused-*` refused; frames end `.lines` or `.length` by their framing.
#[test]
fn the_committed_corpus_keeps_every_property() {
    let corpus = root().join("tests/fixtures/fuzz");
    let targets: [(&str, Property); 4] = [
        ("answers", check_answer),
        ("configs", check_config),
        ("scenes", check_scene),
        ("tasks", check_tasks),
    ];
    let mut replayed = 0;
    for (target, check) in targets {
        for path in corpus_files(&corpus.join(target)) {
            let name = path
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or_default();
            let text = std::fs::read_to_string(&path).expect("a UTF-8 corpus file");
            eprintln!("{target}/{name}");
            let accepted = check(&text);
            assert!(
                name.starts_with(if accepted { "accepted-" } else { "refused-" }),
                "{target}/{name} was {}",
                if accepted { "accepted" } else { "refused" }
            );
            replayed += 1;
        }
    }
    for path in corpus_files(&corpus.join("frames")) {
        let framing = match path.extension().and_then(|e| e.to_str()) {
            Some("lines") => Framing::Lines,
            Some("length") => Framing::Length,
            _ => panic!("{}: neither .lines nor .length", path.display()),
        };
        eprintln!("frames/{}", path.display());
        check_frames(&std::fs::read(&path).expect("a corpus file"), framing);
        replayed += 1;
    }
    assert!(replayed >= 50, "only {replayed} corpus files");
}

/// The files of a corpus directory, sorted.
fn corpus_files(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| entry.expect("a corpus entry").path())
        .collect();
    files.sort();
    files
}
