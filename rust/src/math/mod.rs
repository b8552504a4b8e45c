//! Small mathematics below everything else: rigid poses, 3-vectors, SO(3), random
//! and quasi-random numbers.

mod linalg;
mod pose;
mod rng;
mod so3;

pub(crate) use linalg::*;
pub use pose::*;
pub(crate) use rng::*;
pub(crate) use so3::*;
