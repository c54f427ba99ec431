//! # homie built-in skills
//!
//! Closed-loop low-level policies for homie, written against [`homie_plugin_api`] only, exactly
//! as a third party would write them: `navigate`, `pick`, `put`, `open` and `close` on the
//! privileged observation; `explore`, a Go to that finds its target with the camera, the
//! lidar and the detector under the perception observation; and `look_pick`, the pick that
//! finds its target with the camera first.
//! They are stepped at the control rate and only return [`homie_plugin_api::SkillCommand`]s
//! (base velocity, arm targets, gripper, status); the host integrates everything through physics.

pub mod approach;
pub mod astar;
pub mod carry;
mod common;
pub mod explore;
pub mod follow;
pub mod geom;
pub mod grid;
pub mod ik;
pub mod motion;
pub mod navigate;
pub mod open_close;
pub mod perceive;
mod phase;
pub mod pick;
pub mod put;
pub mod reposition;
pub mod stance;
pub mod viewpoints;

pub use explore::Explore;
pub use navigate::Navigate;
pub use open_close::OpenClose;
pub use pick::Pick;
pub use put::Put;

use homie_plugin_api::Skill;

/// Names of the built-in skills, in registry order.
pub const SKILL_NAMES: [&str; 7] = [
    "navigate",
    "pick",
    "put",
    "open",
    "close",
    "explore",
    "look_pick",
];

/// One fresh instance of every built-in skill, in [`SKILL_NAMES`] order.
pub fn builtin_skills() -> Vec<Box<dyn Skill>> {
    SKILL_NAMES
        .iter()
        .filter_map(|n| builtin_skill(n))
        .collect()
}

/// A fresh instance of the built-in skill called `name` (`navigate`, `pick`, `put`, `open`,
/// `close`, `explore`, `look_pick`), or `None` for an unknown name.
pub fn builtin_skill(name: &str) -> Option<Box<dyn Skill>> {
    match name {
        "navigate" => Some(Box::new(Navigate::new())),
        "pick" => Some(Box::new(Pick::new())),
        "put" => Some(Box::new(Put::new())),
        "open" => Some(Box::new(OpenClose::open())),
        "close" => Some(Box::new(OpenClose::close())),
        "explore" => Some(Box::new(Explore::new())),
        "look_pick" => Some(Box::new(Pick::by_sight())),
        _ => None,
    }
}

#[cfg(any(test, feature = "testing"))]
#[doc(hidden)]
pub mod testing;

#[cfg(test)]
mod tests {
    use super::*;
    use homie_plugin_api::{API_VERSION, Action, PluginError, RobotSpec, SkillRequest};

    #[test]
    fn registry_lists_every_skill_with_its_action() {
        let skills = builtin_skills();
        let infos: Vec<_> = skills.iter().map(|s| s.info()).collect();
        let names: Vec<&str> = infos.iter().map(|i| i.name.as_str()).collect();
        assert_eq!(names, SKILL_NAMES);
        let actions: Vec<Vec<Action>> = infos.iter().map(|i| i.actions.clone()).collect();
        assert_eq!(
            actions,
            vec![
                vec![Action::GoTo],
                vec![Action::Pick],
                vec![Action::Put],
                vec![Action::Open],
                vec![Action::Close],
                vec![Action::GoTo],
                vec![Action::Pick],
            ]
        );
        for info in &infos {
            assert_eq!(info.api_version, API_VERSION);
            assert_eq!(info.version, env!("CARGO_PKG_VERSION"));
        }
        for name in SKILL_NAMES {
            assert_eq!(
                builtin_skill(name).map(|s| s.info().name),
                Some(name.to_string())
            );
        }
        assert!(builtin_skill("teleport").is_none());
    }

    fn request(action: Action) -> SkillRequest {
        let mut sim = testing::Sim::new(RobotSpec::default(), [4.0, 4.0], 0.05, [1.0, 1.0, 0.0]);
        sim.add_furniture(5, "table", [3.0, 3.0, 0.4], 0.0, [0.3, 0.3, 0.4], true);
        sim.request(action, 5, Some(5), 100).expect("request")
    }

    #[test]
    fn skills_reject_requests_they_do_not_serve() {
        for mut skill in builtin_skills() {
            let own = skill.info().actions[0];
            let other = if own == Action::GoTo {
                Action::Pick
            } else {
                Action::GoTo
            };
            assert!(
                matches!(
                    skill.begin(&request(other)),
                    Err(PluginError::InvalidRequest(_))
                ),
                "{own:?} accepted {other:?}"
            );
            // Stepping without a successful begin is an error, not a panic.
            let sim = testing::Sim::new(RobotSpec::default(), [4.0, 4.0], 0.05, [1.0, 1.0, 0.0]);
            let obs = sim.observe(5, None);
            assert!(skill.step(&obs).is_err());
        }
        // Open and close need a joint; put needs a place.
        let mut open = OpenClose::open();
        assert!(open.begin(&request(Action::Open)).is_err());
        let mut put = Put::new();
        let mut req = request(Action::Put);
        req.place = None;
        assert!(put.begin(&req).is_err());
    }

    #[test]
    fn non_finite_requests_are_rejected() {
        let mut req = request(Action::GoTo);
        req.target.position[1] = f64::NAN;
        assert!(Navigate::new().begin(&req).is_err());
        let mut req = request(Action::GoTo);
        req.robot.base_radius = f64::INFINITY;
        assert!(Navigate::new().begin(&req).is_err());
        let mut req = request(Action::GoTo);
        req.map.cells.truncate(3);
        assert!(Navigate::new().begin(&req).is_err());
    }
}
