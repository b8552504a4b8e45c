//! Small mathematics below everything else: rigid poses, 3-vectors, random numbers.

mod pose;

pub use pose::*;
