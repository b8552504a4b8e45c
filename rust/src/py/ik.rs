//! Inverse kinematics bindings: `Arm.ik`, `Arm.ik_path`, `Arm.ik_batch` and their
//! result classes. Arguments are converted here; the solver is `crate::ik`.

use super::arm::PyArm;
use super::{as_f64, py_error, shape_str, to_pyerr, vector_of, DETACH_ROWS};
use crate::dh::Chain;
use crate::ik::{IkOptions, IkReport, Reason, Target};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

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
    /// others from seeded random configurations inside the limits.
    #[pyo3(get)]
    restarts: usize,
    reason: Reason,
}

#[pymethods]
impl PyIkResult {
    /// ``"converged"``, ``"stalled_at_bound"``, ``"unreachable"`` or ``"iteration_limit"``.
    #[getter]
    fn reason(&self) -> &'static str {
        self.reason.as_str()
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
            "IKResult(success={}, reason='{}', position_error={:.3e}, orientation_error={oe}, task_error={:.3e}, iterations={}, restarts={}, q=[{qs}])",
            if self.success { "True" } else { "False" },
            self.reason.as_str(),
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

/// Parses one target: (3,) position or (4, 4) pose.
fn parse_target(obj: &Bound<'_, PyAny>) -> PyResult<Target> {
    let py = obj.py();
    let arr = as_f64(obj, "target")?;
    let shape = arr.shape();
    let data = arr.data();
    match shape {
        [3] => {
            if let Some(i) = data.iter().position(|x| !x.is_finite()) {
                return Err(input_error(
                    py,
                    format!("target[{i}]: expected a finite number, got {}", data[i]),
                ));
            }
            Ok(Target::Position([data[0], data[1], data[2]]))
        }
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

/// Parses N targets: (N, 3) positions or (N, 4, 4) poses.
fn parse_targets(obj: &Bound<'_, PyAny>) -> PyResult<(Vec<Target>, bool)> {
    let py = obj.py();
    let arr = as_f64(obj, "targets")?;
    let shape = arr.shape().to_vec();
    let data = arr.data();
    match shape.as_slice() {
        [_, 3] => {
            let mut out = Vec::with_capacity(shape[0]);
            for (k, p) in data.chunks_exact(3).enumerate() {
                if let Some(i) = p.iter().position(|x| !x.is_finite()) {
                    return Err(input_error(
                        py,
                        format!("targets[{k}, {i}]: expected a finite number, got {}", p[i]),
                    ));
                }
                out.push(Target::Position([p[0], p[1], p[2]]));
            }
            Ok((out, false))
        }
        [_, 4, 4] => {
            let mut out = Vec::with_capacity(shape[0]);
            for (k, m) in data.chunks_exact(16).enumerate() {
                out.push(Target::from_matrix(m, "targets", Some(k)).map_err(|e| to_pyerr(py, e))?);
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

/// Options shared by the three calls.
#[allow(clippy::too_many_arguments)]
fn options(
    py: Python<'_>,
    pose: bool,
    tol: f64,
    orientation_tol: f64,
    step_tol: f64,
    max_iter: i64,
    restarts: i64,
    seed: i64,
    weights: Option<&Bound<'_, PyAny>>,
    mask: Option<&Bound<'_, PyAny>>,
    unreachable_patience: i64,
) -> PyResult<IkOptions> {
    if max_iter < 1 {
        return Err(input_error(
            py,
            format!("max_iter: expected an integer >= 1, got {max_iter}"),
        ));
    }
    if !(0..=1_000_000).contains(&restarts) {
        return Err(input_error(
            py,
            format!("restarts: expected an integer in [0, 1000000], got {restarts}"),
        ));
    }
    if unreachable_patience < 0 {
        return Err(input_error(
            py,
            format!("unreachable_patience: expected an integer >= 0, got {unreachable_patience}"),
        ));
    }
    if seed < 0 {
        return Err(input_error(
            py,
            format!("seed: expected an integer >= 0, got {seed}"),
        ));
    }
    let w = match weights {
        None => [1.0, 1.0],
        Some(o) if o.is_none() => [1.0, 1.0],
        Some(o) => {
            if !pose {
                return Err(input_error(
                    py,
                    "weights: only used with (4, 4) pose targets; a position target needs none"
                        .into(),
                ));
            }
            let v = vector_of(o, "weights", 2, false)?;
            [v[0], v[1]]
        }
    };
    let mask = match mask {
        Some(o) if !o.is_none() => {
            if weights.is_some_and(|w| !w.is_none()) {
                return Err(input_error(
                    py,
                    "weights and mask are exclusive: the mask holds per-axis weights \
                     (give mask=(w_p, w_p, w_p, w_o, w_o, w_o) for both)"
                        .into(),
                ));
            }
            let v = vector_of(o, "mask", 6, false)?;
            if let Some(i) = v.iter().position(|x| *x < 0.0) {
                return Err(input_error(
                    py,
                    format!(
                        "mask[{i}]: expected a weight >= 0 (0 frees the axis), got {}",
                        v[i]
                    ),
                ));
            }
            if v.iter().all(|x| *x == 0.0) {
                return Err(input_error(
                    py,
                    "mask: expected at least one non-zero weight, got all zeros".into(),
                ));
            }
            if !pose {
                if let Some(i) = (3..6).find(|&i| v[i] != 0.0) {
                    return Err(input_error(
                        py,
                        format!(
                            "mask: the rotation axes mask[3:6] need (4, 4) pose targets; with \
                             position targets only mask[0:3] may be non-zero, got mask[{i}] = {}",
                            v[i]
                        ),
                    ));
                }
            }
            Some([v[0], v[1], v[2], v[3], v[4], v[5]])
        }
        _ => None,
    };
    let opts = IkOptions {
        tol,
        orientation_tol,
        step_tol,
        max_iter: max_iter as usize,
        restarts: restarts as usize,
        seed: seed as u64,
        weights: w,
        mask,
        unreachable_patience: unreachable_patience as usize,
    };
    opts.validate().map_err(|e| to_pyerr(py, e))?;
    Ok(opts)
}

fn start(py: Python<'_>, chain: &Chain, q0: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<f64>> {
    let q = match q0 {
        Some(o) if !o.is_none() => Some(vector_of(o, "q0", chain.dof(), false)?),
        _ => None,
    };
    chain.start_from(q.as_deref()).map_err(|e| to_pyerr(py, e))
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

fn batch_result(
    py: Python<'_>,
    n: usize,
    q: Vec<f64>,
    reps: &[IkReport],
    pose: bool,
) -> PyResult<PyIkBatchResult> {
    let count = reps.len();
    let reasons: Vec<&'static str> = reps.iter().map(|r| r.reason.as_str()).collect();
    Ok(PyIkBatchResult {
        q: readonly_2d(py, q, count, n)?.into_any().unbind(),
        success: readonly_1d(py, reps.iter().map(|r| r.success).collect())
            .into_any()
            .unbind(),
        position_error: readonly_1d(py, reps.iter().map(|r| r.position_error).collect())
            .into_any()
            .unbind(),
        orientation_error: if pose {
            Some(
                readonly_1d(py, reps.iter().map(|r| r.orientation_error).collect())
                    .into_any()
                    .unbind(),
            )
        } else {
            None
        },
        task_error: readonly_1d(py, reps.iter().map(|r| r.task_error).collect())
            .into_any()
            .unbind(),
        iterations: readonly_1d(py, reps.iter().map(|r| r.iterations as i64).collect())
            .into_any()
            .unbind(),
        restarts: readonly_1d(py, reps.iter().map(|r| r.restarts as i64).collect())
            .into_any()
            .unbind(),
        reason: PyTuple::new(py, reasons)?.unbind(),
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
};

#[pymethods]
impl PyArm {
    /// Joint-limit-bounded inverse kinematics of one target (paper, eqs. 2-4).
    ///
    /// Bounded Levenberg-Marquardt (projected steps with an active set, Nielsen
    /// damping): every iterate, and the returned ``q``, lies inside the joint limits
    /// exactly; no joint is ever wrapped. Not converging is a result, not an error.
    ///
    /// ``target``: a position, shape (3,), length units (the paper's problem), or a
    /// homogeneous tool pose, shape (4, 4), solved as weighted least squares of
    /// position and orientation (for a 5-joint arm a pose is in general not
    /// reachable: the weighted optimum is returned with ``success=False`` and its
    /// errors). ``q0``: start, shape (n,), inside the limits; ``None`` = the middle
    /// of the limits (the paper's ``q_max / 2``).
    ///
    /// Args:
    ///     tol: position tolerance, length units (default 1e-9); success means
    ///         ``position_error <= tol`` (and ``orientation_error <= orientation_tol``
    ///         for poses; with a ``mask``, the masked components instead).
    ///         Absolute: for arms of very large numbers raise it.
    ///     max_iter: trial evaluations per attempt (>= 1).
    ///     restarts: attempts from seeded random configurations inside the limits
    ///         after a failed first attempt (>= 0); joints with an infinite limit
    ///         are sampled from one turn (R) or a reach length (P) next to it.
    ///     seed: seed of the restart configurations (>= 0); the same stream is used
    ///         for every target, so a result depends only on target, start, options.
    ///     weights: ``(w_position, w_orientation)`` for (4, 4) pose targets only:
    ///         cost ``w_p^2 |dp|^2 + w_o^2 (2 sin(theta/2))^2`` (theta: rotation
    ///         angle to the target). Default ``(1, 1)``: 1 radian weighs as 1 length unit.
    ///         Exclusive with ``mask``.
    ///     mask: 6 non-negative weights of the task axes ``[x, y, z, rx, ry, rz]``
    ///         in the base frame (as Robotics Toolbox's ``mask``); 0 frees an axis,
    ///         1 keeps it, other values weigh it. Cost ``sum_k (m_k e_k)^2`` with
    ///         ``e = [p(q) - p_target, log(R(q) R_target^T)]`` (rotation vector,
    ///         rad). Success: the unweighted masked components meet ``tol``
    ///         (position axes, their norm) and ``orientation_tol`` (rotation axes,
    ///         their norm). A (3,) target allows only ``mask[0:3]`` non-zero.
    ///         ``position_error``/``orientation_error`` stay the full distance and
    ///         angle; ``task_error`` is ``|diag(mask) e|``.
    ///     orientation_tol: rotation-angle tolerance for pose targets, radians.
    ///     step_tol: stop an attempt when every joint step is below
    ///         ``step_tol * (1 + |q_i|)``.
    ///     unreachable_patience: for a target provably out of reach (farther from
    ///         the base than the sum of the link lengths, ``tol`` included, with
    ///         every position axis counted), stop restarting once this many attempts
    ///         ended at the same lowest cost (relative 1e-9); 0 (the default) runs
    ///         every restart. 3 is 2-4x faster on such targets, but on the paper
    ///         arm 4-5 % of them then end up to 2 % farther than the closest
    ///         configuration all restarts find. Success is never affected.
    ///
    /// Returns an ``IKResult``.
    ///
    /// Raises:
    ///     InputError: a non-finite target or one of the wrong shape, a pose whose
    ///         rotation block is not a rotation, ``q0`` of the wrong length,
    ///         non-finite or outside the limits, ``tol``/``orientation_tol``/
    ///         ``step_tol`` <= 0, ``max_iter`` < 1, ``restarts`` < 0, ``seed`` < 0,
    ///         ``unreachable_patience`` < 0, weights on a position target or negative weights; a mask of the
    ///         wrong length, negative, non-finite or all zero, rotation axes masked
    ///         for a position target, or both ``weights`` and ``mask``.
    #[pyo3(signature = (target, *, q0=None, tol=1e-9, max_iter=100, restarts=20, seed=0, weights=None, mask=None, orientation_tol=1e-9, step_tol=1e-12, unreachable_patience=0))]
    #[allow(clippy::too_many_arguments)]
    fn ik(
        &self,
        py: Python<'_>,
        target: &Bound<'_, PyAny>,
        q0: Option<&Bound<'_, PyAny>>,
        tol: f64,
        max_iter: i64,
        restarts: i64,
        seed: i64,
        weights: Option<&Bound<'_, PyAny>>,
        mask: Option<&Bound<'_, PyAny>>,
        orientation_tol: f64,
        step_tol: f64,
        unreachable_patience: i64,
    ) -> PyResult<PyIkResult> {
        let t = parse_target(target)?;
        let pose = matches!(t, Target::Pose(_));
        let opts = options(
            py,
            pose,
            tol,
            orientation_tol,
            step_tol,
            max_iter,
            restarts,
            seed,
            weights,
            mask,
            unreachable_patience,
        )?;
        let chain = &*self.chain;
        let q_start = start(py, chain, q0)?;
        let mut solver = crate::ik::IkSolver::new(chain);
        let mut q = vec![0.0; chain.dof()];
        let rep = solver.solve(&t, &q_start, &opts, None, &mut q);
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
        })
    }

    /// Independent targets solved in parallel on every core (GIL released).
    ///
    /// ``targets``: (N, 3) positions or (N, 4, 4) poses; each is solved as by
    /// ``Arm.ik`` from the same start ``q0`` (``None`` = middle of the limits),
    /// with identical results. Every keyword argument is as for ``Arm.ik`` (see
    /// its docstring).
    ///
    /// Returns an ``IKBatchResult`` of per-target arrays. Raises ``InputError`` as
    /// ``Arm.ik`` (the message names the offending row).
    #[pyo3(signature = (targets, *, q0=None, tol=1e-9, max_iter=100, restarts=20, seed=0, weights=None, mask=None, orientation_tol=1e-9, step_tol=1e-12, unreachable_patience=0))]
    #[allow(clippy::too_many_arguments)]
    fn ik_batch(
        &self,
        py: Python<'_>,
        targets: &Bound<'_, PyAny>,
        q0: Option<&Bound<'_, PyAny>>,
        tol: f64,
        max_iter: i64,
        restarts: i64,
        seed: i64,
        weights: Option<&Bound<'_, PyAny>>,
        mask: Option<&Bound<'_, PyAny>>,
        orientation_tol: f64,
        step_tol: f64,
        unreachable_patience: i64,
    ) -> PyResult<PyIkBatchResult> {
        let (ts, pose) = parse_targets(targets)?;
        let opts = options(
            py,
            pose,
            tol,
            orientation_tol,
            step_tol,
            max_iter,
            restarts,
            seed,
            weights,
            mask,
            unreachable_patience,
        )?;
        let chain = &*self.chain;
        let q_start = start(py, chain, q0)?;
        let n = chain.dof();
        let mut q = vec![0.0; ts.len() * n];
        let mut reps = vec![EMPTY_REPORT; ts.len()];
        if ts.len() >= DETACH_ROWS / 8 {
            py.detach(|| chain.ik_batch_unchecked(&ts, &q_start, &opts, &mut q, &mut reps));
        } else {
            chain.ik_batch_unchecked(&ts, &q_start, &opts, &mut q, &mut reps);
        }
        batch_result(py, n, q, &reps, pose)
    }

    /// A path solved point by point, each warm-started from the previous solution
    /// (the paper's eq. 5), in one call.
    ///
    /// ``targets``: (N, 3) positions or (N, 4, 4) poses in path order; the first is
    /// started from ``q0`` (``None`` = middle of the limits). When a point's warm
    /// start fails, all ``restarts`` run and the converged solution nearest the
    /// previous one is kept (distance in joint steps over joint spans).
    ///
    /// Jump detector: ``max_joint_step[k]`` is the largest ``|q[k, i] - q[k-1, i]|``
    /// divided by joint i's span (limit range; 2 pi for an unbounded revolute joint,
    /// a reach length for an unbounded prismatic one); ``jump[k]`` flags
    /// ``max_joint_step[k] > jump_tol`` (default 0.25: a quarter of a joint's range
    /// between two points means the path left its IK branch; on the paper's spiral,
    /// 145 points, the largest step is 0.14).
    ///
    /// Every other keyword argument is as for ``Arm.ik`` (see its docstring).
    ///
    /// Args:
    ///     jump_tol: bound of the jump detector, fraction of a joint span (> 0).
    ///
    /// Returns an ``IKPathResult``. Raises ``InputError`` as ``Arm.ik``.
    #[pyo3(signature = (targets, *, q0=None, tol=1e-9, max_iter=100, restarts=20, seed=0, weights=None, mask=None, orientation_tol=1e-9, step_tol=1e-12, unreachable_patience=0, jump_tol=0.25))]
    #[allow(clippy::too_many_arguments)]
    fn ik_path(
        &self,
        py: Python<'_>,
        targets: &Bound<'_, PyAny>,
        q0: Option<&Bound<'_, PyAny>>,
        tol: f64,
        max_iter: i64,
        restarts: i64,
        seed: i64,
        weights: Option<&Bound<'_, PyAny>>,
        mask: Option<&Bound<'_, PyAny>>,
        orientation_tol: f64,
        step_tol: f64,
        unreachable_patience: i64,
        jump_tol: f64,
    ) -> PyResult<Py<PyIkPathResult>> {
        let (ts, pose) = parse_targets(targets)?;
        let opts = options(
            py,
            pose,
            tol,
            orientation_tol,
            step_tol,
            max_iter,
            restarts,
            seed,
            weights,
            mask,
            unreachable_patience,
        )?;
        if !(jump_tol.is_finite() && jump_tol > 0.0) {
            return Err(input_error(
                py,
                format!("jump_tol: expected a finite number > 0, got {jump_tol}"),
            ));
        }
        let chain = &*self.chain;
        let q_start = start(py, chain, q0)?;
        let n = chain.dof();
        let count = ts.len();
        let mut q = vec![0.0; count * n];
        let mut reps = vec![EMPTY_REPORT; count];
        let spans = chain.joint_spans();
        let mut steps = vec![0.0; count * n];
        let mut max_step = vec![0.0; count];
        let work =
            |q: &mut [f64], reps: &mut [IkReport], steps: &mut [f64], max_step: &mut [f64]| {
                chain.ik_path_unchecked(&ts, &q_start, &opts, q, reps);
                for k in 0..count {
                    let mut m: f64 = 0.0;
                    for i in 0..n {
                        let prev = if k == 0 {
                            q_start[i]
                        } else {
                            q[(k - 1) * n + i]
                        };
                        let d = q[k * n + i] - prev;
                        steps[k * n + i] = d;
                        m = m.max(d.abs() / spans[i]);
                    }
                    max_step[k] = if k == 0 { 0.0 } else { m };
                }
            };
        if count >= DETACH_ROWS {
            py.detach(|| work(&mut q, &mut reps, &mut steps, &mut max_step));
        } else {
            work(&mut q, &mut reps, &mut steps, &mut max_step);
        }
        let jump: Vec<bool> = max_step.iter().map(|m| *m > jump_tol).collect();
        let base = batch_result(py, n, q, &reps, pose)?;
        let path = PyIkPathResult {
            joint_step: readonly_2d(py, steps, count, n)?.into_any().unbind(),
            max_joint_step: readonly_1d(py, max_step).into_any().unbind(),
            jump: readonly_1d(py, jump).into_any().unbind(),
            jump_tol,
        };
        Py::new(py, PyClassInitializer::from(base).add_subclass(path))
    }
}
