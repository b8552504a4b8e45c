//! Collision checking (`crate::collide`) for Python: `Scene` (static obstacles),
//! `Obstacle` (one of them, read-only) and `Collider` (an arm's check in a scene).
//!
//! The link solids of an arm are built once per arm and mesh mode and shared by
//! every `Collider` of that arm (meshes are read and their hulls computed once).

use super::arm::{pose_of, pose_to_py, PyArm};
use super::{
    arg_bool, as_f64, between, guarded, py_error, release, rows_for_checked_batch, shape_str,
    to_pyerr,
};
use crate::collide::body::{LinkGeometry, Obstacle, Scene};
use crate::collide::checker::{Checker, Nearest, Part};
use crate::collide::mesh::MeshData;
use crate::collide::solid::{MeshMode, Solid};
use crate::math::Pose;
use crate::model::urdf::info::ArmInfo;
use crate::model::urdf::shapes::Shape;
use crate::watch::{watched, Shared};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyList;
use std::sync::{Arc, Mutex, PoisonError, Weak};

/// Batches at least this large run on the pool, watched for Ctrl-C.
const WATCHED_ROWS: usize = 512;

fn input_error(py: Python<'_>, message: String) -> PyErr {
    py_error(py, "InputError", message)
}

/// `"hull"` or `"as_given"`.
fn mesh_mode(py: Python<'_>, meshes: &str) -> PyResult<MeshMode> {
    match meshes {
        "hull" => Ok(MeshMode::Hull),
        "as_given" => Ok(MeshMode::AsGiven),
        other => Err(input_error(
            py,
            format!("meshes: expected 'hull' or 'as_given', got {other:?}"),
        )),
    }
}

fn memory_budget(py: Python<'_>) -> PyResult<u64> {
    py.import("arm5dof._memory")?
        .getattr("memory_budget")?
        .call0()?
        .extract()
}

/// The link solids built so far, by arm description and mesh mode.
type GeometryCache = Vec<(Weak<ArmInfo>, MeshMode, Arc<LinkGeometry>)>;
static GEOMETRY: Mutex<GeometryCache> = Mutex::new(Vec::new());

/// The link solids of `arm` with meshes as `mode`: built on first use, then
/// shared while the arm lives.
pub(crate) fn geometry(py: Python<'_>, arm: &PyArm, mode: MeshMode) -> PyResult<Arc<LinkGeometry>> {
    let cached = |c: &mut GeometryCache| {
        c.retain(|(w, _, _)| w.strong_count() > 0);
        c.iter()
            .find(|(w, m, _)| *m == mode && w.upgrade().is_some_and(|i| Arc::ptr_eq(&i, &arm.info)))
            .map(|(_, _, g)| Arc::clone(g))
    };
    if let Some(g) = cached(&mut GEOMETRY.lock().unwrap_or_else(PoisonError::into_inner)) {
        return Ok(g);
    }
    let budget = memory_budget(py)?;
    // the link frames of the full joint vector (a mimic joint moves a link of its own)
    let (info, frames) = (Arc::clone(&arm.info), arm.chain.joint_count() + 1);
    let g = release(py, move || LinkGeometry::new(&info, frames, mode, budget))?
        .map_err(|e| to_pyerr(py, e))?;
    let g = Arc::new(g);
    GEOMETRY
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
        .push((Arc::downgrade(&arm.info), mode, Arc::clone(&g)));
    Ok(g)
}

/// The collision check of `arm` in `scene` (none: no obstacles), its links
/// against each other when `self_collision`; meshes as `meshes` ("hull" or
/// "as_given"). Never checked: the arm's `disabled_collision_pairs` and `extra`.
pub(crate) fn build_checker(
    py: Python<'_>,
    arm: &PyArm,
    scene: Option<Arc<Scene>>,
    self_collision: bool,
    meshes: &str,
    extra: &[(String, String)],
) -> PyResult<Arc<Checker>> {
    let g = geometry(py, arm, mesh_mode(py, meshes)?)?;
    let scene = scene.unwrap_or_default();
    let mut off: Vec<(String, String)> = arm
        .info
        .disabled_pairs
        .iter()
        .map(|(a, b, _)| (a.clone(), b.clone()))
        .collect();
    off.extend_from_slice(extra);
    let checker = Checker::new(Arc::clone(&arm.chain), g, scene, self_collision, &off);
    Ok(Arc::new(checker))
}

/// The check that the `scene=` and `self_collision=` arguments of the IK
/// family, the maps, placement and trajectories ask for: `None` (no check,
/// today's answers unchanged) when there is no scene and no self-collision.
/// Meshes as convex hulls.
pub(crate) fn optional_checker(
    py: Python<'_>,
    arm: &PyArm,
    scene: Option<&Bound<'_, PyScene>>,
    self_collision: bool,
) -> PyResult<Option<Arc<Checker>>> {
    if scene.is_none() && !self_collision {
        return Ok(None);
    }
    let scene = scene.map(|s| Arc::clone(&s.borrow().inner));
    build_checker(py, arm, scene, self_collision, "hull", &[]).map(Some)
}

/// [`optional_checker`] of the Python arguments `scene` (an `arm5dof.Scene`
/// or `None`) and `self_collision` (a bool, default false), each refused with
/// an `InputTypeError` naming it when of another type.
pub(crate) fn checker_args(
    py: Python<'_>,
    arm: &PyArm,
    scene: Option<&Bound<'_, PyAny>>,
    self_collision: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<Arc<Checker>>> {
    let scene = match scene.filter(|s| !s.is_none()) {
        None => None,
        Some(s) => Some(s.cast::<PyScene>().cloned().map_err(|_| {
            let got = s.get_type().name().map(|n| n.to_string());
            py_error(
                py,
                "InputTypeError",
                format!(
                    "scene: expected an arm5dof.Scene or None, got {}",
                    got.as_deref().unwrap_or("an object")
                ),
            )
        })?),
    };
    let self_collision = arg_bool(self_collision, "self_collision", false)?;
    optional_checker(py, arm, scene.as_ref(), self_collision)
}

/// One static obstacle of a `Scene`, read-only.
///
/// ``kind`` is ``"box"``, ``"sphere"``, ``"cylinder"``, ``"capsule"``,
/// ``"halfspace"``, ``"mesh"`` or ``"points"``; ``size`` its sizes (box: full
/// sides x, y, z; sphere: radius; cylinder and capsule: radius, length along the
/// pose's z axis; half-space: the unit normal and the offset of ``n . x <=
/// offset``; points: the balls' radius; mesh: empty); ``pose`` its 4x4 pose in
/// the world (the identity for half-spaces and points); ``points`` the mesh's
/// vertices (in the pose's frame) or the points' centres, shape (k, 3);
/// ``faces`` the mesh's triangles, shape (m, 3); ``source`` the mesh file, if
/// any. Lengths in the arm's length unit.
#[pyclass(module = "arm5dof._core", name = "Obstacle", frozen)]
pub struct PyObstacle {
    inner: Obstacle,
}

#[pymethods]
impl PyObstacle {
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind
    }

    #[getter]
    fn size(&self) -> Vec<f64> {
        self.inner.size.clone()
    }

    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        pose_to_py(py, &self.inner.pose)
    }

    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let flat: Vec<f64> = self.inner.points.iter().flatten().copied().collect();
        Ok(PyArray1::from_vec(py, flat)
            .reshape([self.inner.points.len(), 3])?
            .into_any())
    }

    #[getter]
    fn faces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let flat: Vec<i64> = self
            .inner
            .faces
            .iter()
            .flatten()
            .map(|&i| i64::from(i))
            .collect();
        Ok(PyArray1::from_vec(py, flat)
            .reshape([self.inner.faces.len(), 3])?
            .into_any())
    }

    #[getter]
    fn source(&self) -> Option<String> {
        self.inner.source.clone()
    }

    /// For a mesh, whether it is used as its convex hull (``False``: its
    /// triangles as given); ``None`` for the other kinds.
    #[getter]
    fn hull(&self) -> Option<bool> {
        match &self.inner.placed.solid {
            Solid::Shape(s) if self.inner.kind == "mesh" => Some(s.as_trimesh().is_none()),
            _ => None,
        }
    }

    fn __repr__(&self) -> String {
        let o = &self.inner;
        match o.kind {
            "mesh" => format!(
                "Obstacle(kind='mesh', vertices={}, faces={}, source={:?})",
                o.points.len(),
                o.faces.len(),
                o.source
            ),
            "points" => format!(
                "Obstacle(kind='points', count={}, radius={})",
                o.points.len(),
                o.size[0]
            ),
            "halfspace" => format!(
                "Obstacle(kind='halfspace', normal={:?}, offset={})",
                &o.size[..3],
                o.size[3]
            ),
            k => format!(
                "Obstacle(kind={k:?}, size={:?}, at={:?})",
                o.size, o.pose.translation
            ),
        }
    }
}

/// Static obstacles in the world frame, to check an arm against
/// (``arm.in_collision(q, scene)``).
///
/// Built empty, then filled with ``add_box``, ``add_sphere``, ``add_cylinder``,
/// ``add_capsule``, ``add_halfspace``, ``add_mesh`` and ``add_points`` (each
/// returns the scene, so calls chain). Lengths in the arm's length unit; a
/// ``pose`` is a 4x4 rigid transform (world <- obstacle) or a position (3,), the
/// identity when ``None``. ``obstacles`` lists what was added.
#[pyclass(module = "arm5dof._core", name = "Scene", subclass)]
pub struct PyScene {
    pub(crate) inner: Arc<Scene>,
}

/// The pose argument of an obstacle: `None` (identity), a position (3,) or a 4x4
/// transform.
fn placement(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Pose> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Pose::IDENTITY);
    };
    let py = obj.py();
    let arr = as_f64(obj, "pose")?;
    if arr.shape() == [3] {
        let v = arr.data();
        if v.iter().any(|x| !x.is_finite()) {
            return Err(input_error(
                py,
                format!("pose: expected finite numbers, got {v:?}"),
            ));
        }
        let mut p = Pose::IDENTITY;
        p.translation = [v[0], v[1], v[2]];
        return Ok(p);
    }
    if arr.shape() != [4, 4] {
        return Err(input_error(
            py,
            format!(
                "pose: expected a 4x4 transform or a position (3,), got shape {}",
                shape_str(arr.shape())
            ),
        ));
    }
    pose_of(obj, "pose")
}

/// `k` values of an argument (a number for `k == 1`).
fn values(obj: &Bound<'_, PyAny>, name: &str, k: usize) -> PyResult<Vec<f64>> {
    let arr = as_f64(obj, name)?;
    let v = arr.data().to_vec();
    if v.len() != k || arr.ndim() > 1 {
        return Err(input_error(
            obj.py(),
            format!(
                "{name}: expected {k} numbers, got shape {}",
                shape_str(arr.shape())
            ),
        ));
    }
    Ok(v)
}

/// Rows of 3 values of an argument, shape (k, 3).
fn points_of(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; 3]>> {
    let arr = as_f64(obj, name)?;
    if arr.ndim() != 2 || arr.shape()[1] != 3 {
        return Err(input_error(
            obj.py(),
            format!(
                "{name}: expected shape (k, 3), got {}",
                shape_str(arr.shape())
            ),
        ));
    }
    Ok(arr
        .data()
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect())
}

impl PyScene {
    fn add_shape(
        slf: &Bound<'_, Self>,
        shape: Shape,
        pose: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let py = slf.py();
        let pose = placement(pose)?;
        let mut me = slf.borrow_mut();
        Arc::make_mut(&mut me.inner)
            .add_primitive(&shape, pose)
            .map_err(|e| to_pyerr(py, e))
    }
}

#[pymethods]
impl PyScene {
    #[new]
    fn new() -> Self {
        PyScene {
            inner: Arc::new(Scene::default()),
        }
    }

    /// Adds a box of full sides ``size`` (x, y, z), centred at ``pose``.
    #[pyo3(signature = (size, pose=None))]
    fn add_box<'py>(
        slf: Bound<'py, Self>,
        size: &Bound<'py, PyAny>,
        pose: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, Self>> {
        let s = values(size, "size", 3)?;
        Self::add_shape(
            &slf,
            Shape::Box {
                size: [s[0], s[1], s[2]],
            },
            pose,
        )?;
        Ok(slf)
    }

    /// Adds a ball of ``radius`` centred at ``pose``.
    #[pyo3(signature = (radius, pose=None))]
    fn add_sphere<'py>(
        slf: Bound<'py, Self>,
        radius: f64,
        pose: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, Self>> {
        Self::add_shape(&slf, Shape::Sphere { radius }, pose)?;
        Ok(slf)
    }

    /// Adds a cylinder of ``radius`` and ``length`` along the z axis of ``pose``,
    /// centred there.
    #[pyo3(signature = (radius, length, pose=None))]
    fn add_cylinder<'py>(
        slf: Bound<'py, Self>,
        radius: f64,
        length: f64,
        pose: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, Self>> {
        Self::add_shape(&slf, Shape::Cylinder { radius, length }, pose)?;
        Ok(slf)
    }

    /// Adds a capsule (a cylinder of ``radius`` and ``length`` along the z axis of
    /// ``pose`` with hemispherical caps of ``radius`` at both ends).
    #[pyo3(signature = (radius, length, pose=None))]
    fn add_capsule<'py>(
        slf: Bound<'py, Self>,
        radius: f64,
        length: f64,
        pose: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, Self>> {
        Self::add_shape(&slf, Shape::Capsule { radius, length }, pose)?;
        Ok(slf)
    }

    /// Adds the half-space of the points ``x`` with ``normal . x <= offset``: the
    /// solid below a floor or table top whose upward normal is ``normal``, at
    /// height ``offset`` along it (``normal`` is normalised, ``offset`` with it).
    fn add_halfspace<'py>(
        slf: Bound<'py, Self>,
        normal: &Bound<'py, PyAny>,
        offset: f64,
    ) -> PyResult<Bound<'py, Self>> {
        let py = slf.py();
        let n = values(normal, "normal", 3)?;
        Arc::make_mut(&mut slf.borrow_mut().inner)
            .add_halfspace([n[0], n[1], n[2]], offset)
            .map_err(|e| to_pyerr(py, e))?;
        Ok(slf)
    }

    /// Adds a mesh at ``pose``: a file (STL, OBJ or Collada, scaled per axis by
    /// ``scale``) or vertices (k, 3) with triangles ``faces`` (m, 3) (without
    /// ``faces``, the vertices' convex hull). ``hull``: use the convex hull (fast,
    /// covers cavities) or the triangles as given (surfaces only).
    #[pyo3(signature = (path_or_vertices, pose=None, *, faces=None, scale=None, hull=true))]
    fn add_mesh<'py>(
        slf: Bound<'py, Self>,
        path_or_vertices: &Bound<'py, PyAny>,
        pose: Option<&Bound<'py, PyAny>>,
        faces: Option<&Bound<'py, PyAny>>,
        scale: Option<&Bound<'py, PyAny>>,
        hull: bool,
    ) -> PyResult<Bound<'py, Self>> {
        let py = slf.py();
        let pose = placement(pose)?;
        let mode = if hull {
            MeshMode::Hull
        } else {
            MeshMode::AsGiven
        };
        let scale = match scale.filter(|s| !s.is_none()) {
            Some(s) => {
                let v = values(s, "scale", 3)?;
                [v[0], v[1], v[2]]
            }
            None => [1.0; 3],
        };
        let path: Option<String> = match path_or_vertices.extract::<std::path::PathBuf>() {
            Ok(p) => Some(p.to_string_lossy().into_owned()),
            Err(_) => None,
        };
        let data = match &path {
            Some(_) => None,
            None => {
                let vertices = points_of(path_or_vertices, "vertices")?;
                let faces = match faces.filter(|f| !f.is_none()) {
                    Some(f) => faces_of(f, vertices.len())?,
                    None if hull => hull_faces(vertices.len()),
                    None => {
                        return Err(input_error(
                            py,
                            "faces: a mesh used as given (hull=False) needs its triangles".into(),
                        ))
                    }
                };
                Some(MeshData { vertices, faces })
            }
        };
        let budget = memory_budget(py)?;
        let file = path.as_deref().map(|p| (p, scale));
        Arc::make_mut(&mut slf.borrow_mut().inner)
            .add_mesh(data, file, pose, mode, budget)
            .map_err(|e| to_pyerr(py, e))?;
        Ok(slf)
    }

    /// Adds balls of ``radius`` about ``points`` (k, 3): a point cloud, e.g. from
    /// a depth camera.
    #[pyo3(signature = (points, radius=0.0))]
    fn add_points<'py>(
        slf: Bound<'py, Self>,
        points: &Bound<'py, PyAny>,
        radius: f64,
    ) -> PyResult<Bound<'py, Self>> {
        let py = slf.py();
        let pts = points_of(points, "points")?;
        Arc::make_mut(&mut slf.borrow_mut().inner)
            .add_points(pts, radius)
            .map_err(|e| to_pyerr(py, e))?;
        Ok(slf)
    }

    /// The obstacles, in the order added (a list of ``Obstacle``).
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(
            py,
            self.inner
                .obstacles
                .iter()
                .map(|o| PyObstacle { inner: o.clone() }),
        )
    }

    fn __len__(&self) -> usize {
        self.inner.obstacles.len()
    }

    fn __repr__(&self) -> String {
        let kinds: Vec<&str> = self.inner.obstacles.iter().map(|o| o.kind).collect();
        format!("Scene({} obstacles: {})", kinds.len(), kinds.join(", "))
    }
}

/// Triangles of integer indices below `n`, shape (m, 3).
fn faces_of(obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<[u32; 3]>> {
    let py = obj.py();
    let arr = as_f64(obj, "faces")?;
    if arr.ndim() != 2 || arr.shape()[1] != 3 {
        return Err(input_error(
            py,
            format!(
                "faces: expected shape (m, 3), got {}",
                shape_str(arr.shape())
            ),
        ));
    }
    arr.data()
        .chunks_exact(3)
        .map(|c| {
            let mut f = [0u32; 3];
            for (o, &x) in f.iter_mut().zip(c) {
                if !(x >= 0.0 && x.fract() == 0.0 && (x as usize) < n) {
                    return Err(input_error(
                        py,
                        format!(
                            "faces: expected vertex indices 0 to {}, got {c:?}",
                            n.saturating_sub(1)
                        ),
                    ));
                }
                *o = x as u32;
            }
            Ok(f)
        })
        .collect()
}

/// Triangles that use every vertex, for a hull of vertices given without faces
/// (the hull needs only the points; the triangles pass the area check).
fn hull_faces(n: usize) -> Vec<[u32; 3]> {
    (2..n).map(|k| [0, (k - 1) as u32, k as u32]).collect()
}

/// An arm's collision check in a scene: built by ``arm5dof.collide.checker``.
///
/// ``Collider(arm, scene=None, *, self_collision=True, meshes="hull",
/// disabled_pairs=())`` checks ``arm``'s collision shapes (``arm.collisions``)
/// against each other (unless ``self_collision`` is false; adjacent links,
/// links on one chain frame and ``arm.disabled_collision_pairs`` plus
/// ``disabled_pairs`` are never checked) and against ``scene``'s obstacles.
/// ``meshes``: ``"hull"`` (each mesh as its convex hull) or ``"as_given"``.
#[pyclass(module = "arm5dof._core", name = "Collider", frozen)]
pub struct PyCollider {
    checker: Arc<Checker>,
}

impl PyCollider {
    fn part_name(&self, p: Part) -> String {
        match p {
            Part::Link(i) => self.checker.geometry().bodies[i].link.clone(),
            Part::Obstacle(o) => format!("scene[{o}]"),
        }
    }

    fn pair_names(&self, n: &Nearest) -> Option<(String, String)> {
        n.pair.map(|(a, b)| (self.part_name(a), self.part_name(b)))
    }
}

#[pymethods]
impl PyCollider {
    #[new]
    #[pyo3(signature = (arm, scene=None, *, self_collision=true, meshes="hull", disabled_pairs=None))]
    fn new(
        py: Python<'_>,
        arm: &Bound<'_, PyArm>,
        scene: Option<&Bound<'_, PyScene>>,
        self_collision: bool,
        meshes: &str,
        disabled_pairs: Option<Vec<(String, String)>>,
    ) -> PyResult<Self> {
        guarded(py, || {
            let scene = scene.map(|s| Arc::clone(&s.borrow().inner));
            let extra = disabled_pairs.unwrap_or_default();
            let checker = build_checker(py, arm.get(), scene, self_collision, meshes, &extra)?;
            Ok(PyCollider { checker })
        })
    }

    /// The link pairs checked for self-collision, ``(link, link)`` each.
    #[getter]
    fn pairs(&self) -> Vec<(String, String)> {
        let b = &self.checker.geometry().bodies;
        self.checker
            .self_pairs()
            .iter()
            .map(|&(i, j)| (b[i].link.clone(), b[j].link.clone()))
            .collect()
    }

    /// The number of solids of the arm's links.
    #[getter]
    fn solid_count(&self) -> usize {
        self.checker.geometry().bodies.len()
    }

    /// Whether configuration ``q`` ((n,): a bool) or each of a batch ((N, n): a
    /// bool array (N,)) has a pair in contact. Batches run on every core with the
    /// GIL released and equal single calls.
    fn in_collision<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guarded(py, || {
            let c = &*self.checker;
            let rows = rows_for_checked_batch(q, "q", c.dof())?;
            let data = rows.data();
            let Some(count) = rows.rows else {
                let mut s = c.scratch();
                let hit = c.in_collision(data, &mut s).map_err(|e| to_pyerr(py, e))?;
                return Ok(pyo3::types::PyBool::new(py, hit).to_owned().into_any());
            };
            let mut out = vec![false; count];
            run_batch(py, count, |sh| c.in_collision_batch(data, &mut out, sh))?;
            Ok(PyArray1::from_vec(py, out).into_any())
        })
    }

    /// The signed distance of the closest pair at ``q`` (length units; negative:
    /// the depth of an overlap) and the pair ``(part, part)`` (link names, or
    /// ``"scene[k]"`` for obstacle ``k``): ``(float, pair)`` for one configuration
    /// ((n,); ``(inf, None)`` without pairs), ``(distances (N,), list of pairs)``
    /// for a batch.
    fn distance<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        guarded(py, || {
            let c = &*self.checker;
            let rows = rows_for_checked_batch(q, "q", c.dof())?;
            let data = rows.data();
            let Some(count) = rows.rows else {
                c.in_collision(data, &mut c.scratch())
                    .map_err(|e| to_pyerr(py, e))?;
                let n = c.nearest_unchecked(data, &mut c.scratch());
                return Ok((n.distance, self.pair_names(&n))
                    .into_pyobject(py)?
                    .into_any());
            };
            let mut out = vec![
                Nearest {
                    distance: 0.0,
                    pair: None
                };
                count
            ];
            run_batch(py, count, |sh| c.nearest_batch(data, &mut out, sh))?;
            let d: Vec<f64> = out.iter().map(|n| n.distance).collect();
            let pairs: Vec<Option<(String, String)>> =
                out.iter().map(|n| self.pair_names(n)).collect();
            Ok((PyArray1::from_vec(py, d), pairs)
                .into_pyobject(py)?
                .into_any())
        })
    }

    /// Per configuration of ``q`` (N, n) and self pair (``pairs``), whether the
    /// pair is in contact: a bool array (N, len(pairs)).
    fn self_contacts<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guarded(py, || {
            let c = &*self.checker;
            let rows = rows_for_checked_batch(q, "q", c.dof())?;
            let data = rows.data();
            let count = rows.count();
            let p = c.self_pairs().len();
            super::check_memory(
                py,
                || "self_contacts".into(),
                (count * p) as u64,
                "check fewer configurations at once",
            )?;
            let mut out = vec![false; count * p];
            run_batch(py, count, |sh| c.self_contacts_batch(data, &mut out, sh))?;
            Ok(PyArray1::from_vec(py, out).reshape([count, p])?.into_any())
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Collider({} link solids, {} obstacles, {} self pairs)",
            self.checker.geometry().bodies.len(),
            self.checker.scene().obstacles.len(),
            self.checker.self_pairs().len()
        )
    }
}

/// Runs a batch of `count` rows: on the calling thread for small ones, else on
/// the pool with the GIL released, Ctrl-C checked every `watch::POLL`.
fn run_batch(
    py: Python<'_>,
    count: usize,
    work: impl FnOnce(&Shared) -> crate::error::Result<()> + Send,
) -> PyResult<()> {
    let done = if count < WATCHED_ROWS {
        Ok(work(&Shared::default()))
    } else {
        release(py, || watched(count as u64, work, between(None)))?
    };
    done?.map_err(|e| to_pyerr(py, e))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScene>()?;
    m.add_class::<PyObstacle>()?;
    m.add_class::<PyCollider>()?;
    Ok(())
}
