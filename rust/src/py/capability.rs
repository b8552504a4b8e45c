//! Bindings of the capability maps and of the range pieces of the reachability
//! maps (what `arm5dof.capability_map` and the distributed engine run).
//!
//! Every call works on a range (grid configurations, samples, voxels) in chunks:
//! each chunk releases the GIL and runs on every core, and between chunks
//! `check_signals` lets Ctrl-C stop the work.

use super::arm::PyArm;
use super::collide::{optional_checker, PyScene};
use super::ik::method_arg;
use super::workspace::{check_voxel, map_to_py, MapParts, PyGrid};
use super::{arg_f64, arg_u64, detach, py_error, rows_of, rows_with_shape, to_pyerr};
use crate::ik::{analytic, IkOptions, Target};
use crate::model::Chain;
use crate::workspace::capability::{self, ApproachAxis, CapAccumulator, Directions};
use crate::workspace::reach::Accumulator;
use crate::workspace::sampling;
use crate::workspace::voxel::VoxelBox;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;

/// Grid configurations per chunk (about 0.1 s of capability binning on 2 idle
/// cores; a Ctrl-C check after each).
const GRID_CHUNK: usize = 1 << 22;
/// Random samples per chunk (about 0.2 s of work).
const SAMPLE_CHUNK: usize = 1 << 21;
/// Wall time after which the IK threads take no new row and Ctrl-C is checked
/// (a row of a UR5 map at 25 mm × 200 directions takes up to about half a
/// second on one idle core).
const IK_SLICE: std::time::Duration = std::time::Duration::from_millis(300);

fn directions(obj: &Bound<'_, PyAny>) -> PyResult<Directions> {
    let py = obj.py();
    let rows = rows_of(obj, "directions", 3)?;
    capability::check_count(rows.count()).map_err(|e| to_pyerr(py, e))?;
    let dirs: Vec<[f64; 3]> = rows
        .data()
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    detach(py, || Directions::new(&dirs))?.map_err(|e| to_pyerr(py, e))
}

/// Checks `0 <= start <= stop <= len` for a range argument.
fn check_range(py: Python<'_>, start: usize, stop: usize, len: usize) -> PyResult<()> {
    if start <= stop && stop <= len {
        Ok(())
    } else {
        Err(py_error(
            py,
            "InputError",
            format!("start, stop: expected 0 <= start <= stop <= {len}, got {start}, {stop}"),
        ))
    }
}

/// Runs `f(a, b)` over `[start, stop)` in chunks of `chunk`, GIL released, with
/// a Ctrl-C check after each.
fn chunked<F>(py: Python<'_>, start: usize, stop: usize, chunk: usize, mut f: F) -> PyResult<()>
where
    F: FnMut(usize, usize) + Send,
{
    let mut a = start;
    while a < stop {
        let b = stop.min(a + chunk);
        detach(py, || f(a, b))?;
        py.check_signals()?;
        a = b;
    }
    Ok(())
}

/// ``n`` Fibonacci-lattice unit directions, shape (n, 3).
#[pyfunction]
pub(crate) fn fibonacci_directions<'py>(
    py: Python<'py>,
    n: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let max = capability::MAX_DIRECTIONS as u64;
    let n = arg_u64(Some(n), "directions", 1, max, 1)? as usize;
    let d = detach(py, || Directions::fibonacci(n))?.map_err(|e| to_pyerr(py, e))?;
    py.check_signals()?;
    let flat: Vec<f64> = d.as_slice().iter().flatten().copied().collect();
    Ok(PyArray1::from_vec(py, flat).reshape([n, 3])?.into_any())
}

/// Index of the nearest of ``directions`` (D, 3) for every row of ``vectors``
/// (N, 3) (largest dot product, lowest index on ties), shape (N,).
#[pyfunction]
pub(crate) fn nearest_directions<'py>(
    py: Python<'py>,
    directions: &Bound<'py, PyAny>,
    vectors: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<i64>>> {
    let d = self::directions(directions)?;
    let v = rows_of(vectors, "approach", 3)?;
    let data = v.data();
    if let Some(r) = data
        .chunks_exact(3)
        .position(|c| c[0] == 0.0 && c[1] == 0.0 && c[2] == 0.0)
    {
        return Err(py_error(
            py,
            "InputError",
            format!("approach[{r}]: expected a non-zero vector, got [0, 0, 0]"),
        ));
    }
    let out = detach(py, || d.nearest_batch(data))?.map_err(|e| to_pyerr(py, e))?;
    Ok(PyArray1::from_vec(py, out))
}

type Frame = ([i64; 3], [usize; 3]);

fn frame_parts(f: &VoxelBox) -> Frame {
    (f.base, f.dims)
}

/// The voxel box ``(base (3,), dims (3,))`` of a map over the whole grid.
#[pyfunction]
pub(crate) fn grid_frame(py: Python<'_>, grid: &PyGrid, voxel: f64) -> PyResult<Frame> {
    let g = grid.grid();
    let (lo, hi) = detach(py, || g.bounds_estimate())?;
    let f = VoxelBox::covering(lo, hi, voxel).map_err(|e| to_pyerr(py, e))?;
    Ok(frame_parts(&f))
}

/// The voxel box ``(base (3,), dims (3,))`` of a map over the joint box of the
/// arm (a conservative bound of every tool position).
#[pyfunction]
pub(crate) fn arm_frame(py: Python<'_>, arm: &Bound<'_, PyArm>, voxel: f64) -> PyResult<Frame> {
    let chain = &*arm.get().chain;
    let (lo, hi) = detach(py, || capability::tool_bounds(chain))?.map_err(|e| to_pyerr(py, e))?;
    let f = VoxelBox::covering(lo, hi, voxel).map_err(|e| to_pyerr(py, e))?;
    Ok(frame_parts(&f))
}

fn voxel_box(py: Python<'_>, base: [i64; 3], dims: [usize; 3], voxel: f64) -> PyResult<VoxelBox> {
    VoxelBox::from_lattice(base, dims, voxel).map_err(|e| to_pyerr(py, e))
}

/// ``(voxel (K,), direction (K,), q (K, n))`` of [`PyCapAcc::ik_row`].
type IkRow<'py> = (
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyAny>,
);

/// An optional keyword argument.
type Arg<'a, 'py> = Option<&'a Bound<'py, PyAny>>;

/// The IK options of the capability IK method, each converted (a number or an
/// integer as the name says, never a bool; ``None`` the core's default) and
/// validated by the core, with `ik_method` checked against `chain` when given.
#[allow(clippy::too_many_arguments)] // the Python keyword arguments, one each
fn ik_options(
    py: Python<'_>,
    chain: Option<&Chain>,
    restarts: Arg<'_, '_>,
    max_iter: Arg<'_, '_>,
    tol: Arg<'_, '_>,
    orientation_tol: Arg<'_, '_>,
    seed: Arg<'_, '_>,
    ik_method: Arg<'_, '_>,
) -> PyResult<IkOptions> {
    let d = chain.map_or_else(IkOptions::default, IkOptions::for_chain);
    let count = |v, name, default: usize| -> PyResult<usize> {
        let k = arg_u64(v, name, 0, usize::MAX as u64, default as u64)?;
        Ok(usize::try_from(k).unwrap_or(usize::MAX))
    };
    let opts = IkOptions {
        restarts: count(restarts, "restarts", d.restarts)?,
        max_iter: count(max_iter, "max_iter", d.max_iter)?,
        tol: arg_f64(tol, "tol", d.tol)?,
        orientation_tol: arg_f64(orientation_tol, "orientation_tol", d.orientation_tol)?,
        seed: arg_u64(seed, "seed", 0, u64::MAX, d.seed)?,
        method: match ik_method.filter(|v| !v.is_none()) {
            Some(v) => method_arg(v, "ik_method")?,
            None => d.method,
        },
        ..d
    };
    opts.validate().map_err(|e| to_pyerr(py, e))?;
    if let Some(c) = chain {
        analytic::check_arm(c, opts.method, "ik_method").map_err(|e| to_pyerr(py, e))?;
    }
    Ok(opts)
}

/// Checks the IK options of ``CapabilityAccumulator.add_ik`` (what
/// ``capability_map(method="ik")`` does before any work); raises as ``add_ik``
/// would for ``arm`` (``ik_method="analytic"`` needs its closed form).
#[pyfunction]
#[pyo3(signature = (*, restarts=None, max_iter=None, tol=None, orientation_tol=None, seed=None, ik_method=None, arm=None))]
#[allow(clippy::too_many_arguments)] // the Python keyword arguments, one each
pub(crate) fn check_ik_options<'py>(
    py: Python<'py>,
    restarts: Option<&Bound<'py, PyAny>>,
    max_iter: Option<&Bound<'py, PyAny>>,
    tol: Option<&Bound<'py, PyAny>>,
    orientation_tol: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    ik_method: Option<&Bound<'py, PyAny>>,
    arm: Option<&Bound<'py, PyArm>>,
) -> PyResult<()> {
    let chain = arm.map(|a| &*a.get().chain);
    ik_options(
        py,
        chain,
        restarts,
        max_iter,
        tol,
        orientation_tol,
        seed,
        ik_method,
    )
    .map(|_| ())
}

/// Task poses (N, 4, 4) or points (N, 3) of a base placement, checked as IK
/// targets are (finite; poses homogeneous rigid transforms), each named
/// ``tasks[k]``; returns whether they are poses.
#[pyfunction]
pub(crate) fn check_tasks(py: Python<'_>, tasks: &Bound<'_, PyAny>) -> PyResult<bool> {
    let shape = super::as_f64(tasks, "tasks")?.shape().to_vec();
    match shape.as_slice() {
        [_, 4, 4] => {
            let rows = rows_with_shape(tasks, "tasks", &[4, 4])?;
            for (k, m) in rows.data().chunks_exact(16).enumerate() {
                Target::from_matrix(m, "tasks", Some(k)).map_err(|e| to_pyerr(py, e))?;
            }
            Ok(true)
        }
        [_, 3] => rows_of(tasks, "tasks", 3).map(|_| false),
        _ => Err(py_error(
            py,
            "InputError",
            format!(
                "tasks: expected task poses (N, 4, 4) or points (N, 3), got {}",
                super::shape_str(&shape)
            ),
        )),
    }
}

/// Capability bits over a fixed voxel box, filled range by range.
#[pyclass(module = "arm5dof._core", name = "CapabilityAccumulator")]
pub struct PyCapAcc {
    acc: Option<CapAccumulator>,
}

impl PyCapAcc {
    fn acc(&mut self, py: Python<'_>) -> PyResult<&mut CapAccumulator> {
        self.acc.as_mut().ok_or_else(|| {
            py_error(
                py,
                "InputError",
                "CapabilityAccumulator: already finished".into(),
            )
        })
    }
}

#[pymethods]
impl PyCapAcc {
    /// Empty bits over the box ``base``, ``dims`` of ``voxel`` for ``directions``
    /// (D, 3) and the tool axis ``approach_axis`` ("z", "-x", ...); one bit array
    /// per thread when ``per_thread``. Raises MemoryLimitError past ``memory_limit``.
    #[new]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (base, dims, voxel, directions, *, approach_axis="z", per_thread=true, memory_limit=u64::MAX))]
    fn new(
        py: Python<'_>,
        base: [i64; 3],
        dims: [usize; 3],
        voxel: f64,
        directions: &Bound<'_, PyAny>,
        approach_axis: &str,
        per_thread: bool,
        memory_limit: u64,
    ) -> PyResult<Self> {
        let frame = voxel_box(py, base, dims, voxel)?;
        let dirs = self::directions(directions)?;
        let axis = ApproachAxis::parse(approach_axis).map_err(|e| to_pyerr(py, e))?;
        let acc = CapAccumulator::new(frame, dirs, axis, per_thread, memory_limit)
            .map_err(|e| to_pyerr(py, e))?;
        Ok(PyCapAcc { acc: Some(acc) })
    }

    /// Number of configurations (or voxel-direction checks) added.
    #[getter]
    fn total(&mut self, py: Python<'_>) -> PyResult<u64> {
        Ok(self.acc(py)?.total())
    }

    /// Number of configurations (grid points, samples, IK solutions) left out
    /// so far because the arm collides there.
    #[getter]
    fn removed(&mut self, py: Python<'_>) -> PyResult<u64> {
        Ok(self.acc(py)?.removed())
    }

    /// From now on, only configurations at which ``arm`` is collision-free in
    /// ``scene`` (and against itself when ``self_collision``) set bits; neither
    /// given: every configuration does.
    #[pyo3(signature = (arm, scene=None, *, self_collision=false))]
    fn set_filter(
        &mut self,
        py: Python<'_>,
        arm: &Bound<'_, PyArm>,
        scene: Option<&Bound<'_, PyScene>>,
        self_collision: bool,
    ) -> PyResult<()> {
        let checker = optional_checker(py, arm.get(), scene, self_collision)?;
        self.acc(py)?.set_filter(checker);
        Ok(())
    }

    /// Bins the grid configurations ``start .. stop``.
    fn add_grid(
        &mut self,
        py: Python<'_>,
        grid: &PyGrid,
        start: usize,
        stop: usize,
    ) -> PyResult<()> {
        let g = grid.grid();
        check_range(py, start, stop, g.count())?;
        let acc = self.acc(py)?;
        chunked(py, start, stop, GRID_CHUNK, |a, b| acc.add_grid(g, a, b))
    }

    /// Bins the random samples ``start .. stop`` of the joint box (stream ``seed``).
    #[pyo3(signature = (arm, start, stop, *, seed=0))]
    fn add_samples(
        &mut self,
        py: Python<'_>,
        arm: &Bound<'_, PyArm>,
        start: usize,
        stop: usize,
        seed: u64,
    ) -> PyResult<()> {
        let chain = &*arm.get().chain;
        sampling::check_sampling(chain).map_err(|e| to_pyerr(py, e))?;
        check_range(py, start, stop, usize::MAX)?;
        let acc = self.acc(py)?;
        chunked(py, start, stop, SAMPLE_CHUNK, |a, b| {
            acc.add_samples(chain, seed, a, b)
        })
    }

    /// Checks voxels ``start .. stop`` (flat C-order indices) with the bounded IK,
    /// every direction, the roll about the approach axis free; rows of voxels
    /// along z are the unit of work (a range that cuts a row solves all of it).
    /// The options default to ``ik_defaults()``'s.
    #[pyo3(signature = (arm, start, stop, *, restarts=None, max_iter=None, tol=None, orientation_tol=None, seed=None, ik_method=None))]
    #[allow(clippy::too_many_arguments)] // the Python keyword arguments, one each
    fn add_ik<'py>(
        &mut self,
        py: Python<'py>,
        arm: &Bound<'py, PyArm>,
        start: usize,
        stop: usize,
        restarts: Option<&Bound<'py, PyAny>>,
        max_iter: Option<&Bound<'py, PyAny>>,
        tol: Option<&Bound<'py, PyAny>>,
        orientation_tol: Option<&Bound<'py, PyAny>>,
        seed: Option<&Bound<'py, PyAny>>,
        ik_method: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<()> {
        let chain = &*arm.get().chain;
        let opts = ik_options(
            py,
            Some(chain),
            restarts,
            max_iter,
            tol,
            orientation_tol,
            seed,
            ik_method,
        )?;
        let acc = self.acc(py)?;
        check_range(py, start, stop, acc.frame().len())?;
        let mut a = start;
        while a < stop {
            let deadline = std::time::Instant::now() + IK_SLICE;
            a = detach(py, || {
                acc.add_ik_until(chain, a, stop, &opts, Some(deadline))
            })?
            .map_err(|e| to_pyerr(py, e))?;
            py.check_signals()?;
        }
        Ok(())
    }

    /// The pairs ``add_ik`` claims in row ``row`` (the voxels along z at
    /// ``(row // ny, row % ny)``) with the configurations found:
    /// ``(voxel (K,) flat indices, direction (K,), q (K, n))``.
    #[pyo3(signature = (arm, row, *, restarts=None, max_iter=None, tol=None, orientation_tol=None, seed=None, ik_method=None))]
    #[allow(clippy::too_many_arguments)] // the Python keyword arguments, one each
    fn ik_row<'py>(
        &mut self,
        py: Python<'py>,
        arm: &Bound<'py, PyArm>,
        row: usize,
        restarts: Option<&Bound<'py, PyAny>>,
        max_iter: Option<&Bound<'py, PyAny>>,
        tol: Option<&Bound<'py, PyAny>>,
        orientation_tol: Option<&Bound<'py, PyAny>>,
        seed: Option<&Bound<'py, PyAny>>,
        ik_method: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<IkRow<'py>> {
        let chain = &*arm.get().chain;
        let opts = ik_options(
            py,
            Some(chain),
            restarts,
            max_iter,
            tol,
            orientation_tol,
            seed,
            ik_method,
        )?;
        let acc = self.acc(py)?;
        let f = acc.frame();
        let rows = f.dims[0] * f.dims[1];
        check_range(py, row, row + 1, rows)?;
        let claims = detach(py, || acc.ik_row(chain, row, &opts))?.map_err(|e| to_pyerr(py, e))?;
        let n = chain.dof();
        let voxels: Vec<i64> = claims.iter().map(|c| c.0 as i64).collect();
        let dirs: Vec<i64> = claims.iter().map(|c| c.1 as i64).collect();
        let q: Vec<f64> = claims.iter().flat_map(|c| c.2.iter().copied()).collect();
        let k = claims.len();
        Ok((
            PyArray1::from_vec(py, voxels),
            PyArray1::from_vec(py, dirs),
            PyArray1::from_vec(py, q).reshape([k, n])?.into_any(),
        ))
    }

    /// ORs the bits of a piece (``finish()`` of an accumulator over the same box
    /// and directions, shape (nx, ny, nz, words) uint64) into this one; ``total``
    /// is the piece's ``total``.
    fn or_bits(
        &mut self,
        py: Python<'_>,
        bits: numpy::PyReadonlyArrayDyn<'_, u64>,
        total: u64,
    ) -> PyResult<()> {
        let acc = self.acc(py)?;
        let bits = bits.as_slice().map_err(|_| {
            py_error(
                py,
                "InputError",
                "bits: expected a C-contiguous, aligned uint64 array".into(),
            )
        })?;
        detach(py, || acc.or_bits(bits, total))?.map_err(|e| to_pyerr(py, e))
    }

    /// ``(bits (nx, ny, nz, words) uint64, base (3 ints))``: the merged bits
    /// cropped to the voxels with a direction and the lattice index of the
    /// cropped box's voxel (0, 0, 0); the accumulator is spent afterwards. Raises
    /// MemoryLimitError when the copy would exceed ``memory_limit``.
    fn finish_cropped<'py>(&mut self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, [i64; 3])> {
        let acc = self.acc.take().ok_or_else(|| {
            py_error(
                py,
                "InputError",
                "CapabilityAccumulator: already finished".into(),
            )
        })?;
        let w = acc.words();
        let (frame, bits) = detach(py, || acc.finish_cropped())?.map_err(|e| to_pyerr(py, e))?;
        let d = frame.dims;
        let bits = PyArray1::from_vec(py, bits).reshape([d[0], d[1], d[2], w])?;
        Ok((bits.into_any(), frame.base))
    }

    /// The merged bits, shape (nx, ny, nz, words) uint64; the accumulator is
    /// spent afterwards.
    fn finish<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let acc = self.acc.take().ok_or_else(|| {
            py_error(
                py,
                "InputError",
                "CapabilityAccumulator: already finished".into(),
            )
        })?;
        let d = acc.frame().dims;
        let w = acc.words();
        let bits = detach(py, || acc.finish())?;
        Ok(PyArray1::from_vec(py, bits)
            .reshape([d[0], d[1], d[2], w])?
            .into_any())
    }
}

/// Voxel counts of the grid configurations ``start .. stop`` (a piece of
/// ``reach_grid``: the same voxel box, cropped to this piece's occupied voxels).
///
/// Returns ``(counts (nx, ny, nz), base (3 ints), best manipulability or None, total)``;
/// ``base`` is the lattice index of voxel (0, 0, 0).
#[pyfunction]
#[pyo3(signature = (grid, voxel, start, stop, *, manipulability=false, memory_limit=u64::MAX))]
pub(crate) fn reach_grid_range<'py>(
    py: Python<'py>,
    grid: &PyGrid,
    voxel: f64,
    start: usize,
    stop: usize,
    manipulability: bool,
    memory_limit: u64,
) -> PyResult<MapParts<'py>> {
    check_voxel(py, voxel)?;
    let g = grid.grid();
    check_range(py, start, stop, g.count())?;
    let (lo, hi) = detach(py, || g.bounds_estimate())?;
    let frame = VoxelBox::covering(lo, hi, voxel).map_err(|e| to_pyerr(py, e))?;
    let mut acc = Accumulator::new(frame, manipulability, (stop - start) as u64, memory_limit)
        .map_err(|e| to_pyerr(py, e))?;
    chunked(py, start, stop, GRID_CHUNK, |a, b| acc.add_grid(g, a, b))?;
    let map = detach(py, || acc.finish())?;
    map_to_py(py, map)
}

/// Voxel counts of the random samples ``start .. stop`` of the joint box (a piece
/// of ``reach_samples``), over the conservative box of the joint box.
///
/// Returns ``(counts (nx, ny, nz), base (3 ints), best manipulability or None, total)``;
/// ``base`` is the lattice index of voxel (0, 0, 0).
#[pyfunction]
#[pyo3(signature = (arm, voxel, start, stop, *, seed=0, manipulability=false, memory_limit=u64::MAX))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn reach_samples_range<'py>(
    py: Python<'py>,
    arm: &Bound<'py, PyArm>,
    voxel: f64,
    start: usize,
    stop: usize,
    seed: u64,
    manipulability: bool,
    memory_limit: u64,
) -> PyResult<MapParts<'py>> {
    check_voxel(py, voxel)?;
    check_range(py, start, stop, usize::MAX)?;
    let chain = &*arm.get().chain;
    let (lo, hi) =
        detach(py, || sampling::joint_box_bounds(chain, 1 << 20))?.map_err(|e| to_pyerr(py, e))?;
    let frame = VoxelBox::covering(lo, hi, voxel).map_err(|e| to_pyerr(py, e))?;
    let mut acc = Accumulator::new(frame, manipulability, (stop - start) as u64, memory_limit)
        .map_err(|e| to_pyerr(py, e))?;
    chunked(py, start, stop, SAMPLE_CHUNK, |a, b| {
        acc.add_samples(chain, seed, a, b)
    })?;
    if acc.outside() > 0 {
        return Err(py_error(
            py,
            "Arm5dofError",
            format!(
                "reach_samples_range: {} samples fell outside the bound of the joint box",
                acc.outside()
            ),
        ));
    }
    let map = detach(py, || acc.finish())?;
    map_to_py(py, map)
}

/// Adds the classes and functions of this file to the extension module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCapAcc>()?;
    m.add_function(wrap_pyfunction!(fibonacci_directions, m)?)?;
    m.add_function(wrap_pyfunction!(nearest_directions, m)?)?;
    m.add_function(wrap_pyfunction!(grid_frame, m)?)?;
    m.add_function(wrap_pyfunction!(arm_frame, m)?)?;
    m.add_function(wrap_pyfunction!(reach_grid_range, m)?)?;
    m.add_function(wrap_pyfunction!(reach_samples_range, m)?)?;
    m.add_function(wrap_pyfunction!(check_ik_options, m)?)?;
    m.add_function(wrap_pyfunction!(check_tasks, m)?)?;
    Ok(())
}
