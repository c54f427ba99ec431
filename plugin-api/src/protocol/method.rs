//! The methods of the contract and the two kinds of plugin, with the names the process protocol
//! writes and the numbers the C ABI passes.

use serde::{Deserialize, Serialize};

/// A planner or a skill: what a plugin says it is in its handshake (`"kind"` in the process
/// protocol's `hello`, `HomiePluginTable::kind` in the C ABI, the exported world of a component).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PluginKind {
    /// A high-level planner.
    Planner,
    /// A low-level skill.
    Skill,
}

impl PluginKind {
    /// Both kinds.
    pub const ALL: [PluginKind; 2] = [PluginKind::Planner, PluginKind::Skill];

    /// `planner` or `skill`.
    pub const fn as_str(self) -> &'static str {
        match self {
            PluginKind::Planner => "planner",
            PluginKind::Skill => "skill",
        }
    }

    /// Its number in the C ABI (`HOMIE_KIND_PLANNER` = 1, `HOMIE_KIND_SKILL` = 2).
    pub const fn code(self) -> u32 {
        match self {
            PluginKind::Planner => 1,
            PluginKind::Skill => 2,
        }
    }

    /// The kind numbered `code`, if any.
    pub const fn from_code(code: u32) -> Option<PluginKind> {
        match code {
            1 => Some(PluginKind::Planner),
            2 => Some(PluginKind::Skill),
            _ => None,
        }
    }
}

impl std::fmt::Display for PluginKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One method of the contract. The discriminant is the method's number in the C ABI
/// (`HOMIE_METHOD_*`); [`Method::wire_name`] is its name in the process protocol.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Method {
    /// Describe yourself: `PlannerInfo` or `SkillInfo`. In the process protocol this is the
    /// `hello` handshake, whose result wraps the info (see [`Hello`](super::Hello)).
    Info = 1,
    /// (Planner) start a trial with a `TrialStart`; answers `null`.
    BeginTrial = 2,
    /// (Planner) answer a `PlanRequest` with a `PlanResponse`.
    Plan = 3,
    /// (Skill) start an attempt with a `SkillRequest`; answers `null`.
    Begin = 4,
    /// (Skill) answer a `SkillObservation` with a `SkillCommand`.
    Step = 5,
    /// (Skill) end the attempt; takes and answers `null`.
    End = 6,
}

impl Method {
    /// Every method, in code order.
    pub const ALL: [Method; 6] = [
        Method::Info,
        Method::BeginTrial,
        Method::Plan,
        Method::Begin,
        Method::Step,
        Method::End,
    ];

    /// Its number in the C ABI.
    pub const fn code(self) -> u32 {
        self as u32
    }

    /// The method numbered `code`, if any.
    pub const fn from_code(code: u32) -> Option<Method> {
        match code {
            1 => Some(Method::Info),
            2 => Some(Method::BeginTrial),
            3 => Some(Method::Plan),
            4 => Some(Method::Begin),
            5 => Some(Method::Step),
            6 => Some(Method::End),
            _ => None,
        }
    }

    /// Its name in the process protocol (`hello`, `begin_trial`, `plan`, `begin`, `step`, `end`).
    pub const fn wire_name(self) -> &'static str {
        match self {
            Method::Info => "hello",
            Method::BeginTrial => "begin_trial",
            Method::Plan => "plan",
            Method::Begin => "begin",
            Method::Step => "step",
            Method::End => "end",
        }
    }

    /// The method named `name` in the process protocol, if any.
    pub fn from_wire_name(name: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.wire_name() == name)
    }

    /// The kind of plugin that has this method; `None` for [`Method::Info`], which both have.
    pub const fn kind(self) -> Option<PluginKind> {
        match self {
            Method::Info => None,
            Method::BeginTrial | Method::Plan => Some(PluginKind::Planner),
            Method::Begin | Method::Step | Method::End => Some(PluginKind::Skill),
        }
    }

    /// Whether a plugin of `kind` has this method.
    pub fn belongs_to(self, kind: PluginKind) -> bool {
        self.kind().is_none_or(|k| k == kind)
    }

    /// Whether the method starts a trial (planner) or an attempt (skill): the call whose request
    /// a fresh instance is given again after a restart.
    pub const fn starts_session(self) -> bool {
        matches!(self, Method::BeginTrial | Method::Begin)
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.wire_name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_and_names_round_trip() {
        for method in Method::ALL {
            assert_eq!(Method::from_code(method.code()), Some(method));
            assert_eq!(Method::from_wire_name(method.wire_name()), Some(method));
        }
        assert_eq!(Method::from_code(0), None);
        assert_eq!(Method::from_code(7), None);
        assert_eq!(Method::from_wire_name("info"), None);
        for kind in PluginKind::ALL {
            assert_eq!(PluginKind::from_code(kind.code()), Some(kind));
        }
        assert_eq!(PluginKind::from_code(3), None);
    }

    #[test]
    fn methods_belong_to_their_kind() {
        assert!(Method::Info.belongs_to(PluginKind::Planner));
        assert!(Method::Info.belongs_to(PluginKind::Skill));
        assert!(Method::Plan.belongs_to(PluginKind::Planner));
        assert!(!Method::Plan.belongs_to(PluginKind::Skill));
        assert!(!Method::Step.belongs_to(PluginKind::Planner));
    }
}
