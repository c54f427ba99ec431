//! Starting a run in a directory that may hold an earlier one: resume it (run only the trials
//! not yet committed), or start afresh; refuse when the earlier run's fingerprint differs.

use super::fingerprint::RunFingerprint;
use super::manifest::Manifest;
use super::run_dir::journal_name;
use super::{ExperimentError, RunDirectory, Shard};
use crate::journal::{self, record};
use crate::trial::TrialSpec;
use homie_metrics::TrialRecord;

/// How a run treats the trials an earlier run committed into its directory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StartMode {
    /// Keep them when the fingerprints agree and run only the rest (the default); refuse when
    /// they differ.
    #[default]
    Resume,
    /// Start afresh, refusing while committed trials are there (`homie run --fresh`).
    Fresh,
    /// Start afresh, removing the committed trials (`homie run --fresh --overwrite`).
    Overwrite,
}

/// The committed trials found for the run's specs: `Some(record)` for each committed one.
pub(super) type Committed = Vec<Option<TrialRecord>>;

/// What a run directory must have been set up with for a run to resume it.
pub(super) struct Setup<'a> {
    /// The run's fingerprint.
    pub(super) fingerprint: &'a RunFingerprint,
    /// Its resolved configuration (TOML), to name the fields that differ.
    pub(super) config: &'a str,
    /// The shard it runs, if any.
    pub(super) shard: Option<Shard>,
}

/// Prepares `run` for the trials `specs` of a run set up as `setup`, as `mode` says: removes
/// temporary files, checks the earlier fingerprint and shard, and returns the trials already
/// committed.
pub(super) fn prepare(
    run: &RunDirectory,
    specs: &[TrialSpec],
    setup: &Setup,
    mode: StartMode,
) -> Result<Committed, ExperimentError> {
    let removed = run.remove_temporaries()?;
    if removed > 0 {
        tracing::info!(removed, "removed the temporary files of an interrupted run");
    }
    let journals = run.journal_names()?.len();
    match mode {
        StartMode::Overwrite => {
            run.remove_results()?;
            return Ok(vec![None; specs.len()]);
        }
        StartMode::Fresh if journals > 0 => {
            return Err(refusal(
                run,
                journals,
                "--fresh starts afresh only with --overwrite, which removes them",
            ));
        }
        StartMode::Resume if journals > 0 => check_setup(run, journals, setup)?,
        // Nothing committed: only the pictures of trials whose journal never came are cleared.
        StartMode::Fresh | StartMode::Resume => {}
    }
    specs
        .iter()
        .map(|spec| committed_trial(run, spec))
        .collect()
}

/// Refuses to resume unless the directory's fingerprint and shard equal the run's.
fn check_setup(run: &RunDirectory, journals: usize, setup: &Setup) -> Result<(), ExperimentError> {
    let earlier = run
        .read_text("manifest.json")?
        .and_then(|text| serde_json::from_str::<Manifest>(&text).ok());
    let Some(earlier) = earlier else {
        return Err(refusal(
            run,
            journals,
            "its manifest.json holds no fingerprint to compare with (an older homie, or no \
             manifest); use --fresh --overwrite to replace them",
        ));
    };
    let earlier_config = run.read_text("config.toml")?;
    let mut differences = setup.fingerprint.differences(
        setup.config,
        &earlier.fingerprint,
        earlier_config.as_deref(),
    );
    let earlier_shard = earlier.shard;
    if earlier_shard != setup.shard {
        let name =
            |shard: Option<Shard>| shard.map_or("the whole run".to_string(), |s| s.to_string());
        differences.push(format!(
            "{} (the directory holds {})",
            name(setup.shard),
            name(earlier_shard)
        ));
    }
    if differences.is_empty() {
        return Ok(());
    }
    let reason = format!(
        "they were run with another setup: {}; resume with the same setup, choose another \
         directory with --out, or use --fresh --overwrite to replace them",
        differences.join("; ")
    );
    Err(refusal(run, journals, &reason))
}

/// The record of `spec`'s trial when its journal is committed and readable; an unreadable one
/// (changed by hand: commits are whole) is removed with its pictures, to be run again, as are
/// the pictures of a trial whose journal never came.
fn committed_trial(
    run: &RunDirectory,
    spec: &TrialSpec,
) -> Result<Option<TrialRecord>, ExperimentError> {
    let path = run.journal_path(&spec.task.id, spec.trial);
    let record = read_record(run, spec)?;
    if record.is_none() {
        if path.exists() {
            tracing::warn!(journal = %path.display(), "an unreadable journal is run again");
        }
        run.remove_trial(&spec.task.id, spec.trial)?;
    }
    Ok(record)
}

/// The record derived from the committed journal of `spec`'s trial; `None` when the journal is
/// absent, unreadable, or of another trial.
pub(super) fn read_record(
    run: &RunDirectory,
    spec: &TrialSpec,
) -> Result<Option<TrialRecord>, ExperimentError> {
    let name = format!("journals/{}", journal_name(&spec.task.id, spec.trial));
    Ok(run.read_text(&name)?.and_then(|text| {
        journal::from_text(&text)
            .ok()
            .and_then(|lines| record::of_journal(&spec.task, &lines))
            .filter(|record| record.trial == spec.trial)
    }))
}

/// The refusal to start in `run`, which holds `journals` committed trials, for `reason`.
fn refusal(run: &RunDirectory, journals: usize, reason: &str) -> ExperimentError {
    ExperimentError::Refused(format!(
        "{} holds {journals} committed trial{}; {reason}",
        run.root().display(),
        if journals == 1 { "" } else { "s" }
    ))
}
