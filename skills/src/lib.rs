//! # homie built-in skills
//!
//! Closed-loop low-level policies for homie, written against [`homie_plugin_api`] only, exactly
//! as a third party would write them: `navigate`, `pick`, `put`, `open` and `close`.
//! They are stepped at the control rate and only return [`homie_plugin_api::SkillCommand`]s
//! (base velocity, arm targets, gripper, status); the host integrates everything through physics.

pub mod approach;
pub mod astar;
mod common;
pub mod follow;
pub mod geom;
pub mod grid;
pub mod ik;
pub mod motion;
pub mod navigate;
pub mod open_close;
pub mod pick;
pub mod put;
pub mod reposition;

pub use navigate::Navigate;
pub use open_close::OpenClose;
pub use pick::Pick;
pub use put::Put;

use homie_plugin_api::Skill;

/// Names of the built-in skills, in registry order.
pub const SKILL_NAMES: [&str; 5] = ["navigate", "pick", "put", "open", "close"];

/// One fresh instance of every built-in skill, in [`SKILL_NAMES`] order.
pub fn builtin_skills() -> Vec<Box<dyn Skill>> {
    SKILL_NAMES
        .iter()
        .filter_map(|n| builtin_skill(n))
        .collect()
}

/// A fresh instance of the built-in skill called `name` (`navigate`, `pick`, `put`, `open`,
/// `close`), or `None` for an unknown name.
pub fn builtin_skill(name: &str) -> Option<Box<dyn Skill>> {
    match name {
        "navigate" => Some(Box::new(Navigate::new())),
        "pick" => Some(Box::new(Pick::new())),
        "put" => Some(Box::new(Put::new())),
        "open" => Some(Box::new(OpenClose::open())),
        "close" => Some(Box::new(OpenClose::close())),
        _ => None,
    }
}

#[cfg(any(test, feature = "testing"))]
#[doc(hidden)]
pub mod testing;
