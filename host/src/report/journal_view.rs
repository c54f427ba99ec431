//! A readable rendering of one trial's journal: its setup, then round by round the prompt, the
//! answer, the checks, the attempts and the feedback, then the goal conditions; with the
//! trial's pictures, linked relative to the report.

use super::ReportError;
use super::links::relative_href;
use crate::journal::JournalLine;
use homie_metrics::{TrialRecord, TrialScore, table};
use minijinja::value::Serde;
use minijinja::{Environment, Value, context};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The name of the journal template.
pub(crate) const TEMPLATE: &str = "journal.html";

/// One first-person view of a round.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub(crate) struct View {
    /// Its direction (`front`, `left`, …).
    pub(crate) name: String,
    /// Its link.
    pub(crate) href: String,
}

/// The pictures a trial's run rendered, as links relative to the report.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub(crate) struct TrialImages {
    /// The top-down picture.
    pub(crate) top_down: Option<String>,
    /// The views of each round, by round.
    pub(crate) rounds: BTreeMap<u32, Vec<View>>,
}

impl TrialImages {
    /// The pictures in the folder `folder` (absolute, canonical), linked from `report_dir`;
    /// none when the folder is absent.
    pub(crate) fn in_folder(folder: &Path, report_dir: &Path) -> TrialImages {
        let mut images = TrialImages::default();
        let Ok(entries) = std::fs::read_dir(folder) else {
            return images;
        };
        let mut names: Vec<String> = entries
            .filter_map(|entry| entry.ok()?.file_name().into_string().ok())
            .collect();
        names.sort();
        for name in names {
            let href = || relative_href(report_dir, &folder.join(&name));
            if name == "top-down.png" {
                images.top_down = Some(href());
            } else if let Some((round, view)) = round_view(&name) {
                let view = View {
                    name: view.to_string(),
                    href: href(),
                };
                images.rounds.entry(round).or_default().push(view);
            }
        }
        images
    }
}

/// The round and direction of a view's file name, `round-NN-<direction>.png`.
fn round_view(name: &str) -> Option<(u32, &str)> {
    let rest = name.strip_prefix("round-")?.strip_suffix(".png")?;
    let (round, view) = rest.split_once('-')?;
    Some((round.parse().ok()?, view))
}

/// The HTML of the journal `lines` (committed: a start line first, an end line last), whose
/// record is `record`; `label` names its run when the report holds several.
pub(crate) fn render(
    env: &Environment<'_>,
    lines: &[JournalLine],
    record: &TrialRecord,
    label: &str,
    images: &TrialImages,
) -> Result<String, ReportError> {
    let rounds: Vec<_> = crate::journal::rounds(lines).collect();
    let (Some(start), Some(end)) = (lines.first(), lines.last()) else {
        return Err(ReportError::Template("an empty journal".to_string()));
    };
    let score = TrialScore::of(record);
    let template = env.get_template(TEMPLATE).map_err(template_error)?;
    template
        .render(context! {
            start => Value::from(Serde(start)),
            end => Value::from(Serde(end)),
            rounds => Value::from(Serde(&rounds)),
            success => score.success,
            tp => table::one_decimal(score.task_progress),
            label => label,
            images => Value::from(Serde(images)),
        })
        .map_err(template_error)
}

/// A template error as the report's.
pub(crate) fn template_error(error: minijinja::Error) -> ReportError {
    ReportError::Template(format!("{error:#}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn view_names_give_their_round_and_direction() {
        assert_eq!(round_view("round-03-left.png"), Some((3, "left")));
        assert_eq!(round_view("top-down.png"), None);
        assert_eq!(round_view("round-xx-left.png"), None);
    }

    #[test]
    fn a_folder_s_pictures_are_linked_and_grouped_by_round() {
        let dir = tempfile::tempdir().expect("tempdir");
        let folder = dir.path().join("images").join("t1-1");
        std::fs::create_dir_all(&folder).expect("folder");
        for name in [
            "top-down.png",
            "round-01-front.png",
            "round-01-back.png",
            "x.txt",
        ] {
            std::fs::write(folder.join(name), b"png").expect("write");
        }
        let images = TrialImages::in_folder(&folder, dir.path());
        assert_eq!(images.top_down.as_deref(), Some("images/t1-1/top-down.png"));
        let names: Vec<&str> = images.rounds[&1].iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, ["back", "front"]);
        assert_eq!(
            TrialImages::in_folder(&dir.path().join("absent"), dir.path()),
            TrialImages::default()
        );
    }
}
