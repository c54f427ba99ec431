//! Locating elements of small JSON documents (lists of strings, lists of lists of strings) so
//! that problems can name the line of the element concerned. `serde_json` validates and decodes;
//! this only finds where things start.

/// Where an array or a string value starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Mark {
    /// `[` at this byte offset; `depth` counts the enclosing arrays, this one included (1 for the
    /// outermost).
    Array { depth: usize, offset: usize },
    /// A string value's opening quote at this byte offset, inside `depth` arrays.
    Str { depth: usize, offset: usize },
}

/// The arrays and strings of `text`, in document order. Never panics; on text that is not JSON
/// the marks are simply meaningless.
pub(crate) fn marks(text: &str) -> Vec<Mark> {
    let mut out = Vec::new();
    let mut depth = 0usize;
    let mut in_string = false;
    let mut escaped = false;
    for (offset, c) in text.char_indices() {
        if in_string {
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_string = false;
            }
            continue;
        }
        match c {
            '"' => {
                in_string = true;
                out.push(Mark::Str { depth, offset });
            }
            '[' => {
                depth += 1;
                out.push(Mark::Array { depth, offset });
            }
            ']' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_nested_arrays_and_strings() {
        let text = "[\n [\"a\", \"b\\\"]\"],\n []\n]";
        let m = marks(text);
        assert_eq!(
            m,
            vec![
                Mark::Array {
                    depth: 1,
                    offset: 0
                },
                Mark::Array {
                    depth: 2,
                    offset: 3
                },
                Mark::Str {
                    depth: 2,
                    offset: 4
                },
                Mark::Str {
                    depth: 2,
                    offset: 9
                },
                Mark::Array {
                    depth: 2,
                    offset: 19
                },
            ]
        );
    }
}
