//! Inverse kinematics bindings: `Arm.ik`, `Arm.ik_solutions`, `Arm.ik_path`,
//! `Arm.ik_batch` and their result classes. Arguments are converted here (the
//! tuning keywords once, by [`options`]); checks and the solver are `crate::ik`.

use super::arm::PyArm;
use super::collide::checker_args;
use super::{
    arg_bool, arg_f64, arg_u64, as_f64, between, check_memory, guarded, py_error, release,
    shape_str, to_pyerr, tuple_of, vector_of, with_progress,
};
use crate::alloc::{try_filled, try_with_capacity};
use crate::ik::{
    analytic, batch_bytes, IkOptions, IkReport, JumpDetector, MaskFrame, Method, Reason, Target,
};
use crate::model::Chain;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};

/// The result of ``Arm.ik``: configuration, success flag, honest errors, reason.
///
/// ``q`` always lies inside the joint limits, also when ``success`` is False (then
/// it is the best configuration found, ``position_error`` the remaining distance).
/// Errors are recomputed by forward kinematics of ``q``. Frozen; ``q`` is a
/// read-only array; ``bool(result)`` is ``result.success``.
#[pyclass(module = "arm5dof._core", name = "IKResult", frozen)]
pub struct PyIkResult {
    /// Joint values, shape (n,), inside the limits: radians (R) / length units (P).
    #[pyo3(get)]
    q: Py<PyArray1<f64>>,
    /// Whether the position (and orientation) tolerances were met; with a ``mask``,
    /// whether the masked components meet them.
    #[pyo3(get)]
    success: bool,
    /// ``‖p(q) − target‖`` from forward kinematics of ``q``, length units.
    #[pyo3(get)]
    position_error: f64,
    /// Rotation angle between the tool and target orientations (rad), or ``None``
    /// for a position target.
    #[pyo3(get)]
    orientation_error: Option<f64>,
    /// Norm of the residual the solver minimised, at ``q`` (from FK): equal to
    /// ``position_error`` for a position target; ``sqrt(w_p^2 |dp|^2 + w_o^2
    /// (2 sin(theta/2))^2)`` for a pose with ``weights``; ``|diag(mask) e|`` with a
    /// ``mask`` (``e`` = position error and rotation vector, base frame).
    #[pyo3(get)]
    task_error: f64,
    /// Trial evaluations summed over all attempts.
    #[pyo3(get)]
    iterations: usize,
    /// Restarts used (0 when the first attempt converged). The first restart starts
    /// from the end of the first attempt with joints near a limit put on it, the
    /// others from a seeded quasi-random (Halton) sequence over the joint box.
    #[pyo3(get)]
    restarts: usize,
    reason: Reason,
    method: Method,
    /// Whether ``q`` is a closed-form branch at a singular pose: one
    /// representative of a continuum of solutions (the free angle 0); False for
    /// the numeric solver.
    #[pyo3(get)]
    singular: bool,
}

#[pymethods]
impl PyIkResult {
    /// Why the solve stopped: one of the reasons listed in ``Arm.ik``'s docstring.
    #[getter]
    fn reason(&self) -> &'static str {
        self.reason.as_str()
    }
    /// Which solver answered: ``"analytic"`` (a closed-form branch, see
    /// ``Arm.ik_method``) or ``"numeric"``.
    #[getter]
    fn method(&self) -> &'static str {
        self.method.as_str()
    }
    fn __bool__(&self) -> bool {
        self.success
    }
    fn __repr__(&self, py: Python<'_>) -> String {
        let q = self.q.bind(py);
        let qs = match q.try_readonly() {
            Ok(a) => a
                .as_slice()
                .map(|s| {
                    s.iter()
                        .map(|x| format!("{x:.6}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                })
                .unwrap_or_default(),
            Err(_) => String::new(),
        };
        let oe = match self.orientation_error {
            Some(v) => format!("{v:.3e}"),
            None => "None".into(),
        };
        format!(
            "IKResult(success={}, reason='{}', method='{}', position_error={:.3e}, orientation_error={oe}, task_error={:.3e}, iterations={}, restarts={}, q=[{qs}])",
            if self.success { "True" } else { "False" },
            self.reason.as_str(),
            self.method.as_str(),
            self.position_error,
            self.task_error,
            self.iterations,
            self.restarts
        )
    }
}

/// Per-target result arrays of ``Arm.ik_batch`` (and the common part of a path).
///
/// Arrays are read-only; row k is what ``Arm.ik`` returns for target k.
#[pyclass(module = "arm5dof._core", name = "IKBatchResult", frozen, subclass)]
pub struct PyIkBatchResult {
    /// Joint values, shape (N, n), every row inside the limits.
    #[pyo3(get)]
    q: Py<PyAny>,
    /// Whether each target met the tolerances, shape (N,) bool.
    #[pyo3(get)]
    success: Py<PyAny>,
    /// ``‖p(q) − target‖`` per target, shape (N,), length units.
    #[pyo3(get)]
    position_error: Py<PyAny>,
    /// Rotation angle to the target orientation per target, shape (N,), rad; ``None``
    /// for position targets.
    #[pyo3(get)]
    orientation_error: Option<Py<PyAny>>,
    /// Norm of the minimised residual per target (see ``IKResult.task_error``),
    /// shape (N,).
    #[pyo3(get)]
    task_error: Py<PyAny>,
    /// Trial evaluations per target, shape (N,) int64.
    #[pyo3(get)]
    iterations: Py<PyAny>,
    /// Restarts used per target, shape (N,) int64.
    #[pyo3(get)]
    restarts: Py<PyAny>,
    /// Reason per target (see ``IKResult.reason``), a tuple of N strings.
    #[pyo3(get)]
    reason: Py<PyTuple>,
    /// Solver per target (see ``IKResult.method``), a tuple of N strings.
    #[pyo3(get)]
    method: Py<PyTuple>,
    /// Per target, whether ``q`` is a singular closed-form branch (see
    /// ``IKResult.singular``), shape (N,) bool.
    #[pyo3(get)]
    singular: Py<PyAny>,
    count: usize,
}

#[pymethods]
impl PyIkBatchResult {
    fn __len__(&self) -> usize {
        self.count
    }
    fn __repr__(&self, py: Python<'_>) -> String {
        let ok = self
            .success
            .bind(py)
            .cast::<PyArray1<bool>>()
            .ok()
            .and_then(|a| {
                a.try_readonly()
                    .ok()
                    .map(|r| r.as_array().iter().filter(|x| **x).count())
            })
            .unwrap_or(0);
        let max_err = self
            .position_error
            .bind(py)
            .cast::<PyArray1<f64>>()
            .ok()
            .and_then(|a| {
                a.try_readonly()
                    .ok()
                    .map(|r| r.as_array().iter().fold(0.0f64, |m, x| m.max(*x)))
            })
            .unwrap_or(f64::NAN);
        format!(
            "IKBatchResult(n={}, success={ok}/{}, max_position_error={max_err:.3e})",
            self.count, self.count
        )
    }
}

/// The result of `Arm.ik_path`: the batch arrays plus the jump detector.
#[pyclass(module = "arm5dof._core", name = "IKPathResult", frozen, extends = PyIkBatchResult)]
pub struct PyIkPathResult {
    /// ``q[k] − q[k−1]`` per point, shape (N, n); row 0 is ``q[0] − q0``.
    #[pyo3(get)]
    joint_step: Py<PyAny>,
    /// Largest joint step per point, each joint's step divided by its span (limit
    /// range; 2π for an unbounded revolute joint), shape (N,); 0 for the first point.
    #[pyo3(get)]
    max_joint_step: Py<PyAny>,
    /// Points whose ``max_joint_step`` exceeds ``jump_tol``, shape (N,) bool: the
    /// path leapt between IK branches there.
    #[pyo3(get)]
    jump: Py<PyAny>,
    /// The bound of the jump detector (fraction of each joint's span).
    #[pyo3(get)]
    jump_tol: f64,
}

#[pymethods]
impl PyIkPathResult {
    fn __repr__(slf: PyRef<'_, Self>) -> String {
        let py = slf.py();
        let jumps = slf
            .jump
            .bind(py)
            .cast::<PyArray1<bool>>()
            .ok()
            .and_then(|a| {
                a.try_readonly()
                    .ok()
                    .map(|r| r.as_array().iter().filter(|x| **x).count())
            })
            .unwrap_or(0);
        let base = slf.as_super().__repr__(py);
        let inner = base
            .strip_prefix("IKBatchResult(")
            .and_then(|s| s.strip_suffix(')'))
            .unwrap_or("");
        format!(
            "IKPathResult({inner}, jumps={jumps}, jump_tol={})",
            slf.jump_tol
        )
    }
}

fn input_error(py: Python<'_>, msg: String) -> PyErr {
    py_error(py, "InputError", msg)
}

/// Converts one target: (3,) position or (4, 4) pose (a pose is built by the core's
/// checked `Target::from_matrix`; a position's values are checked by the solver's
/// entry points, `Chain::ik` and the others).
fn parse_target(obj: &Bound<'_, PyAny>) -> PyResult<Target> {
    let py = obj.py();
    let arr = as_f64(obj, "target")?;
    let shape = arr.shape();
    let data = arr.data();
    match shape {
        [3] => Ok(Target::Position([data[0], data[1], data[2]])),
        [4, 4] => Target::from_matrix(data, "target", None).map_err(|e| to_pyerr(py, e)),
        s => Err(input_error(
            py,
            format!(
                "target: expected shape (3,) (a position) or (4, 4) (a pose), got {}",
                shape_str(s)
            ),
        )),
    }
}

/// Converts N targets: (N, 3) positions or (N, 4, 4) poses (see [`parse_target`]).
fn parse_targets(obj: &Bound<'_, PyAny>) -> PyResult<(Vec<Target>, bool)> {
    let py = obj.py();
    let arr = as_f64(obj, "targets")?;
    let shape = arr.shape().to_vec();
    let data = arr.data();
    let err = |e| to_pyerr(py, e);
    match shape.as_slice() {
        [count, 3] => {
            let mut out = try_with_capacity(*count, "targets: the positions").map_err(err)?;
            out.extend(
                data.chunks_exact(3)
                    .map(|p| Target::Position([p[0], p[1], p[2]])),
            );
            Ok((out, false))
        }
        [count, 4, 4] => {
            let mut out = try_with_capacity(*count, "targets: the poses").map_err(err)?;
            for (k, m) in data.chunks_exact(16).enumerate() {
                out.push(Target::from_matrix(m, "targets", Some(k)).map_err(err)?);
            }
            Ok((out, true))
        }
        s => Err(input_error(
            py,
            format!(
                "targets: expected shape (N, 3) (positions) or (N, 4, 4) (poses), got {}",
                shape_str(s)
            ),
        )),
    }
}

/// The tuning keywords of the IK calls (`**options`), converted once into the
/// core's [`IkOptions`] over the defaults for `chain` ([`IkOptions::for_chain`]);
/// unknown names are a `TypeError`. Only conversion happens here: ranges and
/// combinations are checked by [`IkOptions::validate`] and the solver entry points.
fn options(
    py: Python<'_>,
    chain: &Chain,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<IkOptions> {
    let mut o = IkOptions::for_chain(chain);
    let Some(kw) = kwargs else {
        return Ok(o);
    };
    for (key, v) in kw.iter() {
        let key: String = key.extract()?;
        match key.as_str() {
            "tol" => o.tol = arg_f64(Some(&v), "tol", o.tol)?,
            "orientation_tol" => {
                o.orientation_tol = arg_f64(Some(&v), "orientation_tol", o.orientation_tol)?
            }
            "step_tol" => o.step_tol = arg_f64(Some(&v), "step_tol", o.step_tol)?,
            "max_iter" => o.max_iter = count_arg(&v, "max_iter", o.max_iter)?,
            "restarts" => o.restarts = count_arg(&v, "restarts", o.restarts)?,
            "unreachable_patience" => {
                o.unreachable_patience =
                    count_arg(&v, "unreachable_patience", o.unreachable_patience)?
            }
            "seed" => o.seed = arg_u64(Some(&v), "seed", 0, u64::MAX, o.seed)?,
            "timeout" if v.is_none() => {}
            "timeout" => o.timeout = Some(arg_f64(Some(&v), "timeout", f64::NAN)?),
            "weights" if v.is_none() => {}
            "weights" => {
                let w = vector_of(&v, "weights", 2, false)?;
                o.weights = [w[0], w[1]];
            }
            "mask" if v.is_none() => {}
            "mask" => {
                let m = vector_of(&v, "mask", 6, false)?;
                o.mask = Some([m[0], m[1], m[2], m[3], m[4], m[5]]);
            }
            "method" => o.method = method_arg(&v, "method")?,
            "mask_frame" => {
                let name: String = v.extract().map_err(|_| {
                    py_error(
                        py,
                        "InputTypeError",
                        "mask_frame: expected \"base\" or \"target\"".into(),
                    )
                })?;
                o.mask_frame = MaskFrame::parse(&name).map_err(|e| to_pyerr(py, e))?;
            }
            other => {
                return Err(py_error(
                    py,
                    "InputTypeError",
                    format!(
                        "unexpected keyword argument '{other}'; the IK options are {}",
                        OPTION_NAMES.join(", ")
                    ),
                ))
            }
        }
    }
    Ok(o)
}

/// The solver named by the argument `arg` (`method`, a capability map's
/// `ik_method`): a string, read by [`Method::parse`].
pub(crate) fn method_arg(v: &Bound<'_, PyAny>, arg: &'static str) -> PyResult<Method> {
    let py = v.py();
    if !v.is_instance_of::<PyString>() {
        let got = v.get_type().name().map(|n| n.to_string());
        return Err(py_error(
            py,
            "InputTypeError",
            format!(
                "{arg}: expected \"numeric\", \"analytic\" or \"auto\", got {}",
                got.as_deref().unwrap_or("an object")
            ),
        ));
    }
    Method::parse(arg, &v.extract::<String>()?).map_err(|e| to_pyerr(py, e))
}

/// The keyword names [`options`] accepts.
const OPTION_NAMES: [&str; 12] = [
    "method",
    "tol",
    "orientation_tol",
    "step_tol",
    "max_iter",
    "restarts",
    "seed",
    "weights",
    "mask",
    "mask_frame",
    "unreachable_patience",
    "timeout",
];

/// A count argument (`>= 0`, its upper range checked by the core); `None` keeps
/// the default.
fn count_arg(v: &Bound<'_, PyAny>, name: &str, default: usize) -> PyResult<usize> {
    count_arg_opt(Some(v), name, default)
}

/// [`count_arg`] of an optional argument.
fn count_arg_opt(v: Option<&Bound<'_, PyAny>>, name: &str, default: usize) -> PyResult<usize> {
    let k = arg_u64(v, name, 0, usize::MAX as u64, default as u64)?;
    Ok(usize::try_from(k).unwrap_or(usize::MAX))
}

/// `q0` as a vector of the chain's length, or `None` (the core checks its values).
fn start_arg(chain: &Chain, q0: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<f64>>> {
    match q0 {
        Some(o) if !o.is_none() => Ok(Some(vector_of(o, "q0", chain.dof(), false)?)),
        _ => Ok(None),
    }
}

fn readonly_1d<'py, T: numpy::Element>(py: Python<'py>, v: Vec<T>) -> Bound<'py, PyArray1<T>> {
    let a = PyArray1::from_vec(py, v);
    if let Ok(rw) = a.try_readwrite() {
        drop(rw.make_nonwriteable());
    }
    a
}

fn readonly_2d<'py>(
    py: Python<'py>,
    v: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let a = PyArray1::from_vec(py, v).reshape([rows, cols])?;
    if let Ok(rw) = a.try_readwrite() {
        drop(rw.make_nonwriteable());
    }
    Ok(a)
}

/// `name(r)` of every report as a tuple of Python strings, one string object per
/// distinct name shared by every report that has it (not one new object a
/// target).
fn str_tuple<'py>(
    py: Python<'py>,
    reps: &[IkReport],
    name: impl Fn(&IkReport) -> &'static str,
) -> PyResult<Bound<'py, PyTuple>> {
    let mut made: Vec<(&'static str, Bound<'py, PyAny>)> = Vec::new();
    let mut out = try_with_capacity(reps.len(), "reason").map_err(|e| to_pyerr(py, e))?;
    for r in reps {
        let key = name(r);
        let s = match made.iter().find(|(k, _)| *k == key) {
            Some((_, s)) => s.clone(),
            None => {
                let s = PyString::new(py, key).into_any();
                made.push((key, s.clone()));
                s
            }
        };
        out.push(s);
    }
    tuple_of(py, out)
}

/// `field(r)` of every report, in a vector that reports a failed allocation.
fn column<T>(
    py: Python<'_>,
    reps: &[IkReport],
    field: impl Fn(&IkReport) -> T,
) -> PyResult<Vec<T>> {
    let mut v = try_with_capacity(reps.len(), "the result").map_err(|e| to_pyerr(py, e))?;
    v.extend(reps.iter().map(field));
    Ok(v)
}

fn batch_result(
    py: Python<'_>,
    n: usize,
    q: Vec<f64>,
    reps: &[IkReport],
    pose: bool,
) -> PyResult<PyIkBatchResult> {
    let count = reps.len();
    let array = |v| readonly_1d(py, v).into_any().unbind();
    let int_array = |v| readonly_1d::<i64>(py, v).into_any().unbind();
    Ok(PyIkBatchResult {
        q: readonly_2d(py, q, count, n)?.into_any().unbind(),
        success: readonly_1d(py, column(py, reps, |r| r.success)?)
            .into_any()
            .unbind(),
        position_error: array(column(py, reps, |r| r.position_error)?),
        orientation_error: if pose {
            Some(array(column(py, reps, |r| r.orientation_error)?))
        } else {
            None
        },
        task_error: array(column(py, reps, |r| r.task_error)?),
        iterations: int_array(column(py, reps, |r| r.iterations as i64)?),
        restarts: int_array(column(py, reps, |r| r.restarts as i64)?),
        reason: str_tuple(py, reps, |r| r.reason.as_str())?.unbind(),
        method: str_tuple(py, reps, |r| r.method.as_str())?.unbind(),
        singular: readonly_1d(py, column(py, reps, |r| r.singular)?)
            .into_any()
            .unbind(),
        count,
    })
}

const EMPTY_REPORT: IkReport = IkReport {
    success: false,
    position_error: f64::NAN,
    orientation_error: f64::NAN,
    task_error: f64::NAN,
    iterations: 0,
    restarts: 0,
    reason: Reason::IterationLimit,
    method: Method::Numeric,
    singular: false,
};

#[pymethods]
impl PyArm {
    /// Joint-limit-bounded inverse kinematics of one target (paper, eqs. 2-4).
    ///
    /// Bounded Levenberg-Marquardt (projected steps with an active set, Nielsen
    /// damping): every iterate, and the returned ``q``, lies inside the joint limits
    /// exactly; no joint is ever wrapped. Not converging is a result, not an error.
    /// Ctrl-C interrupts the restarts (``KeyboardInterrupt``).
    ///
    /// An arm with a closed-form decomposition (``Arm.ik_method``: a 6-joint arm
    /// with a spherical wrist or three parallel axes, a 7-joint arm with one joint
    /// locked) solves a (4, 4) pose target in closed form first: the branch inside
    /// the limits nearest ``q0``, polished by Newton steps and checked by forward
    /// kinematics against the tolerances; the numeric solver runs only when no
    /// branch does (``method="auto"``).
    ///
    /// Args:
    ///     target: a position, shape (3,), length units (the paper's problem), or a
    ///         homogeneous tool pose, shape (4, 4), solved as weighted least squares
    ///         of position and orientation (for a 5-joint arm a pose is in general
    ///         not reachable: the weighted optimum is returned with
    ///         ``success=False`` and its errors).
    ///     q0: start, shape (n,), inside the limits; ``None``: the middle of the
    ///         limits (the paper's ``q_max / 2``).
    ///     tol: position tolerance, length units, applied as given; success means
    ///         ``position_error <= tol`` (and ``orientation_error <= orientation_tol``
    ///         for poses; with a ``mask``, the masked components instead).
    ///         Default (``None``): 1e-9, or 1e-13 times the arm's length scale
    ///         (its reach bound) for arms larger than 10,000 length units, where
    ///         1e-9 would be below the rounding of the kinematics
    ///         (``ik_defaults(arm)["tol"]``).
    ///     max_iter: trial evaluations per attempt (>= 1).
    ///     restarts: attempts after a failed first attempt (>= 0): the first from
    ///         the end of the first attempt with joints near a limit put on it, the
    ///         others from a seeded quasi-random (shifted Halton) sequence over the
    ///         joint box; joints with an infinite limit are sampled from one turn
    ///         (R) or a reach length (P) next to it.
    ///     seed: seed of the restart sequence (>= 0); the same stream is used for
    ///         every target, so a result depends only on target, start, options.
    ///     timeout: wall-clock budget of one solve, seconds (> 0), checked before
    ///         every restart and every few iterations of an attempt: when it runs
    ///         out the best configuration so far is returned (reason
    ///         ``"timeout"``). A budget longer than the clock can represent
    ///         (``inf``, ``1e300``) never runs out. ``None`` (default): only
    ///         ``restarts`` bounds the work and the result is deterministic.
    ///     weights: ``(w_position, w_orientation)`` for (4, 4) pose targets only:
    ///         cost ``w_p^2 |dp|^2 + w_o^2 (2 sin(theta/2))^2`` (theta: rotation
    ///         angle to the target). Default ``(1, 1)``: 1 radian weighs as 1 length
    ///         unit. Each 0 or in [1e-100, 1e100]. Exclusive with ``mask``.
    ///     mask: 6 non-negative weights of the task axes ``[x, y, z, rx, ry, rz]``
    ///         (as Robotics Toolbox's ``mask``), each 0 or in [1e-100, 1e100]; 0
    ///         frees an axis, 1 keeps it, other values weigh it. Cost
    ///         ``sum_k (m_k e_k)^2`` with ``e = [p(q) - p_target, log(R(q)
    ///         R_target^T)]`` (rotation vector, rad) in the axes of ``mask_frame``.
    ///         Success: the unweighted masked components meet ``tol`` (position
    ///         axes, their norm) and ``orientation_tol`` (rotation axes, their
    ///         norm). A (3,) target allows only ``mask[0:3]`` non-zero.
    ///         ``position_error``/``orientation_error`` stay the full distance and
    ///         angle; ``task_error`` is ``|diag(mask) e|``.
    ///     mask_frame: ``"base"`` (default): the mask's axes are the base frame's;
    ///         ``"target"``: the target pose's axes, ``e = [R_t^T (p(q) -
    ///         p_target), log(R_t^T R(q))]``, so ``mask=[1, 1, 1, 1, 1, 0]`` holds
    ///         the position and the tool's z (approach) axis on the target's and
    ///         leaves the roll about it free. Needs (4, 4) targets.
    ///     orientation_tol: rotation-angle tolerance for pose targets, radians.
    ///     step_tol: stop an attempt when every joint step is below
    ///         ``step_tol * (1 + |q_i|)``.
    ///     unreachable_patience: for a target provably out of reach (farther from
    ///         the base than the sum of the link lengths, ``tol`` included, with
    ///         every position axis counted), stop restarting once this many attempts
    ///         ended at the same lowest cost (relative 1e-9); 0 (the default) runs
    ///         every restart. Success is never affected.
    ///     method: ``"auto"`` (default): the closed form where the arm and the
    ///         task have one (a (4, 4) pose, unmasked, or masked in the target
    ///         frame with one rotation axis free), the numeric solver otherwise
    ///         and when no in-limit branch meets the tolerances; ``"analytic"``:
    ///         the closed form only (no branch gives ``reason="no_solution"`` and
    ///         ``q`` = the start); ``"numeric"``: the bounded solver only.
    ///     scene: an ``arm5dof.Scene`` of static obstacles (world frame, the
    ///         arm's length unit) that a solution must keep every link solid
    ///         (``Arm.collisions``, meshes as their convex hulls) clear of;
    ///         ``None`` (default): no obstacles.
    ///     self_collision: a solution must also keep the links clear of each
    ///         other (adjacent links, links on one frame and
    ///         ``Arm.disabled_collision_pairs`` are never checked). Default False.
    ///         With a scene or self-collision, a configuration that meets the
    ///         tolerances but collides is not a solution: the restarts go on
    ///         past it, closed-form branches that collide are dropped, and when
    ///         every configuration found collides the best of them is returned
    ///         with ``success=False`` and ``reason="in_collision"``. With
    ///         neither, nothing is checked and the answers are those without
    ///         collision checking.
    ///
    /// The GIL is released while the solver works; Ctrl-C interrupts it within
    /// about 50 ms (``KeyboardInterrupt``), also inside a long attempt.
    ///
    /// Returns:
    ///     An ``IKResult``; its ``reason`` is one of (the one list):
    ///     ``"converged"``; ``"unreachable"`` (proven: the target lies beyond the
    ///     reach bound); ``"timeout"`` (the budget ended the restarts);
    ///     ``"restarts_exhausted"`` (every restart ran, none converged: the target
    ///     may still be reachable); and, when no restart ran (``restarts=0``), how
    ///     the one attempt ended: ``"stalled_at_bound"`` (stationary with a joint
    ///     held at a limit), ``"local_minimum"`` (stationary inside the limits),
    ///     ``"iteration_limit"`` (``max_iter`` used while still progressing);
    ///     ``"no_solution"`` (``method="analytic"``: no closed-form branch inside
    ///     the limits meets the tolerances); ``"in_collision"`` (with ``scene``
    ///     or ``self_collision``: configurations meeting the tolerances were
    ///     found and every one collides; ``q`` is the best of them; this reason
    ///     comes before ``"timeout"`` and ``"restarts_exhausted"``).
    ///     ``IKResult.method`` says which solver answered.
    ///
    /// Raises:
    ///     InputError: a non-finite target or one of the wrong shape, a pose whose
    ///         rotation block is not a rotation, ``q0`` of the wrong length,
    ///         non-finite or outside the limits, ``tol``/``orientation_tol``/
    ///         ``step_tol``/``timeout`` <= 0 or NaN, ``max_iter`` < 1, a negative integer,
    ///         weights on a position target, weights or mask entries negative,
    ///         non-finite, all zero or outside [1e-100, 1e100], rotation axes or
    ///         ``mask_frame="target"`` with a position target, both ``weights``
    ///         and ``mask``, an unknown ``method``, or ``method="analytic"`` for an
    ///         arm without a closed form or a target it does not solve.
    ///     TypeError: an unknown keyword, or a value of the wrong type (a
    ///         ``scene`` that is not an ``arm5dof.Scene``).
    #[pyo3(
        signature = (target, *, q0=None, scene=None, self_collision=None, **options),
        text_signature = "(self, target, *, q0=None, scene=None, self_collision=False, **options)"
    )]
    fn ik(
        &self,
        py: Python<'_>,
        target: &Bound<'_, PyAny>,
        q0: Option<&Bound<'_, PyAny>>,
        scene: Option<&Bound<'_, PyAny>>,
        self_collision: Option<&Bound<'_, PyAny>>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyIkResult> {
        guarded(py, || {
            let opts = self.solve_options(py, options, scene, self_collision)?;
            self.ik_body(py, target, q0, &opts)
        })
    }
}

impl PyArm {
    /// The tuning keywords ([`options`]) and the check that `scene` and
    /// `self_collision` ask for ([`checker_args`]), as the core's options.
    fn solve_options(
        &self,
        py: Python<'_>,
        options: Option<&Bound<'_, PyDict>>,
        scene: Option<&Bound<'_, PyAny>>,
        self_collision: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<IkOptions> {
        let mut opts = self::options(py, &self.chain, options)?;
        opts.collision = checker_args(py, self, scene, self_collision)?;
        Ok(opts)
    }

    fn ik_body(
        &self,
        py: Python<'_>,
        target: &Bound<'_, PyAny>,
        q0: Option<&Bound<'_, PyAny>>,
        opts: &IkOptions,
    ) -> PyResult<PyIkResult> {
        let t = parse_target(target)?;
        let pose = matches!(t, Target::Pose(_));
        let chain = &*self.chain;
        let q0 = start_arg(chain, q0)?;
        let (q, rep) = release(py, || {
            chain.ik_watched(&t, q0.as_deref(), opts, between(None))
        })??
        .map_err(|e| to_pyerr(py, e))?;
        Ok(PyIkResult {
            q: readonly_1d(py, q).unbind(),
            success: rep.success,
            position_error: rep.position_error,
            orientation_error: if pose {
                Some(rep.orientation_error)
            } else {
                None
            },
            task_error: rep.task_error,
            iterations: rep.iterations,
            restarts: rep.restarts,
            reason: rep.reason,
            method: rep.method,
            singular: rep.singular,
        })
    }
}

#[pymethods]
impl PyArm {
    /// Every solution branch of one target: distinct configurations inside the
    /// limits that reach it (elbow up/down, wrist flip, shoulder left/right of a
    /// 6R arm; a spread of the self-motion of a redundant arm), each meeting the
    /// tolerances (errors from FK).
    ///
    /// With a closed form (``Arm.ik_method``, a (4, 4) pose, ``method`` "auto" or
    /// "analytic"): every branch, each revolute joint at every turn ``theta + 2 pi
    /// k`` inside its limits (a joint of limits +-2 pi gives two values), nearest
    /// ``q0`` first; a 7-joint arm takes every branch at ``samples`` values of its
    /// locked joint across its range (its self-motion). An empty result of a
    /// 6-joint arm then proves that no configuration inside the limits reaches
    /// the pose. Otherwise the branches are found by attempts from ``q0`` and then
    /// from the restart sequence (at most ``restarts`` more, ``seed``,
    /// ``timeout``). Every other argument is as for ``Arm.ik``.
    ///
    /// Args:
    ///     target: a position (3,) or a pose (4, 4), as for ``Arm.ik``.
    ///     q0: the first attempt's start, shape (n,), inside the limits; ``None``:
    ///         the middle of the limits.
    ///     max_solutions: stop after this many (>= 1).
    ///     min_distance: two configurations are distinct when some joint differs
    ///         by more than this (> 0; radians or length units). A joint value and
    ///         the same angle one turn away are distinct configurations.
    ///     samples: values of a 7-joint arm's locked joint for the closed form
    ///         (>= 1, default 8).
    ///
    /// Every other keyword argument is as for ``Arm.ik``.
    ///
    /// Returns:
    ///     An ``IKBatchResult`` with one row per solution in the order found
    ///     (``restarts`` = the attempt that found it; empty when none was found or
    ///     the target is proven out of reach). With ``scene`` or
    ///     ``self_collision`` only collision-free solutions are returned
    ///     (colliding branches and attempts are dropped; none left: empty).
    ///
    /// Raises:
    ///     InputError: as ``Arm.ik``, and ``max_solutions`` < 1 or
    ///         ``min_distance`` <= 0.
    #[pyo3(
        signature = (target, *, q0=None, max_solutions=None, min_distance=None, samples=None, scene=None, self_collision=None, **options),
        text_signature = "(self, target, *, q0=None, max_solutions=16, min_distance=0.001, samples=8, scene=None, self_collision=False, **options)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn ik_solutions(
        &self,
        py: Python<'_>,
        target: &Bound<'_, PyAny>,
        q0: Option<&Bound<'_, PyAny>>,
        max_solutions: Option<&Bound<'_, PyAny>>,
        min_distance: Option<&Bound<'_, PyAny>>,
        samples: Option<&Bound<'_, PyAny>>,
        scene: Option<&Bound<'_, PyAny>>,
        self_collision: Option<&Bound<'_, PyAny>>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyIkBatchResult> {
        guarded(py, || {
            let max_solutions = count_arg_opt(max_solutions, "max_solutions", 16)?;
            let min_distance = arg_f64(min_distance, "min_distance", 1e-3)?;
            let t = parse_target(target)?;
            let pose = matches!(t, Target::Pose(_));
            let mut opts = self.solve_options(py, options, scene, self_collision)?;
            opts.samples = count_arg_opt(samples, "samples", opts.samples)?;
            let chain = &*self.chain;
            let q0 = start_arg(chain, q0)?;
            let found = release(py, || {
                let limits = (max_solutions, min_distance);
                chain.ik_solutions_watched(&t, q0.as_deref(), &opts, limits, between(None))
            })??
            .map_err(|e| to_pyerr(py, e))?;
            let n = chain.dof();
            let q: Vec<f64> = found.iter().flat_map(|(q, _)| q.iter().copied()).collect();
            let reps: Vec<IkReport> = found.iter().map(|(_, r)| *r).collect();
            batch_result(py, n, q, &reps, pose)
        })
    }

    /// Independent targets solved in parallel on every core (GIL released).
    ///
    /// Each target is solved as by ``Arm.ik``, with identical results; every other
    /// argument is as for ``Arm.ik``.
    ///
    /// Ctrl-C stops the batch within about 50 ms (``KeyboardInterrupt``).
    ///
    /// Args:
    ///     targets: (N, 3) positions or (N, 4, 4) poses.
    ///     q0: the start of every target, shape (n,), inside the limits; ``None``:
    ///         the middle of the limits.
    ///     progress: ``True`` shows a tqdm bar on stderr, a callable is called as
    ///         ``progress(done, total)`` (targets) about every 50 ms,
    ///         ``None``/``False`` (default) is silent.
    ///
    /// Returns:
    ///     An ``IKBatchResult`` of per-target arrays.
    ///
    /// Raises:
    ///     InputError: as ``Arm.ik``; the message names the offending row.
    ///     MemoryLimitError: the targets and their results would not fit in memory
    ///         (checked before the work starts).
    #[pyo3(
        signature = (targets, *, q0=None, progress=None, scene=None, self_collision=None, **options),
        text_signature = "(self, targets, *, q0=None, progress=None, scene=None, self_collision=False, **options)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn ik_batch(
        &self,
        py: Python<'_>,
        targets: &Bound<'_, PyAny>,
        q0: Option<&Bound<'_, PyAny>>,
        progress: Option<&Bound<'_, PyAny>>,
        scene: Option<&Bound<'_, PyAny>>,
        self_collision: Option<&Bound<'_, PyAny>>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyIkBatchResult> {
        guarded(py, || {
            let (ts, pose, mut q, mut reps) = self.batch_inputs(py, targets, false)?;
            let opts = self.solve_options(py, options, scene, self_collision)?;
            let chain = &*self.chain;
            let q0 = start_arg(chain, q0)?;
            let q_start = chain
                .check_many(&ts, q0.as_deref(), &opts, &q, &reps)
                .map_err(|e| to_pyerr(py, e))?;
            with_progress(py, progress, "ik_batch", "target", |report| {
                release(py, || {
                    chain.ik_batch_watched(&ts, &q_start, &opts, &mut q, &mut reps, between(report))
                })?
            })?;
            batch_result(py, chain.dof(), q, &reps, pose)
        })
    }

    /// A path solved point by point, each warm-started from the previous solution
    /// (the paper's eq. 5), in one call. When a point's warm start fails, all
    /// ``restarts`` run and the converged solution nearest the previous one is kept
    /// (distance in joint steps over joint spans). With ``scene`` or
    /// ``self_collision`` each point's solution must be collision-free (as for
    /// ``Arm.ik``); a point whose every solution found collides fails with
    /// ``reason="in_collision"``, and the next point starts from it. Every
    /// other argument is as for ``Arm.ik``.
    ///
    /// Jump detector: ``max_joint_step[k]`` is the largest ``|q[k, i] - q[k-1, i]|``
    /// divided by joint i's span (limit range; 2 pi for an unbounded revolute joint,
    /// a reach length for an unbounded prismatic one); ``jump[k]`` flags
    /// ``max_joint_step[k] > jump_tol`` (default 0.25: a quarter of a joint's range
    /// between two points means the path left its IK branch; on the paper's spiral,
    /// 145 points, the largest step is 0.14).
    ///
    /// Args:
    ///     targets: (N, 3) positions or (N, 4, 4) poses in path order.
    ///     q0: the first point's start, shape (n,), inside the limits; ``None``:
    ///         the middle of the limits.
    ///     jump_tol: bound of the jump detector, fraction of a joint span (> 0).
    ///     minimal_motion: shorten the path's total joint motion ``sum_k
    ///         |(q[k] - q[k-1]) / span|`` (``q[-1]`` = ``q0``) as far as the task
    ///         allows: after the warm-started pass, sweeps over the points re-solve
    ///         each with a damped posture term toward Weiszfeld's weighted midpoint
    ///         of its neighbours and keep the result only when it converges and
    ///         shortens the point's two steps (until a sweep gains < 1e-6 relative;
    ///         at most 500 sweeps). Never moves more than without it, every point
    ///         meets the tolerances; a redundant arm's self-motion is not travelled
    ///         needlessly. Each sweep solves every point again, so this costs up to
    ///         hundreds of solves a point. Default False.
    ///
    ///     progress: ``True`` shows a tqdm bar on stderr, a callable is called as
    ///         ``progress(done, total)`` (points solved; each sweep of
    ///         ``minimal_motion`` adds N to ``total``) about every 50 ms;
    ///         ``None``/``False`` (default) is silent.
    ///
    /// The GIL is released while the path is solved; Ctrl-C stops it within about
    /// 50 ms (``KeyboardInterrupt``).
    ///
    /// Returns:
    ///     An ``IKPathResult``: per-point arrays, with ``joint_step`` and ``jump``.
    ///
    /// Raises:
    ///     InputError: as ``Arm.ik``, and ``jump_tol`` <= 0.
    ///     MemoryLimitError: as ``Arm.ik_batch``.
    #[pyo3(
        signature = (targets, *, q0=None, jump_tol=None, minimal_motion=None, progress=None, scene=None, self_collision=None, **options),
        text_signature = "(self, targets, *, q0=None, jump_tol=0.25, minimal_motion=False, progress=None, scene=None, self_collision=False, **options)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn ik_path(
        &self,
        py: Python<'_>,
        targets: &Bound<'_, PyAny>,
        q0: Option<&Bound<'_, PyAny>>,
        jump_tol: Option<&Bound<'_, PyAny>>,
        minimal_motion: Option<&Bound<'_, PyAny>>,
        progress: Option<&Bound<'_, PyAny>>,
        scene: Option<&Bound<'_, PyAny>>,
        self_collision: Option<&Bound<'_, PyAny>>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Py<PyIkPathResult>> {
        guarded(py, || {
            let jump_tol = arg_f64(jump_tol, "jump_tol", 0.25)?;
            let minimal_motion = arg_bool(minimal_motion, "minimal_motion", false)?;
            let opts = self.solve_options(py, options, scene, self_collision)?;
            self.ik_path_body(py, targets, q0, jump_tol, minimal_motion, progress, opts)
        })
    }
}

impl PyArm {
    /// The targets of a batch or path and its zeroed outputs, after a check that
    /// they and the results fit the memory budget; every allocation reports its
    /// failure.
    #[allow(clippy::type_complexity)]
    fn batch_inputs(
        &self,
        py: Python<'_>,
        targets: &Bound<'_, PyAny>,
        path: bool,
    ) -> PyResult<(Vec<Target>, bool, Vec<f64>, Vec<IkReport>)> {
        let count = as_f64(targets, "targets")?
            .shape()
            .first()
            .copied()
            .unwrap_or(0);
        let n = self.chain.dof();
        let call = if path { "ik_path" } else { "ik_batch" };
        let what = || format!("{call} of {count} targets");
        let advice = "solve the targets in smaller batches";
        check_memory(py, what, batch_bytes(n, count, path), advice)?;
        let (ts, pose) = parse_targets(targets)?;
        let err = |e| to_pyerr(py, e);
        let len = ts.len().saturating_mul(n);
        let q = try_filled(
            len,
            0.0,
            &format!("{call}: the joint values of {count} targets"),
        )
        .map_err(err)?;
        let reps = try_filled(
            ts.len(),
            EMPTY_REPORT,
            &format!("{call}: the reports of {count} targets"),
        )
        .map_err(err)?;
        Ok((ts, pose, q, reps))
    }

    #[allow(clippy::too_many_arguments)]
    fn ik_path_body(
        &self,
        py: Python<'_>,
        targets: &Bound<'_, PyAny>,
        q0: Option<&Bound<'_, PyAny>>,
        jump_tol: f64,
        minimal_motion: bool,
        progress: Option<&Bound<'_, PyAny>>,
        opts: IkOptions,
    ) -> PyResult<Py<PyIkPathResult>> {
        let (ts, pose, mut q, mut reps) = self.batch_inputs(py, targets, true)?;
        let detector = JumpDetector::new(jump_tol).map_err(|e| to_pyerr(py, e))?;
        let chain = &*self.chain;
        let q0 = start_arg(chain, q0)?;
        let n = chain.dof();
        let count = ts.len();
        let q_start = chain
            .check_many(&ts, q0.as_deref(), &opts, &q, &reps)
            .map_err(|e| to_pyerr(py, e))?;
        with_progress(py, progress, "ik_path", "point", |report| {
            release(py, || {
                let (ts, q0, o) = (&ts, &q_start, &opts);
                chain.ik_path_watched(
                    ts,
                    q0,
                    o,
                    minimal_motion,
                    &mut q,
                    &mut reps,
                    between(report),
                )
            })?
        })?;
        let steps = detector
            .steps(chain, &q_start, &q)
            .map_err(|e| to_pyerr(py, e))?;
        let base = batch_result(py, n, q, &reps, pose)?;
        let path = PyIkPathResult {
            joint_step: readonly_2d(py, steps.joint_step, count, n)?
                .into_any()
                .unbind(),
            max_joint_step: readonly_1d(py, steps.max_joint_step).into_any().unbind(),
            jump: readonly_1d(py, steps.jump).into_any().unbind(),
            jump_tol,
        };
        Py::new(py, PyClassInitializer::from(base).add_subclass(path))
    }
}

#[pymethods]
impl PyArm {
    /// How ``Arm.ik`` and its family solve pose targets: the name of the arm's
    /// closed-form decomposition, detected from its joint axes (base and tool
    /// included; axes parallel or meeting within 1e-9 of the arm's size), or
    /// ``"numeric"`` when it has none. Names: ``"spherical_two_parallel"``
    /// (axes 4, 5, 6 meet, 2 and 3 parallel: Puma, IRB, KR),
    /// ``"spherical_two_intersecting"`` (axes 4, 5, 6 meet, 1 and 2 meet),
    /// ``"three_parallel_two_intersecting"`` (axes 2, 3, 4 parallel, 5 and 6
    /// meet: UR); ``"reversed ..."`` when the structure is at the tool end;
    /// ``"joint k locked, ..."`` for a 7-joint arm whose joint k (from 0) is the
    /// redundancy parameter.
    #[getter]
    fn ik_method(&self) -> String {
        analytic::ik_method(&self.chain).unwrap_or_else(|| "numeric".into())
    }
}

/// The defaults of the IK options (``tol``, ``orientation_tol``, ``step_tol``,
/// ``max_iter``, ``restarts``, ``seed``, ``unreachable_patience``), from the core's
/// ``IkOptions``: the one place they are defined. ``tol`` is that of ``arm``
/// (``1e-9``, or ``1e-13`` times its length scale for arms larger than 10,000
/// length units); without an arm, ``1e-9``.
#[pyfunction]
#[pyo3(signature = (arm=None))]
pub(crate) fn ik_defaults<'py>(
    py: Python<'py>,
    arm: Option<&Bound<'py, PyArm>>,
) -> PyResult<Bound<'py, PyDict>> {
    let o = arm.map_or_else(IkOptions::default, |a| IkOptions::for_chain(&a.get().chain));
    let d = PyDict::new(py);
    d.set_item("tol", o.tol)?;
    d.set_item("orientation_tol", o.orientation_tol)?;
    d.set_item("step_tol", o.step_tol)?;
    d.set_item("max_iter", o.max_iter)?;
    d.set_item("restarts", o.restarts)?;
    d.set_item("seed", o.seed)?;
    d.set_item("unreachable_patience", o.unreachable_patience)?;
    Ok(d)
}
