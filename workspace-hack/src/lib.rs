//! No code: this package exists for its dependency features (see its `Cargo.toml`).
