//! The solids of an arm's links and of a scene of static obstacles.
//!
//! A link's collision shapes (`ArmInfo::collisions`: URDF `<collision>`
//! elements, or shapes given to a DH arm) each become a [`Body`] on the chain
//! frame it moves with; URDF's conventions are kept (cylinders and capsules along
//! their z axis, centred, boxes by their full sides). A scene's obstacles are in
//! the world frame and never move.

use super::mesh::{mesh_solid, read_mesh, MeshData};
use super::solid::{MeshMode, Placed, Solid};
use crate::error::{Error, Result};
use crate::math::Pose;
use crate::model::check_rigid;
use crate::model::urdf::info::ArmInfo;
use crate::model::urdf::shapes::Shape;
use parry3d_f64::math::{Pose as PPose, Vector};
use parry3d_f64::shape::SharedShape;
use std::path::Path;

/// Parry's cylinders stand on y, URDF's on z: the rotation taking one to the
/// other (`Rx(90°)`, exact).
const Y_TO_Z: Pose = Pose {
    x: [1.0, 0.0, 0.0],
    y: [0.0, 0.0, 1.0],
    z: [0.0, -1.0, 0.0],
    translation: [0.0; 3],
};

/// One solid of a link.
#[derive(Debug, Clone)]
pub struct Body {
    /// The URDF link (or the DH arm's link name) it belongs to.
    pub link: String,
    /// The chain frame it moves with (`LinkShape::frame`).
    pub frame: usize,
    /// Its pose in that frame.
    pub origin: Pose,
    pub placed: Placed,
}

/// The solids of an arm's links.
#[derive(Debug, Clone, Default)]
pub struct LinkGeometry {
    pub bodies: Vec<Body>,
    pub mode: Option<MeshMode>,
}

fn bad(at: String, message: String) -> Error {
    Error::ArmDefinition { at, message }
}

/// The solid of a primitive or mesh `shape`, and the pose of the solid's frame
/// in the shape's frame; `at` names the element in errors.
///
/// # Errors
/// A size that is negative or not finite, and the mesh errors of
/// [`read_mesh`]/[`mesh_solid`].
pub fn shape_solid(shape: &Shape, mode: MeshMode, at: &str, budget: u64) -> Result<(Solid, Pose)> {
    let check = |what: &str, v: f64| {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(bad(
                at.to_string(),
                format!("{what}: expected a finite number >= 0, got {v}"),
            ))
        }
    };
    // boxes and cylinders go to GJK/EPA, which need a volume
    let solid_size = |what: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(bad(
                at.to_string(),
                format!(
                    "{what}: expected a finite number > 0 (a {} needs a volume), got {v}",
                    shape.kind()
                ),
            ))
        }
    };
    Ok(match shape {
        Shape::Box { size } => {
            let [x, y, z] = [
                solid_size("size[0]", size[0])?,
                solid_size("size[1]", size[1])?,
                solid_size("size[2]", size[2])?,
            ];
            (
                Solid::Shape(SharedShape::cuboid(x / 2.0, y / 2.0, z / 2.0)),
                Pose::IDENTITY,
            )
        }
        Shape::Cylinder { radius, length } => (
            Solid::Shape(SharedShape::cylinder(
                solid_size("length", *length)? / 2.0,
                solid_size("radius", *radius)?,
            )),
            Y_TO_Z,
        ),
        Shape::Sphere { radius } => (
            Solid::Sphere {
                radius: check("radius", *radius)?,
            },
            Pose::IDENTITY,
        ),
        Shape::Capsule { radius, length } => (
            Solid::Capsule {
                half: check("length", *length)? / 2.0,
                radius: check("radius", *radius)?,
            },
            Pose::IDENTITY,
        ),
        Shape::Mesh { filename, scale } => {
            for (k, s) in scale.iter().enumerate() {
                if !s.is_finite() || *s == 0.0 {
                    return Err(bad(
                        at.to_string(),
                        format!("scale[{k}]: expected a finite non-zero number, got {s}"),
                    ));
                }
            }
            let path = Path::new(filename);
            if !path.is_file() {
                return Err(bad(
                    at.to_string(),
                    format!(
                        "mesh file {filename:?} not found (give package_dirs= for package:// \
                         URIs, or a path relative to the description's folder)"
                    ),
                ));
            }
            let data = read_mesh(path, *scale, at, budget)?;
            (mesh_solid(data, mode, filename, at)?, Pose::IDENTITY)
        }
    })
}

impl LinkGeometry {
    /// The solids of the arm's collision shapes, meshes read as `mode`, within
    /// `budget` bytes per mesh.
    ///
    /// # Errors
    /// A shape that cannot become a solid; the message names the link and shape.
    pub fn new(info: &ArmInfo, frames: usize, mode: MeshMode, budget: u64) -> Result<Self> {
        let mut bodies = Vec::with_capacity(info.collisions.len());
        for (k, s) in info.collisions.iter().enumerate() {
            let at = format!("collisions[{k}] (link {:?}, {})", s.link, s.shape.kind());
            if s.frame >= frames {
                return Err(bad(
                    at,
                    format!(
                        "frame {} is not a frame of the arm (0 to {})",
                        s.frame,
                        frames - 1
                    ),
                ));
            }
            let (solid, fix) = shape_solid(&s.shape, mode, &at, budget)?;
            bodies.push(Body {
                link: s.link.clone(),
                frame: s.frame,
                origin: s.origin.compose(&fix),
                placed: Placed::new(solid),
            });
        }
        Ok(LinkGeometry {
            bodies,
            mode: Some(mode),
        })
    }
}

/// One obstacle of a scene, as given and as a solid.
#[derive(Debug, Clone)]
pub struct Obstacle {
    /// `"box"`, `"sphere"`, `"cylinder"`, `"capsule"`, `"halfspace"`, `"mesh"`
    /// or `"points"`.
    pub kind: &'static str,
    /// The sizes of its kind: box `[x, y, z]` (full sides), sphere `[r]`,
    /// cylinder and capsule `[r, length]`, half-space `[nx, ny, nz, offset]`,
    /// points `[r]`, mesh `[]`.
    pub size: Vec<f64>,
    /// Its pose in the world (the identity for a half-space and points).
    pub pose: Pose,
    /// Mesh vertices (as given) or the points' centres.
    pub points: Vec<[f64; 3]>,
    /// Mesh triangles.
    pub faces: Vec<[u32; 3]>,
    /// The mesh file, when read from one.
    pub source: Option<String>,
    pub(crate) world: Pose,
    pub(crate) placed: Placed,
}

/// Static obstacles in the world frame.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    pub obstacles: Vec<Obstacle>,
}

fn scene_bad(name: &'static str, message: String) -> Error {
    Error::OutOfRange { name, message }
}

fn finite_points(name: &'static str, pts: &[[f64; 3]]) -> Result<()> {
    match pts.iter().position(|p| p.iter().any(|x| !x.is_finite())) {
        Some(k) => Err(scene_bad(
            name,
            format!("point {k} is {:?}; expected finite coordinates", pts[k]),
        )),
        None => Ok(()),
    }
}

impl Scene {
    fn push(&mut self, kind: &'static str, size: Vec<f64>, pose: Pose, solid: Solid, fix: Pose) {
        self.obstacles.push(Obstacle {
            kind,
            size,
            pose,
            points: Vec::new(),
            faces: Vec::new(),
            source: None,
            world: pose.compose(&fix),
            placed: Placed::new(solid),
        });
    }

    /// Adds a primitive (`Shape::Box`, `Cylinder`, `Sphere`, `Capsule`) at `pose`.
    ///
    /// # Errors
    /// A size that is negative or not finite; a pose that is not rigid.
    pub fn add_primitive(&mut self, shape: &Shape, pose: Pose) -> Result<()> {
        check_rigid(&pose, "pose")?;
        let name = match shape {
            Shape::Box { .. } => "add_box",
            Shape::Sphere { .. } => "add_sphere",
            Shape::Cylinder { .. } => "add_cylinder",
            Shape::Capsule { .. } => "add_capsule",
            Shape::Mesh { .. } => "add_mesh",
        };
        let (solid, fix) =
            shape_solid(shape, MeshMode::Hull, name, u64::MAX).map_err(|e| match e {
                Error::ArmDefinition { message, .. } => scene_bad(name, message),
                other => other,
            })?;
        let size = match shape {
            Shape::Box { size } => size.to_vec(),
            Shape::Sphere { radius } => vec![*radius],
            Shape::Cylinder { radius, length } | Shape::Capsule { radius, length } => {
                vec![*radius, *length]
            }
            Shape::Mesh { .. } => vec![],
        };
        self.push(shape.kind(), size, pose, solid, fix);
        Ok(())
    }

    /// Adds the half-space `normal · x <= offset` (the solid below a table top
    /// whose upward normal is `normal`).
    ///
    /// # Errors
    /// A normal that is zero or not finite, an offset that is not finite.
    pub fn add_halfspace(&mut self, normal: [f64; 3], offset: f64) -> Result<()> {
        let len = crate::math::norm(&normal);
        if !(len.is_finite() && len > 0.0) {
            return Err(scene_bad(
                "normal",
                format!("expected a finite non-zero vector, got {normal:?}"),
            ));
        }
        if !offset.is_finite() {
            return Err(scene_bad(
                "offset",
                format!("expected a finite number, got {offset}"),
            ));
        }
        let n = normal.map(|v| v / len);
        let solid = Solid::HalfSpace {
            normal: n,
            offset: offset / len,
        };
        let size = vec![n[0], n[1], n[2], offset / len];
        self.push("halfspace", size, Pose::IDENTITY, solid, Pose::IDENTITY);
        Ok(())
    }

    /// Adds a mesh at `pose`: read from `file` (scaled by `scale`), or given
    /// as `data`; used as its convex hull or as given.
    ///
    /// # Errors
    /// As [`read_mesh`] and [`mesh_solid`]; non-finite vertices given.
    pub fn add_mesh(
        &mut self,
        data: Option<MeshData>,
        file: Option<(&str, [f64; 3])>,
        pose: Pose,
        mode: MeshMode,
        budget: u64,
    ) -> Result<()> {
        check_rigid(&pose, "pose")?;
        let (data, source) = match (data, file) {
            (Some(d), _) => {
                finite_points("vertices", &d.vertices)?;
                if let Some(f) = d
                    .faces
                    .iter()
                    .find(|f| f.iter().any(|&i| i as usize >= d.vertices.len()))
                {
                    return Err(scene_bad(
                        "faces",
                        format!("a triangle names vertex {f:?} of {}", d.vertices.len()),
                    ));
                }
                (d, None)
            }
            (None, Some((f, scale))) => {
                let path = Path::new(f);
                if !path.is_file() {
                    return Err(bad("add_mesh".into(), format!("mesh file {f:?} not found")));
                }
                (
                    read_mesh(path, scale, "add_mesh", budget)?,
                    Some(f.to_string()),
                )
            }
            (None, None) => return Err(scene_bad("mesh", "expected a file or vertices".into())),
        };
        let what = source.clone().unwrap_or_else(|| "given as vertices".into());
        let solid = mesh_solid(data.clone(), mode, &what, "add_mesh")?;
        self.push("mesh", vec![], pose, solid, Pose::IDENTITY);
        let last = self.obstacles.last_mut().expect("just pushed");
        last.points = data.vertices;
        last.faces = data.faces;
        last.source = source;
        Ok(())
    }

    /// Adds balls of `radius` about `points` (a point cloud, e.g. from a depth
    /// camera).
    ///
    /// # Errors
    /// No points, a non-finite point, a radius that is negative or not finite.
    pub fn add_points(&mut self, points: Vec<[f64; 3]>, radius: f64) -> Result<()> {
        if points.is_empty() {
            return Err(scene_bad(
                "points",
                "expected at least one point, got none".into(),
            ));
        }
        finite_points("points", &points)?;
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(scene_bad(
                "radius",
                format!("expected a finite number >= 0, got {radius}"),
            ));
        }
        let ball = SharedShape::ball(radius);
        let parts: Vec<(PPose, SharedShape)> = points
            .iter()
            .map(|p| {
                (
                    PPose::from_translation(Vector::new(p[0], p[1], p[2])),
                    ball.clone(),
                )
            })
            .collect();
        let solid = Solid::Shape(SharedShape::compound(parts));
        self.push(
            "points",
            vec![radius],
            Pose::IDENTITY,
            solid,
            Pose::IDENTITY,
        );
        self.obstacles.last_mut().expect("just pushed").points = points;
        Ok(())
    }
}
