//! Reading the host's feedback sentences (EMMOE §2) back into what went wrong.

/// What a feedback sentence says went wrong with the last subtask.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Feedback {
    /// F1: the action (or the model) is not offered.
    NotInActionList,
    /// L1: the hand holds something.
    HandFull,
    /// L2: the hand is empty.
    HandEmpty,
    /// L3: the named container is closed and must be opened first.
    Closed(String),
    /// L4: the target does not afford the action.
    CannotAct,
    /// F2: the named target does not exist.
    DoesNotExist(String),
    /// D1: the target is too far from the base.
    FarAway,
    /// D2: the target is too close to the base.
    TooClose,
    /// E: the skill failed or ran out of time.
    TimeOut,
    /// E1: the skill failed on its last attempt.
    TooDifficult,
    /// E2: a failed put left the object neither held nor placed.
    ObjectMissing,
    /// A sentence not in the list.
    Other,
}

impl Feedback {
    /// Parses a feedback sentence (leading and trailing space ignored).
    pub fn parse(sentence: &str) -> Feedback {
        let s = sentence.trim();
        if s.ends_with("is not in the action list! You should only choose actions in the list.") {
            return Feedback::NotInActionList;
        }
        if let Some(name) = s.strip_suffix(" does not exist! Please choose another object") {
            return Feedback::DoesNotExist(name.trim().to_string());
        }
        if s.starts_with("Can not ") && s.ends_with("! Please choose another object") {
            return Feedback::CannotAct;
        }
        if let Some(head) = s.strip_suffix(" is closed, you should open it first")
            && let Some(rest) = head.strip_prefix("Unable to ")
            && let Some(at) = rest.find(", the ")
        {
            return Feedback::Closed(rest[at + ", the ".len()..].trim().to_string());
        }
        if !s.starts_with("Unable to ") {
            return Feedback::Other;
        }
        if s.ends_with(", the hand is full") {
            Feedback::HandFull
        } else if s.ends_with(", the hand is empty") {
            Feedback::HandEmpty
        } else if s.ends_with(", the target is far away") {
            Feedback::FarAway
        } else if s.ends_with(", the target is too close") {
            Feedback::TooClose
        } else if s.ends_with(", time out") {
            Feedback::TimeOut
        } else if s.ends_with(", the subtask is too difficult to perform") {
            Feedback::TooDifficult
        } else if s.ends_with(", and the object is missing") {
            Feedback::ObjectMissing
        } else {
            Feedback::Other
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_sentence_of_the_host_is_recognised() {
        let cases = [
            (
                "jump is not in the action list! You should only choose actions in the list.",
                Feedback::NotInActionList,
            ),
            ("Unable to pick, the hand is full", Feedback::HandFull),
            ("Unable to put, the hand is empty", Feedback::HandEmpty),
            (
                "Unable to put, the fridge is closed, you should open it first",
                Feedback::Closed("fridge".into()),
            ),
            (
                "Unable to pick, the top_drawer is closed, you should open it first",
                Feedback::Closed("top_drawer".into()),
            ),
            (
                "Can not open sofa! Please choose another object",
                Feedback::CannotAct,
            ),
            (
                "unicorn does not exist! Please choose another object",
                Feedback::DoesNotExist("unicorn".into()),
            ),
            ("Unable to pick, the target is far away", Feedback::FarAway),
            (
                "Unable to open, the target is too close",
                Feedback::TooClose,
            ),
            ("Unable to go to, time out", Feedback::TimeOut),
            (
                "Unable to go to, the subtask is too difficult to perform",
                Feedback::TooDifficult,
            ),
            (
                "Unable to put, and the object is missing",
                Feedback::ObjectMissing,
            ),
            ("Something else entirely", Feedback::Other),
            ("Unable to fly, the sky is grey", Feedback::Other),
        ];
        for (sentence, expected) in cases {
            assert_eq!(Feedback::parse(sentence), expected, "{sentence}");
            assert_eq!(Feedback::parse(&format!("  {sentence} \n")), expected);
        }
    }
}
