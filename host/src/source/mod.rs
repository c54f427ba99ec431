//! Reading TOML data files with errors that name the file, line and field.

mod fields;

use serde::de::DeserializeOwned;
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// An error in a data file (scene, task, config), located by file, line and field.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct SourceError {
    /// The file.
    pub file: PathBuf,
    /// 1-based line, 0 when the error has no position (e.g. the file cannot be read).
    pub line: usize,
    /// 1-based column, 0 when unknown.
    pub column: usize,
    /// Dotted name of the field concerned (may be empty when the file as a whole is at fault).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for SourceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if self.line > 0 {
            write!(f, ":{}:{}", self.line, self.column)?;
        }
        if !self.field.is_empty() {
            write!(f, ": field `{}`", self.field)?;
        }
        write!(f, ": {}", self.message)
    }
}

/// A parsed TOML document together with its text, for locating later (semantic) errors.
#[derive(Debug, Clone)]
pub struct Source {
    /// The file it came from.
    pub file: PathBuf,
    /// Its full text.
    pub text: String,
}

/// The largest data file (scene, task, configuration) read, bytes.
pub const MAX_SOURCE_BYTES: u64 = 16 * 1024 * 1024;

impl Source {
    /// Reads a file: a regular file (a pipe or a device is refused, not waited on) of at most
    /// [`MAX_SOURCE_BYTES`], in UTF-8.
    pub fn read(path: &Path) -> Result<Source, SourceError> {
        let error = |message: String| SourceError {
            file: path.to_path_buf(),
            line: 0,
            column: 0,
            field: String::new(),
            message,
        };
        // Looked at before opening: opening a named pipe would wait for a writer.
        let meta = std::fs::metadata(path).map_err(|e| error(format!("cannot read file: {e}")))?;
        if !meta.is_file() {
            return Err(error("not a regular file".to_string()));
        }
        if meta.len() > MAX_SOURCE_BYTES {
            return Err(error(format!(
                "{} bytes, more than the {MAX_SOURCE_BYTES} a data file may hold",
                meta.len()
            )));
        }
        let file =
            std::fs::File::open(path).map_err(|e| error(format!("cannot read file: {e}")))?;
        let mut text = String::new();
        std::io::Read::read_to_string(&mut std::io::Read::take(file, MAX_SOURCE_BYTES), &mut text)
            .map_err(|e| error(format!("cannot read file: {e}")))?;
        Ok(Source {
            file: path.to_path_buf(),
            text,
        })
    }

    /// Wraps text that did not come from disk (tests, embedded defaults).
    pub fn inline(name: &str, text: &str) -> Source {
        Source {
            file: PathBuf::from(name),
            text: text.to_string(),
        }
    }

    /// Deserializes the whole document.
    ///
    /// An error names the field by its dotted path (`limits.far`), found from the error's
    /// position: never the offending value, which toml's own message quotes.
    ///
    /// Every float in the document must be finite: `nan` and `inf` are refused wherever they
    /// are written, before the document is read as `T`.
    pub fn parse<T: DeserializeOwned>(&self) -> Result<T, SourceError> {
        if let Some((span, field)) = fields::first_non_finite(&self.text) {
            return Err(self.error_at(span, &field, "must be a finite number"));
        }
        toml::from_str(&self.text).map_err(|e| {
            let message = e.message().trim().to_string();
            let span = e.span().unwrap_or(0..0);
            let field = fields::field_of(&self.text, &span, &message);
            self.error_at(span, &field, message)
        })
    }

    /// An error located at a byte span of this source.
    pub fn error_at(
        &self,
        span: Range<usize>,
        field: &str,
        message: impl Into<String>,
    ) -> SourceError {
        let (line, column) = line_column(&self.text, span.start);
        SourceError {
            file: self.file.clone(),
            line,
            column,
            field: field.to_string(),
            message: message.into(),
        }
    }

    /// An error about a spanned value.
    pub fn error<T>(
        &self,
        value: &toml::Spanned<T>,
        field: &str,
        message: impl Into<String>,
    ) -> SourceError {
        self.error_at(value.span(), field, message)
    }
}

/// 1-based line and column of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before
        .rfind('\n')
        .map_or(before.len(), |i| before.len() - i - 1)
        + 1;
    (line, column)
}

/// The first `backticked` word of a message (toml names fields that way).
pub(crate) fn backticked(message: &str) -> Option<String> {
    let start = message.find('`')? + 1;
    let len = message[start..].find('`')?;
    Some(message[start..start + len].to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Doc {
        name: String,
        size: f64,
    }

    #[test]
    fn syntax_and_type_errors_name_line_and_field() {
        let source = Source::inline("doc.toml", "name = \"a\"\nsize = \"big\"\n");
        let err = source.parse::<Doc>().expect_err("type error");
        assert_eq!(err.line, 2);
        assert!(err.to_string().starts_with("doc.toml:2:"), "{err}");

        let source = Source::inline("doc.toml", "name = \"a\"\n");
        let err = source.parse::<Doc>().expect_err("missing field");
        assert_eq!(err.field, "size");
        assert!(err.to_string().contains("field `size`"), "{err}");

        let source = Source::inline("doc.toml", "name = \"a\"\nsize = 1.0\ncolour = 3\n");
        let err = source.parse::<Doc>().expect_err("unknown field");
        assert_eq!((err.line, err.field.as_str()), (3, "colour"));
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Nested {
        limits: Limits,
        #[serde(default)]
        entry: Vec<Limits>,
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Limits {
        trials: u32,
        #[serde(default)]
        name: String,
    }

    #[test]
    fn non_finite_numbers_are_refused_wherever_they_are() {
        for (text, line, field) in [
            (
                "[limits]\ntrials = 1\nname = \"a\"\nx = nan\n",
                4,
                "limits.x",
            ),
            ("limits = { trials = 1, w = [1.0, -inf] }\n", 1, "limits.w"),
            (
                "[[entry]]\ntrials = 1\n[[entry]]\nsize = 1e400\n",
                4,
                "entry.size",
            ),
        ] {
            let err = Source::inline("doc.toml", text)
                .parse::<toml::Table>()
                .expect_err(text);
            assert_eq!(
                (err.line, err.field.as_str()),
                (line, field),
                "{text}: {err}"
            );
            assert_eq!(err.message, "must be a finite number");
        }
        let fine = Source::inline("doc.toml", "a = 1_000.5\nb = -0.0\nc = 1e300\n");
        assert!(fine.parse::<toml::Table>().is_ok());
    }

    #[test]
    fn type_errors_name_the_field_not_the_value() {
        let cases = [
            ("[limits]\ntrials = -1\n", 2, "limits.trials"),
            ("[limits]\ntrials = 1\nname = 5\n", 3, "limits.name"),
            ("limits = { trials = \"x\" }\n", 1, "limits.trials"),
            (
                "[limits]\ntrials = 1\n[[entry]]\ntrials = 2.5\n",
                4,
                "entry.trials",
            ),
            ("[limits]\nname = \"a\"\n", 1, "limits.trials"),
            ("[limits]\ntrials = 1\ncolour = 3\n", 3, "limits.colour"),
        ];
        for (text, line, field) in cases {
            let err = Source::inline("doc.toml", text)
                .parse::<Nested>()
                .expect_err(text);
            assert_eq!(
                (err.line, err.field.as_str()),
                (line, field),
                "{text}: {err}"
            );
        }
    }

    #[test]
    fn line_and_column_of_offsets() {
        assert_eq!(line_column("ab\ncd", 0), (1, 1));
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
        assert_eq!(line_column("ab", 99), (1, 3));
    }

    #[test]
    fn unreadable_file_is_an_error_not_a_panic() {
        let err = Source::read(Path::new("/nonexistent/scene.toml")).expect_err("missing");
        assert_eq!(err.line, 0);
        assert!(err.to_string().contains("cannot read file"));
    }
}
