//! The error-detection pipeline of EMMOE, one stage a module: asking the planner and parsing its
//! answer ([`ask`]), the pre-execution checks ([`checks`]), execution with retries
//! ([`execute`]) and what the skill senses meanwhile ([`sense`]), how failed skill calls and
//! time-outs are told apart and given up on ([`timeouts`]), the host's physical verdict
//! ([`verify`]), and the feedback sentences ([`feedback`]). What each stage decides is recorded
//! in the journal's types ([`crate::journal`]); the trial ([`crate::trial`]) runs the stages in
//! order.

pub mod ask;
pub mod checks;
pub mod execute;
pub mod feedback;
pub mod sense;
pub mod timeouts;
pub mod verify;

use crate::journal::bounded;
use crate::plugins::guarded;
use homie_plugin_api::PluginError;

/// Runs a plugin call, turning both its error and its panic into the reason recorded (within
/// [`bounded::MAX_REASON_BYTES`]).
pub(crate) fn contained<T>(call: impl FnOnce() -> Result<T, PluginError>) -> Result<T, String> {
    guarded(call)
        .and_then(|result| result.map_err(|error| error.to_string()))
        .map_err(|reason| bounded::noted(reason, bounded::MAX_REASON_BYTES))
}
