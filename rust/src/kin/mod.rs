//! Forward kinematics: joint steps, one configuration, batches, frames, Jacobians.

pub(crate) mod batch;
mod fk;
pub(crate) mod frame_eval;

pub use fk::*;
