//! Binding of the time-optimal trajectory (`crate::traj`); conversion only.

use super::arm::PyArm;
use super::{
    as_f64, between, check_memory, guarded, py_error, release, shape_str, to_pyerr, vector_of,
};
use crate::traj::{self, Limits, Options, Shape, Tool, ToolLimits, DEGREE};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Time-optimal parameterisation of the path (``shape``: ``"spline"`` or ``"pchip"``) through ``q_knots`` (N, n); see
/// ``arm5dof.time_optimal``. Returns a dict of arrays: ``s_knots``, ``slopes``,
/// ``s_grid``, ``t_grid``, ``sd``, ``sdd``, ``knot_grid``, ``coeffs``
/// (7, M, n; PPoly layout in the local time of every interval), ``peak_qd``,
/// ``peak_qdd``, ``active`` (M,) and ``active_ratio`` (M,) (the constraint nearest
/// its limit per interval: joint ``j``'s velocity ``j``, its acceleration ``n + j``,
/// the tool's speed, acceleration, angular speed ``2n``, ``2n + 1``, ``2n + 2``),
/// ``peak_tool`` (3,) and the floats ``duration``, ``stretch`` and int ``repairs``.
/// With ``arm`` and any of ``tool_speed``, ``tool_acceleration``,
/// ``tool_angular_speed``, the tool's motion along the path is limited too.
/// ``per_segment=None``: ``traj::auto_per_segment`` of the knots. The GIL is released; ``progress(done, total)`` (grid steps) is called about every
/// 50 ms if given, and Ctrl-C stops the work.
#[pyfunction]
#[pyo3(signature = (q_knots, vmax, amax, lower=None, upper=None, *, per_segment=None, repair_rounds=8, shape="spline", progress=None, arm=None, tool_speed=None, tool_acceleration=None, tool_angular_speed=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn time_optimal<'py>(
    py: Python<'py>,
    q_knots: &Bound<'py, PyAny>,
    vmax: &Bound<'py, PyAny>,
    amax: &Bound<'py, PyAny>,
    lower: Option<&Bound<'py, PyAny>>,
    upper: Option<&Bound<'py, PyAny>>,
    per_segment: Option<usize>,
    repair_rounds: usize,
    shape: &str,
    progress: Option<Py<PyAny>>,
    arm: Option<PyRef<'py, PyArm>>,
    tool_speed: Option<f64>,
    tool_acceleration: Option<f64>,
    tool_angular_speed: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(py, || {
        let parts = (per_segment, repair_rounds, shape);
        let args = (q_knots, vmax, amax, lower, upper);
        let limits = ToolLimits {
            speed: tool_speed,
            acceleration: tool_acceleration,
            angular_speed: tool_angular_speed,
        };
        let chain = arm.as_ref().map(|a| a.chain.clone());
        let tool = match (&chain, limits == ToolLimits::default()) {
            (_, true) => None,
            (Some(c), false) => Some(Tool { chain: c, limits }),
            (None, false) => {
                return Err(py_error(
                    py,
                    "InputError",
                    "arm: tool limits need the arm (its Jacobian along the path); got none".into(),
                ))
            }
        };
        time_optimal_body(py, args, parts, tool, progress.as_ref())
    })
}

/// The arguments of [`time_optimal`]: the arrays, then the tuning.
type Arrays<'a, 'py> = (
    &'a Bound<'py, PyAny>,
    &'a Bound<'py, PyAny>,
    &'a Bound<'py, PyAny>,
    Option<&'a Bound<'py, PyAny>>,
    Option<&'a Bound<'py, PyAny>>,
);

fn time_optimal_body<'py>(
    py: Python<'py>,
    (q_knots, vmax, amax, lower, upper): Arrays<'_, 'py>,
    (per_segment, repair_rounds, shape): (Option<usize>, usize, &str),
    tool: Option<Tool<'_>>,
    progress: Option<&Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let shape = match shape {
        "spline" => Shape::Spline,
        "pchip" => Shape::Pchip,
        _ => {
            return Err(py_error(
                py,
                "InputError",
                format!("path: expected 'spline' or 'pchip', got {shape:?}"),
            ))
        }
    };
    let arr = as_f64(q_knots, "q_knots")?;
    let dims = arr.shape().to_vec();
    let [nk, n] = dims[..] else {
        return Err(py_error(
            py,
            "InputError",
            format!("q_knots: expected shape (N, n), got {}", shape_str(&dims)),
        ));
    };
    let q = arr.data();
    let per_segment = per_segment.unwrap_or_else(|| traj::auto_per_segment(nk.saturating_sub(1)));
    let vmax = vector_of(vmax, "vmax", n, true)?;
    let amax = vector_of(amax, "amax", n, true)?;
    let lower = lower.map(|b| vector_of(b, "lower", n, true)).transpose()?;
    let upper = upper.map(|b| vector_of(b, "upper", n, true)).transpose()?;
    let lim = Limits {
        vmax: &vmax,
        amax: &amax,
        lower: lower.as_deref(),
        upper: upper.as_deref(),
    };
    let opts = Options {
        per_segment,
        repair_rounds,
        shape,
    };
    let steps = nk.saturating_sub(1).saturating_mul(per_segment.max(2));
    check_memory(
        py,
        || format!("time_optimal on {steps} grid steps"),
        traj::grid_bytes(n, steps),
        "lower per_segment",
    )?;
    let r = release(py, || {
        traj::time_optimal_tool_watched(q, n, &lim, tool.as_ref(), &opts, between(progress))
    })??
    .map_err(|e| to_pyerr(py, e))?;
    let m = r.sdd.len();
    let out = PyDict::new(py);
    out.set_item("duration", r.duration())?;
    out.set_item("stretch", r.stretch)?;
    out.set_item("repairs", r.repairs)?;
    out.set_item("s_knots", PyArray1::from_vec(py, r.path.s))?;
    out.set_item("slopes", PyArray1::from_vec(py, r.path.d).reshape([nk, n])?)?;
    out.set_item("s_grid", PyArray1::from_vec(py, r.s_grid))?;
    out.set_item("t_grid", PyArray1::from_vec(py, r.t_grid))?;
    out.set_item("sd", PyArray1::from_vec(py, r.sd))?;
    out.set_item("sdd", PyArray1::from_vec(py, r.sdd))?;
    out.set_item("knot_grid", PyArray1::from_vec(py, r.knot_grid))?;
    out.set_item(
        "coeffs",
        PyArray1::from_vec(py, r.coeffs).reshape([DEGREE + 1, m, n])?,
    )?;
    out.set_item("peak_qd", PyArray1::from_vec(py, r.peak_qd))?;
    out.set_item("peak_qdd", PyArray1::from_vec(py, r.peak_qdd))?;
    out.set_item("active", PyArray1::from_vec(py, r.active))?;
    out.set_item("active_ratio", PyArray1::from_vec(py, r.active_ratio))?;
    out.set_item("peak_tool", PyArray1::from_vec(py, r.peak_tool.to_vec()))?;
    Ok(out)
}
