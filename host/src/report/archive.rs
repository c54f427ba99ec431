//! The journal renderings a report embeds: one JSON object from trial key to HTML fragment,
//! gzip-compressed as it is written (a run's journals repeat themselves, and compress about
//! thirty-fold) and base64-encoded into the page, where the browser inflates it with its own
//! `DecompressionStream`. Only the compressed bytes are held in memory.

use base64::Engine;
use flate2::Compression;
use flate2::write::GzEncoder;
use std::io::Write;

/// The embedded journals, being written.
pub(crate) struct JournalArchive {
    encoder: GzEncoder<Vec<u8>>,
    entries: usize,
}

impl JournalArchive {
    /// An empty archive.
    pub(crate) fn new() -> JournalArchive {
        let mut encoder = GzEncoder::new(Vec::new(), Compression::best());
        // Writes into a Vec cannot fail.
        let _ = encoder.write_all(b"{");
        JournalArchive {
            encoder,
            entries: 0,
        }
    }

    /// Adds the rendering `html` of the trial `key`.
    pub(crate) fn add(&mut self, key: &str, html: &str) {
        let separator: &[u8] = if self.entries == 0 { b"" } else { b"," };
        let entry = serde_json::to_string(key).unwrap_or_default()
            + ":"
            + &serde_json::to_string(html).unwrap_or_default();
        let _ = self.encoder.write_all(separator);
        let _ = self.encoder.write_all(entry.as_bytes());
        self.entries += 1;
    }

    /// The archive as base64 text.
    pub(crate) fn finish(mut self) -> String {
        let _ = self.encoder.write_all(b"}");
        let bytes = self.encoder.finish().unwrap_or_default();
        base64::engine::general_purpose::STANDARD.encode(bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use base64::Engine;
    use flate2::read::GzDecoder;
    use std::io::Read;

    fn inflate(text: &str) -> serde_json::Value {
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(text)
            .expect("base64");
        let mut json = String::new();
        GzDecoder::new(bytes.as_slice())
            .read_to_string(&mut json)
            .expect("gzip");
        serde_json::from_str(&json).expect("json")
    }

    #[test]
    fn the_archive_inflates_to_every_entry_and_is_the_same_each_time() {
        let write = || {
            let mut archive = JournalArchive::new();
            archive.add("0/t1-1", "<p class=\"ok\">a \"quote\" </script></p>");
            archive.add("1/t1-1", "second");
            archive.finish()
        };
        let text = write();
        assert_eq!(text, write());
        let value = inflate(&text);
        assert_eq!(value["0/t1-1"], "<p class=\"ok\">a \"quote\" </script></p>");
        assert_eq!(value["1/t1-1"], "second");
        assert_eq!(
            inflate(&JournalArchive::new().finish()),
            serde_json::json!({})
        );
    }
}
