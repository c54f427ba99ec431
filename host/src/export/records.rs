//! The records each export writes, one JSON line each, as Rust types: what the writers build
//! and what the JSON Schemas in `docs/schemas/` are generated from ([`schemas`]), so the files
//! and their documented shape cannot drift apart. Fields are declared in alphabetical order,
//! the order JSON objects are written in.

use schemars::{JsonSchema, Schema, schema_for};
use serde::{Deserialize, Serialize};

/// The author of a chat message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// The system prompt.
    System,
    /// The round instruction.
    User,
    /// The planner's answer.
    Assistant,
}

/// One chat message (OpenAI's fine-tuning format, TRL's conversational form).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Message {
    /// The text.
    pub content: String,
    /// Who wrote it.
    pub role: Role,
}

impl Message {
    /// A message of `role` saying `content`.
    pub fn new(role: Role, content: &str) -> Message {
        Message {
            content: content.to_string(),
            role,
        }
    }
}

/// An SFT sample in OpenAI's chat format: the system prompt, the round instruction and the
/// answer.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ChatSample {
    /// System, user and assistant messages, in that order.
    #[schemars(length(min = 3, max = 3))]
    pub messages: Vec<Message>,
}

/// The speaker of a ShareGPT turn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Speaker {
    /// The round instruction.
    Human,
    /// The planner's answer.
    Gpt,
}

/// One turn of a ShareGPT or LLaVA conversation.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Turn {
    /// Who speaks.
    pub from: Speaker,
    /// The text.
    pub value: String,
}

impl Turn {
    /// A turn of `from` saying `value`.
    pub fn new(from: Speaker, value: &str) -> Turn {
        Turn {
            from,
            value: value.to_string(),
        }
    }
}

/// An SFT sample in LLaMA-Factory's ShareGPT layout.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ShareGptSample {
    /// The instruction (human) and the answer (gpt).
    #[schemars(length(min = 2, max = 2))]
    pub conversations: Vec<Turn>,
    /// The system prompt.
    pub system: String,
}

/// An SFT sample in EMMOE's own LLaVA style (EMMOE.md §4).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LlavaSample {
    /// The instruction (human) and the answer (gpt).
    #[schemars(length(min = 2, max = 2))]
    pub conversations: Vec<Turn>,
    /// `<task>-<n>-round-<NN>`.
    pub id: String,
    /// The round's four first-person views, relative to the run directory: front, left, back,
    /// right.
    #[schemars(length(min = 4, max = 4))]
    pub image: Vec<String>,
}

/// A DPO pair in TRL's standard form: instruction i, the failed answer i and the successful
/// re-plan i + 1, as text.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TextPair {
    /// The successful re-plan.
    pub chosen: String,
    /// The round instruction of the failed round.
    pub prompt: String,
    /// The failed answer.
    pub rejected: String,
}

/// A DPO pair in TRL's conversational form.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ChatPair {
    /// The successful re-plan, one assistant message.
    #[schemars(length(min = 1, max = 1))]
    pub chosen: Vec<Message>,
    /// The system prompt and the failed round's instruction.
    #[schemars(length(min = 2, max = 2))]
    pub prompt: Vec<Message>,
    /// The failed answer, one assistant message.
    #[schemars(length(min = 1, max = 1))]
    pub rejected: Vec<Message>,
}

/// `conversation.json` of the `emmoe` export: the saved rounds of one trial, each
/// `"USER:\n" + round instruction + "ASSISTANT:\n" + answer + "\n"`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(transparent)]
pub struct Conversation(pub Vec<String>);

/// `keypath.json` of the `emmoe` export: the task's keypaths, each a list of bracket subtasks
/// (`"[Put, apple, table]"`) ending in `"[End]"`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(transparent)]
pub struct KeypathFile(pub Vec<Vec<String>>);

/// One entry of the `emmoe` export's `tasks.json`: a numeric EMMOE id and the homie task.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TaskNumber {
    /// The numeric id (the folder name under `exp/<planner>/` and `data/<split>/`).
    pub id: u32,
    /// The homie task id.
    pub task: String,
}

/// One exported record, of any format and style (written as the record itself).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(untagged)]
pub enum Record {
    /// `sft --style openai`.
    Chat(ChatSample),
    /// `sft --style sharegpt`.
    ShareGpt(ShareGptSample),
    /// `sft --style llava`.
    Llava(LlavaSample),
    /// `dpo --style trl`.
    TextPair(TextPair),
    /// `dpo --style openai`.
    ChatPair(ChatPair),
}

/// Every export's schema, with the file name it is committed under in `docs/schemas/`.
pub fn schemas() -> Vec<(&'static str, Schema)> {
    vec![
        ("sft-openai.schema.json", schema_for!(ChatSample)),
        ("sft-sharegpt.schema.json", schema_for!(ShareGptSample)),
        ("sft-llava.schema.json", schema_for!(LlavaSample)),
        ("dpo-trl.schema.json", schema_for!(TextPair)),
        ("dpo-openai.schema.json", schema_for!(ChatPair)),
        ("emmoe-conversation.schema.json", schema_for!(Conversation)),
        ("emmoe-keypath.schema.json", schema_for!(KeypathFile)),
        ("emmoe-tasks.schema.json", schema_for!(Vec<TaskNumber>)),
    ]
}

/// The schema's text as committed: pretty JSON and a final newline.
pub fn schema_text(schema: &Schema) -> String {
    serde_json::to_string_pretty(schema).unwrap_or_default() + "\n"
}

/// Records as JSON values, for tests.
#[cfg(test)]
pub(crate) fn as_values(records: &[Record]) -> Vec<serde_json::Value> {
    records
        .iter()
        .map(|r| serde_json::to_value(r).expect("a record encodes"))
        .collect()
}
