//! What an arm carries beside its kinematics (`crate::model::urdf::info`): the
//! `LinkShape` records, the arm's link, limit, configuration and collision-pair
//! properties, their constructor keywords, and the URDF reader's binding.

use super::arm::{joint_list, matrix_list, pose_of, pose_to_py, PyArm};
use super::{as_f64, guarded, opt_str, py_error, shape_str, string_list, to_pyerr};
use crate::math::Pose;
use crate::model::urdf::info::{ArmInfo, MimicJoint};
use crate::model::urdf::links::LinkShape;
use crate::model::urdf::shapes::Shape;
use crate::model::urdf::UrdfOptions;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyMapping, PySequence, PyTuple};
use std::path::PathBuf;

/// One visual or collision shape of an arm link (read from URDF ``<visual>`` /
/// ``<collision>``): immutable.
///
/// ``origin`` is the shape's pose (4x4) in the frame of chain link ``frame``
/// (``arm.link_names[frame]``; see ``Arm.link_frames``); ``link`` the URDF link
/// it belongs to (a link fixed to that chain link, or the chain link itself).
/// ``kind`` is ``"box"`` (``size``: full side lengths, shape (3,)), ``"cylinder"``
/// and ``"capsule"`` (``radius``, ``length``, along z, centred), ``"sphere"``
/// (``radius``) or ``"mesh"`` (``filename``: the resolved path, or the URI as
/// written when no file was found; ``scale``, shape (3,)). Fields a kind does
/// not have are ``None``. Lengths are the arm's length unit. ``rgba`` is the
/// material colour of a visual (``None`` without one).
#[pyclass(module = "arm5dof._core", name = "LinkShape", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyLinkShape {
    pub(crate) inner: LinkShape,
}

fn bad(py: Python<'_>, message: String) -> PyErr {
    py_error(py, "ArmDefinitionError", message)
}

/// `k` finite numbers from a Python value, or an error naming `name`.
fn numbers_of(obj: &Bound<'_, PyAny>, name: &str, k: usize) -> PyResult<Vec<f64>> {
    let py = obj.py();
    let arr = as_f64(obj, name)?;
    let v = arr.data().to_vec();
    if arr.ndim() > 1 || v.len() != k || v.iter().any(|x| !x.is_finite()) {
        return Err(bad(
            py,
            format!(
                "{name}: expected {k} finite numbers, got shape {} {v:?}",
                shape_str(arr.shape())
            ),
        ));
    }
    Ok(v)
}

#[pymethods]
impl PyLinkShape {
    #[new]
    #[pyo3(signature = (*, link, frame, origin, kind, size=None, radius=None, length=None, filename=None, scale=None, rgba=None, name=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        link: String,
        frame: usize,
        origin: &Bound<'_, PyAny>,
        kind: &str,
        size: Option<&Bound<'_, PyAny>>,
        radius: Option<f64>,
        length: Option<f64>,
        filename: Option<String>,
        scale: Option<&Bound<'_, PyAny>>,
        rgba: Option<&Bound<'_, PyAny>>,
        name: Option<String>,
    ) -> PyResult<Self> {
        let need = |v: Option<f64>, what: &str| -> PyResult<f64> {
            match v {
                Some(x) if x >= 0.0 && x.is_finite() => Ok(x),
                _ => Err(bad(
                    py,
                    format!("LinkShape: a {kind} needs {what} (a finite number >= 0), got {v:?}"),
                )),
            }
        };
        let vec3 = |v: &Bound<'_, PyAny>, what| -> PyResult<[f64; 3]> {
            let v = numbers_of(v, what, 3)?;
            Ok([v[0], v[1], v[2]])
        };
        let shape = match kind {
            "box" => match size {
                Some(s) => Shape::Box {
                    size: vec3(s, "size")?,
                },
                None => return Err(bad(py, "LinkShape: a box needs size".into())),
            },
            "cylinder" => Shape::Cylinder {
                radius: need(radius, "radius")?,
                length: need(length, "length")?,
            },
            "capsule" => Shape::Capsule {
                radius: need(radius, "radius")?,
                length: need(length, "length")?,
            },
            "sphere" => Shape::Sphere {
                radius: need(radius, "radius")?,
            },
            "mesh" => Shape::Mesh {
                filename: filename.unwrap_or_default(),
                scale: match scale {
                    Some(s) => vec3(s, "scale")?,
                    None => [1.0; 3],
                },
            },
            other => {
                return Err(bad(
                    py,
                    format!(
                        "LinkShape.kind: expected 'box', 'cylinder', 'capsule', 'sphere' or 'mesh', got {other:?}"
                    ),
                ))
            }
        };
        let rgba = match rgba.filter(|r| !r.is_none()) {
            Some(r) => {
                let v = numbers_of(r, "rgba", 4)?;
                Some([v[0], v[1], v[2], v[3]])
            }
            None => None,
        };
        let origin = pose_of(origin, "origin")?;
        crate::model::check_rigid(&origin, "LinkShape.origin").map_err(|e| to_pyerr(py, e))?;
        Ok(PyLinkShape {
            inner: LinkShape {
                link,
                frame,
                origin,
                shape,
                rgba,
                name,
            },
        })
    }

    /// The URDF link the shape belongs to.
    #[getter]
    fn link(&self) -> &str {
        &self.inner.link
    }

    /// The chain frame it moves with (an index into ``Arm.link_names``).
    #[getter]
    fn frame(&self) -> usize {
        self.inner.frame
    }

    /// The shape's pose in that frame, a 4x4 array.
    #[getter]
    fn origin<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        pose_to_py(py, &self.inner.origin)
    }

    /// ``"box"``, ``"cylinder"``, ``"capsule"``, ``"sphere"`` or ``"mesh"``.
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.shape.kind()
    }

    /// A box's full side lengths, shape (3,); ``None`` for other kinds.
    #[getter]
    fn size<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        match &self.inner.shape {
            Shape::Box { size } => Some(PyArray1::from_slice(py, size)),
            _ => None,
        }
    }

    /// The radius of a cylinder, capsule or sphere; ``None`` for other kinds.
    #[getter]
    fn radius(&self) -> Option<f64> {
        match self.inner.shape {
            Shape::Cylinder { radius, .. }
            | Shape::Capsule { radius, .. }
            | Shape::Sphere { radius } => Some(radius),
            _ => None,
        }
    }

    /// The length (along z) of a cylinder or capsule (without its caps); ``None``
    /// for other kinds.
    #[getter]
    fn length(&self) -> Option<f64> {
        match self.inner.shape {
            Shape::Cylinder { length, .. } | Shape::Capsule { length, .. } => Some(length),
            _ => None,
        }
    }

    /// A mesh's file (resolved path, or the URI as written); ``None`` for other kinds.
    #[getter]
    fn filename(&self) -> Option<&str> {
        match &self.inner.shape {
            Shape::Mesh { filename, .. } => Some(filename),
            _ => None,
        }
    }

    /// A mesh's scale per axis, shape (3,); ``None`` for other kinds.
    #[getter]
    fn scale<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        match &self.inner.shape {
            Shape::Mesh { scale, .. } => Some(PyArray1::from_slice(py, scale)),
            _ => None,
        }
    }

    /// The material colour ``(r, g, b, a)`` in [0, 1], ``None`` without one.
    #[getter]
    fn rgba(&self) -> Option<(f64, f64, f64, f64)> {
        self.inner.rgba.map(|c| (c[0], c[1], c[2], c[3]))
    }

    /// The element's ``name`` attribute, ``None`` without one.
    #[getter]
    fn name(&self) -> Option<&str> {
        self.inner.name.as_deref()
    }

    fn __repr__(&self) -> String {
        let s = &self.inner;
        let what = match &s.shape {
            Shape::Box { size } => format!("size={size:?}"),
            Shape::Cylinder { radius, length } | Shape::Capsule { radius, length } => {
                format!("radius={radius}, length={length}")
            }
            Shape::Sphere { radius } => format!("radius={radius}"),
            Shape::Mesh { filename, scale } => format!("filename={filename:?}, scale={scale:?}"),
        };
        format!(
            "LinkShape(link={:?}, frame={}, kind={:?}, {what})",
            s.link,
            s.frame,
            s.shape.kind()
        )
    }

    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        let kw = PyDict::new(py);
        let s = &self.inner;
        kw.set_item("link", &s.link)?;
        kw.set_item("frame", s.frame)?;
        kw.set_item("origin", matrix_list(&s.origin))?;
        kw.set_item("kind", s.shape.kind())?;
        kw.set_item("size", self.size(py))?;
        kw.set_item("radius", self.radius())?;
        kw.set_item("length", self.length())?;
        kw.set_item("filename", self.filename())?;
        kw.set_item("scale", self.scale(py))?;
        kw.set_item("rgba", self.rgba())?;
        kw.set_item("name", &s.name)?;
        Ok((PyTuple::empty(py), kw))
    }
}

/// The keywords of `Arm(...)` that fill [`ArmInfo`], as given (or `None`).
pub(crate) struct InfoArgs<'a, 'py> {
    pub link_names: Option<&'a Bound<'py, PyAny>>,
    pub visuals: Option<&'a Bound<'py, PyAny>>,
    pub collisions: Option<&'a Bound<'py, PyAny>>,
    pub velocity_limits: Option<&'a Bound<'py, PyAny>>,
    pub effort_limits: Option<&'a Bound<'py, PyAny>>,
    pub named_configurations: Option<&'a Bound<'py, PyAny>>,
    pub disabled_collision_pairs: Option<&'a Bound<'py, PyAny>>,
}

fn given<'a, 'py>(o: Option<&'a Bound<'py, PyAny>>) -> Option<&'a Bound<'py, PyAny>> {
    o.filter(|x| !x.is_none())
}

/// Per-joint limits: `n` numbers >= 0 (inf: no limit), NaN where not given.
fn joint_limits(
    py: Python<'_>,
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
    n: usize,
) -> PyResult<Vec<f64>> {
    let Some(o) = given(obj) else {
        return Ok(vec![f64::NAN; n]);
    };
    let arr = as_f64(o, name)?;
    if arr.ndim() != 1 || arr.len() != n {
        return Err(py_error(
            py,
            "InputError",
            format!(
                "{name}: expected shape ({n},) (one per joint), got {}",
                shape_str(arr.shape())
            ),
        ));
    }
    let v = arr.data().to_vec();
    if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| **x < 0.0) {
        return Err(py_error(
            py,
            "InputError",
            format!("{name}[{i}]: expected a number >= 0 (or NaN: not given), got {x}"),
        ));
    }
    Ok(v)
}

fn shapes(
    py: Python<'_>,
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
    n: usize,
) -> PyResult<Vec<LinkShape>> {
    let Some(o) = given(obj) else {
        return Ok(Vec::new());
    };
    let seq = o
        .cast::<PySequence>()
        .map_err(|_| bad(py, format!("{name}: expected a list of LinkShape")))?;
    let mut out = Vec::new();
    for (i, item) in seq.try_iter()?.enumerate() {
        let item = item?;
        let s = item.cast::<PyLinkShape>().map_err(|_| {
            bad(
                py,
                format!("{name}[{i}]: expected a LinkShape, got {}", item.get_type()),
            )
        })?;
        let s = s.get().inner.clone();
        if s.frame > n {
            return Err(bad(
                py,
                format!(
                    "{name}[{i}].frame: expected 0 to {n} (a chain frame), got {}",
                    s.frame
                ),
            ));
        }
        out.push(s);
    }
    Ok(out)
}

fn named(
    py: Python<'_>,
    obj: Option<&Bound<'_, PyAny>>,
    n: usize,
) -> PyResult<Vec<(String, Vec<f64>)>> {
    let Some(o) = given(obj) else {
        return Ok(Vec::new());
    };
    let m = o.cast::<PyMapping>().map_err(|_| {
        bad(
            py,
            "named_configurations: expected a mapping name -> joint values".into(),
        )
    })?;
    let mut out = Vec::new();
    for item in m.items()?.try_iter()? {
        let (k, v): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item?.extract()?;
        let name: String = k.extract().map_err(|_| {
            bad(
                py,
                format!(
                    "named_configurations: expected string names, got {}",
                    k.get_type()
                ),
            )
        })?;
        let q = numbers_of(&v, &format!("named_configurations[{name:?}]"), n)?;
        out.push((name, q));
    }
    Ok(out)
}

fn pairs(
    py: Python<'_>,
    obj: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<(String, String, String)>> {
    let Some(o) = given(obj) else {
        return Ok(Vec::new());
    };
    let what = "disabled_collision_pairs: expected a sequence of (link, link, reason) strings";
    let seq = o.cast::<PySequence>().map_err(|_| bad(py, what.into()))?;
    seq.try_iter()?
        .map(|item| {
            item?
                .extract::<(String, String, String)>()
                .map_err(|_| bad(py, what.into()))
        })
        .collect()
}

impl InfoArgs<'_, '_> {
    /// The info of an arm of `n` independent joints and `m` joints in all
    /// (mimic joints included; `m + 1` frames), checked.
    pub(crate) fn parse(&self, py: Python<'_>, n: usize, m: usize) -> PyResult<ArmInfo> {
        let link_names = match string_list(given(self.link_names), "link_names")? {
            Some(v) if v.len() != m + 1 => {
                return Err(bad(
                    py,
                    format!(
                        "link_names: expected {} names (the base link, then one per joint), got {}",
                        m + 1,
                        v.len()
                    ),
                ))
            }
            Some(v) => v,
            None => std::iter::once("base".to_string())
                .chain((1..=m).map(|i| format!("link{i}")))
                .collect(),
        };
        Ok(ArmInfo {
            link_names,
            visuals: shapes(py, self.visuals, "visuals", m)?,
            collisions: shapes(py, self.collisions, "collisions", m)?,
            velocity: joint_limits(py, self.velocity_limits, "velocity_limits", n)?,
            effort: joint_limits(py, self.effort_limits, "effort_limits", n)?,
            named: named(py, self.named_configurations, n)?,
            disabled_pairs: pairs(py, self.disabled_collision_pairs)?,
            mimic: Vec::new(),
        })
    }
}

/// One entry of `Arm(coupling=...)`: `(source, multiplier, offset)` for an
/// independent joint (`(i, 1.0, 0.0)`), `(source, multiplier, offset, name)` for
/// a mimic joint.
type CouplingTuple = (usize, f64, f64, Option<String>);

/// `Arm(coupling=...)`: one entry per joint (see [`CouplingTuple`]). Returns the
/// couplings, the independent joints' kinds (the kind of the first joint that is
/// the independent joint itself, else of its first follower) and the mimic joints.
pub(crate) fn parse_coupling(
    obj: &Bound<'_, PyAny>,
    joints: &[crate::Joint],
) -> PyResult<(Vec<crate::Coupling>, Vec<crate::JointKind>, Vec<MimicJoint>)> {
    let py = obj.py();
    let what = "coupling: expected one (source, multiplier, offset[, mimic name]) per joint";
    let seq = obj.cast::<PySequence>().map_err(|_| bad(py, what.into()))?;
    let mut items: Vec<CouplingTuple> = Vec::new();
    for item in seq.try_iter()? {
        let item = item?;
        let t = match item.extract::<(usize, f64, f64)>() {
            Ok((s, w, o)) => (s, w, o, None),
            Err(_) => item
                .extract::<CouplingTuple>()
                .map_err(|_| bad(py, what.into()))?,
        };
        items.push(t);
    }
    if items.len() != joints.len() {
        return Err(bad(
            py,
            format!(
                "coupling: expected {} entries (one per joint), got {}",
                joints.len(),
                items.len()
            ),
        ));
    }
    let n = items.iter().map(|t| t.0 + 1).max().unwrap_or(0);
    let kind_of = |i: usize| {
        let own = items
            .iter()
            .zip(joints)
            .find(|(t, _)| t.0 == i && t.3.is_none());
        let any = items.iter().zip(joints).find(|(t, _)| t.0 == i);
        own.or(any)
            .map_or(crate::JointKind::Revolute, |(_, j)| j.kind)
    };
    let kinds = (0..n).map(kind_of).collect();
    let mimic = (items.iter().enumerate())
        .filter_map(|(index, (source, multiplier, offset, name))| {
            name.as_ref().map(|name| MimicJoint {
                index,
                name: name.clone(),
                source: *source,
                multiplier: *multiplier,
                offset: *offset,
            })
        })
        .collect();
    let coupling = (items.iter())
        .map(|&(source, multiplier, offset, _)| crate::Coupling {
            source,
            multiplier,
            offset,
        })
        .collect();
    Ok((coupling, kinds, mimic))
}

/// `Arm(coupling=...)` of a chain and its mimic joints (a mimic joint may
/// follow its source with multiplier 1 and offset 0 at its own index: the chain
/// then has no couplings, and the mimic joint is still one).
pub(crate) fn coupling_list(chain: &crate::Chain, info: &ArmInfo) -> Vec<CouplingTuple> {
    let name = |k: usize| {
        info.mimic
            .iter()
            .find(|m| m.index == k)
            .map(|m| m.name.clone())
    };
    let of = |k: usize| {
        chain
            .coupling()
            .map_or(crate::Coupling::independent(k), |c| c[k])
    };
    (0..chain.joint_count())
        .map(|k| (of(k).source, of(k).multiplier, of(k).offset, name(k)))
        .collect()
}

fn shape_list<'py>(py: Python<'py>, v: &[LinkShape]) -> PyResult<Bound<'py, PyList>> {
    PyList::new(py, v.iter().map(|s| PyLinkShape { inner: s.clone() }))
}

/// Writes the keywords that rebuild `info` into `kw` (pickling, `with_base`).
pub(crate) fn info_kwargs(py: Python<'_>, info: &ArmInfo, kw: &Bound<'_, PyDict>) -> PyResult<()> {
    kw.set_item("link_names", &info.link_names)?;
    kw.set_item("visuals", shape_list(py, &info.visuals)?)?;
    kw.set_item("collisions", shape_list(py, &info.collisions)?)?;
    kw.set_item("velocity_limits", &info.velocity)?;
    kw.set_item("effort_limits", &info.effort)?;
    let named = PyDict::new(py);
    for (k, q) in &info.named {
        named.set_item(k, q)?;
    }
    kw.set_item("named_configurations", named)?;
    kw.set_item("disabled_collision_pairs", &info.disabled_pairs)?;
    Ok(())
}

#[pymethods]
impl PyArm {
    /// The chain's links, one per frame: the base link, then the child link of
    /// each joint (URDF link names; ``base``, ``link1`` ... by default).
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.info.link_names.clone()
    }

    /// The joints that follow another (URDF ``<mimic>``), in chain order: a list
    /// of ``(name, source, multiplier, offset)`` with ``source`` a name in
    /// ``joint_names``; the joint's value is ``multiplier * q[source] + offset``
    /// (radians or length units). Empty for an arm without mimic joints.
    #[getter]
    fn mimic_joints(&self) -> Vec<(String, String, f64, f64)> {
        (self.info.mimic.iter())
            .map(|m| {
                let source = self.joint_names[m.source].clone();
                (m.name.clone(), source, m.multiplier, m.offset)
            })
            .collect()
    }

    /// The links' visual shapes (URDF ``<visual>``), a list of ``LinkShape``.
    #[getter]
    fn visuals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        shape_list(py, &self.info.visuals)
    }

    /// The links' collision shapes (URDF ``<collision>``), a list of ``LinkShape``.
    #[getter]
    fn collisions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        shape_list(py, &self.info.collisions)
    }

    /// The joints' largest speeds, shape (n,): rad/s (R) or length unit/s (P)
    /// (URDF ``<limit velocity>``); NaN where not given.
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.info.velocity)
    }

    /// The joints' largest efforts, shape (n,): N m (R) or N (P) (URDF ``<limit
    /// effort>``); NaN where not given.
    #[getter]
    fn effort_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.info.effort)
    }

    /// Named configurations (SRDF ``group_state``): a new dict name -> joint
    /// values, shape (n,), ordered as ``joint_names`` (radians / length units).
    #[getter]
    fn named_configurations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, q) in &self.info.named {
            d.set_item(k, PyArray1::from_slice(py, q))?;
        }
        Ok(d)
    }

    /// Link pairs never checked for collision (SRDF ``disable_collisions``): a
    /// tuple of ``(link, link, reason)``.
    #[getter]
    fn disabled_collision_pairs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.info.disabled_pairs)
    }

    /// The arm as URDF text, loaded by ROS tools (RViz, MoveIt), Pinocchio, RTB
    /// and ``Arm.from_urdf`` to the same forward kinematics (to rounding).
    ///
    /// Links are named by ``link_names``, joints by ``joint_names``; a base other
    /// than the identity is a fixed joint from a root link ``world``, the tool a
    /// fixed joint to a link ``tool`` (the tip link to give ``from_urdf``). A DH
    /// joint's link frame is the DH frame before its ``Tx(a) Rx(alpha)``. Lengths
    /// are written in the arm's length unit (URDF means metres: scale a
    /// millimetre arm before use in ROS). Unbounded limits are written as the
    /// largest float (URDF has no infinity), velocity and effort limits that are
    /// not known as 0 (urdfdom requires them). Visual and collision shapes are
    /// written on the link they move with.
    fn to_urdf(&self, py: Python<'_>) -> PyResult<String> {
        guarded(py, || {
            Ok(crate::model::urdf::write::write_urdf(
                &self.chain,
                &self.joint_names,
                &self.name,
                &self.info,
            ))
        })
    }

    /// The world poses of the chain's links (``link_names``): the base link, then
    /// the child link of each joint, as ``fk_frames`` without the tip and tool on
    /// the last one. ``LinkShape.origin`` is relative to these.
    ///
    /// Args:
    ///     q: joint values, shape (n,) or (N, n), radians / length units.
    ///
    /// Returns:
    ///     (n+1, 4, 4) or (N, n+1, 4, 4) homogeneous transforms (length units).
    fn link_frames<'py>(
        slf: &Bound<'py, Self>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let frames = slf.call_method1("fk_frames", (q,))?;
        let arm = slf.get();
        let n = arm.chain.joint_count(); // one frame per link: mimic joints included
        let post = arm.chain.tip().compose(&arm.chain.tool()).inverse();
        let arr = frames.cast::<numpy::PyArrayDyn<f64>>()?.clone();
        let mut rw = arr.readwrite();
        let data = rw.as_slice_mut().map_err(|e| bad(py, e.to_string()))?;
        for chunk in data.chunks_mut((n + 1) * 16) {
            let last = &mut chunk[n * 16..];
            let p = Pose::from_row_major(last).compose(&post);
            p.write_row_major(last);
        }
        drop(rw);
        Ok(arr.into_any())
    }
}

/// Reads a URDF (see ``Arm.from_urdf``) into the keywords of ``Arm(...)``, plus
/// ``robot_name``, ``base_link`` and ``tip_link``.
#[pyfunction]
#[pyo3(signature = (xml, *, base_link=None, tip_link=None, folder=None, package_dirs=None, srdf=None, group=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn read_urdf_arm<'py>(
    py: Python<'py>,
    xml: &Bound<'py, PyAny>,
    base_link: Option<&Bound<'py, PyAny>>,
    tip_link: Option<&Bound<'py, PyAny>>,
    folder: Option<&Bound<'py, PyAny>>,
    package_dirs: Option<&Bound<'py, PyAny>>,
    srdf: Option<&Bound<'py, PyAny>>,
    group: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(py, || {
        let xml = super::arg_str(Some(xml), "source")?;
        let base_link = opt_str(base_link, "base_link")?;
        let tip_link = opt_str(tip_link, "tip_link")?;
        let folder = opt_str(folder, "folder")?.map(PathBuf::from);
        let package_dirs = string_list(package_dirs, "package_dirs")?
            .unwrap_or_default()
            .into_iter()
            .map(PathBuf::from)
            .collect();
        let srdf = opt_str(srdf, "srdf")?;
        let group = opt_str(group, "group")?;
        let options = UrdfOptions {
            base_link: base_link.as_deref(),
            tip_link: tip_link.as_deref(),
            folder,
            package_dirs,
            srdf: srdf.as_deref(),
            group: group.as_deref(),
        };
        let u = py
            .detach(|| crate::model::urdf::read_urdf(&xml, &options))
            .map_err(|e| to_pyerr(py, e))?;
        let c = &u.chain;
        let kw = PyDict::new(py);
        kw.set_item("joints", joint_list(c.joints().unwrap_or(&[])))?;
        if c.has_coupling() || !u.info.mimic.is_empty() {
            kw.set_item("coupling", coupling_list(c, &u.info))?;
        }
        kw.set_item("tip", matrix_list(&c.tip()))?;
        kw.set_item("lower", c.lower().to_vec())?;
        kw.set_item("upper", c.upper().to_vec())?;
        kw.set_item("joint_names", &u.joint_names)?;
        info_kwargs(py, &u.info, &kw)?;
        kw.set_item("robot_name", &u.robot_name)?;
        kw.set_item("base_link", &u.base_link)?;
        kw.set_item("tip_link", &u.tip_link)?;
        Ok(kw)
    })
}
