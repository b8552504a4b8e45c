//! Small mathematics below everything else: rigid poses, 3-vectors, SO(3), random
//! and quasi-random numbers.

mod linalg;
mod pose;
mod rng;
mod so3;

pub use linalg::{cross, dot, lin2, norm, sub};
pub(crate) use linalg::{norm_n, rows3, spd_inverse3};
pub use pose::*;
pub use rng::SplitMix64;
pub(crate) use rng::{radical_inverse, PRIMES};
pub(crate) use so3::*;
