//! Links from the report to the files of a run (its pictures): relative to the report's own
//! folder, so the report and the runs can be moved together, and percent-encoded.

use std::path::{Component, Path};

/// The relative URL of `target` seen from the folder `from`; both must be absolute and
/// canonical (no `.` or `..`, no symbolic links).
pub(crate) fn relative_href(from: &Path, target: &Path) -> String {
    let from: Vec<Component> = from.components().collect();
    let to: Vec<Component> = target.components().collect();
    let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
    let mut parts: Vec<String> = vec!["..".to_string(); from.len() - common];
    parts.extend(
        to[common..]
            .iter()
            .map(|part| encode(&part.as_os_str().to_string_lossy())),
    );
    if parts.is_empty() {
        return ".".to_string();
    }
    parts.join("/")
}

/// `part` with every byte outside RFC 3986's unreserved set percent-encoded.
fn encode(part: &str) -> String {
    let mut out = String::with_capacity(part.len());
    for byte in part.bytes() {
        if byte.is_ascii_alphanumeric() || b"-._~".contains(&byte) {
            out.push(char::from(byte));
        } else {
            out.push_str(&format!("%{byte:02X}"));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_picture_inside_the_report_folder_is_linked_downwards() {
        let href = relative_href(
            Path::new("/runs/default"),
            Path::new("/runs/default/images/t001-1/top-down.png"),
        );
        assert_eq!(href, "images/t001-1/top-down.png");
    }

    #[test]
    fn a_picture_of_another_run_is_linked_through_the_common_folder() {
        let href = relative_href(
            Path::new("/work/reports"),
            Path::new("/work/runs/my run/images/t1-2/top-down.png"),
        );
        assert_eq!(href, "../runs/my%20run/images/t1-2/top-down.png");
        assert_eq!(relative_href(Path::new("/a"), Path::new("/a")), ".");
    }

    #[test]
    fn every_reserved_byte_is_encoded() {
        assert_eq!(encode("a#b?c%d/é"), "a%23b%3Fc%25d%2F%C3%A9");
    }
}
