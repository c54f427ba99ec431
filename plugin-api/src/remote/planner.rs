//! A planner over any channel.

use super::link::Link;
use super::{Channel, ConnectError, Open, decode_info};
use crate::protocol::{Method, PluginKind};
use crate::{PlanRequest, PlanResponse, Planner, PlannerInfo, PluginError, TrialStart};
use serde_json::Value;

/// A planner reached through a [`Channel`]; see [the module](super) for what it does.
#[derive(Debug)]
pub struct RemotePlanner<C> {
    link: Link<C>,
    info: PlannerInfo,
}

impl<C: Channel> RemotePlanner<C> {
    pub(crate) fn new(link: Link<C>, info: Value) -> Result<RemotePlanner<C>, ConnectError> {
        let info = decode_info(info, "PlannerInfo")?;
        Ok(RemotePlanner { link, info })
    }

    /// Starts the plugin behind `channel` and connects it as a planner.
    pub fn connect(mut channel: C) -> Result<RemotePlanner<C>, ConnectError> {
        let hello = channel.start().map_err(ConnectError::Start)?;
        let (link, info) = Link::accept(channel, &hello, Some(PluginKind::Planner))?;
        RemotePlanner::new(link, info)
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

impl<C: Open> RemotePlanner<C> {
    /// Opens the channel `config` describes and connects the planner behind it.
    pub fn load(config: &C::Config) -> Result<RemotePlanner<C>, C::Error> {
        let channel = C::open(config, PluginKind::Planner)?;
        RemotePlanner::connect(channel).map_err(|error| C::refused(config, error))
    }
}

impl<C: Channel> Planner for RemotePlanner<C> {
    fn info(&self) -> PlannerInfo {
        self.info.clone()
    }

    fn begin_trial(&mut self, start: &TrialStart) -> Result<(), PluginError> {
        self.link.call(Method::BeginTrial, start)
    }

    fn plan(&mut self, request: &PlanRequest) -> Result<PlanResponse, PluginError> {
        self.link.call(Method::Plan, request)
    }
}
