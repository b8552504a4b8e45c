//! Kinematics of serial robot arms: DH tables and general (URDF) chains.
//!
//! The core of the `arm5dof` Python package, usable from Rust on its own: a
//! [`Chain`] of revolute and prismatic joints — DH rows in the standard or modified
//! convention, or general joints (a constant transform, then a motion about or
//! along a unit axis) read from URDF by [`urdf::chain_from_urdf`] — mounted with a
//! base and a tool transform; forward kinematics of one configuration or of a batch
//! in parallel, every frame of the chain and the geometric Jacobian.
//!
//! ```
//! use arm5dof::Chain;
//! let arm = Chain::paper_arm();
//! let t = arm.fk(&[0.0; 5]).unwrap();
//! assert!((t.translation[2] - 18.0).abs() < 1e-12);
//! ```
//!
//! Python types live only in `py/`, behind the `python` feature, so `cargo test`
//! needs no interpreter.

pub mod alloc;
pub mod collide;
pub mod error;
pub mod fault;
pub mod ik;
pub mod kin;
pub mod math;
pub mod model;
pub mod par;
mod simd;
pub mod traj;
pub mod watch;
pub mod workspace;

pub use error::{Error, Result};
pub use math::Pose;
pub use model::urdf;
pub use model::{Chain, Convention, Coupling, DhRow, Joint, JointKind};

#[cfg(feature = "python")]
mod py;
