//! Bindings of the workspace grid and the reachability maps.
//!
//! Long enumerations run in chunks: each chunk releases the GIL and runs on every
//! core, and between chunks `check_signals` lets Ctrl-C stop the work.

use super::arm::PyArm;
use super::collide::{optional_checker, PyScene};
use super::{arg_u64, as_f64, detach, new_output, py_error, revolute_degrees_to_radians, to_pyerr};
use crate::collide::Checker;
use crate::workspace::reach::{self, Counts, ReachMap};
use crate::workspace::Grid;
use crate::workspace::{free, sampling};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt, PyList, PyTuple};
use std::sync::Arc;

/// Configurations per chunk when materialising points (about 0.03 s of work).
const POINT_CHUNK: usize = 1 << 22;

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
        // Its tables take up to seconds for the finest steps: GIL released.
        let chain = &*a.chain;
        let grid = detach(py, || {
            Grid::with_budget(chain, &steps, include_upper, memory_limit)
        })?
        .map_err(|e| to_pyerr(py, e))?;
        py.check_signals()?;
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
    /// (``frames=True``, shape (K, n+1, 3)) of configurations ``start .. stop``;
    /// ``progress(done, K)`` is called between chunks of the work if given.
    #[pyo3(signature = (start=None, stop=None, *, frames=false, progress=None))]
    fn positions<'py>(
        &self,
        py: Python<'py>,
        start: Option<&Bound<'py, PyAny>>,
        stop: Option<&Bound<'py, PyAny>>,
        frames: bool,
        progress: Option<Py<PyAny>>,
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
        // one frame per link: mimic joints included (as `Arm.fk_frames`)
        let n = self.grid.chain().joint_count();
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
                if let Some(f) = &progress {
                    f.call1(py, (a - start, k))?;
                }
            }
            Ok(())
        })
    }

    /// Whether ``arm`` (the grid's) is collision-free in ``scene`` (and against
    /// itself when ``self_collision``) at each configuration ``start .. stop``:
    /// a bool array (K,); ``progress(done, K)`` is called between chunks.
    #[pyo3(signature = (arm, scene=None, *, self_collision=false, start=None, stop=None, progress=None))]
    #[allow(clippy::too_many_arguments)] // the Python keyword arguments, one each
    fn collision_free<'py>(
        &self,
        py: Python<'py>,
        arm: &Bound<'py, PyArm>,
        scene: Option<&Bound<'py, PyScene>>,
        self_collision: bool,
        start: Option<&Bound<'py, PyAny>>,
        stop: Option<&Bound<'py, PyAny>>,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let count = self.grid.count();
        let c = count as u64;
        let start = arg_u64(start, "start", 0, c, 0)? as usize;
        let stop = arg_u64(stop, "stop", 0, c, c)? as usize;
        if start > stop {
            return Err(py_error(
                py,
                "InputError",
                format!("start, stop: expected 0 <= start <= stop <= {count}, got {start}, {stop}"),
            ));
        }
        let grid = &*self.grid;
        let k = stop - start;
        let mut out =
            crate::alloc::try_filled(k, true, "collision_free").map_err(|e| to_pyerr(py, e))?;
        let Some(checker) = grid_filter(py, grid, Some(arm), scene, self_collision)? else {
            return Ok(PyArray1::from_vec(py, out));
        };
        let mut a = start;
        for part in out.chunks_mut(POINT_CHUNK / 8) {
            detach(py, || free::grid_free_into(grid, &checker, a, part))?;
            a += part.len();
            py.check_signals()?;
            if let Some(f) = &progress {
                f.call1(py, (a - start, k))?;
            }
        }
        Ok(PyArray1::from_vec(py, out))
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

/// A map for Python: ``(counts (nx, ny, nz), base (3 ints), best
/// manipulability or None, total, removed)``, ``base`` the lattice index of
/// voxel (0, 0, 0) (its lower corner is at ``base * voxel``), ``removed`` the
/// configurations left out in collision.
pub(crate) type MapParts<'py> = (
    Bound<'py, PyAny>,
    [i64; 3],
    Option<Bound<'py, PyAny>>,
    u64,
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
    Ok((counts, map.frame.base, best, map.total, map.removed))
}

/// The core's check of a voxel edge, before any work.
pub(crate) fn check_voxel(py: Python<'_>, voxel: f64) -> PyResult<()> {
    reach::check_voxel(voxel).map_err(|e| to_pyerr(py, e))
}

/// The `between` callback of the core's map drivers: with the GIL re-acquired,
/// Ctrl-C checked and ``progress(done, total)`` called if given (configurations
/// processed so far and in all; ``total`` grows if a second pass turns out to be
/// needed); an exception from either stops the work.
fn between(progress: &Option<Py<PyAny>>) -> impl FnMut(u64, u64) -> PyResult<()> + Send + '_ {
    move |done, total| {
        Python::attach(|py| {
            py.check_signals()?;
            if let Some(f) = progress {
                f.call1(py, (done, total))?;
            }
            Ok(())
        })
    }
}

/// The collision filter of a map of `grid` (`None`: every configuration):
/// the check of `arm` (the arm the grid was built from) in `scene` and
/// against itself when `self_collision`.
pub(crate) fn grid_filter(
    py: Python<'_>,
    grid: &Grid,
    arm: Option<&Bound<'_, PyArm>>,
    scene: Option<&Bound<'_, PyScene>>,
    self_collision: bool,
) -> PyResult<Option<Arc<Checker>>> {
    let Some(arm) = arm else {
        if scene.is_none() && !self_collision {
            return Ok(None);
        }
        return Err(py_error(
            py,
            "InputError",
            "arm: a map with scene= or self_collision=True needs the grid's arm".into(),
        ));
    };
    let a = arm.get();
    if a.chain.dof() != grid.chain().dof() {
        return Err(py_error(
            py,
            "InputError",
            format!(
                "arm: expected the grid's arm ({} joints), got an arm of {}",
                grid.chain().dof(),
                a.chain.dof()
            ),
        ));
    }
    optional_checker(py, a, scene, self_collision)
}

/// Voxel counts of the tool positions of every grid configuration; with
/// ``scene`` or ``self_collision``, of the configurations at which ``arm`` (the
/// grid's) is collision-free only.
///
/// Returns ``(counts (nx, ny, nz), base (3 ints), best manipulability or None,
/// total, removed)``; ``base`` is the lattice index of voxel (0, 0, 0),
/// ``removed`` the configurations left out in collision.
#[pyfunction]
#[pyo3(signature = (grid, voxel, *, manipulability=false, memory_limit=u64::MAX, progress=None, arm=None, scene=None, self_collision=false))]
#[allow(clippy::too_many_arguments)] // the Python keyword arguments, one each
pub(crate) fn reach_grid<'py>(
    py: Python<'py>,
    grid: &PyGrid,
    voxel: f64,
    manipulability: bool,
    memory_limit: u64,
    progress: Option<Py<PyAny>>,
    arm: Option<&Bound<'py, PyArm>>,
    scene: Option<&Bound<'py, PyScene>>,
    self_collision: bool,
) -> PyResult<MapParts<'py>> {
    let g = &*grid.grid;
    let filter = grid_filter(py, g, arm, scene, self_collision)?;
    let map = detach(py, || {
        let each = between(&progress);
        reach::grid_map(g, voxel, manipulability, memory_limit, filter, each)
    })??;
    map_to_py(py, map)
}

/// Voxel counts of ``samples`` uniform random configurations of the joint box
/// (tails of 32 sharing joints 2..n, joint 1 stratified; see ``sample_configs``).
///
/// With ``scene`` or ``self_collision``, only the samples at which the arm is
/// collision-free count.
///
/// Returns ``(counts (nx, ny, nz), base (3 ints), best manipulability or None,
/// total, removed)``; ``base`` is the lattice index of voxel (0, 0, 0),
/// ``removed`` the samples left out in collision.
#[pyfunction]
#[pyo3(signature = (arm, samples, voxel, *, seed=0, manipulability=false, memory_limit=u64::MAX, progress=None, scene=None, self_collision=false))]
#[allow(clippy::too_many_arguments)] // the Python keyword arguments, one each
pub(crate) fn reach_samples<'py>(
    py: Python<'py>,
    arm: &Bound<'py, PyArm>,
    samples: usize,
    voxel: f64,
    seed: u64,
    manipulability: bool,
    memory_limit: u64,
    progress: Option<Py<PyAny>>,
    scene: Option<&Bound<'py, PyScene>>,
    self_collision: bool,
) -> PyResult<MapParts<'py>> {
    let chain = &*arm.get().chain;
    let filter = optional_checker(py, arm.get(), scene, self_collision)?;
    let map = detach(py, || {
        let each = between(&progress);
        reach::sample_map(
            chain,
            samples,
            voxel,
            seed,
            manipulability,
            memory_limit,
            filter,
            each,
        )
    })??;
    map_to_py(py, map)
}

/// Random configurations ``start .. stop`` of the stream ``seed`` that
/// ``reach_samples`` counts, shape (K, n): sample ``i`` is value ``k = i % 32`` of
/// joint 1 in tail ``i // 32``, i.e. ``lo_1 + (k + u)·(hi_1 − lo_1)/32`` with one
/// uniform ``u`` per tail; joints 2..n are uniform draws shared by the tail.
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
    sampling::check_sampling(chain).map_err(|e| to_pyerr(py, e))?;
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
        crate::alloc::try_zeroed_or(len, "sample_configs").map_err(|e| to_pyerr(py, e))?;
    detach(py, || {
        sampling::sample_configs_into(chain, seed, start, &mut out)
    })?;
    Ok(PyArray1::from_vec(py, out)
        .reshape([stop - start, n])?
        .into_any())
}
