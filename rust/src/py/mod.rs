//! Python bindings: conversion at the boundary only, no kinematics here.
//!
//! Inputs are taken as any array-like (zero-copy for float64 numpy arrays), checked
//! for shape and finiteness with messages that name the argument; outputs are fresh
//! numpy arrays written in place by the core. Batch work releases the GIL. Every
//! core error is mapped onto the package's exception hierarchy (defined in Python,
//! `arm5dof/_errors.py`, so that input faults can subclass both the package root and
//! `ValueError`) in one place: [`to_pyerr`].

mod arm;
mod capability;
mod collide;
mod ik;
mod robot;
mod traj;
mod workspace;

use crate::error::Error;
use numpy::{
    PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyType;

static ERRORS: PyOnceLock<Py<PyModule>> = PyOnceLock::new();

/// Batches at least this large release the GIL while the core works.
pub(crate) const DETACH_ROWS: usize = 64;

/// Releases the GIL and runs `f` on a thread pool with live threads, also in a
/// child forked after parallel work ([`crate::par::install`]). Every batch call of
/// the bindings goes through here. A panic becomes an `InternalError` (see
/// [`guarded`]).
pub(crate) fn detach<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> T + Send,
{
    let run = std::panic::AssertUnwindSafe(f);
    py.detach(|| std::panic::catch_unwind(|| crate::par::install(run)))
        .map_err(|payload| internal_error(py, payload.as_ref()))
}

/// Releases the GIL and runs `f` on the calling thread: for work that the core
/// watches (`crate::watch`), whose `between` must run on this thread to see
/// Ctrl-C (parallel work starts its own pool thread there). A panic becomes an
/// `InternalError` (see [`guarded`]).
pub(crate) fn release<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> T + Send,
{
    let run = std::panic::AssertUnwindSafe(f);
    py.detach(|| std::panic::catch_unwind(run))
        .map_err(|payload| internal_error(py, payload.as_ref()))
}

/// The `between(done, total)` of a watched core call (`crate::watch`): with the
/// GIL re-acquired, Ctrl-C checked and `report(done, total)` called if given; an
/// exception from either stops the work. At the end of a call without `report`
/// it does nothing: Python checks for Ctrl-C itself when the call returns.
pub(crate) fn between(
    report: Option<&Py<PyAny>>,
) -> impl FnMut(u64, u64) -> PyResult<()> + Send + '_ {
    move |done, total| {
        if report.is_none() && done >= total {
            return Ok(());
        }
        Python::attach(|py| {
            py.check_signals()?;
            if let Some(f) = report {
                f.call1(py, (done, total))?;
            }
            Ok(())
        })
    }
}

/// Runs `f` with the caller's `progress=` argument made one `report(done, total)`
/// callable (or `None`: silent) by `arm5dof._progress.reporter`, whose tqdm bar
/// (`progress=True`) is closed when `f` returns or fails.
pub(crate) fn with_progress<T>(
    py: Python<'_>,
    progress: Option<&Bound<'_, PyAny>>,
    desc: &str,
    unit: &str,
    f: impl FnOnce(Option<&Py<PyAny>>) -> PyResult<T>,
) -> PyResult<T> {
    let Some(p) = progress.filter(|p| !p.is_none()) else {
        return f(None);
    };
    let kwargs = pyo3::types::PyDict::new(py);
    kwargs.set_item("desc", desc)?;
    kwargs.set_item("unit", unit)?;
    let cm = py
        .import("arm5dof._progress")?
        .getattr("reporter")?
        .call((p,), Some(&kwargs))?;
    let report = cm.call_method0("__enter__")?;
    let report = (!report.is_none()).then(|| report.unbind());
    let out = f(report.as_ref());
    let closed = cm.call_method1("__exit__", (py.None(), py.None(), py.None()));
    let out = out?;
    closed?;
    Ok(out)
}

/// Results at least this large are checked against the default memory budget
/// (`arm5dof._memory.memory_budget`) before anything is allocated; smaller ones
/// are not worth reading `/proc` for.
const BUDGET_CHECK_BYTES: u64 = 64 << 20;

/// Refuses `needed` bytes for `what` when they exceed the default memory budget
/// ([`crate::error::Error::MemoryLimit`] with `advice`).
pub(crate) fn check_memory(
    py: Python<'_>,
    what: impl FnOnce() -> String,
    needed: u64,
    advice: &'static str,
) -> PyResult<()> {
    if needed < BUDGET_CHECK_BYTES {
        return Ok(());
    }
    let limit: u64 = py
        .import("arm5dof._memory")?
        .getattr("memory_budget")?
        .call0()?
        .extract()?;
    crate::error::check_memory(what, needed, limit, advice).map_err(|e| to_pyerr(py, e))
}

/// A tuple of `items`, or a `MemoryLimitError` when Python cannot allocate it
/// (pyo3's `PyTuple::new` panics then).
pub(crate) fn tuple_of<'py>(
    py: Python<'py>,
    items: Vec<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
    let len = isize::try_from(items.len()).map_err(|_| out_of_memory(py, &[items.len()]))?;
    // SAFETY: `PyTuple_New` returns a new reference or null with a Python
    // exception set; each of its `len` slots is then set once, by
    // `PyTuple_SetItem`, which steals the reference `into_ptr` hands it, before the
    // tuple is used.
    unsafe {
        let ptr = pyo3::ffi::PyTuple_New(len);
        if ptr.is_null() {
            let e = PyErr::fetch(py);
            return Err(if e.is_instance_of::<pyo3::exceptions::PyMemoryError>(py) {
                out_of_memory(py, &[items.len()])
            } else {
                e
            });
        }
        for (i, item) in items.into_iter().enumerate() {
            pyo3::ffi::PyTuple_SetItem(ptr, i as isize, item.into_ptr());
        }
        Ok(Bound::from_owned_ptr(py, ptr).cast_into_unchecked())
    }
}

/// Runs the body `f` of a binding with panics caught: a panic (a broken internal
/// invariant, never user input) becomes an `InternalError`, an `Arm5dofError`,
/// instead of pyo3's `PanicException`, which derives from `BaseException` and so
/// escapes `except Exception`. Every binding that computes anything runs its body
/// through here (or [`detach`]).
pub(crate) fn guarded<T>(py: Python<'_>, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
        .unwrap_or_else(|payload| Err(internal_error(py, payload.as_ref())))
}

/// The `InternalError` of a caught panic's payload.
fn internal_error(py: Python<'_>, payload: &(dyn std::any::Any + Send)) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_default();
    py_error(
        py,
        "InternalError",
        format!("internal error (please report it): {what}"),
    )
}

/// Panics on the calling thread (`in_pool=False`) or inside a GIL-released batch
/// (`True`): for the test suite, which checks that every caught panic is an
/// `InternalError`.
#[pyfunction]
#[pyo3(signature = (in_pool))]
fn _panic_for_tests(py: Python<'_>, in_pool: bool) -> PyResult<()> {
    if in_pool {
        detach(py, || panic!("a test panic inside a batch"))
    } else {
        guarded(py, || panic!("a test panic"))
    }
}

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
        | Error::LimitOrder { .. }
        | Error::EmptyLimits { .. }
        | Error::BadTransform { .. }
        | Error::ArmDefinition { .. } => "ArmDefinitionError",
        Error::MemoryLimit { .. } | Error::OutOfMemory { .. } => "MemoryLimitError",
        _ => "InputError",
    };
    py_error(py, class, e.to_string())
}

/// An array argument as C-contiguous, aligned, native-endian float64 values: the
/// one input path of every array argument (q, targets, poses, steps, limits).
///
/// A numpy float64 array that is already C-contiguous, aligned and native-endian
/// is read in place (zero-copy); anything else (Fortran order, negative or zero
/// strides, strides that are not a multiple of 8 such as the fields of packed
/// records, misaligned or big-endian data, other real dtypes, lists) is copied by
/// numpy in `arm5dof._validate.as_float_array`, which reads every layout right and
/// refuses non-numeric input with a `TypeError` naming the argument.
pub(crate) struct F64Array<'py> {
    arr: PyReadonlyArrayDyn<'py, f64>,
    /// The caller's own array when it is read in place (for the `out=` overlap test).
    in_place: bool,
}

impl<'py> F64Array<'py> {
    /// The values in C order.
    pub fn data(&self) -> &[f64] {
        // Never empty by accident: `as_f64` only builds C-contiguous arrays, whose
        // `as_slice` cannot fail.
        self.arr.as_slice().unwrap_or(&[])
    }

    pub fn shape(&self) -> &[usize] {
        self.arr.shape()
    }

    pub fn ndim(&self) -> usize {
        self.arr.ndim()
    }

    pub fn len(&self) -> usize {
        self.arr.len()
    }

    /// The caller's array, when it is read in place (no copy was made).
    fn source(&self) -> Option<&Bound<'py, PyArrayDyn<f64>>> {
        self.in_place.then(|| &*self.arr)
    }
}

/// Whether `a` can be read in place as C-order float64 values.
fn readable_in_place(a: &Bound<'_, PyArrayDyn<f64>>) -> bool {
    a.is_c_contiguous() && a.is_aligned() && a.dtype().is_native_byteorder() != Some(false)
}

/// Reads any array-like as C-contiguous float64 values; see [`F64Array`].
pub(crate) fn as_f64<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<F64Array<'py>> {
    let py = obj.py();
    let (arr, in_place) = match obj.cast::<PyArrayDyn<f64>>() {
        Ok(a) if readable_in_place(a) => (a.clone(), true),
        _ => (
            py.import("arm5dof._validate")?
                .getattr("as_float_array")?
                .call1((obj, name))?
                .cast_into::<PyArrayDyn<f64>>()
                .map_err(PyErr::from)?,
            false,
        ),
    };
    if !readable_in_place(&arr) {
        return Err(py_error(
            py,
            "Arm5dofError",
            format!("{name}: internal error: the converted array is not C-contiguous float64"),
        ));
    }
    let arr = arr.try_readonly().map_err(|_| {
        py_error(
            py,
            "InputError",
            format!(
                "{name}: the array is being written by a running call (it is the out= of a \
                 call in another thread); wait for that call or pass a copy"
            ),
        )
    })?;
    Ok(F64Array { arr, in_place })
}

/// Outputs of at least this many values (256 MiB) are allocated by Rust and handed
/// to numpy without a copy; smaller ones by numpy (see [`new_output`]).
const LARGE_OUTPUT: usize = 1 << 25;

/// A fresh float64 array of `shape`, filled by `fill`, the one place that
/// allocates the outputs of batch calls. Every element starts at zero, so an
/// element `fill` leaves alone reads as 0.0, never as uninitialised memory.
///
/// Small outputs are allocated by numpy and zeroed here. Large ones are
/// `vec![0.0; len]` (calloc's fresh zero pages, faulted in by the parallel workers
/// as they write) moved into numpy: numpy's allocator asks for transparent huge
/// pages, and a huge page is a whole free 2 MiB block, the unit a VM's free page
/// reporting (virtio-balloon, `page_reporting_order` 9) returns to the hypervisor,
/// so its first touch faults on the host as well (docs/performance.md).
pub(crate) fn new_output<'py>(
    py: Python<'py>,
    shape: &[usize],
    fill: impl FnOnce(&mut [f64]) -> PyResult<()>,
) -> PyResult<Bound<'py, PyAny>> {
    let len = shape
        .iter()
        .try_fold(1usize, |a, &b| a.checked_mul(b))
        .filter(|&l| l <= isize::MAX as usize / 8)
        .ok_or_else(|| out_of_memory(py, shape))?;
    if len < LARGE_OUTPUT {
        let out = numpy_empty(py, shape)?;
        // SAFETY: `out` is a fresh C-contiguous array of `len` f64 values, so its
        // data pointer is valid for `len` writes.
        unsafe { std::ptr::write_bytes(out.data(), 0, len) };
        // SAFETY: `out` was just created, so no other borrow of its data exists, and
        // every element was initialised above.
        let slice = unsafe { out.as_slice_mut() }
            .map_err(|e| py_error(py, "Arm5dofError", format!("output array: {e}")))?;
        fill(slice)?;
        Ok(out.into_any())
    } else {
        let mut data = crate::alloc::try_zeroed(len).ok_or_else(|| out_of_memory(py, shape))?;
        fill(&mut data)?;
        Ok(numpy::PyArray1::from_vec(py, data)
            .reshape(shape)?
            .into_any())
    }
}

/// The `MemoryLimitError` of an output of `shape` that could not be allocated.
pub(crate) fn out_of_memory(py: Python<'_>, shape: &[usize]) -> PyErr {
    let bytes = shape.iter().map(|&x| x as f64).product::<f64>() * 8.0;
    py_error(
        py,
        "MemoryLimitError",
        format!(
            "the output of {} needs {bytes:.4} bytes ({:.2} GiB), which could not be allocated",
            shape_str(shape),
            bytes / 1073741824.0
        ),
    )
}

/// An uninitialised C-order float64 numpy array (callers initialise it before any
/// reference to its data is formed); numpy's allocation failure is raised as
/// `MemoryLimitError` (rust-numpy's `PyArray::new` would panic on it).
fn numpy_empty<'py>(py: Python<'py>, shape: &[usize]) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    use numpy::npyffi::{self, npy_intp, PY_ARRAY_API};
    use numpy::Element;
    let mut dims: Vec<npy_intp> = shape.iter().map(|&d| d as npy_intp).collect();
    // SAFETY: the arguments follow numpy's C API for PyArray_NewFromDescr (which
    // steals the dtype reference); a null result has set a Python exception.
    unsafe {
        let ptr = PY_ARRAY_API.PyArray_NewFromDescr(
            py,
            npyffi::get_type_object(py, npyffi::NpyTypes::PyArray_Type),
            f64::get_dtype(py).into_dtype_ptr(),
            dims.len() as std::os::raw::c_int,
            dims.as_mut_ptr(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            0,
            std::ptr::null_mut(),
        );
        if ptr.is_null() {
            let e = PyErr::fetch(py);
            return Err(if e.is_instance_of::<pyo3::exceptions::PyMemoryError>(py) {
                out_of_memory(py, shape)
            } else {
                e
            });
        }
        Ok(Bound::from_owned_ptr(py, ptr).cast_into_unchecked())
    }
}

/// Checks a caller's ``out=`` array (float64, exactly `shape`, C-contiguous,
/// aligned, native-endian, writeable, sharing no memory with any of `inputs`) and
/// lets `fill` write into it.
pub(crate) fn fill_out(
    py: Python<'_>,
    out: &Bound<'_, PyAny>,
    shape: &[usize],
    inputs: &[(&str, &F64Array<'_>)],
    fill: impl FnOnce(&mut [f64]) -> PyResult<()>,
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
    if !readable_in_place(arr) {
        return Err(err(
            "expected a C-contiguous, aligned, native-endian array (np.empty(shape))".to_string(),
        ));
    }
    // Both are C-contiguous, so each occupies exactly `[data, data + nbytes)` and
    // intersecting ranges are numpy's exact overlap (`np.shares_memory`), whatever
    // base objects the two views have.
    let span = |a: &Bound<'_, PyArrayDyn<f64>>| {
        let start = a.data() as usize;
        start..start + a.len() * std::mem::size_of::<f64>()
    };
    let o = span(arr);
    for (name, input) in inputs {
        if let Some(src) = input.source() {
            let i = span(src);
            if !o.is_empty() && !i.is_empty() && o.start < i.end && i.start < o.end {
                return Err(err(format!(
                    "shares memory with {name}; pass a separate output array"
                )));
            }
        }
    }
    let mut rw = arr.try_readwrite().map_err(|_| {
        err(
            "cannot write to the array: it is read-only, or in use by a running call \
             (in another thread)"
                .to_string(),
        )
    })?;
    let slice = rw
        .as_slice_mut()
        .map_err(|e| err(format!("cannot write to the array: {e}")))?;
    fill(slice)
}

/// A checked float64 input of shape `(k,)` (single) or `(N, k)` (batch).
pub(crate) struct Rows<'py> {
    values: Values<'py>,
    /// `None` for one row of shape `(k,)`, `Some(N)` for a batch.
    pub rows: Option<usize>,
}

enum Values<'py> {
    List(Vec<f64>),
    Array(F64Array<'py>),
}

impl<'py> Rows<'py> {
    /// The values, row-major and contiguous.
    pub fn data(&self) -> &[f64] {
        match &self.values {
            Values::List(v) => v,
            Values::Array(a) => a.data(),
        }
    }

    /// Number of rows (1 for a single row).
    pub fn count(&self) -> usize {
        self.rows.unwrap_or(1)
    }

    /// The array read, for the `out=` overlap test (`None` for a Python list).
    pub fn array(&self) -> Option<&F64Array<'py>> {
        match &self.values {
            Values::List(_) => None,
            Values::Array(a) => Some(a),
        }
    }
}

/// One degree in radians: the bindings' `degrees=True` arguments.
pub(crate) const DEG: f64 = std::f64::consts::PI / 180.0;

/// Converts the revolute joints' entries of `values` (one per joint) from degrees
/// to radians in place; prismatic ones are lengths and stay as given.
pub(crate) fn revolute_degrees_to_radians(values: &mut [f64], kinds: &[crate::model::JointKind]) {
    for (x, k) in values.iter_mut().zip(kinds) {
        if *k == crate::model::JointKind::Revolute {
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
    let out = rows_any_values(obj, name, inner)?;
    check_finite(obj.py(), &out, name, inner)?;
    Ok(out)
}

/// [`rows_of`] for a batch whose finiteness the core checks, fused with its kernel
/// ([`crate::Chain::fk_batch_checked`]): a single row `(k,)` is checked here, a
/// batch `(N, k)` is not.
pub(crate) fn rows_for_checked_batch<'py>(
    obj: &Bound<'py, PyAny>,
    name: &'static str,
    k: usize,
) -> PyResult<Rows<'py>> {
    let out = rows_any_values(obj, name, &[k])?;
    if out.rows.is_none() {
        check_finite(obj.py(), &out, name, &[k])?;
    }
    Ok(out)
}

/// [`rows_with_shape`] without the finiteness check.
fn rows_any_values<'py>(
    obj: &Bound<'py, PyAny>,
    name: &'static str,
    inner: &[usize],
) -> PyResult<Rows<'py>> {
    let py = obj.py();
    if let [k] = inner {
        if let Some(v) = flat_number_list(obj, *k) {
            return Ok(Rows {
                values: Values::List(v),
                rows: None,
            });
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
    Ok(Rows {
        values: Values::Array(arr),
        rows,
    })
}

/// The Python type name of `obj`, for messages.
fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".into())
}

/// A scalar argument as a float (Python or numpy number, not a bool), or an
/// `InputTypeError` naming `name`; `None` gives `default`.
pub(crate) fn arg_f64(obj: Option<&Bound<'_, PyAny>>, name: &str, default: f64) -> PyResult<f64> {
    let Some(o) = obj.filter(|o| !o.is_none()) else {
        return Ok(default);
    };
    let is_number = !is_bool(o)
        && !o.is_instance_of::<pyo3::types::PyString>()
        && (o.hasattr("__float__")? || o.hasattr("__index__")?);
    match is_number.then(|| o.extract::<f64>()) {
        Some(Ok(x)) => Ok(x),
        _ => Err(py_error(
            o.py(),
            "InputTypeError",
            format!("{name}: expected a number, got {}", type_name(o)),
        )),
    }
}

/// A flag argument: `True`/`False` (Python or numpy), or an `InputTypeError`
/// naming `name`; `None` gives `default`.
pub(crate) fn arg_bool(
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
    default: bool,
) -> PyResult<bool> {
    let Some(o) = obj.filter(|o| !o.is_none()) else {
        return Ok(default);
    };
    if is_bool(o) {
        return o.is_truthy();
    }
    Err(py_error(
        o.py(),
        "InputTypeError",
        format!("{name}: expected True or False, got {}", type_name(o)),
    ))
}

/// A text argument, or an `InputTypeError` naming `name`; `None` gives "".
pub(crate) fn arg_str(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<String> {
    let Some(o) = obj.filter(|o| !o.is_none()) else {
        return Ok(String::new());
    };
    if !o.is_instance_of::<pyo3::types::PyString>() {
        return Err(py_error(
            o.py(),
            "InputTypeError",
            format!("{name}: expected a string, got {}", type_name(o)),
        ));
    }
    o.extract::<String>()
}

/// An optional text argument: `None` stays `None`, anything but a string is an
/// `InputTypeError` naming `name`.
pub(crate) fn opt_str(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<String>> {
    match obj.filter(|o| !o.is_none()) {
        Some(o) => arg_str(Some(o), name).map(Some),
        None => Ok(None),
    }
}

/// An optional list or tuple of strings; anything else is an `InputTypeError`
/// naming `name` (a single string too: it is not a list of names).
pub(crate) fn string_list(
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
) -> PyResult<Option<Vec<String>>> {
    use pyo3::types::{PyList, PyTuple};
    let Some(o) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let type_error = |what: String| py_error(o.py(), "InputTypeError", format!("{name}: {what}"));
    if !(o.is_instance_of::<PyList>() || o.is_instance_of::<PyTuple>()) {
        return Err(type_error(format!(
            "expected a list of strings, got {}",
            type_name(o)
        )));
    }
    o.try_iter()?
        .enumerate()
        .map(|(i, item)| {
            let item = item?;
            if item.is_instance_of::<pyo3::types::PyString>() {
                item.extract::<String>()
            } else {
                Err(type_error(format!(
                    "expected a list of strings, got {} at index {i}",
                    type_name(&item)
                )))
            }
        })
        .collect::<PyResult<Vec<String>>>()
        .map(Some)
}

/// An integer argument in `[min, max]` (Python or numpy int, not a bool): an
/// `InputTypeError` or `InputError` naming `name` otherwise, also for ints beyond
/// 64 bits; `None` gives `default`.
pub(crate) fn arg_u64(
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
    min: u64,
    max: u64,
    default: u64,
) -> PyResult<u64> {
    let Some(o) = obj.filter(|o| !o.is_none()) else {
        return Ok(default);
    };
    let py = o.py();
    if is_bool(o) || !o.hasattr("__index__")? {
        return Err(py_error(
            py,
            "InputTypeError",
            format!("{name}: expected an integer, got {}", type_name(o)),
        ));
    }
    match o.extract::<u64>() {
        Ok(k) if (min..=max).contains(&k) => Ok(k),
        _ => Err(py_error(
            py,
            "InputError",
            format!(
                "{name}: expected an integer in [{min}, {max}], got {}",
                o.str().map(|s| s.to_string()).unwrap_or_default()
            ),
        )),
    }
}

/// Whether `obj` is a Python or numpy bool, refused where numbers are expected
/// (numpy and `float()` would read it as 0 or 1).
pub(crate) fn is_bool(obj: &Bound<'_, PyAny>) -> bool {
    obj.is_instance_of::<pyo3::types::PyBool>()
        || obj
            .get_type()
            .fully_qualified_name()
            .is_ok_and(|n| n == "numpy.bool" || n == "numpy.bool_")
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
    let v: Vec<f64> = arr.data().to_vec();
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
    // Record this process as the owner of rayon's global pool before any work, so
    // that a child forked later (even after IK batches) gets a pool of its own.
    crate::par::claim_global_pool();
    m.add_class::<arm::PyArm>()?;
    m.add_function(wrap_pyfunction!(robot::read_urdf_arm, m)?)?;
    m.add_class::<robot::PyLinkShape>()?;
    m.add_class::<ik::PyIkResult>()?;
    m.add_function(wrap_pyfunction!(ik::ik_defaults, m)?)?;
    m.add_class::<ik::PyIkBatchResult>()?;
    m.add_class::<ik::PyIkPathResult>()?;
    m.add_class::<workspace::PyGrid>()?;
    m.add_function(wrap_pyfunction!(workspace::grid_shape, m)?)?;
    m.add_function(wrap_pyfunction!(workspace::reach_grid, m)?)?;
    m.add_function(wrap_pyfunction!(workspace::reach_samples, m)?)?;
    m.add_function(wrap_pyfunction!(workspace::sample_configs, m)?)?;
    capability::register(m)?;
    collide::register(m)?;
    m.add_function(wrap_pyfunction!(traj::time_optimal, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    let range = &crate::traj::MAGNITUDE;
    m.add("TRAJECTORY_LIMIT_RANGE", (*range.start(), *range.end()))?;
    let rows: Vec<(String, f64, f64, f64, f64)> = crate::model::PAPER_DH_ROWS
        .iter()
        .map(|&(k, theta, d, a, alpha)| (k.letter().to_string(), theta, d, a, alpha))
        .collect();
    m.add("PAPER_DH_ROWS", pyo3::types::PyTuple::new(m.py(), rows)?)?;
    m.add(
        "PAPER_QMAX",
        pyo3::types::PyTuple::new(m.py(), crate::model::PAPER_QMAX)?,
    )?;
    Ok(())
}
