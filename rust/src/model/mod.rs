//! The chain model: joints, the chain (DH rows or general joints, base, tool), its
//! compiled evaluation constants, reach and sampling bounds, and the URDF reader.

mod chain;
pub mod urdf;

pub use chain::*;
