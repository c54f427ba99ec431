//! The planner battery.

use super::measure::{episodes, latency_check};
use super::{Budgets, Check, Report, micro_scene};
use crate::observe::observe;
use crate::plugins::guarded;
use crate::world::World;
use homie_plugin_api::text::{parse_response, render_instruction, system_prompt};
use homie_plugin_api::{
    API_VERSION, Action, Goal, GoalKind, HistoryEntry, ModelInfo, Observation, PlanRequest,
    Planner, PlannerInfo, Prompt, RobotSpec, Subtask, TrialStart,
};
use std::sync::Arc;
use std::time::Instant;

const INSTRUCTION: &str = "Put the block on the stand.";

fn models() -> Vec<ModelInfo> {
    homie_skills::builtin_skills()
        .iter()
        .map(|s| {
            let info = s.info();
            ModelInfo {
                name: info.name,
                actions: info.actions,
            }
        })
        .collect()
}

fn start(info: &PlannerInfo) -> TrialStart {
    let keypath = vec![
        Subtask::new(Action::GoTo, "block"),
        Subtask::new(Action::Pick, "block"),
        Subtask::new(Action::GoTo, "stand"),
        Subtask::put("block", "stand"),
        Subtask::end(),
    ];
    TrialStart {
        task_id: "conformance".to_string(),
        instruction: INSTRUCTION.to_string(),
        trial: 0,
        seed: 11,
        models: models(),
        keypaths: if info.privileged {
            vec![keypath]
        } else {
            Vec::new()
        },
        rooms: Vec::new(),
        goals: if info.goal_informed {
            vec![Goal {
                kind: GoalKind::On,
                objects: vec!["block".to_string()],
                place: Some("stand".to_string()),
            }]
        } else {
            Vec::new()
        },
    }
}

fn request(observation: Observation, history: Vec<HistoryEntry>, task: &str) -> PlanRequest {
    let models = models();
    let user = render_instruction(task, &[], &history, None, &observation);
    PlanRequest {
        round: history.len() as u32 + 1,
        reask: 0,
        task: task.to_string(),
        inventory: Vec::new(),
        history,
        feedback: None,
        observation,
        prompt: Prompt {
            system: system_prompt(&models),
            user,
        },
        models,
        images: Vec::new(),
    }
}

/// Runs the battery on a planner.
pub fn check_planner(planner: &mut dyn Planner, budgets: &Budgets) -> Report {
    let info = match guarded(|| planner.info()) {
        Ok(info) => info,
        Err(panic) => {
            return Report::new(
                "?".to_string(),
                "planner",
                vec![Check::new("metadata", false, panic)],
                None,
                None,
            );
        }
    };
    let mut checks = vec![
        Check::new(
            "metadata",
            !info.name.trim().is_empty(),
            format!("name `{}`, privileged {}", info.name, info.privileged),
        ),
        Check::new(
            "api version",
            API_VERSION.accepts(info.api_version),
            format!("plugin {} / host {API_VERSION}", info.api_version),
        ),
    ];
    let scene = match micro_scene() {
        Ok(scene) => Arc::new(scene),
        Err(error) => {
            checks.push(Check::new("micro-scene", false, error.to_string()));
            return Report::new(info.name, "planner", checks, None, None);
        }
    };
    let world = World::new(scene, RobotSpec::default(), [4.0, 2.5, 0.0]);
    let canonical = request(observe(&world), Vec::new(), INSTRUCTION);
    let trial = start(&info);
    let ask = |planner: &mut dyn Planner, request: &PlanRequest| {
        guarded(|| {
            planner.begin_trial(&trial)?;
            planner.plan(request)
        })
    };

    let started = Instant::now();
    let first = ask(planner, &canonical);
    let elapsed = started.elapsed();
    let answer = match &first {
        Ok(Ok(response)) => Some(response.text.clone()),
        _ => None,
    };
    checks.push(Check::new(
        "answers a canonical round",
        answer.is_some(),
        match &first {
            Ok(Ok(_)) => format!("in {:.1} ms", elapsed.as_secs_f64() * 1e3),
            Ok(Err(e)) => e.to_string(),
            Err(panic) => panic.clone(),
        },
    ));
    if let Some(text) = &answer {
        let parsed = parse_response(text);
        checks.push(Check::new(
            "answer in EMMOE format",
            parsed.as_ref().is_ok_and(|p| p.action.is_some()),
            match &parsed {
                Ok(p) => format!("[{}]", p.inner_text()),
                Err(e) => e.to_string(),
            },
        ));
        let again = ask(planner, &canonical);
        let same = matches!(&again, Ok(Ok(r)) if r.text == *text);
        checks.push(Check::new(
            "deterministic",
            same,
            "same trial start and request, same answer",
        ));
    }

    let long_history: Vec<HistoryEntry> = (1..=100)
        .map(|round| HistoryEntry {
            round,
            text: "Go to, block".to_string(),
            subtask: Some(Subtask::new(Action::GoTo, "block")),
            success: round % 2 == 0,
        })
        .collect();
    let empty = Observation {
        room: None,
        views: Vec::new(),
        inventory: Vec::new(),
    };
    let hostile = [
        (
            "empty task and observation",
            request(empty.clone(), Vec::new(), ""),
        ),
        (
            "100-round history",
            request(empty.clone(), long_history, INSTRUCTION),
        ),
        (
            "unusual text",
            request(
                empty,
                Vec::new(),
                "Räume \u{1F37A} auf; \"quotes\" [brackets] \\ back\nslash",
            ),
        ),
    ];
    let crashed: Vec<String> = hostile
        .iter()
        .filter_map(|(what, r)| {
            ask(planner, r)
                .err()
                .map(|panic| format!("{what}: {panic}"))
        })
        .collect();
    checks.push(Check::new(
        "hostile requests",
        crashed.is_empty(),
        if crashed.is_empty() {
            "empty, long and unusual requests handled".to_string()
        } else {
            crashed.join("; ")
        },
    ));

    let (episodes, memory, durations) =
        episodes(budgets, || matches!(ask(planner, &canonical), Ok(Ok(_))));
    checks.push(episodes);
    let (latency, check) = latency_check("plan latency", &durations, budgets);
    checks.extend(check);
    Report::new(info.name, "planner", checks, latency, memory)
}
