//! Mesh files read into solids: STL (binary and ASCII), Wavefront OBJ and
//! Collada (`.dae`), by `mesh-loader` (openrr's reader of the three formats
//! robot descriptions use).
//!
//! The memory a mesh needs is estimated from the file before it is read (the
//! triangle count in a binary STL's header, else the file's size), and refused
//! beyond the caller's budget. Vertices must be finite; triangles with a repeated
//! or collinear corner are dropped (they have no area and touch nothing the
//! other triangles do not); a mesh left without triangles, or whose hull is
//! flat, is refused. Holes need no repair: a hull covers them, and a mesh used
//! as given is checked by its triangles (surfaces) only.

use super::solid::{MeshMode, Solid};
use crate::error::{check_memory, Error, Result};
use parry3d_f64::math::Vector;
use parry3d_f64::shape::SharedShape;
use std::path::Path;

/// Bytes per triangle of a mesh while it is read and built: the loader's
/// vertices and faces, ours in f64, parry's tree and normals.
const BYTES_PER_TRIANGLE: u64 = 400;

/// Vertices and triangles of a mesh, in the shape's frame (scaled).
#[derive(Debug, Clone, Default)]
pub struct MeshData {
    pub vertices: Vec<[f64; 3]>,
    pub faces: Vec<[u32; 3]>,
}

fn bad(at: &str, message: String) -> Error {
    Error::ArmDefinition {
        at: at.to_string(),
        message,
    }
}

/// The triangle count in the header of a binary STL file (`None` for other
/// files): bytes 80–83, little-endian, after an 80-byte header that does not
/// start with `solid` (an ASCII STL).
fn binary_stl_triangles(path: &Path) -> Option<u64> {
    use std::io::Read;
    let stl = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("stl"));
    let mut head = [0u8; 84];
    let read = std::fs::File::open(path).and_then(|mut f| f.read_exact(&mut head));
    (stl && read.is_ok() && !head.starts_with(b"solid"))
        .then(|| u64::from(u32::from_le_bytes([head[80], head[81], head[82], head[83]])))
}

/// The bytes reading the mesh file `path` is expected to need.
///
/// # Errors
/// The file cannot be opened, or it is a binary STL shorter than its header
/// says.
pub fn estimate_bytes(path: &Path, at: &str) -> Result<u64> {
    let size = std::fs::metadata(path)
        .map_err(|e| {
            bad(
                at,
                format!("mesh file {} cannot be read: {e}", path.display()),
            )
        })?
        .len();
    let triangles = match binary_stl_triangles(path) {
        Some(n) if size < 84 + 50 * n => {
            return Err(bad(
                at,
                format!(
                    "mesh file {}: truncated: its header announces {n} triangles \
                     ({} bytes), the file has {size} bytes",
                    path.display(),
                    84 + 50 * n
                ),
            ))
        }
        Some(n) => n,
        // an ASCII triangle takes well over 40 bytes of text
        None => size / 40,
    };
    Ok(size + triangles * BYTES_PER_TRIANGLE)
}

/// Reads the mesh file `path` (its kind from its content and extension),
/// scaled per axis by `scale`; `at` names the element in errors and `budget` is
/// the memory allowed (bytes).
///
/// # Errors
/// A missing or unreadable file, an unknown format, a truncated file, a
/// non-finite vertex, no triangle with an area, or more memory than `budget`.
pub fn read_mesh(path: &Path, scale: [f64; 3], at: &str, budget: u64) -> Result<MeshData> {
    let needed = estimate_bytes(path, at)?;
    check_memory(
        || format!("{at}: reading mesh {}", path.display()),
        needed,
        budget,
        "simplify the mesh, or raise the memory budget",
    )?;
    let scene = mesh_loader::Loader::default()
        .merge_meshes(true)
        .load(path)
        .map_err(|e| {
            bad(
                at,
                format!("mesh file {} cannot be read: {e}", path.display()),
            )
        })?;
    let mut out = MeshData::default();
    for m in &scene.meshes {
        let base = u32::try_from(out.vertices.len()).map_err(|_| {
            bad(
                at,
                format!("mesh file {}: too many vertices", path.display()),
            )
        })?;
        for (k, v) in m.vertices.iter().enumerate() {
            let p = [
                f64::from(v[0]) * scale[0],
                f64::from(v[1]) * scale[1],
                f64::from(v[2]) * scale[2],
            ];
            if p.iter().any(|x| !x.is_finite()) {
                return Err(bad(
                    at,
                    format!(
                        "mesh file {}: vertex {k} is {:?}; expected finite coordinates",
                        path.display(),
                        v
                    ),
                ));
            }
            out.vertices.push(p);
        }
        let nv = m.vertices.len();
        for f in &m.faces {
            if f.iter().any(|&i| i as usize >= nv) {
                return Err(bad(
                    at,
                    format!(
                        "mesh file {}: a triangle names vertex {:?} of {nv}",
                        path.display(),
                        f
                    ),
                ));
            }
            out.faces.push([f[0] + base, f[1] + base, f[2] + base]);
        }
    }
    Ok(out)
}

/// Whether triangle `f` has an area (no repeated or collinear corners).
fn has_area(v: &[[f64; 3]], f: &[u32; 3]) -> bool {
    let [a, b, c] = f.map(|i| v[i as usize]);
    let (u, w) = (
        [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
        [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
    );
    let n = [
        u[1] * w[2] - u[2] * w[1],
        u[2] * w[0] - u[0] * w[2],
        u[0] * w[1] - u[1] * w[0],
    ];
    n.iter().any(|x| *x != 0.0)
}

/// The solid of a mesh's vertices and triangles, as its convex hull or as given.
///
/// # Errors
/// No triangle with an area, or a hull without volume (all points on a plane).
pub fn mesh_solid(mut data: MeshData, mode: MeshMode, what: &str, at: &str) -> Result<Solid> {
    let verts = &data.vertices;
    data.faces.retain(|f| has_area(verts, f));
    if data.faces.is_empty() {
        return Err(bad(
            at,
            format!("mesh {what} has no triangle with an area (an empty or degenerate mesh)"),
        ));
    }
    if flat(&data.vertices) {
        return Err(bad(
            at,
            format!("mesh {what}: it has no volume (all its points lie on a plane)"),
        ));
    }
    let points: Vec<Vector> = data
        .vertices
        .iter()
        .map(|p| Vector::new(p[0], p[1], p[2]))
        .collect();
    let shape = match mode {
        MeshMode::Hull => SharedShape::convex_hull(&points).ok_or_else(|| {
            bad(
                at,
                format!("mesh {what}: its convex hull could not be built"),
            )
        })?,
        MeshMode::AsGiven => SharedShape::trimesh(points, data.faces)
            .map_err(|e| bad(at, format!("mesh {what}: {e}")))?,
    };
    Ok(Solid::Shape(shape))
}

/// Whether the points lie on one plane (or a line, or a point), to 1e-12 of
/// their extent: the two points farthest apart along the first point's
/// farthest, the point farthest from their line, then the farthest from that
/// plane.
fn flat(v: &[[f64; 3]]) -> bool {
    use crate::math::{cross, dot, norm, sub};
    let far = |from: &dyn Fn(&[f64; 3]) -> f64| {
        v.iter()
            .map(|p| (from(p), *p))
            .fold(
                (f64::NEG_INFINITY, [0.0; 3]),
                |a, b| if b.0 > a.0 { b } else { a },
            )
    };
    let Some(&a) = v.first() else { return true };
    let (_, b) = far(&|p| norm(&sub(p, &a)));
    let ab = sub(&b, &a);
    let (extent, c) = far(&|p| norm(&cross(&ab, &sub(p, &a))));
    let n = cross(&ab, &sub(&c, &a));
    let scale = norm(&ab);
    if extent <= 1e-12 * scale * scale || scale == 0.0 {
        return true;
    }
    let (h, _) = far(&|p| dot(&n, &sub(p, &a)).abs() / norm(&n));
    h <= 1e-12 * scale
}
