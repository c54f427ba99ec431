//! # homie host
//!
//! Runs high-level planners and low-level skills in the EMMOE loop against rapier3d scenes and
//! scores the result. See `ARCHITECTURE.md` in the repository for the flow of one trial.

pub mod scene;
pub mod source;
pub mod world;
