//! `[world]`: the profile, the observation, the grasp model and the noise, checked field by field and resolved
//! (the profile's values, then every field written) into [`WorldSettings`].

use super::raw::WorldSection;
use crate::source::{Source, SourceError};
use crate::world::{NoiseSettings, Profile, WorldSettings};
use homie_plugin_api::{GraspModel, ObservationMode};
use toml::Spanned;

/// The grasp models by their configuration names.
const GRASPS: [(&str, GraspModel); 2] = [
    ("magic", GraspModel::Magic),
    ("physical", GraspModel::Physical),
];

/// The observation modes by their configuration names.
const OBSERVATIONS: [ObservationMode; 2] =
    [ObservationMode::Privileged, ObservationMode::Perception];

/// Validates `[world]` and fills every field of `section` in with its resolved value.
pub(super) fn resolve(
    source: &Source,
    section: &mut WorldSection,
) -> Result<WorldSettings, SourceError> {
    let profile = match &section.profile {
        None => Profile::default(),
        Some(name) => Profile::named(name.get_ref()).ok_or_else(|| {
            source.error(
                name,
                "world.profile",
                format!("must be one of: {}", Profile::names()),
            )
        })?,
    };
    let mut settings = profile.settings();
    if let Some(name) = &section.observation {
        settings.observation = OBSERVATIONS
            .into_iter()
            .find(|mode| mode.name() == name.get_ref())
            .ok_or_else(|| {
                source.error(
                    name,
                    "world.observation",
                    "must be `privileged` or `perception`",
                )
            })?;
    }
    if let Some(name) = &section.grasp {
        settings.grasp = GRASPS
            .iter()
            .find(|(n, _)| n == name.get_ref())
            .map(|(_, model)| *model)
            .ok_or_else(|| source.error(name, "world.grasp", "must be `magic` or `physical`"))?;
    }
    for ((field, value), written) in settings
        .noise
        .fields_mut()
        .into_iter()
        .zip(section.noise.fields_mut())
    {
        if let Some(spanned) = written {
            if let Some(problem) = NoiseSettings::problem(field, *spanned.get_ref()) {
                return Err(source.error(spanned, &format!("world.noise.{field}"), problem));
            }
            *value = *spanned.get_ref();
        }
    }
    write_back(section, profile, &settings);
    Ok(settings)
}

/// Every field of `section` set to its resolved value (unwritten, so without a position).
pub(super) fn write_back(section: &mut WorldSection, profile: Profile, settings: &WorldSettings) {
    let unwritten = |text: &str| Some(Spanned::new(0..0, text.to_string()));
    section.profile = unwritten(profile.name());
    section.observation = unwritten(settings.observation.name());
    section.grasp = GRASPS
        .iter()
        .find(|(_, model)| *model == settings.grasp)
        .and_then(|(name, _)| unwritten(name));
    for ((_, value), slot) in settings
        .noise
        .fields()
        .into_iter()
        .zip(section.noise.fields_mut())
    {
        *slot = Some(Spanned::new(0..0, value));
    }
}
