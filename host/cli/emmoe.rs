//! `homie emmoe`: the original EMMOE-100 benchmark's files.

use crate::args::EmmoeCommand;
use crate::error::CliError;

/// `homie emmoe …`: import or score the original benchmark's files.
pub(crate) fn emmoe(command: EmmoeCommand) -> Result<String, CliError> {
    use homie_emmoe::{EmmoeError, ScoreMode};
    let failure = |error: EmmoeError| match error {
        EmmoeError::Write { .. } => CliError::Run(error.to_string()),
        _ => CliError::Input(error.to_string()),
    };
    match command {
        EmmoeCommand::Import { data, names, out } => homie_emmoe::import(&data, &names, &out)
            .map(|report| homie_emmoe::render_import(&report))
            .map_err(failure),
        EmmoeCommand::Score {
            exp,
            data,
            names,
            reference_compatible,
            json,
        } => {
            let mode = if reference_compatible {
                ScoreMode::ReferenceCompatible
            } else {
                ScoreMode::Corrected
            };
            let report = homie_emmoe::score(&exp, &data, &names, mode).map_err(failure)?;
            if json {
                serde_json::to_string_pretty(&report)
                    .map(|text| text + "\n")
                    .map_err(|e| CliError::Run(format!("cannot encode the report: {e}")))
            } else {
                Ok(homie_emmoe::render_table(&report))
            }
        }
    }
}
