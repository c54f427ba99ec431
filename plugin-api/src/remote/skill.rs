//! A skill over any channel.

use super::link::Link;
use super::{Channel, ConnectError, Open, decode_info};
use crate::protocol::{Method, PluginKind};
use crate::{PluginError, Skill, SkillCommand, SkillInfo, SkillObservation, SkillRequest};
use serde_json::Value;

/// A skill reached through a [`Channel`]; see [the module](super) for what it does.
#[derive(Debug)]
pub struct RemoteSkill<C> {
    link: Link<C>,
    info: SkillInfo,
}

impl<C: Channel> RemoteSkill<C> {
    pub(crate) fn new(link: Link<C>, info: Value) -> Result<RemoteSkill<C>, ConnectError> {
        let info = decode_info(info, "SkillInfo")?;
        Ok(RemoteSkill { link, info })
    }

    /// Starts the plugin behind `channel` and connects it as a skill.
    pub fn connect(mut channel: C) -> Result<RemoteSkill<C>, ConnectError> {
        let hello = channel.start().map_err(ConnectError::Start)?;
        let (link, info) = Link::accept(channel, &hello, Some(PluginKind::Skill))?;
        RemoteSkill::new(link, info)
    }

    /// The channel underneath.
    pub fn channel(&self) -> &C {
        self.link.channel()
    }

    /// The channel underneath, to change.
    pub fn channel_mut(&mut self) -> &mut C {
        self.link.channel_mut()
    }
}

impl<C: Open> RemoteSkill<C> {
    /// Opens the channel `config` describes and connects the skill behind it.
    pub fn load(config: &C::Config) -> Result<RemoteSkill<C>, C::Error> {
        let channel = C::open(config, PluginKind::Skill)?;
        RemoteSkill::connect(channel).map_err(|error| C::refused(config, error))
    }
}

impl<C: Channel> Skill for RemoteSkill<C> {
    fn info(&self) -> SkillInfo {
        self.info.clone()
    }

    fn begin(&mut self, request: &SkillRequest) -> Result<(), PluginError> {
        self.link.call(Method::Begin, request)
    }

    fn step(&mut self, observation: &SkillObservation) -> Result<SkillCommand, PluginError> {
        self.link.call(Method::Step, observation)
    }

    fn end(&mut self) {
        self.link.end(Method::End);
    }

    fn deadline(&self) -> Option<std::time::Duration> {
        self.link.channel().deadline()
    }
}
