//! The on-disk response cache: one JSON file per request, written atomically.

use homie_plugin_api::PlanResponse;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Names the layout of a cache file.
const FORMAT: &str = "homie-llm-cache/1";

/// The cache directory cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("response cache {}: {source}", path.display())]
pub struct CacheError {
    /// The directory.
    pub path: PathBuf,
    /// What went wrong.
    #[source]
    pub source: std::io::Error,
}

/// Recorded answers of an OpenAI-compatible endpoint, one file `<key>.json` per request in a
/// directory, the key being the SHA-256 of the URL, the ask index (`PlanRequest::reask`) and the
/// exact JSON body sent (never the API key).
///
/// Shared as an `Arc` by the planners of concurrent trials, and by several processes through the
/// directory: files are written to a temporary name and renamed into place.
#[derive(Debug)]
pub struct ResponseCache {
    dir: PathBuf,
    hits: AtomicU64,
    misses: AtomicU64,
}

/// One cache file.
#[derive(Serialize, Deserialize)]
struct Entry {
    /// [`FORMAT`].
    format: String,
    /// The key the file is named after.
    key: String,
    /// Where the request went.
    url: String,
    /// What the planner answered, usage included.
    response: PlanResponse,
    /// The server's answer, for auditing.
    raw: Value,
}

/// Distinguishes the temporary files of one process.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

impl ResponseCache {
    /// Opens (creating it when needed) the cache directory `dir`.
    pub fn open(dir: &Path) -> Result<ResponseCache, CacheError> {
        std::fs::create_dir_all(dir).map_err(|source| CacheError {
            path: dir.to_path_buf(),
            source,
        })?;
        Ok(ResponseCache {
            dir: dir.to_path_buf(),
            hits: AtomicU64::new(0),
            misses: AtomicU64::new(0),
        })
    }

    /// The cache directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Lookups answered from the cache so far.
    pub fn hits(&self) -> u64 {
        self.hits.load(Ordering::Relaxed)
    }

    /// Lookups that found nothing usable so far.
    pub fn misses(&self) -> u64 {
        self.misses.load(Ordering::Relaxed)
    }

    /// The key of a request: hex SHA-256 of the URL, the ask index and the body.
    pub(crate) fn key(url: &str, reask: u32, body: &str) -> String {
        let reask = reask.to_string();
        homie_plugin_api::digest::sha256_hex([
            url.as_bytes(),
            b"\n",
            reask.as_bytes(),
            b"\n",
            body.as_bytes(),
        ])
    }

    /// The file holding `key`'s answer.
    pub(crate) fn path(&self, key: &str) -> PathBuf {
        self.dir.join(format!("{key}.json"))
    }

    /// The recorded answer for `key`, counting a hit or a miss; an unreadable or corrupt file is
    /// a miss (and a warning).
    pub(crate) fn get(&self, key: &str) -> Option<PlanResponse> {
        let found = self.read(key);
        match found {
            Some(_) => self.hits.fetch_add(1, Ordering::Relaxed),
            None => self.misses.fetch_add(1, Ordering::Relaxed),
        };
        found
    }

    fn read(&self, key: &str) -> Option<PlanResponse> {
        let path = self.path(key);
        let bytes = match std::fs::read(&path) {
            Ok(bytes) => bytes,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return None,
            Err(e) => {
                tracing::warn!(
                    "response cache: cannot read {}: {e}; asking the server",
                    path.display()
                );
                return None;
            }
        };
        match serde_json::from_slice::<Entry>(&bytes) {
            Ok(entry) if entry.format == FORMAT && entry.key == key => Some(entry.response),
            Ok(_) => {
                tracing::warn!(
                    "response cache: {} is not a {FORMAT} entry for its key; asking the server",
                    path.display()
                );
                None
            }
            Err(e) => {
                tracing::warn!(
                    "response cache: {} is corrupt ({e}); asking the server",
                    path.display()
                );
                None
            }
        }
    }

    /// Records `response` (and the server's `raw` answer) under `key`, atomically.
    pub(crate) fn put(
        &self,
        key: &str,
        url: &str,
        response: &PlanResponse,
        raw: &Value,
    ) -> std::io::Result<()> {
        let entry = Entry {
            format: FORMAT.to_string(),
            key: key.to_string(),
            url: url.to_string(),
            response: response.clone(),
            raw: raw.clone(),
        };
        let mut bytes = serde_json::to_vec_pretty(&entry)?;
        bytes.push(b'\n');
        let temp = self.dir.join(format!(
            ".{key}.{}.{}.tmp",
            std::process::id(),
            TEMP_COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let written = std::fs::File::create(&temp).and_then(|mut file| {
            file.write_all(&bytes)?;
            file.sync_all()
        });
        let renamed = written.and_then(|()| std::fs::rename(&temp, self.path(key)));
        if renamed.is_err() {
            // Best effort: the temporary file is useless now.
            let _ = std::fs::remove_file(&temp);
        }
        renamed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use homie_plugin_api::Usage;

    #[test]
    fn round_trip_counts_and_corruption() {
        let dir = tempfile::tempdir().expect("tempdir");
        let cache = ResponseCache::open(&dir.path().join("a/b")).expect("opens");
        let key = ResponseCache::key("http://h/v1/chat/completions", 0, "{}");
        assert_eq!(key.len(), 64);
        assert_ne!(
            key,
            ResponseCache::key("http://h/v1/chat/completions", 1, "{}")
        );
        assert_ne!(
            key,
            ResponseCache::key("http://h/v1/chat/completions", 0, "{ }")
        );
        assert_ne!(
            key,
            ResponseCache::key("http://g/v1/chat/completions", 0, "{}")
        );
        assert_eq!(cache.get(&key), None);
        let response = PlanResponse {
            text: "Analysis: a\nSubtask: [End]\nModel: m".into(),
            truncated: true,
            usage: Some(Usage {
                prompt_tokens: 10,
                completion_tokens: 3,
                requests: 2,
                // Values whose shortest decimal forms need 17 digits must read back exactly.
                latency_ms: 0.1 + 0.2,
                cost: Some(2.2250738585072014e-308 * 3.0),
            }),
        };
        cache
            .put(
                &key,
                "http://h/v1/chat/completions",
                &response,
                &serde_json::json!({"id": 1}),
            )
            .expect("writes");
        assert_eq!(cache.get(&key), Some(response.clone()));
        assert_eq!((cache.hits(), cache.misses()), (1, 1));
        // Only the entry remains: no temporary files.
        let names: Vec<_> = std::fs::read_dir(cache.dir())
            .expect("lists")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from(format!("{key}.json"))]);

        std::fs::write(
            cache.path(&key),
            b"{\"format\": \"homie-llm-cache/1\", trunc",
        )
        .expect("corrupt");
        assert_eq!(cache.get(&key), None);
        // An entry filed under the wrong key is not trusted either.
        let other = ResponseCache::key("u", 0, "b");
        cache
            .put(&other, "u", &response, &Value::Null)
            .expect("writes");
        std::fs::copy(cache.path(&other), cache.path(&key)).expect("copies");
        assert_eq!(cache.get(&key), None);
        assert_eq!((cache.hits(), cache.misses()), (1, 3));
    }

    #[test]
    fn open_fails_on_a_file() {
        let dir = tempfile::tempdir().expect("tempdir");
        let file = dir.path().join("f");
        std::fs::write(&file, b"x").expect("writes");
        let error = ResponseCache::open(&file.join("sub")).expect_err("not a directory");
        assert!(error.to_string().contains("response cache"), "{error}");
    }
}
