//! Collision checking: the arm's links against each other and against a static
//! scene of obstacles, per configuration and in batches.
//!
//! The layers inside point one way: `solid` (a shape in its own frame, its
//! bounding sphere and the closed-form sphere/capsule/half-space distances) ←
//! `mesh` (STL, OBJ and Collada files read into a convex hull or a triangle mesh)
//! ← `body` (the arm's link shapes and the scene's obstacles as solids) ←
//! `checker` (the pairs to check, the per-configuration yes/no and signed
//! distance, batches on the pool of [`crate::par`]).
//!
//! Convex–convex tests, distances and penetration depths (GJK/EPA), triangle
//! meshes and their bounding-volume trees and convex hulls are parry's
//! (`parry3d-f64`); only the pairs of spheres, capsules and half-spaces, the hot
//! path of capsule models, are computed here in closed form.
//!
//! Lengths are the arm's length unit throughout; mesh files are read in their own
//! units times the shape's `scale`.

pub mod body;
pub mod checker;
pub mod mesh;
pub mod solid;

pub use body::{LinkGeometry, Obstacle, Scene};
pub use checker::{Checker, Nearest, Part, Scratch};
pub use solid::{MeshMode, Solid};

#[cfg(test)]
pub(crate) mod tests;
