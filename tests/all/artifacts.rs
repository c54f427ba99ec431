//! Every plugin the build script builds is loaded by some test: an artifact no test uses is a
//! failure (drop it from the build script, or test it).

use homie_tests::artifacts::ALL;

/// Each artifact and the token by which a test loads it.
const USES: [(&str, &str); 9] = [
    ("NATIVE_PICK", "NATIVE_PICK"),
    ("NATIVE_KEYPATH", "NATIVE_KEYPATH"),
    ("NATIVE_PANIC", "NATIVE_PANIC"),
    ("NATIVE_WRONG_API", "NATIVE_WRONG_API"),
    ("PROCESS_PICK", "PROCESS_PICK"),
    ("WASM_PICK", "guests().pick"),
    ("WASM_KEYPATH", "guests().keypath"),
    ("WASM_FAULTS", "guests().fault"),
    ("WASM_WRONG_API", "guests().wrong_api"),
];

#[test]
fn every_built_plugin_is_loaded_by_some_test() {
    let dir = homie_tests::root().join("tests/all");
    let sources: Vec<(String, String)> = std::fs::read_dir(&dir)
        .expect("tests/all")
        .map(|entry| entry.expect("entry").path())
        .filter(|path| {
            path.extension().is_some_and(|e| e == "rs") && !path.ends_with("artifacts.rs")
        })
        .map(|path| {
            let text = std::fs::read_to_string(&path).expect("test source");
            (path.display().to_string(), text)
        })
        .collect();
    for name in ALL {
        let (_, token) = USES
            .iter()
            .find(|(artifact, _)| *artifact == name)
            .unwrap_or_else(|| panic!("artifact {name} has no entry in USES"));
        assert!(
            sources.iter().any(|(_, text)| text.contains(token)),
            "no test in tests/all loads {name} (by `{token}`)"
        );
    }
}
