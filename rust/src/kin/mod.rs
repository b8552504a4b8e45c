//! Forward kinematics: joint steps, one configuration, batches, frames, Jacobians.

pub(crate) mod batch;
mod fk;

pub use fk::*;
