//! The on-disk cache of compiled components.
//!
//! A compiled component is stored as `<dir>/wasm/<key>.cwasm` next to `<key>.sha256` (the
//! SHA-256 of the `.cwasm` file). The key is the SHA-256 of the wasmtime version, the engine's
//! configuration hash and the SHA-256 of the component's bytes, so a change of any of them is
//! a miss. A file that cannot be read, fails its checksum or does not deserialize is ignored and
//! the component is compiled (and the cache rewritten); a cache that cannot be written only costs
//! the next load a compilation.

use crate::Loaded;
use crate::engine::config_hash;
use homie_plugin_api::digest::sha256_hex;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use wasmtime::Engine;
use wasmtime::component::Component;

/// The cache root: `explicit`, else `$XDG_CACHE_HOME/homie`, else `~/.cache/homie`; `None` when
/// none of them is known.
pub(crate) fn directory(explicit: Option<&Path>) -> Option<PathBuf> {
    if let Some(dir) = explicit {
        return Some(dir.to_path_buf());
    }
    if let Some(xdg) = std::env::var_os("XDG_CACHE_HOME").filter(|v| !v.is_empty()) {
        return Some(PathBuf::from(xdg).join("homie"));
    }
    std::env::var_os("HOME")
        .filter(|v| !v.is_empty())
        .map(|home| PathBuf::from(home).join(".cache").join("homie"))
}

/// The cache key of `bytes` compiled by `engine`.
pub(crate) fn key(engine: &Engine, bytes: &[u8]) -> String {
    let config = config_hash(engine).to_le_bytes();
    let component = Sha256::digest(bytes);
    sha256_hex([
        crate::WASMTIME_VERSION.as_bytes(),
        &[0],
        config.as_slice(),
        component.as_slice(),
    ])
}

/// Compiles `bytes`, or deserializes them from the cache under `root` when present there.
pub(crate) fn load_or_compile(
    engine: &Engine,
    bytes: &[u8],
    root: Option<&Path>,
    name: &str,
) -> Result<Loaded, String> {
    let Some(root) = root else {
        return compile(engine, bytes).map(|component| Loaded {
            component,
            from_cache: false,
        });
    };
    let dir = root.join("wasm");
    let key = key(engine, bytes);
    let code = dir.join(format!("{key}.cwasm"));
    let sum = dir.join(format!("{key}.sha256"));
    match read_cached(engine, &code, &sum) {
        Ok(Some(component)) => {
            tracing::debug!(plugin = name, path = %code.display(), "compiled component from the cache");
            return Ok(Loaded {
                component,
                from_cache: true,
            });
        }
        Ok(None) => {}
        Err(reason) => {
            tracing::warn!(plugin = name, path = %code.display(), "ignoring the cached component: {reason}");
        }
    }
    let component = compile(engine, bytes)?;
    if let Err(reason) = write_cached(&component, &dir, &code, &sum) {
        tracing::warn!(plugin = name, dir = %dir.display(), "cannot cache the compiled component: {reason}");
    }
    Ok(Loaded {
        component,
        from_cache: false,
    })
}

fn compile(engine: &Engine, bytes: &[u8]) -> Result<Component, String> {
    Component::from_binary(engine, bytes).map_err(|e| format!("{e:#}"))
}

/// The cached component, `None` on a miss, an error for an unusable file.
fn read_cached(engine: &Engine, code: &Path, sum: &Path) -> Result<Option<Component>, String> {
    let expected = match std::fs::read_to_string(sum) {
        Ok(text) => text.trim().to_string(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("cannot read {}: {e}", sum.display())),
    };
    let data = match std::fs::read(code) {
        Ok(data) => data,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("cannot read {}: {e}", code.display())),
    };
    if sha256_hex([data.as_slice()]) != expected {
        return Err("checksum mismatch (corrupted or partly written)".into());
    }
    deserialize(engine, &data).map(Some)
}

#[allow(unsafe_code)]
fn deserialize(engine: &Engine, data: &[u8]) -> Result<Component, String> {
    // SAFETY: `Component::deserialize` trusts its input to be wasmtime's own output. These bytes
    // were written by `write_cached` from `Component::serialize` under a key that includes the
    // wasmtime version and the engine's configuration hash, and they match the SHA-256 recorded
    // next to them, so they are unchanged since; wasmtime additionally checks the version and
    // configuration recorded inside the artifact. The cache directory belongs to the user
    // running homie (like any other cache of executable code they run).
    unsafe { Component::deserialize(engine, data) }.map_err(|e| format!("{e:#}"))
}

fn write_cached(component: &Component, dir: &Path, code: &Path, sum: &Path) -> Result<(), String> {
    let data = component.serialize().map_err(|e| format!("{e:#}"))?;
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    // Write to unique temporary names, then rename: a concurrent reader sees a whole file or
    // none, and the checksum is written last.
    let unique = format!("{}-{:?}", std::process::id(), std::thread::current().id());
    let unique: String = unique.chars().filter(char::is_ascii_alphanumeric).collect();
    let code_tmp = code.with_extension(format!("cwasm.{unique}.tmp"));
    let sum_tmp = sum.with_extension(format!("sha256.{unique}.tmp"));
    let result = (|| {
        std::fs::write(&code_tmp, &data)?;
        std::fs::rename(&code_tmp, code)?;
        std::fs::write(&sum_tmp, sha256_hex([data.as_slice()]))?;
        std::fs::rename(&sum_tmp, sum)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&code_tmp);
        let _ = std::fs::remove_file(&sum_tmp);
    }
    result.map_err(|e| format!("cannot write {}: {e}", code.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_depends_on_the_bytes_only_through_their_hash() {
        let engine = crate::engine::shared().expect("engine");
        assert_eq!(key(engine, b"one"), key(engine, b"one"));
        assert_ne!(key(engine, b"one"), key(engine, b"two"));
        assert_eq!(key(engine, b"one").len(), 64);
    }

    #[test]
    fn an_explicit_directory_wins() {
        let dir = Path::new("/some/where");
        assert_eq!(directory(Some(dir)), Some(dir.to_path_buf()));
    }

    #[test]
    fn a_missing_cache_entry_is_a_miss() {
        let engine = crate::engine::shared().expect("engine");
        let dir = std::env::temp_dir().join(format!("homie-wasm-miss-{}", std::process::id()));
        let found = read_cached(engine, &dir.join("x.cwasm"), &dir.join("x.sha256"));
        assert!(matches!(found, Ok(None)));
    }
}
