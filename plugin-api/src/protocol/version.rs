//! Versions: the process protocol's (semver, negotiated in `hello`) and the plugin API's.

use crate::{API_VERSION, ApiVersion};
use semver::{Comparator, Op, Prerelease, Version, VersionReq};

/// Name of the protocol, sent in every `hello`.
pub const PROTOCOL: &str = "homie-plugin";

/// The newest version of the process protocol spoken here. 0.2 added the error's kind (an
/// `"error"` may be a JSON [`PluginError`](crate::PluginError) instead of a string).
pub const PROTOCOL_VERSION: &str = "0.2.0";

/// The oldest version of the process protocol still spoken here.
pub const OLDEST_PROTOCOL_VERSION: &str = "0.1.0";

/// The version of the process protocol that added typed errors.
const TYPED_ERRORS: (u64, u64) = (0, 2);

/// Reads a protocol version: semver (`0.2.0`), or `MAJOR.MINOR` as older plugins may write it.
pub fn parse_protocol_version(text: &str) -> Option<Version> {
    let text = text.trim();
    Version::parse(text)
        .ok()
        .or_else(|| Version::parse(&format!("{text}.0")).ok())
}

/// `major.minor.patch` of a version constant of this module.
fn constant(text: &str) -> Version {
    parse_protocol_version(text).unwrap_or_else(|| Version::new(0, 0, 0))
}

/// The protocol versions this side speaks: from [`OLDEST_PROTOCOL_VERSION`] up to, not
/// including, the minor version after [`PROTOCOL_VERSION`].
pub fn supported_protocol_versions() -> VersionReq {
    let (oldest, newest) = (
        constant(OLDEST_PROTOCOL_VERSION),
        constant(PROTOCOL_VERSION),
    );
    let bound = |op, version: &Version| Comparator {
        op,
        major: version.major,
        minor: Some(version.minor),
        patch: Some(version.patch),
        pre: Prerelease::EMPTY,
    };
    let next_minor = Version::new(newest.major, newest.minor + 1, 0);
    VersionReq {
        comparators: vec![bound(Op::GreaterEq, &oldest), bound(Op::Less, &next_minor)],
    }
}

/// Whether a peer speaking protocol `version` can be talked to.
pub fn protocol_compatible(version: &str) -> bool {
    parse_protocol_version(version).is_some_and(|v| supported_protocol_versions().matches(&v))
}

/// Whether a peer speaking protocol `version` reads and writes typed errors (0.2 and later).
pub fn speaks_typed_errors(version: &str) -> bool {
    parse_protocol_version(version).is_some_and(|v| (v.major, v.minor) >= TYPED_ERRORS)
}

/// The version a plugin answers a host's `hello` with: [`OLDEST_PROTOCOL_VERSION`] to a host
/// speaking 0.1 (or not saying), else [`PROTOCOL_VERSION`].
pub fn answer_version(host: Option<&str>) -> &'static str {
    if host.is_some_and(speaks_typed_errors) {
        PROTOCOL_VERSION
    } else {
        OLDEST_PROTOCOL_VERSION
    }
}

/// A plugin built against a plugin API this host does not speak.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("built against plugin API {found}, this host speaks {host}")]
pub struct ApiMismatch {
    /// The plugin's API version.
    pub found: ApiVersion,
    /// The host's ([`API_VERSION`]).
    pub host: ApiVersion,
}

/// Accepts a plugin built against `found` when this host can drive it (same major, minor not
/// newer: [`ApiVersion::accepts`]). The one place a plugin's API version is checked: the
/// handshake of every transport calls it, and a `plugin.toml` is refused early with it.
pub fn accept_api(found: ApiVersion) -> Result<(), ApiMismatch> {
    if API_VERSION.accepts(found) {
        Ok(())
    } else {
        Err(ApiMismatch {
            found,
            host: API_VERSION,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_host_speaks_every_version_from_the_oldest_to_its_own() {
        for version in ["0.1.0", "0.1.7", "0.2.0", "0.2.9", "0.1", " 0.2.0 "] {
            assert!(protocol_compatible(version), "{version}");
        }
        for version in ["0.0.9", "0.3.0", "1.0.0", "banana", "", "0.2.0-rc.1"] {
            assert!(!protocol_compatible(version), "{version}");
        }
    }

    #[test]
    fn typed_errors_start_at_0_2() {
        assert!(!speaks_typed_errors("0.1.0"));
        assert!(speaks_typed_errors("0.2.0"));
        assert!(speaks_typed_errors("1.0.0"));
        assert!(!speaks_typed_errors("nonsense"));
        assert_eq!(answer_version(Some("0.1.0")), OLDEST_PROTOCOL_VERSION);
        assert_eq!(answer_version(None), OLDEST_PROTOCOL_VERSION);
        assert_eq!(answer_version(Some("0.2.0")), PROTOCOL_VERSION);
        assert!(protocol_compatible(answer_version(Some(PROTOCOL_VERSION))));
    }

    #[test]
    fn api_versions_are_accepted_by_the_host_rule() {
        assert_eq!(accept_api(API_VERSION), Ok(()));
        let newer = ApiVersion {
            major: API_VERSION.major,
            minor: API_VERSION.minor + 1,
        };
        let error = accept_api(newer).expect_err("newer minor");
        assert_eq!(
            error.to_string(),
            format!("built against plugin API {newer}, this host speaks {API_VERSION}")
        );
        assert!(
            accept_api(ApiVersion {
                major: 99,
                minor: 0
            })
            .is_err()
        );
    }
}
