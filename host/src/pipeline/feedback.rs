//! The feedback sentences of EMMOE's error-detection pipeline, verbatim.

use homie_metrics::ErrorCode;

/// The feedback sentence for an error. `action` is the lower-cased action as written, `target`
/// the name concerned as written by the planner (for L3 on a pick: the closed container's name).
pub fn sentence(code: ErrorCode, action: &str, target: &str) -> String {
    match code {
        ErrorCode::F1 => format!(
            "{action} is not in the action list! You should only choose actions in the list."
        ),
        ErrorCode::F2 => format!("{target} does not exist! Please choose another object"),
        ErrorCode::L1 => format!("Unable to {action}, the hand is full"),
        ErrorCode::L2 => format!("Unable to {action}, the hand is empty"),
        ErrorCode::L3 => {
            format!("Unable to {action}, the {target} is closed, you should open it first")
        }
        ErrorCode::L4 => format!("Can not {action} {target}! Please choose another object"),
        ErrorCode::D1 => format!("Unable to {action}, the target is far away"),
        ErrorCode::D2 => format!("Unable to {action}, the target is too close"),
        ErrorCode::E => format!("Unable to {action}, time out"),
        ErrorCode::E1 => format!("Unable to {action}, the subtask is too difficult to perform"),
        ErrorCode::E2 => format!("Unable to {action}, and the object is missing"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_sentence_is_verbatim() {
        let cases = [
            (
                ErrorCode::F1,
                "jump",
                "",
                "jump is not in the action list! You should only choose actions in the list.",
            ),
            (
                ErrorCode::F2,
                "pick",
                "unicorn",
                "unicorn does not exist! Please choose another object",
            ),
            (
                ErrorCode::L1,
                "pick",
                "apple",
                "Unable to pick, the hand is full",
            ),
            (
                ErrorCode::L2,
                "put",
                "apple",
                "Unable to put, the hand is empty",
            ),
            (
                ErrorCode::L3,
                "put",
                "fridge",
                "Unable to put, the fridge is closed, you should open it first",
            ),
            (
                ErrorCode::L4,
                "open",
                "sofa",
                "Can not open sofa! Please choose another object",
            ),
            (
                ErrorCode::D1,
                "pick",
                "apple",
                "Unable to pick, the target is far away",
            ),
            (
                ErrorCode::D2,
                "open",
                "fridge",
                "Unable to open, the target is too close",
            ),
            (ErrorCode::E, "put", "apple", "Unable to put, time out"),
            (
                ErrorCode::E1,
                "go to",
                "sofa",
                "Unable to go to, the subtask is too difficult to perform",
            ),
            (
                ErrorCode::E2,
                "put",
                "apple",
                "Unable to put, and the object is missing",
            ),
        ];
        for (code, action, target, expected) in cases {
            assert_eq!(sentence(code, action, target), expected);
        }
    }
}
