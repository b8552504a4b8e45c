//! Time-optimal joint trajectories through knots, inside the joint limits.
//!
//! **The path.** All joints share one path parameter `s`, the chord length of the
//! knots in velocity-scaled joint space: `s_{k+1} - s_k = |(q_{k+1} - q_k) / vmax|`
//! (Euclidean norm, so `s` is in seconds and every secant slope `dq_j/ds` is at most
//! `vmax_j`). Each joint is a piecewise cubic Hermite interpolant of its knots over
//! `s`, C¹, with a bounded second derivative; its slopes at the knots come from
//! [`Shape`]:
//!
//! * [`Shape::Pchip`]: the monotone PCHIP of Fritsch & Carlson, "Monotone piecewise
//!   cubic interpolation", SIAM J. Numer. Anal. 17(2), 1980, with the slopes of
//!   Fritsch & Butland, "A method for constructing local monotone piecewise cubic
//!   interpolants", SIAM J. Sci. Stat. Comput. 5(2), 1984 (weighted harmonic mean of
//!   the neighbouring secants, zero at a local extremum, three-point end slopes
//!   limited to `3 |secant|`), exactly as SciPy's `PchipInterpolator`. Every slope is
//!   zero or has its secants' sign and is at most three times either secant, inside
//!   the Fritsch–Carlson monotonicity region, so each joint is monotone on every
//!   segment and never leaves the box spanned by its two knots.
//! * [`Shape::Spline`] (the default): the C² natural cubic spline over `s`, except
//!   where a segment of it would leave the joint limits: the exact range of every
//!   segment's cubic is computed (ends and the roots of its derivative), and both
//!   knots of a segment that leaves get that joint's PCHIP slopes, repeatedly until no
//!   segment leaves (it ends: PCHIP slopes on both knots keep a segment inside). The
//!   result is C² at the untouched knots, C¹ everywhere and inside the limits; closer
//!   to the smooth curve through the knots than PCHIP, which flattens every local
//!   extremum.
//!
//! **The time parameterisation** is TOPP-RA: Pham & Pham, "A New Approach to
//! Time-Optimal Path Parameterization Based on Reachability Analysis", IEEE Trans.
//! Robotics 34(3), 2018. The path parameter is discretised (every knot is a grid point,
//! each segment split into `per_segment` equal steps); on grid interval `i` the path
//! acceleration `u_i = s''` is constant, so `x = s'^2` is linear in `s` and
//! `x_{i+1} = x_i + 2 Δ_i u_i`. The joint velocity `q'(s) s'` and acceleration
//! `q'(s) u + q''(s) x` are bounded at both ends of every interval (the paper's
//! first-order interpolation scheme; `q''` taken from the interval's own cubic piece),
//! which makes each interval's feasible set a polygon in `(x_i, x_{i+1})` that contains
//! the origin and is star-shaped about it. A backward pass computes the controllable
//! sets `[0, K_i]` (from rest at the end, `K_N = 0`) and a greedy forward pass from rest
//! takes the largest `x_{i+1}` in `K_{i+1}`; that is time-optimal on the grid
//! (Pham & Pham, Theorem 1).
//!
//! **Limits everywhere, not only on the grid.** Inside an interval `x` is linear and
//! `q'`, `q''` are polynomials, so the exact peaks of `|q'| s'` and `|q' u + q'' x|` are
//! found in closed form (ends and the roots of a quadratic). Intervals whose exact peak
//! exceeds a limit are tightened locally and the passes rerun (`repair_rounds`); what
//! remains is removed by one uniform time stretch `t -> λ t` (velocities scale by
//! `1/λ`, accelerations by `1/λ²`), so the returned trajectory is within the limits
//! everywhere up to rounding (a relative margin of `MARGIN` is kept).
//!
//! ```
//! use arm5dof::traj::{time_optimal, Limits, Options};
//! let q = [0.0, 0.0, 1.0, 0.5, 0.5, 1.0];            // 3 knots, 2 joints
//! let lim = Limits { vmax: &[1.0, 1.0], amax: &[2.0, 2.0], lower: None, upper: None };
//! let r = time_optimal(&q, 2, &lim, &Options::default()).unwrap();
//! assert!(r.peak_qd.iter().all(|&v| v <= 1.0) && r.peak_qdd.iter().all(|&a| a <= 2.0));
//! assert_eq!(r.knot_grid.len(), 3);
//! ```

use crate::alloc::{try_filled, try_with_capacity};
use crate::error::{Error, Result};
use crate::watch::Watch;

mod path;
mod tool;
pub use path::{KnotPath, Shape};
use tool::ToolPoint;
pub use tool::{Tool, ToolLimits, CHECKS, POLYGON};

/// Relative safety margin on every limit inside the passes (rounding headroom).
pub const MARGIN: f64 = 1e-9;

/// Polynomial degree in time of the returned pieces: a cubic in `s` composed with
/// `s(t)` quadratic in `t`.
pub const DEGREE: usize = 6;

/// Joint limits for [`time_optimal`], one value per joint.
#[derive(Debug, Clone, Copy)]
pub struct Limits<'a> {
    /// Velocity limits, finite and positive (rad/s or length unit/s).
    pub vmax: &'a [f64],
    /// Acceleration limits, finite and positive (per s²).
    pub amax: &'a [f64],
    /// Lower joint limits every knot must respect (`None`: unbounded).
    pub lower: Option<&'a [f64]>,
    /// Upper joint limits every knot must respect (`None`: unbounded).
    pub upper: Option<&'a [f64]>,
}

/// Tuning of [`time_optimal`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Grid intervals per knot segment (equal steps in `s`), at least 1 (2 when
    /// there is only one segment).
    pub per_segment: usize,
    /// Rounds of local tightening where an interval's exact peak exceeds a limit.
    pub repair_rounds: usize,
    /// Slopes of the path at the knots.
    pub shape: Shape,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            per_segment: 32,
            repair_rounds: 8,
            shape: Shape::Spline,
        }
    }
}

/// Grid intervals over the whole path that [`auto_per_segment`] aims at: fine enough
/// for a close approach to the continuous optimum on sparse knots, and no finer than
/// dense knots (a sampled Cartesian path) need.
pub const AUTO_GRID: usize = 4096;

/// Grid intervals per segment for `segments` knot segments when the caller leaves it
/// to the core: `ceil(AUTO_GRID / segments)`, between 1 and the default 32.
pub fn auto_per_segment(segments: usize) -> usize {
    AUTO_GRID
        .div_ceil(segments.max(1))
        .clamp(1, Options::default().per_segment)
}

/// Accepted range of the velocity and acceleration limits (and 1e100 bounds |q|), so
/// that the degree-6 pieces in time and their derivatives stay finite; Python's
/// jerk-limited trajectories hold their jerk limits to it too.
pub const MAGNITUDE: std::ops::RangeInclusive<f64> = 1e-100..=1e100;

/// Knots beyond a limit by at most this much (absolute) are accepted.
pub const KNOT_LIMIT_TOL: f64 = 1e-9;

/// Times a grid is refined (steps doubled) when the greedy pass stops on it for good.
pub const MAX_REFINEMENTS: usize = 3;

/// Largest number of grid intervals (the output holds `7 n` values per interval).
pub const MAX_INTERVALS: usize = 1 << 24;

/// How the slopes of the path at the knots are chosen (see the module documentation).
/// A time-optimal trajectory: the path, the grid and `q(t)` as piecewise polynomials.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeOptimal {
    /// The geometric path.
    pub path: KnotPath,
    /// `(M + 1,)` grid of the path parameter (M intervals).
    pub s_grid: Vec<f64>,
    /// `(M + 1,)` time at every grid point, s; `t_grid[0] = 0`.
    pub t_grid: Vec<f64>,
    /// `(M + 1,)` path speed `s'` at every grid point.
    pub sd: Vec<f64>,
    /// `(M,)` path acceleration `s''` on every interval (constant on it).
    pub sdd: Vec<f64>,
    /// `(N,)` grid index of every knot.
    pub knot_grid: Vec<usize>,
    /// `(DEGREE + 1, M, n)` row-major coefficients of `q(t)` on every interval in the
    /// local time `t - t_grid[i]`, highest power first (SciPy `PPoly` layout).
    pub coeffs: Vec<f64>,
    /// `(n,)` exact peak |joint velocity| over the whole trajectory.
    pub peak_qd: Vec<f64>,
    /// `(n,)` exact peak |joint acceleration| (one-sided at the grid points).
    pub peak_qdd: Vec<f64>,
    /// Uniform time stretch applied after the passes (1 if none was needed).
    pub stretch: f64,
    /// Repair rounds run.
    pub repairs: usize,
    /// `(M,)` the constraint closest to its limit on every interval: `j` the
    /// velocity of joint `j`, `n + j` its acceleration, `2n`, `2n + 1`, `2n + 2` the
    /// tool's speed, acceleration and angular speed (see [`Constraint`]).
    pub active: Vec<u32>,
    /// `(M,)` that constraint's peak over its limit on the interval (1: at the limit).
    pub active_ratio: Vec<f64>,
    /// Peak tool speed, acceleration and angular speed at the checked points of
    /// every interval ([`CHECKS`] each; zero for a limit not set).
    pub peak_tool: [f64; 3],
}

/// A constraint named by [`TimeOptimal::active`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Constraint {
    /// Velocity limit of a joint.
    Velocity(usize),
    /// Acceleration limit of a joint.
    Acceleration(usize),
    /// The tool's linear speed.
    ToolSpeed,
    /// The tool's linear acceleration.
    ToolAcceleration,
    /// The tool's angular speed.
    ToolAngularSpeed,
}

impl Constraint {
    /// The constraint of code `c` for `n` joints.
    pub fn from_code(c: u32, n: usize) -> Self {
        let c = c as usize;
        match c {
            _ if c < n => Constraint::Velocity(c),
            _ if c < 2 * n => Constraint::Acceleration(c - n),
            _ if c == 2 * n => Constraint::ToolSpeed,
            _ if c == 2 * n + 1 => Constraint::ToolAcceleration,
            _ => Constraint::ToolAngularSpeed,
        }
    }
}

impl TimeOptimal {
    /// Total duration, s.
    pub fn duration(&self) -> f64 {
        self.t_grid.last().copied().unwrap_or(0.0)
    }
}

/// One grid interval: its segment, offset into it, length and joint Taylor data.
struct Interval {
    k: usize,
    w0: f64,
    len: f64,
}

/// Half-plane `p x + r y <= c` in `(x_i, x_{i+1})`.
#[derive(Clone, Copy)]
struct Half {
    p: f64,
    r: f64,
    c: f64,
}

/// Per-joint derivative data of one interval: `q'(w) = a + b w + c w²` on `[0, len]`.
#[derive(Clone, Copy)]
struct Slope {
    a: f64,
    b: f64,
    c: f64,
}

impl Slope {
    fn d1(&self, w: f64) -> f64 {
        self.a + w * (self.b + w * self.c)
    }
    fn d2(&self, w: f64) -> f64 {
        self.b + 2.0 * self.c * w
    }
}

fn check_limits(lim: &Limits<'_>, n: usize) -> Result<()> {
    for (name, v) in [("vmax", lim.vmax), ("amax", lim.amax)] {
        if v.len() != n {
            return Err(Error::LimitLength {
                name,
                expected: n,
                got: v.len(),
            });
        }
        if let Some(j) = v.iter().position(|x| !(MAGNITUDE.contains(x))) {
            return Err(Error::OutOfRange {
                name,
                message: format!(
                    "expected positive limits in [1e-100, 1e100], got {name}[{j}] = {}",
                    v[j]
                ),
            });
        }
    }
    for (name, b) in [("lower", lim.lower), ("upper", lim.upper)] {
        if let Some(b) = b {
            if b.len() != n {
                return Err(Error::LimitLength {
                    name,
                    expected: n,
                    got: b.len(),
                });
            }
            if let Some(j) = b.iter().position(|x| x.is_nan()) {
                return Err(Error::NanLimit { name, joint: j });
            }
        }
    }
    if let (Some(lo), Some(hi)) = (lim.lower, lim.upper) {
        if let Some(j) = (0..n).find(|&j| lo[j] > hi[j]) {
            return Err(Error::OutOfRange {
                name: "lower",
                message: format!(
                    "lower[{j}] = {} > upper[{j}] = {}: the joint limits are inverted \
                     (expected lower <= upper)",
                    lo[j], hi[j]
                ),
            });
        }
    }
    Ok(())
}

fn check_knots(q: &[f64], n: usize, lim: &Limits<'_>) -> Result<()> {
    if let Some(i) = q.iter().position(|x| !x.is_finite()) {
        return Err(Error::NonFiniteBatch {
            name: "q_knots",
            row: i / n,
            col: i % n,
            value: q[i],
        });
    }
    if let Some(i) = q.iter().position(|x| x.abs() > 1e100) {
        return Err(Error::OutOfRange {
            name: "q_knots",
            message: format!(
                "q_knots[{}, {}] = {}: expected joint values within +-1e100",
                i / n,
                i % n,
                q[i]
            ),
        });
    }
    let lo = lim.lower.unwrap_or(&[]);
    let hi = lim.upper.unwrap_or(&[]);
    for (i, &v) in q.iter().enumerate() {
        let j = i % n;
        let l = lo.get(j).copied().unwrap_or(f64::NEG_INFINITY);
        let u = hi.get(j).copied().unwrap_or(f64::INFINITY);
        if v < l - KNOT_LIMIT_TOL || v > u + KNOT_LIMIT_TOL {
            return Err(Error::OutOfRange {
                name: "q_knots",
                message: format!(
                    "knot {} joint {j} = {v} is outside the joint limits [{l}, {u}]",
                    i / n
                ),
            });
        }
    }
    Ok(())
}

/// Time-optimal trajectory through the knots `q` (`(N, n)` row-major), at rest at both
/// ends, within `vmax`/`amax` everywhere and the joint box of the knots.
///
/// # Errors
/// Shapes, non-finite values, limits that are not finite and positive, `lower >
/// upper`, knots outside `lower`/`upper` (by more than [`KNOT_LIMIT_TOL`]), equal
/// consecutive knots, a grid larger than [`MAX_INTERVALS`], knots so close that the
/// path's curvature overflows, limits so small that the trajectory's times overflow,
/// or [`Error::OutOfMemory`] for the grid's tables.
pub fn time_optimal(q: &[f64], n: usize, lim: &Limits<'_>, opts: &Options) -> Result<TimeOptimal> {
    let never = |_: u64, _: u64| Ok::<(), std::convert::Infallible>(());
    let Ok(r) = time_optimal_watched(q, n, lim, opts, never);
    r
}

/// [`time_optimal`] watched by the caller (see [`crate::watch`]), on the calling
/// thread: `between(done, total)` runs every [`crate::watch::POLL`] with the grid
/// steps processed so far (every pass over the grid adds its steps to `total`), and
/// its error stops the computation and is returned (outer error).
///
/// # Errors
/// Outer: the error of `between`; inner: as [`time_optimal`].
pub fn time_optimal_watched<E>(
    q: &[f64],
    n: usize,
    lim: &Limits<'_>,
    opts: &Options,
    between: impl FnMut(u64, u64) -> std::result::Result<(), E>,
) -> std::result::Result<Result<TimeOptimal>, E> {
    time_optimal_tool_watched(q, n, lim, None, opts, between)
}

/// [`time_optimal_watched`] with limits on the tool's motion too (see the `tool`
/// module): its speed, acceleration and angular speed along the path, through the
/// Jacobian of `tool.chain`.
///
/// # Errors
/// As [`time_optimal_watched`], and a tool limit out of [`MAGNITUDE`] or a chain
/// whose number of joints is not `n`.
pub fn time_optimal_tool_watched<E>(
    q: &[f64],
    n: usize,
    lim: &Limits<'_>,
    tool: Option<&Tool<'_>>,
    opts: &Options,
    mut between: impl FnMut(u64, u64) -> std::result::Result<(), E>,
) -> std::result::Result<Result<TimeOptimal>, E> {
    let mut watch = Watch::new(0, &mut between);
    let out = solve(q, n, lim, tool, opts, &mut watch);
    watch.finish()?;
    Ok(out.map_err(|halt| match halt {
        Halt::Failed(e) => e,
        // a stop comes with the error of `between`, returned above
        Halt::Stopped => Error::OutOfRange {
            name: "time_optimal",
            message: "stopped".into(),
        },
    }))
}

/// Why the computation ended without a trajectory.
enum Halt {
    Failed(Error),
    /// The caller's watch said stop.
    Stopped,
}

impl From<Error> for Halt {
    fn from(e: Error) -> Self {
        Halt::Failed(e)
    }
}

type Run<T> = std::result::Result<T, Halt>;

/// Grid steps between two polls of the watch.
const POLL_STEPS: usize = 4096;

/// Counts `steps` more grid steps done; [`Halt::Stopped`] when the watch says stop.
fn poll<E>(watch: &mut Watch<'_, E>, steps: usize) -> Run<()> {
    watch.advance(steps as u64);
    if watch.stop() {
        Err(Halt::Stopped)
    } else {
        Ok(())
    }
}

/// Bytes the tables of a grid of `intervals` steps for `n` joints take (the
/// intervals, slopes, scales, the passes' speeds, the peaks, the active constraints,
/// the tool points and the pieces).
pub fn grid_bytes(n: usize, intervals: usize) -> u64 {
    let f = std::mem::size_of::<f64>() as u64;
    let per_step = std::mem::size_of::<Interval>() as u64
        + n as u64 * std::mem::size_of::<Slope>() as u64
        + 13 * f
        + CHECKS as u64 * std::mem::size_of::<ToolPoint>() as u64
        + (DEGREE as u64 + 1) * n as u64 * f;
    (intervals as u64).saturating_mul(per_step)
}

fn solve<E>(
    q: &[f64],
    n: usize,
    lim: &Limits<'_>,
    tool: Option<&Tool<'_>>,
    opts: &Options,
    watch: &mut Watch<'_, E>,
) -> Run<TimeOptimal> {
    check_limits(lim, n)?;
    if let Some(t) = tool {
        t.check(n)?;
    }
    if n > 0 && q.len().is_multiple_of(n) {
        check_knots(q, n, lim)?;
    }
    let path = KnotPath::new(q, n, lim.vmax, opts.shape, lim.lower, lim.upper)?;
    if opts.per_segment == 0 {
        return Err(Error::OutOfRange {
            name: "per_segment",
            message: "expected at least 1 grid interval per segment, got 0".into(),
        }
        .into());
    }
    let segs = path.knots() - 1;
    // from rest to rest needs two grid steps at least (one step would have s' = 0 at both ends)
    let mut per = if segs == 1 {
        opts.per_segment.max(2)
    } else {
        opts.per_segment
    };
    let mut refinements = 0;
    let (intervals, s_grid, slopes, tp, x, stretch, repairs) = loop {
        if refinements > MAX_REFINEMENTS {
            return Err(Error::OutOfRange {
                name: "q_knots",
                message: format!(
                    "no finite-time profile on {per} grid steps per segment: the path stops where it cannot move on (extreme knots or limits)"
                ),
            }
            .into());
        }
        if segs.checked_mul(per).is_none_or(|m| m > MAX_INTERVALS) {
            return Err(Error::OutOfRange {
                name: "per_segment",
                message: format!(
                    "{segs} segments x {per} intervals exceeds the grid limit of {MAX_INTERVALS} intervals"
                ),
            }
            .into());
        }
        // A grid so coarse that the greedy pass stops the path at a grid point from
        // which it cannot move (s' = 0 at both ends of a step) is refined.
        match on_grid(&path, per, lim, tool, opts, watch)? {
            Some(sol) => break sol,
            None => {
                per *= 2;
                refinements += 1;
            }
        }
    };
    let tl = tool.map(|t| (t.limits, tp.as_slice()));
    let r = assemble(
        path, intervals, s_grid, &slopes, tl, x, stretch, repairs, lim, watch,
    )?;
    // pieces evaluated as polynomials of degree 6 in the local time need h^6 finite
    let finite = r.coeffs.iter().all(|c| c.is_finite())
        && r.t_grid
            .windows(2)
            .all(|w| (w[1] - w[0]).powi(DEGREE as i32).is_finite());
    if !finite {
        return Err(Error::OutOfRange {
            name: "vmax",
            message: format!(
                "the limits are too small for these knots: the trajectory's times overflow (duration {} s)",
                r.duration()
            ),
        }
        .into());
    }
    Ok(r)
}

/// Grid, slopes, `x = s'^2` (stretched), stretch and repairs on a grid of `per` steps
/// per segment; `None` if the path stops at a grid point it cannot leave.
#[allow(clippy::type_complexity)]
fn on_grid<E>(
    path: &KnotPath,
    per: usize,
    lim: &Limits<'_>,
    tool: Option<&Tool<'_>>,
    opts: &Options,
    watch: &mut Watch<'_, E>,
) -> Run<Option<OnGrid>> {
    let n = path.n;
    let (intervals, s_grid) = grid(path, per)?;
    let mut slopes = try_with_capacity(intervals.len().saturating_mul(n), "the path's slopes")?;
    slopes.extend(intervals.iter().flat_map(|iv| {
        (0..n).map(move |j| {
            let t = path.taylor(iv.k, j, iv.w0);
            Slope {
                a: t[1],
                b: 2.0 * t[2],
                c: 3.0 * t[3],
            }
        })
    }));
    if slopes
        .iter()
        .any(|s| !(s.a.is_finite() && s.b.is_finite() && s.c.is_finite()))
    {
        return Err(Error::OutOfRange {
            name: "q_knots",
            message: "consecutive knots are so close that the path's curvature overflows".into(),
        }
        .into());
    }
    let tp = match tool {
        Some(t) => tool::tool_points(t, path, &intervals, watch)?,
        None => Vec::new(),
    };
    let tl = tool.map(|t| (t.limits, tp.as_slice()));
    let mut scale = try_filled(intervals.len(), 1.0 - MARGIN, "the grid's scales")?;
    let mut repairs = 0;
    let (mut x, ratio) = loop {
        // a round: the backward and forward passes and the exact peaks
        watch.grow(3 * intervals.len() as u64);
        let x = passes(&intervals, &slopes, n, lim, tl, &scale, watch)?;
        let (tighten, ratio) = peak_ratios(&intervals, &slopes, n, lim, tl, &x, watch)?;
        if repairs >= opts.repair_rounds || tighten.iter().all(|&r| r <= 1.0) {
            break (x, ratio);
        }
        for (sc, &r) in scale.iter_mut().zip(&tighten) {
            if r > 1.0 {
                *sc *= (1.0 - MARGIN) / r;
            }
        }
        repairs += 1;
    };
    // one uniform stretch removes what the repairs left
    let worst = ratio.iter().copied().fold(0.0, f64::max);
    let stretch = if worst > 1.0 - MARGIN {
        worst / (1.0 - MARGIN)
    } else {
        1.0
    };
    for xi in x.iter_mut() {
        *xi /= stretch * stretch;
    }
    if x.windows(2).any(|w| w[0] <= 0.0 && w[1] <= 0.0) {
        return Ok(None);
    }
    Ok(Some((intervals, s_grid, slopes, tp, x, stretch, repairs)))
}

/// What [`on_grid`] finds: grid, grid points, slopes, tool points, `x`, stretch, repairs.
type OnGrid = (
    Vec<Interval>,
    Vec<f64>,
    Vec<Slope>,
    Vec<ToolPoint>,
    Vec<f64>,
    f64,
    usize,
);

/// The tool's limits and its points on the grid ([`CHECKS`] per interval), if any.
type ToolGrid<'a> = Option<(ToolLimits, &'a [ToolPoint])>;

/// The grid: every knot segment split into `per` equal steps in `s`.
fn grid(path: &KnotPath, per: usize) -> Result<(Vec<Interval>, Vec<f64>)> {
    let segs = path.knots() - 1;
    let m = segs.saturating_mul(per);
    let mut iv = try_with_capacity(m, "the grid")?;
    let mut sg = try_with_capacity(m.saturating_add(1), "the grid")?;
    for k in 0..segs {
        let h = path.s[k + 1] - path.s[k];
        for r in 0..per {
            let w0 = h * r as f64 / per as f64;
            let w1 = h * (r + 1) as f64 / per as f64;
            iv.push(Interval {
                k,
                w0,
                len: w1 - w0,
            });
            sg.push(path.s[k] + w0);
        }
    }
    sg.push(path.s[segs]);
    Ok((iv, sg))
}

/// The acceleration half-planes of interval `i` (both ends, both signs) with limits
/// scaled by `sc`.
fn halves(iv: &Interval, sl: &[Slope], lim: &Limits<'_>, sc: f64, out: &mut Vec<Half>) {
    out.clear();
    let inv = 1.0 / (2.0 * iv.len);
    for (j, s) in sl.iter().enumerate() {
        let c = sc * lim.amax[j];
        // left end: a (y - x) / (2Δ) + b x; right end: a' (y - x) / (2Δ) + b' y
        let (a0, b0) = (s.d1(0.0), s.d2(0.0));
        let (a1, b1) = (s.d1(iv.len), s.d2(iv.len));
        for (p, r) in [(b0 - a0 * inv, a0 * inv), (-a1 * inv, a1 * inv + b1)] {
            out.push(Half { p, r, c });
            out.push(Half { p: -p, r: -r, c });
        }
    }
}

/// Largest `x = s'^2` allowed by the velocity limits at the left end of an interval.
fn x_velocity(sl: &[Slope], lim: &Limits<'_>, sc: f64, w: f64) -> f64 {
    sl.iter()
        .zip(lim.vmax)
        .map(|(s, &v)| {
            let d = s.d1(w).abs();
            if d > 0.0 {
                (sc * v / d).powi(2)
            } else {
                f64::INFINITY
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// TOPP-RA's backward (controllable sets) and forward (greedy) passes; `x` at the
/// grid points, at rest at both ends.
fn passes<E>(
    iv: &[Interval],
    slopes: &[Slope],
    n: usize,
    lim: &Limits<'_>,
    tl: ToolGrid<'_>,
    scale: &[f64],
    watch: &mut Watch<'_, E>,
) -> Run<Vec<f64>> {
    let m = iv.len();
    // velocity bound at grid point i: both adjacent intervals' scales
    let mut xv = try_with_capacity(m + 1, "the grid's speeds")?;
    xv.extend((0..=m).map(|i| {
        let sc_l = if i > 0 { scale[i - 1] } else { 1.0 };
        let sc = if i < m { scale[i].min(sc_l) } else { sc_l };
        let joints = if i < m {
            x_velocity(&slopes[i * n..(i + 1) * n], lim, sc, 0.0)
        } else {
            x_velocity(&slopes[(m - 1) * n..m * n], lim, sc, iv[m - 1].len)
        };
        let tool = tl.map_or(f64::INFINITY, |(l, tp)| {
            let at = if i < m { i * CHECKS } else { m * CHECKS - 1 };
            tool::x_bound(&l, &tp[at], sc)
        });
        joints.min(tool)
    }));
    let mut dirs = Vec::with_capacity(POLYGON);
    let mut all_halves = |i: usize, hp: &mut Vec<Half>| {
        halves(&iv[i], &slopes[i * n..(i + 1) * n], lim, scale[i], hp);
        if let Some((l, tp)) = tl {
            let (a, b) = (&tp[i * CHECKS], &tp[i * CHECKS + CHECKS - 1]);
            tool::halves(&l, a, b, iv[i].len, scale[i], &mut dirs, hp);
        }
    };
    let mut k = try_filled(m + 1, 0.0, "the grid's speeds")?;
    let mut hp = Vec::with_capacity(4 * n + 2 * POLYGON);
    let mut bounds = (Vec::with_capacity(hp.capacity() + 1), Vec::new());
    bounds.1.reserve(hp.capacity() + 1);
    for i in (0..m).rev() {
        if i % POLL_STEPS == 0 {
            poll(watch, POLL_STEPS.min(m - i))?;
        }
        all_halves(i, &mut hp);
        k[i] = xv[i].min(max_x(&hp, k[i + 1], &mut bounds));
    }
    let mut x = try_filled(m + 1, 0.0, "the grid's speeds")?;
    for i in 0..m {
        if i % POLL_STEPS == 0 {
            poll(watch, POLL_STEPS.min(m - i))?;
        }
        all_halves(i, &mut hp);
        let xi = x[i];
        let mut y = k[i + 1];
        for h in &hp {
            if h.r > 0.0 {
                y = y.min((h.c - h.p * xi) / h.r);
            }
        }
        x[i + 1] = y.max(0.0);
    }
    Ok(x)
}

/// Scratch of [`max_x`]: its lower and upper bounds `(offset, slope)` on `y`.
type Bounds = (Vec<(f64, f64)>, Vec<(f64, f64)>);

/// Largest `x >= 0` for which some `y` in `[0, ymax]` satisfies every half-plane.
fn max_x(hp: &[Half], ymax: f64, bounds: &mut Bounds) -> f64 {
    // lower bounds y >= al + be x, upper bounds y <= ga + de x, plain bounds on x
    let (lower, upper) = bounds;
    lower.clear();
    upper.clear();
    lower.push((0.0, 0.0));
    upper.push((ymax, 0.0));
    let mut best = f64::INFINITY;
    for h in hp {
        if h.r > 0.0 {
            upper.push((h.c / h.r, -h.p / h.r));
        } else if h.r < 0.0 {
            lower.push((h.c / h.r, -h.p / h.r));
        } else if h.p > 0.0 {
            best = best.min(h.c / h.p);
        }
    }
    for &(al, be) in lower.iter() {
        for &(ga, de) in upper.iter() {
            let coef = be - de;
            if coef > 0.0 {
                best = best.min(((ga - al) / coef).max(0.0));
            }
        }
    }
    best
}

/// Per interval, from the exact peaks: `max_j max(v_j / vmax_j, a_j / amax_j)` (how
/// much to tighten its limits) and `max_j max(v_j / vmax_j, sqrt(a_j / amax_j))` (the
/// time stretch that would bring it within them).
fn peak_ratios<E>(
    iv: &[Interval],
    slopes: &[Slope],
    n: usize,
    lim: &Limits<'_>,
    tl: ToolGrid<'_>,
    x: &[f64],
    watch: &mut Watch<'_, E>,
) -> Run<(Vec<f64>, Vec<f64>)> {
    let mut tighten = try_with_capacity(iv.len(), "the grid's peaks")?;
    let mut stretch = try_with_capacity(iv.len(), "the grid's peaks")?;
    for (i, it) in iv.iter().enumerate() {
        if i % POLL_STEPS == 0 {
            poll(watch, POLL_STEPS.min(iv.len() - i))?;
        }
        let u = (x[i + 1] - x[i]) / (2.0 * it.len);
        let (p, q) = slopes[i * n..(i + 1) * n]
            .iter()
            .enumerate()
            .map(|(j, s)| {
                let (v, a) = interval_peaks(s, x[i], u, it.len);
                let (rv, ra) = (v / lim.vmax[j], a / lim.amax[j]);
                (rv.max(ra), rv.max(ra.sqrt()))
            })
            .fold((0.0_f64, 0.0_f64), |(p, q), (r, t)| (p.max(r), q.max(t)));
        let [sv, sa, sw] = tool_ratios(tl, i, it, x[i], u);
        let sp = sv.max(sw);
        tighten.push(p.max(sp).max(sa));
        stretch.push(q.max(sp).max(sa.sqrt()));
    }
    Ok((tighten, stretch))
}

/// Largest tool speed, acceleration and angular speed ratios over the [`CHECKS`]
/// points of interval `i` (`x = x0 + 2 u w` on it); zeros without tool limits.
fn tool_ratios(tl: ToolGrid<'_>, i: usize, it: &Interval, x0: f64, u: f64) -> [f64; 3] {
    let Some((l, tp)) = tl else {
        return [0.0; 3];
    };
    let mut out = [0.0_f64; 3];
    for c in 0..CHECKS {
        let w = it.len * c as f64 / (CHECKS - 1) as f64;
        let r = tool::ratios(&l, &tp[i * CHECKS + c], x0 + 2.0 * u * w, u);
        for (o, v) in out.iter_mut().zip(r) {
            *o = o.max(v);
        }
    }
    out
}

/// Exact peak |q' s'| and |q' u + q'' x| of one joint on an interval of length `len`
/// with `x(w) = x0 + 2 u w`.
fn interval_peaks(s: &Slope, x0: f64, u: f64, len: f64) -> (f64, f64) {
    let xw = |w: f64| (x0 + 2.0 * u * w).max(0.0);
    let vel = |w: f64| s.d1(w).abs() * xw(w).sqrt();
    let acc = |w: f64| (s.d1(w) * u + s.d2(w) * xw(w)).abs();
    let inside = |w: f64| w > 0.0 && w < len;
    let mut v = vel(0.0).max(vel(len));
    // d/dw (q'^2 x) = q' (2 q'' x + q' x'): roots of 10 c u w^2 + (6 b u + 4 c x0) w + 2 (b x0 + a u)
    for w in quadratic_roots(
        10.0 * s.c * u,
        6.0 * s.b * u + 4.0 * s.c * x0,
        2.0 * (s.b * x0 + s.a * u),
    )
    .into_iter()
    .flatten()
    {
        if inside(w) {
            v = v.max(vel(w));
        }
    }
    // acceleration (a u + b x0) + (3 b u + 2 c x0) w + 5 c u w^2: ends and vertex
    let mut a = acc(0.0).max(acc(len));
    let (qa, qb) = (5.0 * s.c * u, 3.0 * s.b * u + 2.0 * s.c * x0);
    if qa != 0.0 {
        let w = -qb / (2.0 * qa);
        if inside(w) {
            a = a.max(acc(w));
        }
    }
    (v, a)
}

/// Real roots of `a w^2 + b w + c` (a linear or constant polynomial allowed).
fn quadratic_roots(a: f64, b: f64, c: f64) -> [Option<f64>; 2] {
    if a == 0.0 {
        return [(b != 0.0).then(|| -c / b), None];
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return [None, None];
    }
    // numerically stable pair
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    [Some(q / a), (q != 0.0).then(|| c / q)]
}

#[allow(clippy::too_many_arguments)]
fn assemble<E>(
    path: KnotPath,
    iv: Vec<Interval>,
    s_grid: Vec<f64>,
    slopes: &[Slope],
    tl: ToolGrid<'_>,
    x: Vec<f64>,
    stretch: f64,
    repairs: usize,
    lim: &Limits<'_>,
    watch: &mut Watch<'_, E>,
) -> Run<TimeOptimal> {
    let n = path.n;
    let m = iv.len();
    watch.grow(m as u64);
    let mut sd = try_with_capacity(m + 1, "the path speeds")?;
    sd.extend(x.iter().map(|v| v.sqrt()));
    let mut sdd = try_with_capacity(m, "the path accelerations")?;
    sdd.extend((0..m).map(|i| (x[i + 1] - x[i]) / (2.0 * iv[i].len)));
    let mut t_grid = try_filled(m + 1, 0.0, "the grid times")?;
    for i in 0..m {
        t_grid[i + 1] = t_grid[i] + 2.0 * iv[i].len / (sd[i] + sd[i + 1]);
    }
    let stride = m * n;
    let mut coeffs = try_filled((DEGREE + 1) * stride, 0.0, "the trajectory's pieces")?;
    let mut peak_qd = vec![0.0_f64; n];
    let mut peak_qdd = vec![0.0_f64; n];
    let mut active = try_with_capacity(m, "the active constraints")?;
    let mut active_ratio = try_with_capacity(m, "the active constraints")?;
    let mut peak_tool = [0.0_f64; 3];
    for (i, it) in iv.iter().enumerate() {
        if i % POLL_STEPS == 0 {
            poll(watch, POLL_STEPS.min(m - i))?;
        }
        let (e1, e2) = (sd[i], 0.5 * sdd[i]);
        let mut best = (0_u32, f64::NEG_INFINITY);
        for j in 0..n {
            let [a0, a1, a2, a3] = path.taylor(it.k, j, it.w0);
            // q(τ) = a0 + a1 σ + a2 σ² + a3 σ³ with σ = e1 τ + e2 τ², ascending powers
            let asc = [
                a0,
                a1 * e1,
                a1 * e2 + a2 * e1 * e1,
                2.0 * a2 * e1 * e2 + a3 * e1.powi(3),
                a2 * e2 * e2 + 3.0 * a3 * e1 * e1 * e2,
                3.0 * a3 * e1 * e2 * e2,
                a3 * e2.powi(3),
            ];
            for (p, c) in asc.iter().enumerate() {
                coeffs[(DEGREE - p) * stride + i * n + j] = *c;
            }
            let (v, a) = interval_peaks(&slopes[i * n + j], x[i], sdd[i], it.len);
            peak_qd[j] = peak_qd[j].max(v);
            peak_qdd[j] = peak_qdd[j].max(a);
            for (code, r) in [(j, v / lim.vmax[j]), (n + j, a / lim.amax[j])] {
                best = nearer(best, (code as u32, r));
            }
        }
        let tr = tool_ratios(tl, i, it, x[i], sdd[i]);
        if let Some((l, _)) = tl {
            let lims = [l.speed, l.acceleration, l.angular_speed];
            for (c, (r, lm)) in tr.iter().zip(lims).enumerate() {
                if let Some(lm) = lm {
                    peak_tool[c] = peak_tool[c].max(r * lm);
                    best = nearer(best, ((2 * n + c) as u32, *r));
                }
            }
        }
        active.push(best.0);
        active_ratio.push(best.1);
    }
    debug_assert!(peak_qd
        .iter()
        .zip(lim.vmax)
        .all(|(p, v)| p <= &(v * (1.0 + 1e-12))));
    let knot_grid = (0..path.knots())
        .map(|k| k * (m / (path.knots() - 1)))
        .collect();
    Ok(TimeOptimal {
        path,
        s_grid,
        t_grid,
        sd,
        sdd,
        knot_grid,
        coeffs,
        peak_qd,
        peak_qdd,
        stretch,
        repairs,
        active,
        active_ratio,
        peak_tool,
    })
}

/// Of two `(constraint code, ratio to its limit)` pairs, the one nearer its limit
/// (the first on a tie).
fn nearer(a: (u32, f64), b: (u32, f64)) -> (u32, f64) {
    if b.1 > a.1 {
        b
    } else {
        a
    }
}

#[cfg(test)]
mod tests;
