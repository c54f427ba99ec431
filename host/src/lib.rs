//! # homie host
//!
//! Runs high-level planners and low-level skills in the EMMOE loop against rapier3d scenes and
//! scores the result. See `ARCHITECTURE.md` in the repository for the flow of one trial.

pub mod conformance;
pub mod experiment;
pub mod export;
pub mod goals;
pub mod ground;
pub mod journal;
pub mod observe;
pub mod pipeline;
pub mod plugins;
pub mod render;
pub mod report;
pub mod safe_name;
pub mod scene;
pub mod skillbench;
pub mod source;
pub mod task;
pub mod trial;
pub mod validate;
pub mod world;
