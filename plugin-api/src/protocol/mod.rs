//! The wire contract, written once for every transport and free of I/O (it builds for
//! `wasm32-unknown-unknown` like the rest of this crate):
//!
//! - [`Method`] and [`PluginKind`]: the calls and the two kinds of plugin, with the names the
//!   process protocol writes and the numbers the C ABI passes (`HOMIE_METHOD_*`,
//!   `HOMIE_KIND_*`);
//! - [`error`]: one encoding of [`PluginError`](crate::PluginError), so that every kind
//!   survives every transport (the C ABI's statuses 1–3 are [`ErrorKind::code`](crate::ErrorKind::code));
//! - [`Hello`] and [`Hello::accept`]: the handshake and its checks (protocol, semver version,
//!   kind, plugin API version), the same for every transport;
//! - [`message`]: the process protocol's requests and responses;
//! - [`Framing`] and [`FrameDecoder`]: `lines` and `length` framing, with a size bound checked
//!   before anything is allocated;
//! - [`dispatch`]: the plugin side, answering a call on a [`Planner`](crate::Planner) or
//!   [`Skill`](crate::Skill).
//!
//! The host side over any transport is [`crate::remote`]. `docs/plugins.md` describes the
//! protocol for plugin authors.

pub mod dispatch;
pub mod error;
pub mod framing;
pub mod handshake;
pub mod message;
pub mod method;
pub mod version;

pub use dispatch::{Dispatch, DispatchError, PlannerCalls, SkillCalls};
pub use error::{error_from_json, error_from_text, error_to_json, error_to_text};
pub use framing::{FrameDecoder, FrameError, Framing, MAX_MESSAGE_BYTES, MAX_RESPONSE_BYTES};
pub use handshake::{HandshakeError, Hello, HelloParams};
pub use message::{BadRequest, Request, Response, encode_request, encode_response};
pub use method::{Method, PluginKind};
pub use version::{
    ApiMismatch, OLDEST_PROTOCOL_VERSION, PROTOCOL, PROTOCOL_VERSION, accept_api, answer_version,
    protocol_compatible, speaks_typed_errors,
};
