//! Bindings of the workspace grid and the reachability maps.
//!
//! Long enumerations run in chunks: each chunk releases the GIL and runs on every
//! core, and between chunks `check_signals` lets Ctrl-C stop the work.

use super::arm::PyArm;
use super::{arg_u64, as_f64, detach, new_output, py_error, revolute_degrees_to_radians, to_pyerr};
use crate::workspace::reach::{self, Accumulator, Counts, ReachMap, VoxelBox, SAMPLE_BLOCK};
use crate::workspace::Grid;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt, PyList, PyTuple};
use std::sync::Arc;

/// Configurations per chunk when materialising points (about 0.03 s of work).
const POINT_CHUNK: usize = 1 << 22;
/// Configurations per chunk when counting voxels (about 0.1 s of work).
const COUNT_CHUNK: usize = 1 << 24;

/// A regular grid over the joint limits of an arm; see ``arm5dof.workspace_grid``.
#[pyclass(module = "arm5dof._core", name = "Grid", frozen)]
pub struct PyGrid {
    grid: Arc<Grid>,
}

impl PyGrid {
    /// The core grid.
    pub(crate) fn grid(&self) -> &Grid {
        &self.grid
    }
}

fn parse_steps(step: &Bound<'_, PyAny>, arm: &PyArm, degrees: bool) -> PyResult<Vec<f64>> {
    let py = step.py();
    let n = arm.chain.dof();
    if step.is_instance_of::<PyBool>() {
        return Err(py_error(
            py,
            "InputTypeError",
            "step: expected a number or one number per joint, got a bool".into(),
        ));
    }
    // Python and numpy scalars (numpy turns 0-d inputs into shape (1,)).
    let scalar = step.is_instance_of::<PyFloat>()
        || step.is_instance_of::<PyInt>()
        || step
            .getattr("ndim")
            .ok()
            .and_then(|d| d.extract::<usize>().ok())
            == Some(0);
    let arr = as_f64(step, "step")?;
    let mut v: Vec<f64> = match arr.ndim() {
        _ if scalar && arr.len() == 1 => vec![arr.data()[0]; n],
        1 if arr.len() == n => arr.data().to_vec(),
        _ => {
            return Err(py_error(
                py,
                "InputError",
                format!(
                    "step: expected one number or one per joint, shape ({n},), got {}",
                    super::shape_str(arr.shape())
                ),
            ))
        }
    };
    if degrees {
        revolute_degrees_to_radians(&mut v, arm.chain.joint_kinds());
    }
    Ok(v)
}

/// A box `(lower (3,), upper (3,))`.
type Bounds<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

#[pymethods]
impl PyGrid {
    /// The grid of ``arm`` with ``step`` (one number or one per joint); its tables
    /// (32 bytes per joint value) are checked against ``memory_limit`` bytes first.
    #[new]
    #[pyo3(signature = (arm, step, *, include_upper=false, degrees=false, memory_limit=u64::MAX))]
    fn new(
        arm: &Bound<'_, PyArm>,
        step: &Bound<'_, PyAny>,
        include_upper: bool,
        degrees: bool,
        memory_limit: u64,
    ) -> PyResult<Self> {
        let py = arm.py();
        let a = arm.get();
        let steps = parse_steps(step, a, degrees)?;
        let grid = Grid::with_budget(&a.chain, &steps, include_upper, memory_limit)
            .map_err(|e| to_pyerr(py, e))?;
        Ok(PyGrid {
            grid: Arc::new(grid),
        })
    }

    /// Number of configurations.
    #[getter]
    fn count(&self) -> usize {
        self.grid.count()
    }

    /// Number of values of every joint, a tuple of n ints.
    #[getter]
    fn shape<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.grid.shape())
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.grid.chain().dof()
    }

    /// The values of every joint: a list of n float arrays (radians / length units).
    #[getter]
    fn axes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(
            py,
            self.grid.axes().iter().map(|a| PyArray1::from_slice(py, a)),
        )
    }

    /// Tool positions (``frames=False``, shape (K, 3)) or every frame origin
    /// (``frames=True``, shape (K, n+1, 3)) of configurations ``start .. stop``.
    #[pyo3(signature = (start=None, stop=None, *, frames=false))]
    fn positions<'py>(
        &self,
        py: Python<'py>,
        start: Option<&Bound<'py, PyAny>>,
        stop: Option<&Bound<'py, PyAny>>,
        frames: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let count = self.grid.count();
        let c = count as u64;
        let start = arg_u64(start, "start", 0, c, 0)? as usize;
        let stop = arg_u64(stop, "stop", 0, c, c)? as usize;
        if !(start <= stop && stop <= count) {
            return Err(py_error(
                py,
                "InputError",
                format!("start, stop: expected 0 <= start <= stop <= {count}, got {start}, {stop}"),
            ));
        }
        let n = self.grid.chain().dof();
        let k = stop - start;
        let width = if frames { 3 * (n + 1) } else { 3 };
        let shape: Vec<usize> = if frames {
            vec![k, n + 1, 3]
        } else {
            vec![k, 3]
        };
        let grid = &*self.grid;
        new_output(py, &shape, |slice| {
            let mut a = start;
            for part in slice.chunks_mut(POINT_CHUNK * width) {
                detach(py, || {
                    if frames {
                        grid.frame_origins_into(a, part)
                    } else {
                        grid.positions_into(a, part)
                    }
                })?;
                a += part.len() / width;
                py.check_signals()?;
            }
            Ok(())
        })
    }

    /// A box ``(lower (3,), upper (3,))`` that contains every tool position,
    /// from a pass over the outer joints only (conservative).
    fn bounds_estimate<'py>(&self, py: Python<'py>) -> PyResult<Bounds<'py>> {
        let grid = &*self.grid;
        let (lo, hi) = detach(py, || grid.bounds_estimate())?;
        Ok((PyArray1::from_slice(py, &lo), PyArray1::from_slice(py, &hi)))
    }
}

/// Number of values of every joint of the grid ``Grid(arm, step, ...)`` would
/// build, a tuple of n ints, without allocating it.
#[pyfunction]
#[pyo3(signature = (arm, step, *, include_upper=false, degrees=false))]
pub(crate) fn grid_shape<'py>(
    arm: &Bound<'py, PyArm>,
    step: &Bound<'py, PyAny>,
    include_upper: bool,
    degrees: bool,
) -> PyResult<Bound<'py, PyTuple>> {
    let py = arm.py();
    let a = arm.get();
    let steps = parse_steps(step, a, degrees)?;
    let shape = crate::workspace::grid_shape(&a.chain, &steps, include_upper)
        .map_err(|e| to_pyerr(py, e))?;
    PyTuple::new(py, shape)
}

pub(crate) type MapParts<'py> = (
    Bound<'py, PyAny>,
    Bound<'py, PyArray1<f64>>,
    Option<Bound<'py, PyAny>>,
    u64,
);

pub(crate) fn map_to_py<'py>(
    py: Python<'py>,
    map: crate::Result<ReachMap>,
) -> PyResult<MapParts<'py>> {
    let map = map.map_err(|e| to_pyerr(py, e))?;
    let d = map.frame.dims;
    let counts = match map.counts {
        Counts::U32(v) => PyArray1::from_vec(py, v).reshape(d)?.into_any(),
        Counts::U64(v) => PyArray1::from_vec(py, v).reshape(d)?.into_any(),
    };
    let best = match map.best {
        Some(b) => Some(PyArray1::from_vec(py, b).reshape(d)?.into_any()),
        None => None,
    };
    Ok((
        counts,
        PyArray1::from_slice(py, &map.frame.origin),
        best,
        map.total,
    ))
}

pub(crate) fn check_voxel(py: Python<'_>, voxel: f64) -> PyResult<()> {
    if voxel.is_finite() && voxel > 0.0 {
        Ok(())
    } else {
        Err(py_error(
            py,
            "InputError",
            format!("voxel: expected a finite number > 0, got {voxel}"),
        ))
    }
}

/// Calls ``progress(done, total)`` if given: configurations processed so far and in
/// all (``total`` grows if a second pass turns out to be needed). Between chunks,
/// with the GIL held; an exception from it stops the work.
fn report(progress: Option<&Bound<'_, PyAny>>, done: usize, total: usize) -> PyResult<()> {
    if let Some(f) = progress {
        f.call1((done, total))?;
    }
    Ok(())
}

/// Voxel counts of the tool positions of every grid configuration.
///
/// Returns ``(counts (nx, ny, nz), origin (3,), best manipulability or None, total)``.
#[pyfunction]
#[pyo3(signature = (grid, voxel, *, manipulability=false, memory_limit=u64::MAX, progress=None))]
pub(crate) fn reach_grid<'py>(
    py: Python<'py>,
    grid: &PyGrid,
    voxel: f64,
    manipulability: bool,
    memory_limit: u64,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<MapParts<'py>> {
    check_voxel(py, voxel)?;
    let g = &*grid.grid;
    let (lo, hi) = detach(py, || g.bounds_estimate())?;
    let frame = VoxelBox::covering(lo, hi, voxel).map_err(|e| to_pyerr(py, e))?;
    let mut acc = Accumulator::new(frame, manipulability, g.count() as u64, memory_limit)
        .map_err(|e| to_pyerr(py, e))?;
    let mut a = 0;
    while a < g.count() {
        let b = g.count().min(a + COUNT_CHUNK);
        detach(py, || acc.add_grid(g, a, b))?;
        py.check_signals()?;
        report(progress.as_ref(), b, g.count())?;
        a = b;
    }
    let map = detach(py, || acc.finish())?;
    map_to_py(py, map)
}

/// Voxel counts of ``samples`` uniform random configurations of the joint box.
///
/// Returns ``(counts (nx, ny, nz), origin (3,), best manipulability or None, total)``.
#[pyfunction]
#[pyo3(signature = (arm, samples, voxel, *, seed=0, manipulability=false, memory_limit=u64::MAX, progress=None))]
#[allow(clippy::too_many_arguments)] // the Python keyword arguments, one each
pub(crate) fn reach_samples<'py>(
    py: Python<'py>,
    arm: &Bound<'py, PyArm>,
    samples: usize,
    voxel: f64,
    seed: u64,
    manipulability: bool,
    memory_limit: u64,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<MapParts<'py>> {
    check_voxel(py, voxel)?;
    if samples < 1 {
        return Err(py_error(
            py,
            "InputError",
            format!("samples: expected an integer >= 1, got {samples}"),
        ));
    }
    let chain = &*arm.get().chain;
    reach::check_sampling(chain).map_err(|e| to_pyerr(py, e))?;
    let chunk = COUNT_CHUNK / 4 / SAMPLE_BLOCK * SAMPLE_BLOCK;
    let mut done = 0; // for progress: samples processed over all passes
                      // One pass over the samples inside a conservative box of the joint box when
                      // its counters fit the budget; otherwise (or should a sample fall outside it,
                      // which the bound rules out) an exact bound pass first, then the count.
    let (elo, ehi) =
        detach(py, || reach::joint_box_bounds(chain, 1 << 20))?.map_err(|e| to_pyerr(py, e))?;
    if let Ok(frame) = VoxelBox::covering(elo, ehi, voxel) {
        if let Ok(mut acc) = Accumulator::new(frame, manipulability, samples as u64, memory_limit) {
            let mut a = 0;
            while a < samples {
                let b = samples.min(a + chunk);
                detach(py, || acc.add_samples(chain, seed, a, b))?;
                py.check_signals()?;
                report(progress.as_ref(), b, samples)?;
                a = b;
            }
            done = samples;
            if acc.outside() == 0 {
                let map = detach(py, || acc.finish())?;
                return map_to_py(py, map);
            }
        }
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut a = 0;
    while a < samples {
        let b = samples.min(a + chunk);
        let (l, h) = detach(py, || reach::sample_bounds(chain, seed, a, b))?;
        for c in 0..3 {
            lo[c] = lo[c].min(l[c]);
            hi[c] = hi[c].max(h[c]);
        }
        py.check_signals()?;
        report(progress.as_ref(), done + b, done + 2 * samples)?;
        a = b;
    }
    let frame = VoxelBox::covering(lo, hi, voxel).map_err(|e| to_pyerr(py, e))?;
    let mut acc = Accumulator::new(frame, manipulability, samples as u64, memory_limit)
        .map_err(|e| to_pyerr(py, e))?;
    let mut a = 0;
    while a < samples {
        let b = samples.min(a + chunk);
        detach(py, || acc.add_samples(chain, seed, a, b))?;
        py.check_signals()?;
        report(progress.as_ref(), done + samples + b, done + 2 * samples)?;
        a = b;
    }
    let map = detach(py, || acc.finish())?;
    map_to_py(py, map)
}

/// Random configurations ``start .. stop`` of the stream ``seed`` that
/// ``reach_samples`` counts, shape (K, n).
#[pyfunction]
#[pyo3(signature = (arm, start, stop, *, seed=None))]
pub(crate) fn sample_configs<'py>(
    py: Python<'py>,
    arm: &Bound<'py, PyArm>,
    start: &Bound<'py, PyAny>,
    stop: &Bound<'py, PyAny>,
    seed: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let max = usize::MAX as u64;
    let start = arg_u64(Some(start), "start", 0, max, 0)? as usize;
    let stop = arg_u64(Some(stop), "stop", 0, max, 0)? as usize;
    let seed = arg_u64(seed, "seed", 0, u64::MAX, 0)?;
    let chain = &*arm.get().chain;
    reach::check_sampling(chain).map_err(|e| to_pyerr(py, e))?;
    if start > stop {
        return Err(py_error(
            py,
            "InputError",
            format!("start, stop: expected start <= stop, got {start}, {stop}"),
        ));
    }
    let n = chain.dof();
    let len = (stop - start).saturating_mul(n);
    let mut out =
        crate::alloc::try_with_capacity(len, "sample_configs").map_err(|e| to_pyerr(py, e))?;
    for i in start..stop {
        out.extend(reach::sample_config(chain, seed, i));
    }
    Ok(PyArray1::from_vec(py, out)
        .reshape([stop - start, n])?
        .into_any())
}
