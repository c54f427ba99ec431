//! The error-detection pipeline of EMMOE: pre-execution checks ([`checks`]), execution with
//! retries ([`execute`]), the host's physical verdict ([`verify`]), and the feedback sentences
//! ([`feedback`]).

pub mod checks;
pub mod execute;
pub mod feedback;
pub mod verify;
