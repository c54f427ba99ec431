//! Supervised fine-tuning samples: one per successful subtask, its prompt as the planner saw it
//! (the system prompt and the round instruction, which holds every earlier subtask in its
//! history) and the planner's answer.

use super::records::{
    ChatSample, LlavaSample, Message, Record, Role, ShareGptSample, Speaker, Turn,
};
use super::writer::WriteError;
use super::{ExportError, Style, Trial};
use crate::experiment::run_dir::trial_name;
use homie_plugin_api::ViewDirection;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Why a successful round is left out.
pub(crate) const FAILED_TRIAL_END: &str = "an End that closed a failed trial";

/// Why a successful round is left out of the `llava` style.
pub(crate) const NO_VIEWS: &str = "the run rendered no views for the round ([images] views = true)";

/// The four views of `round` of `trial`, relative to the run directory `run`, in
/// [`ViewDirection::ALL`] order; `None` unless all four are there.
fn views(run: &Path, trial: &Trial, round: u32) -> Option<Vec<String>> {
    let folder = format!("images/{}", trial_name(&trial.task, trial.trial));
    ViewDirection::ALL
        .iter()
        .map(|direction| {
            let path = format!("{folder}/round-{round:02}-{}.png", direction.as_str());
            run.join(&path).is_file().then_some(path)
        })
        .collect()
}

/// The instruction as the human's turn, the answer as gpt's.
fn conversation(prompt: &str, answer: &str) -> Vec<Turn> {
    vec![
        Turn::new(Speaker::Human, prompt),
        Turn::new(Speaker::Gpt, answer),
    ]
}

/// The samples of `trial` (of the run directory `run`) in `style` (OpenAI, ShareGPT or LLaVA),
/// counting what is left out.
pub fn records(
    trial: &Trial,
    style: Style,
    run: &Path,
    skipped: &mut BTreeMap<String, usize>,
) -> Vec<Record> {
    let mut records = Vec::new();
    let mut skip = |reason: &str| *skipped.entry(reason.to_string()).or_insert(0) += 1;
    for turn in trial.turns.iter().flatten().filter(|t| t.success) {
        if turn.end && !trial.success {
            skip(FAILED_TRIAL_END);
            continue;
        }
        records.push(match style {
            Style::Llava => {
                let Some(images) = views(run, trial, turn.round) else {
                    skip(NO_VIEWS);
                    continue;
                };
                Record::Llava(LlavaSample {
                    conversations: conversation(&turn.prompt, &turn.answer),
                    id: format!(
                        "{}-round-{:02}",
                        trial_name(&trial.task, trial.trial),
                        turn.round
                    ),
                    image: images,
                })
            }
            Style::ShareGpt => Record::ShareGpt(ShareGptSample {
                conversations: conversation(&turn.prompt, &turn.answer),
                system: trial.system.clone(),
            }),
            _ => Record::Chat(ChatSample {
                messages: vec![
                    Message::new(Role::System, &trial.system),
                    Message::new(Role::User, &turn.prompt),
                    Message::new(Role::Assistant, &turn.answer),
                ],
            }),
        });
    }
    records
}

/// Adds (or replaces) the entry of the ShareGPT file `out` in `dataset_info.json` beside it,
/// named after the file's stem, as LLaMA-Factory reads it; returns that file.
pub fn write_dataset_info(out: &Path) -> Result<PathBuf, ExportError> {
    let path = out.with_file_name("dataset_info.json");
    let failed = |message: String| {
        ExportError::Write(WriteError {
            path: path.clone(),
            message,
        })
    };
    let mut info: serde_json::Map<String, Value> = match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str(&text)
            .map_err(|e| failed(format!("not a dataset_info.json object: {e}")))?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => serde_json::Map::new(),
        Err(e) => return Err(failed(e.to_string())),
    };
    let file_name = out.file_name().unwrap_or_default().to_string_lossy();
    let stem = out.file_stem().unwrap_or_default().to_string_lossy();
    info.insert(
        stem.into_owned(),
        json!({
            "file_name": file_name,
            "formatting": "sharegpt",
            "columns": {"messages": "conversations", "system": "system"},
            "tags": {
                "role_tag": "from",
                "content_tag": "value",
                "user_tag": "human",
                "assistant_tag": "gpt",
            },
        }),
    );
    let text = serde_json::to_string_pretty(&info).map_err(|e| failed(e.to_string()))?;
    std::fs::write(&path, text + "\n").map_err(|e| failed(e.to_string()))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::records::as_values;
    use crate::export::turns::tests::{trial, turn};

    #[test]
    fn successful_subtasks_become_samples_in_both_styles() {
        let t = trial(
            true,
            vec![
                turn(1, "[Open, fridge]", false),
                turn(2, "[Go to, fridge]", true),
                None,
                turn(4, "[End]", true),
            ],
        );
        let mut skipped = BTreeMap::new();
        let openai = as_values(&records(
            &t,
            Style::OpenAi,
            Path::new("/nonexistent"),
            &mut skipped,
        ));
        assert_eq!(openai.len(), 2);
        assert_eq!(
            openai[0],
            json!({"messages": [
                {"role": "system", "content": "system"},
                {"role": "user", "content": "instruction 2"},
                {"role": "assistant", "content": "[Go to, fridge]"},
            ]})
        );
        let sharegpt = as_values(&records(
            &t,
            Style::ShareGpt,
            Path::new("/nonexistent"),
            &mut skipped,
        ));
        assert_eq!(sharegpt[1]["conversations"][1]["value"], "[End]");
        assert_eq!(sharegpt[1]["system"], "system");
        assert!(skipped.is_empty());
    }

    #[test]
    fn the_end_of_a_failed_trial_is_left_out_and_counted() {
        let t = trial(
            false,
            vec![turn(1, "[Go to, fridge]", true), turn(2, "[End]", true)],
        );
        let mut skipped = BTreeMap::new();
        assert_eq!(
            records(&t, Style::OpenAi, Path::new("/nonexistent"), &mut skipped).len(),
            1
        );
        assert_eq!(skipped[FAILED_TRIAL_END], 1);
    }

    #[test]
    fn llava_samples_carry_the_four_views_and_rounds_without_them_are_counted() {
        let dir = tempfile::tempdir().expect("tempdir");
        let folder = dir.path().join("images/t1-1");
        std::fs::create_dir_all(&folder).expect("mkdir");
        for direction in ["front", "left", "back", "right"] {
            std::fs::write(folder.join(format!("round-02-{direction}.png")), b"png").expect("png");
        }
        let t = trial(
            true,
            vec![turn(2, "[Go to, fridge]", true), turn(3, "[End]", true)],
        );
        let mut skipped = BTreeMap::new();
        let samples = as_values(&records(&t, Style::Llava, dir.path(), &mut skipped));
        assert_eq!(
            samples,
            [json!({
                "id": "t1-1-round-02",
                "image": [
                    "images/t1-1/round-02-front.png",
                    "images/t1-1/round-02-left.png",
                    "images/t1-1/round-02-back.png",
                    "images/t1-1/round-02-right.png",
                ],
                "conversations": [
                    {"from": "human", "value": "instruction 2"},
                    {"from": "gpt", "value": "[Go to, fridge]"},
                ],
            })]
        );
        assert_eq!(skipped[NO_VIEWS], 1);
    }

    #[test]
    fn the_dataset_info_entry_is_added_beside_other_entries() {
        let dir = tempfile::tempdir().expect("tempdir");
        std::fs::write(
            dir.path().join("dataset_info.json"),
            r#"{"other": {"file_name": "o"}}"#,
        )
        .expect("write");
        let path = write_dataset_info(&dir.path().join("homie.jsonl")).expect("written");
        let info: Value =
            serde_json::from_str(&std::fs::read_to_string(path).expect("read")).expect("json");
        assert_eq!(info["other"]["file_name"], "o");
        assert_eq!(info["homie"]["file_name"], "homie.jsonl");
        assert_eq!(info["homie"]["formatting"], "sharegpt");
    }
}
