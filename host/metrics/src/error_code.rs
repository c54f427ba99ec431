//! EMMOE's error codes (`docs/emmoe.md` §2), their detection order and the paper's buckets.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// An error the host detected in one round. Serialized as its code string (`"F1"`, `"L3"`, …).
///
/// The derived order (used for map keys) is the declaration order F1, F2, L1–L4, D1, D2, E, E1,
/// E2; the order in which the host checks them is [`ErrorCode::pipeline_order`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum ErrorCode {
    /// The action (or the model) is not in the offered list.
    F1,
    /// The target (or a put's object or place) does not exist in the scene.
    F2,
    /// Pick, open or close while the hand is full.
    L1,
    /// Put with an empty hand.
    L2,
    /// Put into or pick from a closed container.
    L3,
    /// Open or close something that cannot be opened.
    L4,
    /// The target is farther than 2.0 m from the base.
    D1,
    /// The target is closer than 0.1 m to the base.
    D2,
    /// The skill failed or ran out of time (one attempt).
    E,
    /// The third failed attempt: the subtask is too difficult.
    E1,
    /// A failed put left the object neither held nor placed.
    E2,
}

/// Text that is not one of the error codes.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{0}` is not an error code (expected F1, F2, L1-L4, D1, D2, E, E1 or E2)")]
pub struct UnknownErrorCode(pub String);

impl ErrorCode {
    /// Every code in declaration order (F, L, D, E).
    pub const ALL: [ErrorCode; 11] = [
        ErrorCode::F1,
        ErrorCode::F2,
        ErrorCode::L1,
        ErrorCode::L2,
        ErrorCode::L3,
        ErrorCode::L4,
        ErrorCode::D1,
        ErrorCode::D2,
        ErrorCode::E,
        ErrorCode::E1,
        ErrorCode::E2,
    ];

    /// Every code in the order the host checks them (`docs/emmoe.md` §2, "order" column).
    pub const PIPELINE: [ErrorCode; 11] = [
        ErrorCode::F1,
        ErrorCode::L1,
        ErrorCode::L2,
        ErrorCode::L3,
        ErrorCode::L4,
        ErrorCode::F2,
        ErrorCode::D1,
        ErrorCode::D2,
        ErrorCode::E,
        ErrorCode::E1,
        ErrorCode::E2,
    ];

    /// The ten buckets of the paper's error statistics (every code except [`ErrorCode::E`]).
    pub const BUCKETS: [ErrorCode; 10] = [
        ErrorCode::F1,
        ErrorCode::F2,
        ErrorCode::L1,
        ErrorCode::L2,
        ErrorCode::L3,
        ErrorCode::L4,
        ErrorCode::D1,
        ErrorCode::D2,
        ErrorCode::E1,
        ErrorCode::E2,
    ];

    /// The code as written in reports (`"F1"`, `"E"`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorCode::F1 => "F1",
            ErrorCode::F2 => "F2",
            ErrorCode::L1 => "L1",
            ErrorCode::L2 => "L2",
            ErrorCode::L3 => "L3",
            ErrorCode::L4 => "L4",
            ErrorCode::D1 => "D1",
            ErrorCode::D2 => "D2",
            ErrorCode::E => "E",
            ErrorCode::E1 => "E1",
            ErrorCode::E2 => "E2",
        }
    }

    /// The bucket the paper reports this code in: plain time-outs ([`ErrorCode::E`]) count as
    /// [`ErrorCode::E2`]; every other code is its own bucket.
    pub fn paper_bucket(self) -> ErrorCode {
        match self {
            ErrorCode::E => ErrorCode::E2,
            other => other,
        }
    }

    /// Position in the host's detection pipeline, from 1 (F1) to 11 (E2); earlier checks win.
    pub fn pipeline_order(self) -> u8 {
        match self {
            ErrorCode::F1 => 1,
            ErrorCode::L1 => 2,
            ErrorCode::L2 => 3,
            ErrorCode::L3 => 4,
            ErrorCode::L4 => 5,
            ErrorCode::F2 => 6,
            ErrorCode::D1 => 7,
            ErrorCode::D2 => 8,
            ErrorCode::E => 9,
            ErrorCode::E1 => 10,
            ErrorCode::E2 => 11,
        }
    }

    /// Whether the error is found before any skill runs (F, L and D codes); such errors are not
    /// retried and do not end the trial.
    pub fn is_pre_execution(self) -> bool {
        self.pipeline_order() <= ErrorCode::D2.pipeline_order()
    }

    /// Parses a code exactly as [`ErrorCode::as_str`] writes it, ignoring surrounding whitespace
    /// and letter case.
    pub fn parse(text: &str) -> Option<ErrorCode> {
        let text = text.trim();
        ErrorCode::ALL
            .into_iter()
            .find(|code| code.as_str().eq_ignore_ascii_case(text))
    }
}

impl fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for ErrorCode {
    type Err = UnknownErrorCode;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        ErrorCode::parse(text).ok_or_else(|| UnknownErrorCode(text.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serializes_as_the_code_string() {
        let json = serde_json::to_string(&ErrorCode::L3).expect("serialize");
        assert_eq!(json, "\"L3\"");
        let back: ErrorCode = serde_json::from_str("\"E\"").expect("deserialize");
        assert_eq!(back, ErrorCode::E);
        for code in ErrorCode::ALL {
            let json = serde_json::to_string(&code).expect("serialize");
            assert_eq!(json, format!("\"{}\"", code.as_str()));
        }
    }

    #[test]
    fn paper_bucket_folds_time_outs_into_e2() {
        assert_eq!(ErrorCode::E.paper_bucket(), ErrorCode::E2);
        for code in ErrorCode::BUCKETS {
            assert_eq!(code.paper_bucket(), code);
        }
    }

    #[test]
    fn pipeline_order_matches_the_reference_table() {
        let orders: Vec<u8> = ErrorCode::PIPELINE
            .iter()
            .map(|c| c.pipeline_order())
            .collect();
        assert_eq!(orders, (1..=11).collect::<Vec<u8>>());
        assert_eq!(ErrorCode::F2.pipeline_order(), 6);
        assert_eq!(ErrorCode::L1.pipeline_order(), 2);
    }

    #[test]
    fn pre_execution_codes_are_f_l_and_d() {
        let pre: Vec<&str> = ErrorCode::ALL
            .into_iter()
            .filter(|c| c.is_pre_execution())
            .map(ErrorCode::as_str)
            .collect();
        assert_eq!(pre, ["F1", "F2", "L1", "L2", "L3", "L4", "D1", "D2"]);
    }

    #[test]
    fn parses_codes_and_rejects_others() {
        assert_eq!(ErrorCode::parse(" e1 "), Some(ErrorCode::E1));
        assert_eq!("D2".parse::<ErrorCode>(), Ok(ErrorCode::D2));
        assert_eq!(
            "X9".parse::<ErrorCode>(),
            Err(UnknownErrorCode("X9".to_string()))
        );
        for code in ErrorCode::ALL {
            assert_eq!(code.to_string().parse::<ErrorCode>(), Ok(code));
        }
    }
}
