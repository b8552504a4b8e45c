//! Python bindings: conversion at the boundary only, no kinematics here.
//!
//! Inputs are taken as any array-like (zero-copy for float64 numpy arrays), checked
//! for shape and finiteness with messages that name the argument; outputs are fresh
//! numpy arrays written in place by the core. Batch work releases the GIL. Every
//! core error is mapped onto the package's exception hierarchy (defined in Python,
//! `arm5dof/_errors.py`, so that input faults can subclass both the package root and
//! `ValueError`) in one place: [`to_pyerr`].

mod arm;
mod ik;
mod workspace;

use crate::error::Error;
use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyType;

static ERRORS: PyOnceLock<Py<PyModule>> = PyOnceLock::new();

/// Batches at least this large release the GIL while the core works.
pub(crate) const DETACH_ROWS: usize = 64;

fn errors_module(py: Python<'_>) -> PyResult<&Bound<'_, PyModule>> {
    ERRORS
        .get_or_try_init(py, || py.import("arm5dof._errors").map(Bound::unbind))
        .map(|m| m.bind(py))
}

/// An exception of the package's class `class` (e.g. `"InputError"`).
pub(crate) fn py_error(py: Python<'_>, class: &str, message: String) -> PyErr {
    let ty = errors_module(py)
        .and_then(|m| m.getattr(class)?.cast_into::<PyType>().map_err(PyErr::from));
    match ty {
        Ok(t) => PyErr::from_type(t, message),
        Err(e) => e,
    }
}

/// The one mapping from core errors to Python exceptions.
pub(crate) fn to_pyerr(py: Python<'_>, e: Error) -> PyErr {
    let class = match e {
        Error::NoJoints
        | Error::BadKind { .. }
        | Error::NonFiniteRow { .. }
        | Error::LimitLength { .. }
        | Error::NanLimit { .. }
        | Error::LimitOrder { .. } => "ArmDefinitionError",
        Error::MemoryLimit { .. } => "MemoryLimitError",
        _ => "InputError",
    };
    py_error(py, class, e.to_string())
}

/// A float64 view of any array-like: zero-copy for float64 arrays, otherwise
/// converted by `arm5dof._errors._as_float_array`, which rejects non-numeric input
/// with a `TypeError` naming the argument.
pub(crate) fn as_f64<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    let py = obj.py();
    let arr = match obj.cast::<PyArrayDyn<f64>>() {
        Ok(a) => a.clone(),
        Err(_) => errors_module(py)?
            .getattr("_as_float_array")?
            .call1((obj, name))?
            .cast_into::<PyArrayDyn<f64>>()
            .map_err(PyErr::from)?,
    };
    arr.try_readonly().map_err(|e| {
        py_error(
            py,
            "InputError",
            format!("{name}: cannot read the array: {e}"),
        )
    })
}

/// Outputs of at least this many values (256 MiB) are allocated by Rust and handed
/// to numpy without a copy; smaller ones by numpy (see [`new_output`]).
const LARGE_OUTPUT: usize = 1 << 25;

/// A fresh float64 array of `shape`, filled by `fill` (which must write every
/// element), the one place that allocates the outputs of batch calls.
///
/// Small outputs are allocated by numpy. Large ones are `vec![0.0; len]` (calloc's
/// fresh zero pages, faulted in by the parallel workers as they write) moved into
/// numpy: numpy's allocator asks for transparent huge pages, which on kernels with
/// THP `defrag = madvise` stalls the first touch of every 2 MiB page in memory
/// compaction. Measured on this project's 2-core machine: the first step-2
/// workspace grid of the paper arm (857 MB) in a fresh process took 1.7 s with
/// numpy's allocation and 0.46 s with calloc'd pages, while for repeated 128 MB
/// outputs (fk of 10^6 configurations, six fresh processes each) numpy's huge pages
/// were faster once warm: 51-57 ms a call against 63-68 ms.
pub(crate) fn new_output<'py>(
    py: Python<'py>,
    shape: &[usize],
    fill: impl FnOnce(&mut [f64]) -> PyResult<()>,
) -> PyResult<Bound<'py, PyAny>> {
    let len: usize = shape.iter().product();
    if len < LARGE_OUTPUT {
        // SAFETY: `fill` writes every element before the array is returned; on an
        // error the array is dropped unread.
        let out = unsafe { numpy::PyArray::<f64, _>::new(py, shape, false) };
        // SAFETY: the array was just created, so no other borrow of it exists.
        let slice = unsafe { out.as_slice_mut() }
            .map_err(|e| py_error(py, "Arm5dofError", format!("output array: {e}")))?;
        fill(slice)?;
        Ok(out.into_any())
    } else {
        let mut data = vec![0.0; len];
        fill(&mut data)?;
        Ok(numpy::PyArray1::from_vec(py, data)
            .reshape(shape)?
            .into_any())
    }
}

/// Checks a caller's ``out=`` array (float64, exactly `shape`, C-contiguous,
/// writeable, not aliasing an input) and lets `fill` write into it.
pub(crate) fn fill_out(
    py: Python<'_>,
    out: &Bound<'_, PyAny>,
    shape: &[usize],
    fill: impl FnOnce(&mut [f64]),
) -> PyResult<()> {
    let err = |msg: String| py_error(py, "InputError", format!("out: {msg}"));
    let expected = shape_str(shape);
    let arr = out
        .cast::<PyArrayDyn<f64>>()
        .map_err(|_| err(format!("expected a float64 numpy array of {expected}")))?;
    if arr.shape() != shape {
        return Err(err(format!(
            "expected {expected}, got {}",
            shape_str(arr.shape())
        )));
    }
    if !arr.is_c_contiguous() {
        return Err(err("expected a C-contiguous array".to_string()));
    }
    let mut rw = arr
        .try_readwrite()
        .map_err(|e| err(format!("cannot write to the array: {e}")))?;
    let slice = rw
        .as_slice_mut()
        .map_err(|e| err(format!("cannot write to the array: {e}")))?;
    fill(slice);
    Ok(())
}

/// A checked float64 input of shape `(k,)` (single) or `(N, k)` (batch).
pub(crate) struct Rows<'py> {
    arr: Option<PyReadonlyArrayDyn<'py, f64>>,
    owned: Option<Vec<f64>>,
    /// `None` for one row of shape `(k,)`, `Some(N)` for a batch.
    pub rows: Option<usize>,
}

impl Rows<'_> {
    /// The values, row-major and contiguous.
    pub fn data(&self) -> &[f64] {
        match (&self.owned, &self.arr) {
            (Some(v), _) => v,
            (None, Some(a)) => a.as_slice().unwrap_or(&[]),
            (None, None) => &[],
        }
    }

    /// Number of rows (1 for a single row).
    pub fn count(&self) -> usize {
        self.rows.unwrap_or(1)
    }
}

/// One degree in radians: the bindings' `degrees=True` arguments.
pub(crate) const DEG: f64 = std::f64::consts::PI / 180.0;

/// Converts the revolute joints' entries of `values` (one per row) from degrees to
/// radians in place; prismatic ones are lengths and stay as given.
pub(crate) fn revolute_degrees_to_radians(values: &mut [f64], rows: &[crate::dh::DhRow]) {
    for (x, r) in values.iter_mut().zip(rows) {
        if r.kind == crate::dh::JointKind::Revolute {
            *x *= DEG;
        }
    }
}

pub(crate) fn shape_str(shape: &[usize]) -> String {
    match shape {
        [] => "a scalar".to_string(),
        [n] => format!("shape ({n},)"),
        s => format!(
            "shape ({})",
            s.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Converts `obj` to rows of `k` finite values: shape `(k,)` or `(N, k)`.
pub(crate) fn rows_of<'py>(
    obj: &Bound<'py, PyAny>,
    name: &'static str,
    k: usize,
) -> PyResult<Rows<'py>> {
    rows_with_shape(obj, name, &[k])
}

/// Converts `obj` to rows whose trailing shape is `inner` (e.g. `[3]` for points,
/// `[4, 4]` for poses): shape `inner` (single) or `(N, *inner)` (batch), all finite.
pub(crate) fn rows_with_shape<'py>(
    obj: &Bound<'py, PyAny>,
    name: &'static str,
    inner: &[usize],
) -> PyResult<Rows<'py>> {
    let py = obj.py();
    if let [k] = inner {
        if let Some(v) = flat_number_list(obj, *k) {
            let out = Rows {
                arr: None,
                owned: Some(v),
                rows: None,
            };
            check_finite(py, &out, name, inner)?;
            return Ok(out);
        }
    }
    let arr = as_f64(obj, name)?;
    let shape = arr.shape().to_vec();
    let rows = if shape.as_slice() == inner {
        None
    } else if shape.len() == inner.len() + 1 && &shape[1..] == inner {
        Some(shape[0])
    } else {
        let inner_s = inner
            .iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(", ");
        let single = if inner.len() == 1 {
            format!("({inner_s},)")
        } else {
            format!("({inner_s})")
        };
        return Err(py_error(
            py,
            "InputError",
            format!(
                "{name}: expected shape {single} or (N, {inner_s}), got {}",
                shape_str(&shape)
            ),
        ));
    };
    // `as_slice` also accepts Fortran-ordered arrays: only a C-contiguous array can be
    // read row-major in place; anything else is copied in logical (C) order.
    let owned = if arr.is_c_contiguous() {
        None
    } else {
        Some(arr.as_array().iter().copied().collect())
    };
    let out = Rows {
        arr: Some(arr),
        owned,
        rows,
    };
    check_finite(py, &out, name, inner)?;
    Ok(out)
}

/// A list or tuple of exactly `k` Python floats or ints (not bools), read without
/// numpy: the common `arm.fk([0.1, 2, ...])` call. `None` for anything else.
fn flat_number_list(obj: &Bound<'_, PyAny>, k: usize) -> Option<Vec<f64>> {
    use pyo3::types::{PyBool, PyFloat, PyInt, PyList, PyTuple};
    let read = |item: Bound<'_, PyAny>| -> Option<f64> {
        if let Ok(f) = item.cast::<PyFloat>() {
            Some(f.value())
        } else if item.is_instance_of::<PyInt>() && !item.is_instance_of::<PyBool>() {
            item.extract::<f64>().ok()
        } else {
            None
        }
    };
    if let Ok(list) = obj.cast::<PyList>() {
        if list.len() != k {
            return None;
        }
        list.iter().map(read).collect()
    } else if let Ok(tuple) = obj.cast::<PyTuple>() {
        if tuple.len() != k {
            return None;
        }
        tuple.iter().map(read).collect()
    } else {
        None
    }
}

/// Raises for the first non-finite value, naming its index in the argument.
fn check_finite(py: Python<'_>, out: &Rows<'_>, name: &str, inner: &[usize]) -> PyResult<()> {
    let rows = out.rows;
    let data = out.data();
    if let Some(idx) = data.iter().position(|x| !x.is_finite()) {
        let k: usize = inner.iter().product();
        let mut pos: Vec<usize> = Vec::new();
        let mut rem = idx % k.max(1);
        for (d, _) in inner.iter().enumerate() {
            let stride: usize = inner[d + 1..].iter().product();
            pos.push(rem / stride);
            rem %= stride;
        }
        if rows.is_some() {
            pos.insert(0, idx / k.max(1));
        }
        let pos_s = pos
            .iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(", ");
        return Err(py_error(
            py,
            "InputError",
            format!(
                "{name}[{pos_s}]: expected a finite number, got {}",
                data[idx]
            ),
        ));
    }
    Ok(())
}

/// A 1-D vector of exactly `n` values (finite unless `allow_inf`), e.g. joint limits.
pub(crate) fn vector_of(
    obj: &Bound<'_, PyAny>,
    name: &'static str,
    n: usize,
    allow_inf: bool,
) -> PyResult<Vec<f64>> {
    let py = obj.py();
    let arr = as_f64(obj, name)?;
    if arr.ndim() != 1 || arr.len() != n {
        return Err(py_error(
            py,
            "InputError",
            format!(
                "{name}: expected shape ({n},), got {}",
                shape_str(arr.shape())
            ),
        ));
    }
    let v: Vec<f64> = arr.as_array().iter().copied().collect();
    for (i, x) in v.iter().enumerate() {
        if x.is_nan() || (!allow_inf && x.is_infinite()) {
            let what = if allow_inf {
                "a number or +-inf"
            } else {
                "a finite number"
            };
            return Err(py_error(
                py,
                "InputError",
                format!("{name}[{i}]: expected {what}, got {x}"),
            ));
        }
    }
    Ok(v)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<arm::PyArm>()?;
    m.add_class::<ik::PyIkResult>()?;
    m.add_class::<ik::PyIkBatchResult>()?;
    m.add_class::<ik::PyIkPathResult>()?;
    m.add_class::<workspace::PyGrid>()?;
    m.add_function(wrap_pyfunction!(workspace::reach_grid, m)?)?;
    m.add_function(wrap_pyfunction!(workspace::reach_samples, m)?)?;
    m.add_function(wrap_pyfunction!(workspace::sample_configs, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
