//! Measuring a plugin: a recording wrapper around a skill, latency percentiles, resident memory.

use homie_plugin_api::{
    PluginError, Skill, SkillCommand, SkillInfo, SkillObservation, SkillRequest,
};
use std::time::{Duration, Instant};

use super::{Budgets, Check, Latency};

/// Wraps a skill, recording every command it returns and how long each `step` took.
pub(super) struct Recording<'a> {
    pub inner: &'a mut dyn Skill,
    pub commands: Vec<String>,
    pub durations: Vec<Duration>,
}

impl<'a> Recording<'a> {
    pub(super) fn new(inner: &'a mut dyn Skill) -> Self {
        Recording {
            inner,
            commands: Vec::new(),
            durations: Vec::new(),
        }
    }
}

impl Skill for Recording<'_> {
    fn info(&self) -> SkillInfo {
        self.inner.info()
    }

    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
        self.inner.begin(request)
    }

    fn step(&mut self, observation: &SkillObservation) -> Result<SkillCommand, PluginError> {
        let started = Instant::now();
        let result = self.inner.step(observation);
        self.durations.push(started.elapsed());
        self.commands.push(match &result {
            Ok(command) => serde_json::to_string(command).unwrap_or_default(),
            Err(error) => format!("error: {error}"),
        });
        result
    }

    fn end(&mut self) {
        self.inner.end();
    }
}

/// Median and 99th percentile of call durations.
pub(super) fn latency(durations: &[Duration]) -> Option<Latency> {
    if durations.is_empty() {
        return None;
    }
    let mut micros: Vec<f64> = durations.iter().map(|d| d.as_secs_f64() * 1e6).collect();
    micros.sort_by(f64::total_cmp);
    let at = |q: f64| micros[((micros.len() - 1) as f64 * q).round() as usize];
    Some(Latency {
        samples: micros.len(),
        p50_us: at(0.5),
        p99_us: at(0.99),
    })
}

/// Runs `episode` for a warm-up tenth of `budgets.episodes`, then `budgets.episodes` times,
/// timing each measured one. Returns the episodes check, the memory growth and the durations.
/// `episode` reports whether it ran without a fault.
pub(super) fn episodes(
    budgets: &Budgets,
    mut episode: impl FnMut() -> bool,
) -> (Check, Option<i64>, Vec<Duration>) {
    let mut faults = 0;
    for _ in 0..(budgets.episodes / 10).max(1) {
        faults += usize::from(!episode());
    }
    let before = resident_kib();
    let mut durations = Vec::new();
    for _ in 0..budgets.episodes {
        let started = Instant::now();
        faults += usize::from(!episode());
        durations.push(started.elapsed());
    }
    let memory = before.zip(resident_kib()).map(|(b, a)| a - b);
    let check = Check::new(
        format!("{} episodes", budgets.episodes),
        faults == 0 && memory.is_none_or(|m| m <= budgets.memory_growth_kib as i64),
        format!(
            "{faults} faults, memory growth {}",
            memory.map_or("unknown".to_string(), |m| format!(
                "{m} KiB (budget {} KiB)",
                budgets.memory_growth_kib
            ))
        ),
    );
    (check, memory, durations)
}

/// The latency figures of `durations` and the check of their 99th percentile against the budget.
pub(super) fn latency_check(
    name: &str,
    durations: &[Duration],
    budgets: &Budgets,
) -> (Option<Latency>, Option<Check>) {
    let figures = latency(durations);
    let check = figures.map(|l| {
        Check::new(
            name,
            l.p99_us <= budgets.p99_ms * 1000.0,
            format!("p99 {:.1} µs (budget {:.1} ms)", l.p99_us, budgets.p99_ms),
        )
    });
    (figures, check)
}

/// Resident memory of this process, KiB (Linux; None elsewhere).
pub(super) fn resident_kib() -> Option<i64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: i64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_known_samples() {
        let durations: Vec<Duration> = (1..=100).map(Duration::from_micros).collect();
        let l = latency(&durations).expect("samples");
        assert_eq!(l.samples, 100);
        assert!((l.p50_us - 51.0).abs() < 1.01, "{l:?}");
        assert!((l.p99_us - 99.0).abs() < 1.01, "{l:?}");
        assert!(latency(&[]).is_none());
    }
}
