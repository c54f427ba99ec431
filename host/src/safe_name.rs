//! Names the host writes into file paths: task ids (a trial's journal is
//! `journals/<task>-<trial>.jsonl`) and the experiment's name (its run directory). Checked
//! where they are read, so no name can point outside the run directory, hide a file or fail a
//! run half-way through.

/// The longest name allowed in a path, bytes.
pub const MAX_NAME_BYTES: usize = 100;

/// What a name in a path may be, for error messages.
pub const RULE: &str = "must be 1 to 100 characters of ASCII letters, digits, `-`, `_` and `.`, \
     starting with a letter or a digit";

/// Whether `name` may be used as (part of) a file name: 1 to [`MAX_NAME_BYTES`] ASCII letters,
/// digits, `-`, `_` and `.`, the first a letter or a digit (so never `.`, `..`, a hidden file,
/// an option-like `-x`, an absolute path or a path with a separator).
pub fn is_safe(name: &str) -> bool {
    let mut bytes = name.bytes();
    let first_ok = bytes.next().is_some_and(|b| b.is_ascii_alphanumeric());
    first_ok
        && name.len() <= MAX_NAME_BYTES
        && bytes.all(|b| b.is_ascii_alphanumeric() || matches!(b, b'-' | b'_' | b'.'))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_names_pass() {
        for name in ["t001", "default", "emmoe-100", "run_2.b", "7"] {
            assert!(is_safe(name), "{name}");
        }
    }

    #[test]
    fn names_that_leave_or_hide_in_the_directory_fail() {
        let long = "a".repeat(MAX_NAME_BYTES + 1);
        for name in [
            "",
            ".",
            "..",
            "../x",
            "../../../x",
            "/etc/x",
            "a/b",
            "a\\b",
            ".hidden",
            "-rf",
            "tâche",
            "a b",
            "a\0b",
            "x\n",
            &long,
        ] {
            assert!(!is_safe(name), "{name:?}");
        }
        assert!(is_safe(&long[1..]));
    }
}
