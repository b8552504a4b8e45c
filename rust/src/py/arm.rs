//! The `Arm` class: construction, read-only properties, forward kinematics.

use super::{
    fill_out, new_output, py_error, revolute_degrees_to_radians, rows_of, to_pyerr, vector_of,
    Rows, DEG, DETACH_ROWS,
};

use crate::dh::{Chain, Convention, DhRow, JointKind};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PySequence, PyTuple};
use std::sync::Arc;

/// A serial DH chain of revolute and prismatic joints with joint limits.
///
/// Immutable and safe to share between threads. Built by `Arm.from_dh`,
/// `Arm.from_toml` or `arm5dof.paper_arm()`.
#[pyclass(module = "arm5dof._core", name = "Arm", subclass, frozen, eq)]
#[derive(PartialEq)]
pub struct PyArm {
    pub(crate) chain: Arc<Chain>,
    name: String,
    length_unit: String,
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
            num[k] = item.extract::<f64>().map_err(|_| {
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
    rows: &[DhRow],
    degrees: bool,
    default: f64,
) -> PyResult<Vec<f64>> {
    let n = rows.len();
    match obj {
        None => Ok(vec![default; n]),
        Some(o) if o.is_none() => Ok(vec![default; n]),
        Some(o) => {
            let mut v = vector_of(o, name, n, true)?;
            if degrees {
                revolute_degrees_to_radians(&mut v, rows);
            }
            Ok(v)
        }
    }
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
        batch: impl Fn(&Chain, &[f64], &mut [f64]) + Send + Sync,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut shape: Vec<usize> = Vec::with_capacity(inner.len() + 1);
        if let Some(n) = q.rows {
            shape.push(n);
        }
        shape.extend_from_slice(inner);
        let chain = &*self.chain;
        let data = q.data();
        let run = |slice: &mut [f64]| {
            if q.count() >= DETACH_ROWS {
                py.detach(|| batch(chain, data, slice));
            } else {
                batch(chain, data, slice);
            }
        };
        match out.filter(|o| !o.is_none()) {
            Some(o) => {
                fill_out(py, o, &shape, run)?;
                Ok(o.clone())
            }
            None => new_output(py, &shape, |slice| {
                run(slice);
                Ok(())
            }),
        }
    }
}

#[pymethods]
impl PyArm {
    /// Build an arm from DH rows ``(kind, theta, d, a, alpha)``; see ``Arm.from_dh``.
    #[new]
    #[pyo3(signature = (rows, *, lower=None, upper=None, modified=false, degrees=false, name=None, length_unit=None))]
    fn new(
        rows: &Bound<'_, PyAny>,
        lower: Option<&Bound<'_, PyAny>>,
        upper: Option<&Bound<'_, PyAny>>,
        modified: bool,
        degrees: bool,
        name: Option<String>,
        length_unit: Option<String>,
    ) -> PyResult<Self> {
        let py = rows.py();
        let dh = parse_rows(rows, degrees)?;
        if dh.is_empty() {
            return Err(to_pyerr(py, crate::Error::NoJoints));
        }
        let lo = limits(lower, "lower", &dh, degrees, f64::NEG_INFINITY)?;
        let hi = limits(upper, "upper", &dh, degrees, f64::INFINITY)?;
        let conv = if modified {
            Convention::Modified
        } else {
            Convention::Standard
        };
        let chain = Chain::new(dh, lo, hi, conv).map_err(|e| to_pyerr(py, e))?;
        Ok(PyArm {
            chain: Arc::new(chain),
            name: name.unwrap_or_default(),
            length_unit: length_unit.unwrap_or_default(),
        })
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
    #[getter]
    fn dh<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v: Vec<Vec<f64>> = self
            .chain
            .rows()
            .iter()
            .map(|r| vec![r.theta, r.d, r.a, r.alpha])
            .collect();
        PyArray2::from_vec2(py, &v).map_err(|e| py_error(py, "Arm5dofError", e.to_string()))
    }

    /// Whether the arm uses the modified (Craig) DH convention.
    #[getter]
    fn modified(&self) -> bool {
        self.chain.convention() == Convention::Modified
    }

    fn __repr__(&self) -> String {
        let c = &*self.chain;
        let conv = match c.convention() {
            Convention::Standard => "standard",
            Convention::Modified => "modified",
        };
        let mut s = format!(
            "Arm(name={:?}, dof={}, kinds='{}', convention='{conv}', length_unit={:?})\n  joint kind  theta[deg]           d           a  alpha[deg]       lower       upper",
            self.name,
            c.dof(),
            c.kinds(),
            self.length_unit
        );
        for (i, r) in c.rows().iter().enumerate() {
            let (lo, hi, unit) = match r.kind {
                JointKind::Revolute => (c.lower()[i] / DEG, c.upper()[i] / DEG, "deg"),
                JointKind::Prismatic => (c.lower()[i], c.upper()[i], ""),
            };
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
        s
    }

    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        let rows: Vec<(String, f64, f64, f64, f64)> = self
            .chain
            .rows()
            .iter()
            .map(|r| (r.kind.letter().to_string(), r.theta, r.d, r.a, r.alpha))
            .collect();
        let kwargs = PyDict::new(py);
        kwargs.set_item("lower", self.lower(py))?;
        kwargs.set_item("upper", self.upper(py))?;
        kwargs.set_item("modified", self.modified())?;
        kwargs.set_item("name", &self.name)?;
        kwargs.set_item("length_unit", &self.length_unit)?;
        Ok((PyTuple::new(py, [rows])?, kwargs))
    }

    /// Tool pose T_n in the base frame.
    ///
    /// ``q``: shape (n,) or (N, n), radians / length units, any finite values.
    /// Returns (4, 4) or (N, 4, 4) homogeneous transforms (length units).
    ///
    /// Every FK call takes ``out=``: a C-contiguous float64 array of the result's
    /// shape to write into and return, so that a loop over batches allocates (and
    /// page-faults) nothing.
    #[pyo3(signature = (q, *, out=None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let rows = self.rows(q)?;
        self.compute(py, &rows, &[4, 4], out, |c, d, o| c.fk_batch(d, o))
    }

    /// Every frame T_0 = I, T_1, ..., T_n: (n+1, 4, 4) or (N, n+1, 4, 4).
    #[pyo3(signature = (q, *, out=None))]
    fn fk_frames<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let rows = self.rows(q)?;
        let n = self.chain.dof();
        self.compute(py, &rows, &[n + 1, 4, 4], out, |c, d, o| {
            c.frames_batch(d, o)
        })
    }

    /// Tool position only: (3,) or (N, 3), length units.
    #[pyo3(signature = (q, *, out=None))]
    fn position<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let rows = self.rows(q)?;
        self.compute(py, &rows, &[3], out, |c, d, o| c.position_batch(d, o))
    }

    /// Geometric Jacobian in the base frame: (6, n) or (N, 6, n); rows are the
    /// linear velocity (length units per joint unit) then the angular velocity.
    #[pyo3(signature = (q, *, out=None))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let rows = self.rows(q)?;
        let n = self.chain.dof();
        self.compute(py, &rows, &[6, n], out, |c, d, o| c.jacobian_batch(d, o))
    }

    /// Whether each configuration lies within the joint limits (inclusive, widened
    /// by ``tol`` on both sides): bool or (N,) bool array.
    #[pyo3(signature = (q, *, tol=0.0))]
    fn within_limits<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        tol: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        if !(tol >= 0.0 && tol.is_finite()) {
            return Err(py_error(
                py,
                "InputError",
                format!("tol: expected a finite number >= 0, got {tol}"),
            ));
        }
        let rows = self.rows(q)?;
        let data = rows.data();
        let c = &*self.chain;
        match rows.rows {
            None => Ok(pyo3::types::PyBool::new(py, c.within_limits(data, tol))
                .to_owned()
                .into_any()),
            Some(nrows) => {
                let mut out = vec![false; nrows];
                c.within_limits_batch(data, tol, &mut out);
                Ok(PyArray1::from_vec(py, out).into_any())
            }
        }
    }
}
