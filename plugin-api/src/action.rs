//! Actions and subtasks in EMMOE's bracket notation (`[Put, apple, kitchen_table]`).

use serde::{Deserialize, Serialize};
use std::fmt;

/// One of the six actions a planner may choose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Action {
    /// Navigate the base to a target (an object, a piece of furniture or a room).
    #[serde(rename = "Go to")]
    GoTo,
    /// Grasp an object and lift it.
    Pick,
    /// Place the held object on a receptacle or inside a container.
    Put,
    /// Open an articulated piece of furniture (door or drawer).
    Open,
    /// Close an articulated piece of furniture.
    Close,
    /// Declare the task finished.
    End,
}

impl Action {
    /// Every action, in the order of EMMOE's action list.
    pub const ALL: [Action; 6] = [
        Action::GoTo,
        Action::Pick,
        Action::Put,
        Action::Open,
        Action::Close,
        Action::End,
    ];

    /// The canonical spelling used in prompts and keypaths (`Go to`, `Pick`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            Action::GoTo => "Go to",
            Action::Pick => "Pick",
            Action::Put => "Put",
            Action::Open => "Open",
            Action::Close => "Close",
            Action::End => "End",
        }
    }

    /// The lower-case spelling used inside feedback sentences (`go to`, `pick`, …).
    pub fn lower(self) -> &'static str {
        match self {
            Action::GoTo => "go to",
            Action::Pick => "pick",
            Action::Put => "put",
            Action::Open => "open",
            Action::Close => "close",
            Action::End => "end",
        }
    }

    /// Parses an action name case-insensitively, ignoring spacing, `_` and `-`
    /// (`go to`, `Go To`, `goto`, `go_to` are all [`Action::GoTo`]).
    pub fn parse(text: &str) -> Option<Action> {
        let key: String = text
            .chars()
            .filter(|c| !c.is_whitespace() && *c != '_' && *c != '-')
            .flat_map(char::to_lowercase)
            .collect();
        match key.as_str() {
            "goto" => Some(Action::GoTo),
            "pick" => Some(Action::Pick),
            "put" => Some(Action::Put),
            "open" => Some(Action::Open),
            "close" => Some(Action::Close),
            "end" => Some(Action::End),
            _ => None,
        }
    }

    /// Number of arguments the action takes: 0 for End, 2 for Put (object, place), 1 otherwise.
    pub fn arity(self) -> usize {
        match self {
            Action::End => 0,
            Action::Put => 2,
            _ => 1,
        }
    }
}

impl fmt::Display for Action {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A subtask as written by a planner or in a keypath: an action and its arguments.
///
/// `target` is the object (or furniture, or room) acted on; `place` is only used by
/// [`Action::Put`]. Names are kept exactly as written; grounding them to scene objects is the
/// host's job.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Subtask {
    /// The action.
    pub action: Action,
    /// The object acted on, as written (absent for End).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<String>,
    /// Where a Put places the object, as written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub place: Option<String>,
}

/// Why a bracket string is not a valid subtask.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SubtaskParseError {
    /// The text has no `[`…`]` pair.
    #[error("expected a subtask in brackets like `[Pick, apple]`, found `{0}`")]
    NoBrackets(String),
    /// The first element is not one of the six actions.
    #[error("`{0}` is not an action (expected Go to, Pick, Put, Open, Close or End)")]
    UnknownAction(String),
    /// The number of arguments does not fit the action.
    #[error("`{action}` takes {expected} argument(s), found {found}")]
    Arity {
        /// The action.
        action: Action,
        /// Arguments the action takes.
        expected: usize,
        /// Arguments found.
        found: usize,
    },
}

impl Subtask {
    /// A subtask with one target.
    pub fn new(action: Action, target: impl Into<String>) -> Self {
        Subtask {
            action,
            target: Some(target.into()),
            place: None,
        }
    }

    /// A Put of `object` on or into `place`.
    pub fn put(object: impl Into<String>, place: impl Into<String>) -> Self {
        Subtask {
            action: Action::Put,
            target: Some(object.into()),
            place: Some(place.into()),
        }
    }

    /// The End subtask.
    pub fn end() -> Self {
        Subtask {
            action: Action::End,
            target: None,
            place: None,
        }
    }

    /// Splits the inside of a bracket pair into trimmed, non-empty comma-separated parts.
    /// Surrounding quotes and backticks on each part are removed.
    pub fn split_parts(inner: &str) -> Vec<String> {
        inner
            .split(',')
            .map(|p| {
                p.trim()
                    .trim_matches(|c| c == '"' || c == '\'' || c == '`')
                    .trim()
            })
            .filter(|p| !p.is_empty())
            .map(str::to_string)
            .collect()
    }

    /// Parses EMMOE bracket notation, e.g. `[Go to, fridge]`, `[Put, apple, table]`, `[End]`.
    ///
    /// The action is matched case-insensitively ([`Action::parse`]); text outside the first
    /// bracket pair is ignored.
    pub fn parse_bracket(text: &str) -> Result<Subtask, SubtaskParseError> {
        let open = text
            .find('[')
            .ok_or_else(|| SubtaskParseError::NoBrackets(text.to_string()))?;
        let close = text[open..]
            .find(']')
            .map(|i| open + i)
            .ok_or_else(|| SubtaskParseError::NoBrackets(text.to_string()))?;
        let parts = Subtask::split_parts(&text[open + 1..close]);
        Subtask::from_parts(&parts)
    }

    /// Builds a subtask from already split parts: the action name followed by its arguments.
    pub fn from_parts(parts: &[String]) -> Result<Subtask, SubtaskParseError> {
        let (first, args) = parts
            .split_first()
            .ok_or_else(|| SubtaskParseError::UnknownAction(String::new()))?;
        let action =
            Action::parse(first).ok_or_else(|| SubtaskParseError::UnknownAction(first.clone()))?;
        if args.len() != action.arity() {
            return Err(SubtaskParseError::Arity {
                action,
                expected: action.arity(),
                found: args.len(),
            });
        }
        Ok(Subtask {
            action,
            target: args.first().cloned(),
            place: args.get(1).cloned(),
        })
    }

    /// The text inside the brackets: `Put, apple, table`. Used in the history line.
    pub fn inner_text(&self) -> String {
        let mut text = self.action.as_str().to_string();
        for arg in [&self.target, &self.place].into_iter().flatten() {
            text.push_str(", ");
            text.push_str(arg);
        }
        text
    }
}

impl fmt::Display for Subtask {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}]", self.inner_text())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actions_parse_case_and_spacing_insensitively() {
        for text in ["go to", "Go To", "GOTO", " go_to ", "Go-to"] {
            assert_eq!(Action::parse(text), Some(Action::GoTo), "{text}");
        }
        assert_eq!(Action::parse("pIcK"), Some(Action::Pick));
        assert_eq!(Action::parse("jump"), None);
        for action in Action::ALL {
            assert_eq!(Action::parse(action.as_str()), Some(action));
            assert_eq!(Action::parse(action.lower()), Some(action));
        }
    }

    #[test]
    fn bracket_round_trip() {
        let cases = [
            ("[Go to, fridge]", Subtask::new(Action::GoTo, "fridge")),
            (
                "[Put, apple, kitchen_table]",
                Subtask::put("apple", "kitchen_table"),
            ),
            ("[End]", Subtask::end()),
        ];
        for (text, subtask) in cases {
            assert_eq!(Subtask::parse_bracket(text).as_ref(), Ok(&subtask));
            assert_eq!(subtask.to_string(), text);
        }
    }

    #[test]
    fn bracket_parsing_tolerates_quotes_and_spacing() {
        let parsed = Subtask::parse_bracket("noise [ pick ,  'apple' ] more");
        assert_eq!(parsed, Ok(Subtask::new(Action::Pick, "apple")));
    }

    #[test]
    fn bracket_errors_are_specific() {
        assert!(matches!(
            Subtask::parse_bracket("Pick apple"),
            Err(SubtaskParseError::NoBrackets(_))
        ));
        assert!(matches!(
            Subtask::parse_bracket("[Jump, apple]"),
            Err(SubtaskParseError::UnknownAction(a)) if a == "Jump"
        ));
        assert!(matches!(
            Subtask::parse_bracket("[Put, apple]"),
            Err(SubtaskParseError::Arity {
                expected: 2,
                found: 1,
                ..
            })
        ));
    }

    #[test]
    fn action_serializes_with_its_canonical_name() {
        let json = serde_json::to_string(&Action::GoTo).expect("serialize");
        assert_eq!(json, "\"Go to\"");
    }
}
