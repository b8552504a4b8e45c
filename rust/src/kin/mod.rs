//! Forward kinematics: joint steps, one configuration, batches, frames, Jacobians.
//!
//! The layers inside point one way: `joint` (one joint's step, the model dispatch)
//! ← `batch` (the vector kernels) ← `fk` (the checked entry points on `Chain`);
//! `frame_eval` serves the IK solver.

pub(crate) mod batch;
mod fk;
pub(crate) mod frame_eval;
pub(crate) mod joint;

pub use fk::*;
pub use joint::{axis_column, jacobian_column};
pub(crate) use joint::{by_model, joint_trig, step_any, step_model, DH_STANDARD};
