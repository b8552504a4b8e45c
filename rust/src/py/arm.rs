//! The `Arm` class: construction, read-only properties, forward kinematics; the
//! URDF reader's binding.

use super::{
    arg_bool, arg_f64, arg_str, as_f64, detach, fill_out, guarded, is_bool, new_output, py_error,
    revolute_degrees_to_radians, rows_for_checked_batch, rows_of, rows_with_shape, shape_str,
    string_list, to_pyerr, vector_of, Rows, DEG, DETACH_ROWS,
};
use crate::alloc::try_filled;

use crate::kin::batch::Stores;
use crate::math::Pose;
use crate::model::{Chain, Convention, DhRow, Joint, JointKind};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PySequence, PyTuple};
use std::sync::Arc;

/// A serial chain of revolute and prismatic joints with joint limits, a base and
/// a tool transform: a DH table or a general list of joints (URDF).
///
/// Immutable and safe to share between threads. Built by `Arm.from_dh`,
/// `Arm.from_urdf`, `Arm.from_joints`, `Arm.from_toml` or `arm5dof.paper_arm()`.
#[pyclass(module = "arm5dof._core", name = "Arm", subclass, frozen, eq)]
#[derive(PartialEq)]
pub struct PyArm {
    pub(crate) chain: Arc<Chain>,
    pub(crate) name: String,
    length_unit: String,
    pub(crate) joint_names: Vec<String>,
    /// Links, shapes, limits beside the kinematics (`super::robot`).
    pub(crate) info: Arc<crate::model::urdf::info::ArmInfo>,
}

/// A 4×4 homogeneous rigid transform from any array-like; `name` names it.
pub(super) fn pose_of(obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<Pose> {
    let py = obj.py();
    let rows = rows_with_shape(obj, name, &[4, 4])?;
    let m = rows.data();
    if rows.rows.is_some() || m.len() != 16 {
        return Err(py_error(
            py,
            "InputError",
            format!("{name}: expected one 4x4 transform, got a batch"),
        ));
    }
    if m[12..] != [0.0, 0.0, 0.0, 1.0] {
        return Err(py_error(
            py,
            "ArmDefinitionError",
            format!(
                "{name}: the last row of a homogeneous transform must be [0, 0, 0, 1], got {:?}",
                &m[12..]
            ),
        ));
    }
    Ok(Pose::from_row_major(m))
}

pub(super) fn pose_to_py<'py>(py: Python<'py>, p: &Pose) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let mut m = [0.0; 16];
    p.write_row_major(&mut m);
    PyArray1::from_slice(py, &m).reshape([4, 4])
}

/// One general joint `(kind, origin, axis)`: `origin` a 4×4 transform or the
/// rows `[xyz, rpy]` (metres or the arm's unit, radians).
fn parse_joint(item: &Bound<'_, PyAny>, i: usize) -> PyResult<Joint> {
    let py = item.py();
    let bad = |msg: String| py_error(py, "ArmDefinitionError", msg);
    let t = item
        .cast::<PySequence>()
        .ok()
        .filter(|s| s.len().ok() == Some(3) && !item.is_instance_of::<pyo3::types::PyString>())
        .ok_or_else(|| bad(format!("joints[{i}]: expected (kind, origin, axis)")))?;
    let kind_obj = t.get_item(0)?;
    let kind: String = kind_obj.extract().map_err(|_| {
        bad(format!(
            "joints[{i}].kind: expected 'R' (revolute) or 'P' (prismatic), got {}",
            kind_obj.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    })?;
    let kind = JointKind::parse(&kind, i).map_err(|e| to_pyerr(py, e))?;
    let origin_obj = t.get_item(1)?;
    let shape = as_f64(&origin_obj, "origin")?.shape().to_vec();
    let origin = match shape[..] {
        [2, 3] => {
            let v = rows_with_shape(&origin_obj, "origin", &[2, 3])?;
            let d = v.data();
            Pose::from_xyz_rpy([d[0], d[1], d[2]], [d[3], d[4], d[5]])
        }
        _ => pose_of(&origin_obj, "origin").map_err(|_| {
            bad(format!(
                "joints[{i}].origin: expected a 4x4 transform or [xyz, rpy] of shape (2, 3), got {}",
                shape_str(&shape)
            ))
        })?,
    };
    let axis = vector_of(&t.get_item(2)?, "axis", 3, false)
        .map_err(|e| bad(format!("joints[{i}].{}", e.value(py))))?;
    Ok(Joint {
        kind,
        origin,
        axis: [axis[0], axis[1], axis[2]],
    })
}

fn parse_rows(rows: &Bound<'_, PyAny>, degrees: bool) -> PyResult<Vec<DhRow>> {
    let py = rows.py();
    let bad = |msg: String| py_error(py, "ArmDefinitionError", msg);
    if rows.is_instance_of::<pyo3::types::PyString>() {
        return Err(bad(
            "rows: expected a sequence of (kind, theta, d, a, alpha) rows, got a string".into(),
        ));
    }
    let seq = rows.cast::<PySequence>().map_err(|_| {
        bad(format!(
            "rows: expected a sequence of (kind, theta, d, a, alpha) rows, got {}",
            rows.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    let mut out = Vec::with_capacity(seq.len()?);
    for (i, row) in seq.try_iter()?.enumerate() {
        let row = row?;
        let fields = row
            .cast::<PySequence>()
            .ok()
            .filter(|_| !row.is_instance_of::<pyo3::types::PyString>())
            .ok_or_else(|| {
                bad(format!(
                    "rows[{i}]: expected (kind, theta, d, a, alpha), got {}",
                    row.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?;
        let len = fields.len()?;
        if len != 5 {
            return Err(bad(format!(
                "rows[{i}]: expected 5 fields (kind, theta, d, a, alpha), got {len}"
            )));
        }
        let kind_obj = fields.get_item(0)?;
        let kind_str: String = kind_obj.extract().map_err(|_| {
            bad(format!(
                "rows[{i}].kind: expected 'R' (revolute) or 'P' (prismatic), got {}",
                kind_obj.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        })?;
        let kind = JointKind::parse(&kind_str, i).map_err(|e| to_pyerr(py, e))?;
        let mut num = [0.0; 4];
        for (k, field) in ["theta", "d", "a", "alpha"].iter().enumerate() {
            let item = fields.get_item(k + 1)?;
            let value = if is_bool(&item) {
                Err(())
            } else {
                item.extract::<f64>().map_err(|_| ())
            };
            num[k] = value.map_err(|_| {
                py_error(
                    py,
                    "InputTypeError",
                    format!(
                        "rows[{i}].{field}: expected a number, got {}",
                        item.repr().map(|r| r.to_string()).unwrap_or_default()
                    ),
                )
            })?;
        }
        let scale = if degrees { DEG } else { 1.0 };
        out.push(DhRow {
            kind,
            theta: num[0] * scale,
            d: num[1],
            a: num[2],
            alpha: num[3] * scale,
        });
    }
    Ok(out)
}

fn limits(
    obj: Option<&Bound<'_, PyAny>>,
    name: &'static str,
    kinds: &[JointKind],
    degrees: bool,
    default: f64,
) -> PyResult<Vec<f64>> {
    let n = kinds.len();
    match obj {
        None => Ok(vec![default; n]),
        Some(o) if o.is_none() => Ok(vec![default; n]),
        Some(o) => {
            let mut v = vector_of(o, name, n, true)?;
            if degrees {
                revolute_degrees_to_radians(&mut v, kinds);
            }
            Ok(v)
        }
    }
}

/// General joints as ``(kind, origin rows, axis)``, as ``Arm(joints=...)`` takes them.
pub(super) type JointTuple = (String, Vec<Vec<f64>>, Vec<f64>);

pub(super) fn joint_list(joints: &[Joint]) -> Vec<JointTuple> {
    joints
        .iter()
        .map(|j| {
            (
                j.kind.letter().to_string(),
                matrix_list(&j.origin),
                j.axis.to_vec(),
            )
        })
        .collect()
}

pub(super) fn matrix_list(p: &Pose) -> Vec<Vec<f64>> {
    let mut m = [0.0; 16];
    p.write_row_major(&mut m);
    m.chunks(4).map(<[f64]>::to_vec).collect()
}

impl PyArm {
    fn rows<'py>(&self, q: &Bound<'py, PyAny>) -> PyResult<Rows<'py>> {
        rows_of(q, "q", self.chain.dof())
    }

    /// Runs `batch(data, out)` into a fresh array of shape `(N, *inner)` (or
    /// `inner` for one configuration), releasing the GIL for large batches.
    fn compute<'py>(
        &self,
        py: Python<'py>,
        q: &Rows<'py>,
        inner: &[usize],
        out: Option<&Bound<'py, PyAny>>,
        batch: impl Fn(&Chain, &[f64], &mut [f64], Stores) -> crate::Result<()> + Send + Sync,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut shape: Vec<usize> = Vec::with_capacity(inner.len() + 1);
        if let Some(n) = q.rows {
            shape.push(n);
        }
        shape.extend_from_slice(inner);
        let chain = &*self.chain;
        let data = q.data();
        let run = |slice: &mut [f64], stores| {
            if q.count() >= DETACH_ROWS {
                detach(py, || batch(chain, data, slice, stores))?
            } else {
                batch(chain, data, slice, stores)
            }
            .map_err(|e| to_pyerr(py, e))
        };
        match out.filter(|o| !o.is_none()) {
            Some(o) => {
                let inputs: Vec<(&str, &super::F64Array<'_>)> =
                    q.array().map(|a| ("q", a)).into_iter().collect();
                fill_out(py, o, &shape, &inputs, |s| run(s, Stores::Reused))?;
                Ok(o.clone())
            }
            None => new_output(py, &shape, |s| run(s, Stores::Fresh)),
        }
    }
}

#[pymethods]
impl PyArm {
    /// Build an arm from DH rows ``(kind, theta, d, a, alpha)`` or from general
    /// ``joints=[(kind, origin, axis), ...]`` (with ``tip=``); see ``Arm.from_dh``
    /// and ``Arm.from_joints``.
    #[new]
    #[pyo3(signature = (rows=None, *, joints=None, coupling=None, tip=None, base=None, tool=None, lower=None, upper=None, modified=None, degrees=None, name=None, length_unit=None, joint_names=None, link_names=None, visuals=None, collisions=None, velocity_limits=None, effort_limits=None, named_configurations=None, disabled_collision_pairs=None))]
    #[allow(clippy::too_many_arguments)]
    fn new<'py>(
        py: Python<'py>,
        rows: Option<&Bound<'py, PyAny>>,
        joints: Option<&Bound<'py, PyAny>>,
        coupling: Option<&Bound<'py, PyAny>>,
        tip: Option<&Bound<'py, PyAny>>,
        base: Option<&Bound<'py, PyAny>>,
        tool: Option<&Bound<'py, PyAny>>,
        lower: Option<&Bound<'py, PyAny>>,
        upper: Option<&Bound<'py, PyAny>>,
        modified: Option<&Bound<'py, PyAny>>,
        degrees: Option<&Bound<'py, PyAny>>,
        name: Option<&Bound<'py, PyAny>>,
        length_unit: Option<&Bound<'py, PyAny>>,
        joint_names: Option<&Bound<'py, PyAny>>,
        link_names: Option<&Bound<'py, PyAny>>,
        visuals: Option<&Bound<'py, PyAny>>,
        collisions: Option<&Bound<'py, PyAny>>,
        velocity_limits: Option<&Bound<'py, PyAny>>,
        effort_limits: Option<&Bound<'py, PyAny>>,
        named_configurations: Option<&Bound<'py, PyAny>>,
        disabled_collision_pairs: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Self> {
        guarded(py, || {
            let modified = arg_bool(modified, "modified", false)?;
            let degrees = arg_bool(degrees, "degrees", false)?;
            let name = arg_str(name, "name")?;
            let length_unit = arg_str(length_unit, "length_unit")?;
            let some = |o: Option<&Bound<'py, PyAny>>| o.filter(|x| !x.is_none()).cloned();
            let err = |e| to_pyerr(py, e);
            let mut mimic = Vec::new();
            if some(coupling).is_some() && some(joints).is_none() {
                return Err(py_error(
                    py,
                    "ArmDefinitionError",
                    "coupling: only general chains (joints=) take mimic joints".into(),
                ));
            }
            let chain = match (some(rows), some(joints)) {
                (Some(rows), None) => {
                    let dh = parse_rows(&rows, degrees)?;
                    if dh.is_empty() {
                        return Err(err(crate::Error::NoJoints));
                    }
                    let kinds: Vec<JointKind> = dh.iter().map(|r| r.kind).collect();
                    let lo = limits(lower, "lower", &kinds, degrees, f64::NEG_INFINITY)?;
                    let hi = limits(upper, "upper", &kinds, degrees, f64::INFINITY)?;
                    let conv = if modified {
                        Convention::Modified
                    } else {
                        Convention::Standard
                    };
                    if some(tip).is_some() {
                        return Err(py_error(
                            py,
                            "ArmDefinitionError",
                            "tip: only general chains (joints=) take a tip transform; use tool="
                                .into(),
                        ));
                    }
                    Chain::new(dh, lo, hi, conv).map_err(err)?
                }
                (None, Some(joints)) => {
                    let seq = joints.cast::<PySequence>().map_err(|_| {
                        py_error(
                            py,
                            "ArmDefinitionError",
                            "joints: expected a sequence of (kind, origin, axis)".into(),
                        )
                    })?;
                    let mut js = Vec::new();
                    for (i, item) in seq.try_iter()?.enumerate() {
                        js.push(parse_joint(&item?, i)?);
                    }
                    if js.is_empty() {
                        return Err(err(crate::Error::NoJoints));
                    }
                    let (cp, kinds) = match some(coupling) {
                        Some(c) => {
                            let (cp, kinds, m) = super::robot::parse_coupling(&c, &js)?;
                            mimic = m;
                            (cp, kinds)
                        }
                        None => {
                            let kinds: Vec<JointKind> = js.iter().map(|j| j.kind).collect();
                            let cp = (0..js.len()).map(crate::Coupling::independent).collect();
                            (cp, kinds)
                        }
                    };
                    let lo = limits(lower, "lower", &kinds, degrees, f64::NEG_INFINITY)?;
                    let hi = limits(upper, "upper", &kinds, degrees, f64::INFINITY)?;
                    let tip = match some(tip) {
                        Some(t) => pose_of(&t, "tip")?,
                        None => Pose::IDENTITY,
                    };
                    Chain::coupled(js, tip, cp, kinds, lo, hi).map_err(err)?
                }
                _ => {
                    return Err(py_error(
                        py,
                        "ArmDefinitionError",
                        "expected either DH rows or joints=, not both or neither".into(),
                    ))
                }
            };
            let mut chain = chain;
            if let Some(b) = some(base) {
                chain = chain.with_base(pose_of(&b, "base")?).map_err(err)?;
            }
            if let Some(t) = some(tool) {
                chain = chain.with_tool(pose_of(&t, "tool")?).map_err(err)?;
            }
            let n = chain.dof();
            let joint_names = match string_list(joint_names, "joint_names")? {
                Some(v) if v.len() != n => {
                    return Err(py_error(
                        py,
                        "ArmDefinitionError",
                        format!(
                            "joint_names: expected {n} names (one per joint), got {}",
                            v.len()
                        ),
                    ))
                }
                Some(v) => v,
                None => (1..=n).map(|i| format!("q{i}")).collect(),
            };
            let mut info = super::robot::InfoArgs {
                link_names,
                visuals,
                collisions,
                velocity_limits,
                effort_limits,
                named_configurations,
                disabled_collision_pairs,
            }
            .parse(py, n, chain.joint_count())?;
            info.mimic = mimic;
            Ok(PyArm {
                chain: Arc::new(chain),
                name,
                length_unit,
                joint_names,
                info: Arc::new(info),
            })
        })
    }

    /// The joints' names (the URDF joint names; ``q1`` ... ``qn`` by default).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.joint_names.clone()
    }

    /// The base transform (world <- chain base), a 4x4 array.
    #[getter]
    fn base<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        pose_to_py(py, &self.chain.base())
    }

    /// The tool transform (flange -> tool point), a 4x4 array.
    #[getter]
    fn tool<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        pose_to_py(py, &self.chain.tool())
    }

    /// The constant transform after the last joint of a general chain (the fixed
    /// links up to the URDF tip link), a 4x4 array; the identity for DH arms.
    #[getter]
    fn tip<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        pose_to_py(py, &self.chain.tip())
    }

    /// Whether the arm is described by a DH table (else by general joints).
    #[getter]
    fn is_dh(&self) -> bool {
        self.chain.dh_rows().is_some()
    }

    /// The general joints as ``(kind, origin 4x4, axis)``, base to tip (``None``
    /// for a DH arm): the origin maps the previous joint's frame to this one's, the
    /// axis is given in this joint's frame.
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyList>>> {
        let Some(js) = self.chain.joints() else {
            return Ok(None);
        };
        let items = js
            .iter()
            .map(|j| {
                Ok((
                    j.kind.letter().to_string(),
                    pose_to_py(py, &j.origin)?,
                    PyArray1::from_slice(py, &j.axis),
                ))
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Some(PyList::new(py, items)?))
    }

    /// The arm's name (free text, may be empty).
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// The unit of lengths (DH ``d``, ``a``, prismatic joints), e.g. ``"mm"``; may be empty.
    #[getter]
    fn length_unit(&self) -> &str {
        &self.length_unit
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// Joint kinds, one letter per joint: ``"R"`` revolute, ``"P"`` prismatic.
    #[getter]
    fn kinds(&self) -> String {
        self.chain.kinds()
    }

    /// Lower joint limits, shape (n,): radians (R) or length units (P).
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.chain.lower())
    }

    /// Upper joint limits, shape (n,): radians (R) or length units (P).
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.chain.upper())
    }

    /// The middle of the joint limits, shape (n,): the paper's first IK guess
    /// (``q_max / 2``). A joint bounded on one side takes that bound, an unbounded one 0.
    #[getter]
    fn qmid<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.chain.mid())
    }

    /// The DH table, shape (n, 4): columns theta [rad], d, a [length], alpha [rad].
    /// A general (URDF) arm has none: ``ArmDefinitionError``.
    #[getter]
    fn dh<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows = self.chain.dh_rows().ok_or_else(|| {
            py_error(
                py,
                "ArmDefinitionError",
                "dh: this arm is a general chain (see Arm.joints), not a DH table".into(),
            )
        })?;
        let v: Vec<Vec<f64>> = rows
            .iter()
            .map(|r| vec![r.theta, r.d, r.a, r.alpha])
            .collect();
        PyArray2::from_vec2(py, &v).map_err(|e| py_error(py, "Arm5dofError", e.to_string()))
    }

    /// Whether the arm uses the modified (Craig) DH convention.
    #[getter]
    fn modified(&self) -> bool {
        self.chain.dh_rows().is_some() && self.chain.convention() == Convention::Modified
    }

    fn __repr__(&self) -> String {
        let c = &*self.chain;
        let model = match (c.dh_rows(), c.convention()) {
            (None, _) => "general",
            (Some(_), Convention::Standard) => "standard DH",
            (Some(_), Convention::Modified) => "modified DH",
        };
        let mut s = format!(
            "Arm(name={:?}, dof={}, kinds='{}', model='{model}', length_unit={:?}{}{})",
            self.name,
            c.dof(),
            c.kinds(),
            self.length_unit,
            if c.base() == Pose::IDENTITY {
                ""
            } else {
                ", base=..."
            },
            if c.tool() == Pose::IDENTITY {
                ""
            } else {
                ", tool=..."
            },
        );
        let limits = |i: usize| match c.joint_kinds()[i] {
            JointKind::Revolute => (c.lower()[i] / DEG, c.upper()[i] / DEG, "deg"),
            JointKind::Prismatic => (c.lower()[i], c.upper()[i], ""),
        };
        if let Some(rows) = c.dh_rows() {
            s.push_str("\n  joint kind  theta[deg]           d           a  alpha[deg]       lower       upper");
            for (i, r) in rows.iter().enumerate() {
                let (lo, hi, unit) = limits(i);
                s.push_str(&format!(
                    "\n  {:>5} {:>4} {:>11.4} {:>11.4} {:>11.4} {:>11.4} {:>11.4} {:>11.4} {unit}",
                    i + 1,
                    r.kind.letter(),
                    r.theta / DEG,
                    r.d,
                    r.a,
                    r.alpha / DEG,
                    lo,
                    hi
                ));
            }
        } else {
            s.push_str(
                "\n  joint                kind          axis (joint frame)       lower       upper",
            );
            for (k, j) in c.joints().unwrap_or(&[]).iter().enumerate() {
                let mimic = self.info.mimic.iter().find(|m| m.index == k);
                let i = c.coupling().map_or(k, |cp| cp[k].source);
                let (name, limits) = match mimic {
                    // a mimic joint: how it follows its independent joint
                    Some(m) => (
                        &m.name,
                        format!(
                            "= {} * {} + {}",
                            m.multiplier, self.joint_names[m.source], m.offset
                        ),
                    ),
                    None => {
                        let (lo, hi, unit) = limits(i);
                        (
                            &self.joint_names[i],
                            format!("{lo:>11.4} {hi:>11.4} {unit}"),
                        )
                    }
                };
                let name: String = name.chars().take(20).collect();
                s.push_str(&format!(
                    "\n  {name:<20} {:>4} {:>7.3} {:>7.3} {:>7.3} {limits}",
                    j.kind.letter(),
                    j.axis[0],
                    j.axis[1],
                    j.axis[2],
                ));
            }
        }
        s
    }

    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        let c = &*self.chain;
        let kwargs = PyDict::new(py);
        let args = match (c.dh_rows(), c.joints()) {
            (Some(rows), _) => {
                let rows: Vec<(String, f64, f64, f64, f64)> = rows
                    .iter()
                    .map(|r| (r.kind.letter().to_string(), r.theta, r.d, r.a, r.alpha))
                    .collect();
                kwargs.set_item("modified", self.modified())?;
                PyTuple::new(py, [rows])?
            }
            (None, joints) => {
                kwargs.set_item("joints", joint_list(joints.unwrap_or(&[])))?;
                if c.has_coupling() || !self.info.mimic.is_empty() {
                    kwargs.set_item("coupling", super::robot::coupling_list(c, &self.info))?;
                }
                kwargs.set_item("tip", matrix_list(&c.tip()))?;
                PyTuple::empty(py)
            }
        };
        kwargs.set_item("lower", self.lower(py))?;
        kwargs.set_item("upper", self.upper(py))?;
        kwargs.set_item("name", &self.name)?;
        kwargs.set_item("length_unit", &self.length_unit)?;
        kwargs.set_item("joint_names", &self.joint_names)?;
        kwargs.set_item("base", matrix_list(&c.base()))?;
        kwargs.set_item("tool", matrix_list(&c.tool()))?;
        super::robot::info_kwargs(py, &self.info, &kwargs)?;
        Ok((args, kwargs))
    }

    /// Tool pose in the world frame: ``base @ A_1(q_1) ... A_n(q_n) @ tool``.
    ///
    /// ``fk`` and ``position`` check a batch's finiteness inside the parallel kernel:
    /// when ``q`` holds a NaN or infinity the error is raised after the batch ran,
    /// and ``out`` may then be partly written.
    ///
    /// Args:
    ///     q: joint values, shape (n,) or (N, n), radians / length units, any
    ///         finite values.
    ///     out: a C-contiguous float64 array of the result's shape to write into
    ///         and return, so that a loop over batches allocates (and page-faults)
    ///         nothing (every FK call takes one); ``None``: a new array.
    ///
    /// Returns:
    ///     (4, 4) or (N, 4, 4) homogeneous transforms (length units).
    ///
    /// Raises:
    ///     InputError: ``q`` of the wrong shape or not finite, or ``out`` of the
    ///         wrong shape, type or layout.
    #[pyo3(signature = (q, *, out=None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guarded(py, || {
            let rows = rows_for_checked_batch(q, "q", self.chain.dof())?;
            self.compute(py, &rows, &[4, 4], out, |c, d, o, stores| {
                c.fk_batch_checked_with(d, o, "q", stores)
            })
        })
    }

    /// Every frame in the world frame: T_0 = base, T_i the frame of joint i (the DH
    /// frame, or the URDF child link of joint i), T_n the tool pose (as ``fk``).
    ///
    /// Args:
    ///     q: joint values, shape (n,) or (N, n), radians / length units.
    ///     out: a C-contiguous float64 array of the result's shape to write into
    ///         and return (as for ``fk``); ``None``: a new array.
    ///
    /// Returns:
    ///     (n+1, 4, 4) or (N, n+1, 4, 4) homogeneous transforms (length units).
    #[pyo3(signature = (q, *, out=None))]
    fn fk_frames<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guarded(py, || {
            let rows = self.rows(q)?;
            let m = self.chain.joint_count();
            self.compute(py, &rows, &[m + 1, 4, 4], out, |c, d, o, _| {
                c.frames_batch(d, o);
                Ok(())
            })
        })
    }

    /// Tool position only (world frame).
    ///
    /// Args:
    ///     q: joint values, shape (n,) or (N, n), radians / length units.
    ///     out: a C-contiguous float64 array of the result's shape to write into
    ///         and return (as for ``fk``); ``None``: a new array.
    ///
    /// Returns:
    ///     (3,) or (N, 3) positions, length units.
    #[pyo3(signature = (q, *, out=None))]
    fn position<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guarded(py, || {
            let rows = rows_for_checked_batch(q, "q", self.chain.dof())?;
            self.compute(py, &rows, &[3], out, |c, d, o, _| {
                c.position_batch_checked(d, o, "q")
            })
        })
    }

    /// Geometric Jacobian at the tool point in the world frame.
    ///
    /// Args:
    ///     q: joint values, shape (n,) or (N, n), radians / length units.
    ///     out: a C-contiguous float64 array of the result's shape to write into
    ///         and return (as for ``fk``); ``None``: a new array.
    ///
    /// Returns:
    ///     (6, n) or (N, 6, n): rows are the linear velocity (length units per
    ///     joint unit) then the angular velocity (rad per joint unit).
    #[pyo3(signature = (q, *, out=None))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guarded(py, || {
            let rows = self.rows(q)?;
            let n = self.chain.dof();
            self.compute(py, &rows, &[6, n], out, |c, d, o, _| {
                c.jacobian_batch(d, o);
                Ok(())
            })
        })
    }

    /// Whether each configuration lies within the joint limits (inclusive).
    ///
    /// Args:
    ///     q: joint values, shape (n,) or (N, n), radians / length units.
    ///     tol: the limits widened by this on both sides (>= 0; radians / length
    ///         units); ``None``: 0.
    ///
    /// Returns:
    ///     A bool for one configuration, a (N,) bool array for a batch.
    #[pyo3(signature = (q, *, tol=None))]
    fn within_limits<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        tol: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let tol = arg_f64(tol, "tol", 0.0)?;
        if !(tol >= 0.0 && tol.is_finite()) {
            return Err(py_error(
                py,
                "InputError",
                format!("tol: expected a finite number >= 0, got {tol}"),
            ));
        }
        guarded(py, || {
            let rows = self.rows(q)?;
            let data = rows.data();
            let c = &*self.chain;
            match rows.rows {
                None => Ok(pyo3::types::PyBool::new(py, c.within_limits(data, tol))
                    .to_owned()
                    .into_any()),
                Some(nrows) => {
                    let mut out = try_filled(nrows, false, "within_limits: the result")
                        .map_err(|e| to_pyerr(py, e))?;
                    c.within_limits_batch(data, tol, &mut out);
                    Ok(PyArray1::from_vec(py, out).into_any())
                }
            }
        })
    }
}
