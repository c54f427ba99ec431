//! Running one episode: the world reset to the episode's start and checked, the skill's single
//! attempt stepped through the same execution and verdict as in a trial, and what the attempt
//! did measured tick by tick.

use super::episode::Episode;
use crate::ground::resolve;
use crate::journal::Execution;
use crate::journal::round4;
use crate::pipeline::checks::Grounded;
use crate::pipeline::execute::{ExecutionSetup, execute_watched};
use crate::scene::Scene;
use crate::trial::TrialSettings;
use crate::world::{CommandReport, EntityId, World, WorldSettings, grid};
use homie_plugin_api::{Action, CONTROL_HZ, RobotSpec, Skill, Subtask};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The journal of one episode: the episode, the setting it ran in, and what happened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeJournal {
    /// The episode.
    pub episode: Episode,
    /// The skill that ran.
    pub skill: String,
    /// The execution setting.
    pub world: WorldSettings,
    /// The seed of the world's noise and the skill's request.
    pub seed: u64,
    /// What happened.
    pub outcome: Outcome,
}

/// How an episode went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Outcome {
    /// The start could not be set up (not counted in any rate).
    Invalid {
        /// Why.
        reason: String,
    },
    /// The skill ran.
    Ran {
        /// The attempt, as a trial records it.
        execution: Execution,
        /// What it measured.
        measures: Measures,
    },
}

/// What one attempt measured.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Measures {
    /// The host's verdict.
    pub success: bool,
    /// Control ticks the skill ran.
    pub ticks: u32,
    /// Seconds to success (`None` on failure).
    pub seconds_to_success: Option<f64>,
    /// Distance the base travelled, m.
    pub path_length: f64,
    /// Navigation: success weighted by path length, `S · l / max(p, l)` with `l` the shortest
    /// path and `p` the path taken.
    pub spl: Option<f64>,
    /// Physics steps in which the base touched an obstacle.
    pub collision_steps: u64,
    /// Contact impulse the base and finger pads exchanged with the world (anything but the
    /// object the pads hold), N·s (absent from journals before this field: 0).
    #[serde(default)]
    pub contact_impulse: f64,
    /// The largest total contact force on the base and pads in any physics step, N.
    #[serde(default)]
    pub peak_contact_force: f64,
    /// Ticks whose base velocity exceeded its limit (clamped by the host).
    pub base_limit_ticks: u32,
    /// Ticks whose arm command exceeded a joint's velocity or position limit (clamped).
    pub arm_limit_ticks: u32,
    /// Ticks with a value that was not finite (replaced by the host).
    pub non_finite_ticks: u32,
    /// Times the target left the hand while the gripper stayed closed (a slip or a drop).
    pub drops: u32,
}

/// Runs `episode` in `scene` with `skill` (named `skill_name`) under `settings`.
pub fn run_episode(
    scene: &Arc<Scene>,
    episode: &Episode,
    settings: &TrialSettings,
    skill: &mut dyn Skill,
    skill_name: &str,
    seed: u64,
) -> EpisodeJournal {
    let outcome = match reset(scene, episode, settings, seed) {
        Ok((mut world, grounded)) => attempt(
            &mut world, &grounded, episode, settings, skill, skill_name, seed,
        ),
        Err(reason) => Outcome::Invalid { reason },
    };
    EpisodeJournal {
        episode: episode.clone(),
        skill: skill_name.to_string(),
        world: settings.world,
        seed,
        outcome,
    }
}

/// The world at the episode's start, checked (the base free, the names resolved, a held object
/// in the hand), and the grounded subtask.
fn reset(
    scene: &Arc<Scene>,
    episode: &Episode,
    settings: &TrialSettings,
    seed: u64,
) -> Result<(World, Grounded), String> {
    let robot = RobotSpec::default();
    let radius = robot.base_radius;
    let world = World::with_initial_state(
        Arc::clone(scene),
        robot,
        episode.start,
        settings.world,
        seed,
        &episode.initial,
    )
    .map_err(|e| e.to_string())?;
    if !grid::base_fits(
        &world.occupancy_grid(),
        [episode.start[0], episode.start[1]],
        radius,
    ) {
        return Err("start: the base does not fit there".to_string());
    }
    let named = |field: &str, name: &str| -> Result<EntityId, String> {
        resolve(&world, name).ok_or_else(|| format!("{field}: no entity named {name:?}"))
    };
    let target = named("target", &episode.target)?;
    let place = episode
        .place
        .as_deref()
        .map(|p| named("place", p))
        .transpose()?;
    let subtask = match (&episode.place, episode.action) {
        (Some(place), Action::Put) => Subtask::put(&episode.target, place),
        _ => Subtask::new(episode.action, &episode.target),
    };
    let grounded = Grounded {
        subtask,
        target: Some(target),
        place,
        model: None,
    };
    Ok((world, grounded))
}

/// The skill's one attempt, watched tick by tick.
fn attempt(
    world: &mut World,
    grounded: &Grounded,
    episode: &Episode,
    settings: &TrialSettings,
    skill: &mut dyn Skill,
    skill_name: &str,
    seed: u64,
) -> Outcome {
    let limits = crate::pipeline::execute::ExecutionLimits {
        attempts: 1,
        put_attempts: 1,
        ..settings.execution
    };
    let setup = ExecutionSetup {
        skill_name,
        limits: &limits,
        criteria: settings.criteria,
        seed,
    };
    let target = grounded.target;
    let mut measures = Measures::default();
    let mut held = world.held();
    let collisions_before = world.robot().collision_steps;
    world.reset_contacts(target.filter(|_| matches!(episode.action, Action::Pick | Action::Put)));
    let mut watch = |world: &World, report: &CommandReport| {
        measures.base_limit_ticks += u32::from(report.base_clamped);
        measures.arm_limit_ticks += u32::from(report.arm_clamped);
        measures.non_finite_ticks += u32::from(report.non_finite);
        let now = world.held();
        if held.is_some() && held == target && now != held && world.robot().gripper_closed {
            measures.drops += 1;
        }
        held = now;
    };
    let execution = execute_watched(world, skill, grounded, &setup, &mut watch);
    let log = execution.attempts.first();
    measures.success = execution.success;
    measures.ticks = log.map_or(0, |l| l.ticks);
    measures.path_length = log.map_or(0.0, |l| round4(l.base_path));
    measures.collision_steps = world.robot().collision_steps - collisions_before;
    let contacts = world.robot().contacts;
    measures.contact_impulse = round4(contacts.impulse);
    measures.peak_contact_force = round4(contacts.peak_force);
    measures.seconds_to_success = execution
        .success
        .then(|| round4(f64::from(measures.ticks) / f64::from(CONTROL_HZ)));
    measures.spl = episode.geodesic.map(|shortest| {
        let taken = measures.path_length;
        match (execution.success, shortest.max(taken)) {
            (false, _) => 0.0,
            (true, longest) if longest <= 0.0 => 1.0,
            (true, longest) => round4(shortest / longest),
        }
    });
    Outcome::Ran {
        execution,
        measures,
    }
}
