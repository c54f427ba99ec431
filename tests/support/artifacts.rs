//! Where the plugins the tests load were built (by this crate's build script): native libraries,
//! the process pick executable, and the WebAssembly guests' core modules (see [`crate::guests`]
//! for them as components).

include!(concat!(env!("OUT_DIR"), "/artifacts.rs"));
