//! Workspace enumeration on a joint grid (the paper's section 2.2) and voxel
//! reachability maps.
//!
//! The paper computes the workspace with nested loops: every joint from its lower
//! limit to its upper limit in steps of 10° or 10 mm, forward kinematics of every
//! combination. [`Grid`] enumerates the same combinations in the same order (C
//! order, the last joint fastest) without calling the generic FK per point:
//!
//! * the sine and cosine of every grid value are computed once ([`Grid::new`]);
//! * the chain is split into a *prefix* (the outer joints) and a *tail* (the last
//!   `s` joints, chosen so that the tail has at most [`TAIL_MAX`] combinations). The
//!   tool origin expressed in frame `n - s`, `v_k = A_{n-s+1} ⋯ A_n · 0`, depends on
//!   the tail joints only and is tabulated once for every tail combination `k`;
//! * for every prefix combination the transform `T_{n-s} = (R, t)` is built once
//!   from the tabulated sines, and each of its `T` tail points is `R v_k + t`: nine
//!   multiply-adds per configuration.
//!
//! Work is split into ranges of whole prefixes and run in parallel ([`crate::par`]). Every
//! routine takes a range of flat indices `[start, end)` so that callers can stream
//! a grid in chunks and check for interruption between chunks.
//!
//! [`reach`] builds voxel counts (and the best Yoshikawa manipulability per voxel)
//! from a grid or from uniform random samples of the joint box.

pub mod capability;
pub mod free;
pub mod manipulability;
pub mod reach;
pub mod sampling;
pub mod voxel;

use crate::error::{Error, Result};
use crate::kin::{joint_trig, Pose};
use crate::math::{box_include, box_union, Bounds, EMPTY_BOX};
use crate::model::Chain;

/// Largest number of tail combinations tabulated (the table stays in L2 cache).
pub const TAIL_MAX: usize = 16_384;
/// Largest number of values allowed on one joint's axis.
pub const AXIS_MAX: usize = 100_000_000;
/// Configurations per parallel work item (rounded up to whole prefixes).
const ITEM_CONFIGS: usize = 8_192;

/// Relative tolerance when deciding whether `lower + k·step` reaches `upper`: a
/// step of 10° reaches 60° although `(π/3) / (π/18)` is 5.999999999999999.
const REACH_TOL: f64 = 1e-9;

/// The values of every joint on a regular grid and the tables of the fast
/// enumeration.
///
/// Joint `i` takes `lower_i, lower_i + step_i, …` up to `upper_i` (and `upper_i`
/// itself when `include_upper` is set and the steps miss it). Configuration
/// `index` is the C-order (row-major, last joint fastest) flattening of the
/// per-joint indices, the order of the paper's nested loops.
#[derive(Debug, Clone)]
pub struct Grid {
    chain: Chain,
    axes: Vec<Vec<f64>>,
    shape: Vec<usize>,
    count: usize,
    /// Number of prefix joints `m` of the full joint vector (the joints that
    /// move with the outer `n - s` independent joints).
    split: usize,
    /// Number of independent prefix joints `n - s`.
    isplit: usize,
    /// Stride of each independent prefix joint in the prefix index (C order).
    pstride: Vec<usize>,
    /// The independent joint (its axis) of every joint of the full vector.
    src: Vec<usize>,
    /// `(sin θ, cos θ, d)` of every joint of the full vector at every value of its
    /// independent joint's axis.
    trig: Vec<Vec<(f64, f64, f64)>>,
    /// Number of tail combinations `T` (1 when `s = 0`).
    tail_count: usize,
    /// Tool origin in frame `m`, one per tail combination.
    tail_pos: Vec<[f64; 3]>,
    /// Origins of frames `m+1 ..= n` in frame `m`, `s` per tail combination.
    tail_org: Vec<[f64; 3]>,
    /// The tool origins of `tail_pos`, one array per coordinate (for lane kernels).
    tail_xyz: [Vec<f64>; 3],
    /// The Gram matrix `Σ c cᵀ` of the tail joints' linear-velocity Jacobian
    /// columns `c` in frame `m`, lower triangle, one array per entry.
    tail_gram: [Vec<f64>; 6],
}

impl Grid {
    /// Builds the grid of `chain` with one step per joint (radians for revolute
    /// joints, length units for prismatic ones).
    ///
    /// # Errors
    /// `steps` of the wrong length, a step that is not a finite number `> 0`, a
    /// joint with an infinite limit, an axis with more than [`AXIS_MAX`] values or
    /// more than `usize::MAX` configurations in total.
    ///
    /// # Examples
    /// The paper's grid (section 2.2): 10° and 10 mm steps, 7·21·7·5·4 points.
    /// ```
    /// use arm5dof::{workspace::Grid, Chain};
    /// let arm = Chain::paper_arm();
    /// let deg = std::f64::consts::PI / 180.0;
    /// let grid = Grid::new(&arm, &[10.0 * deg, 10.0, 10.0 * deg, 10.0 * deg, 10.0 * deg], false).unwrap();
    /// assert_eq!(grid.shape(), &[7, 21, 7, 5, 4]);
    /// assert_eq!(grid.count(), 20_580);
    /// ```
    pub fn new(chain: &Chain, steps: &[f64], include_upper: bool) -> Result<Grid> {
        Grid::with_budget(chain, steps, include_upper, u64::MAX)
    }

    /// [`Grid::new`] that first checks the grid's own tables ([`table_bytes`])
    /// against `memory_limit` bytes, before allocating them.
    ///
    /// # Errors
    /// As [`Grid::new`]; [`Error::MemoryLimit`] when the tables exceed the budget,
    /// [`Error::OutOfMemory`] when their allocation fails.
    pub fn with_budget(
        chain: &Chain,
        steps: &[f64],
        include_upper: bool,
        memory_limit: u64,
    ) -> Result<Grid> {
        let shape = grid_shape(chain, steps, include_upper)?;
        let needed = table_bytes(&shape);
        if needed > memory_limit {
            return Err(Error::MemoryLimit {
                what: format!(
                    "the grid's tables ({} joint values, {TABLE_BYTES_PER_VALUE} bytes each)",
                    shape.iter().sum::<usize>()
                ),
                needed,
                limit: memory_limit,
                advice: "use a coarser step, or raise memory_limit",
            });
        }
        let mut axes = crate::alloc::try_with_capacity(shape.len(), "grid axes")?;
        for (i, &len) in shape.iter().enumerate() {
            let axis = axis_spec(chain, i, steps[i], include_upper)?;
            let mut v = crate::alloc::try_with_capacity(len, "grid axes")?;
            v.extend((0..axis.k).map(|j| (axis.lo + j as f64 * axis.step).min(axis.hi)));
            if axis.push_upper {
                v.push(axis.hi);
            }
            axes.push(v);
        }
        Grid::from_axes(chain, axes)
    }

    /// Builds a grid from explicit per-joint values (each axis non-empty, finite).
    ///
    /// The axes are those of the independent joints (`q`); a coupled (mimic) joint
    /// takes `multiplier · value + offset` of its source's value.
    ///
    /// # Errors
    /// Wrong number of axes, an empty axis, a non-finite value, too many values.
    pub fn from_axes(chain: &Chain, axes: Vec<Vec<f64>>) -> Result<Grid> {
        let n = chain.dof();
        if axes.len() != n {
            return Err(Error::ConfigLength {
                name: "axes",
                expected: n,
                got: axes.len(),
            });
        }
        let mut count: usize = 1;
        for (i, ax) in axes.iter().enumerate() {
            if ax.is_empty() || ax.len() > AXIS_MAX {
                return Err(Error::OutOfRange {
                    name: "axes",
                    message: format!("axis {i} has {} values; expected 1 to {AXIS_MAX}", ax.len()),
                });
            }
            if let Some(k) = ax.iter().position(|x| !x.is_finite()) {
                return Err(Error::NonFiniteBatch {
                    name: "axes",
                    row: i,
                    col: k,
                    value: ax[k],
                });
            }
            count = count
                .checked_mul(ax.len())
                .ok_or_else(|| Error::OutOfRange {
                    name: "step",
                    message: "the grid has more configurations than fit in a 64-bit index".into(),
                })?;
        }
        let shape: Vec<usize> = axes.iter().map(Vec::len).collect();
        let src: Vec<usize> = (0..chain.joint_count())
            .map(|k| chain.coupling().map_or(k, |c| c[k].source))
            .collect();
        let mut trig = crate::alloc::try_with_capacity(src.len(), "grid tables")?;
        for (k, j) in chain.consts.iter().enumerate() {
            let ax = &axes[src[k]];
            let mut t = crate::alloc::try_with_capacity(ax.len(), "grid tables")?;
            match chain.coupling() {
                None => t.extend(ax.iter().map(|&q| joint_trig(j, q))),
                Some(c) => {
                    let c = c[k];
                    t.extend(
                        ax.iter()
                            .map(|&q| joint_trig(j, c.multiplier * q + c.offset)),
                    );
                }
            }
            trig.push(t);
        }
        let (s, m, tail_count) = tail_split(&shape, &src);
        let pstride = (0..n - s)
            .map(|j| shape[j + 1..n - s].iter().product())
            .collect();
        let mut grid = Grid {
            chain: chain.clone(),
            axes,
            shape,
            count,
            split: m,
            isplit: n - s,
            pstride,
            src,
            trig,
            tail_count,
            tail_pos: Vec::new(),
            tail_org: Vec::new(),
            tail_xyz: Default::default(),
            tail_gram: Default::default(),
        };
        grid.build_tail();
        Ok(grid)
    }

    fn build_tail(&mut self) {
        let chain = &self.chain;
        let (m, im) = (self.split, self.isplit);
        // the tail's joints of the full vector and its independent joints
        let (s, si) = (chain.joint_count() - m, chain.dof() - im);
        let tool = chain.tool_point();
        let mut idx = vec![0usize; si];
        let mut frames = vec![Pose::IDENTITY; s + 1];
        let mut cols = vec![[0.0; 3]; si];
        self.tail_pos.reserve(self.tail_count);
        self.tail_org.reserve(self.tail_count * s);
        for v in self.tail_xyz.iter_mut().chain(&mut self.tail_gram) {
            v.reserve(self.tail_count);
        }
        for k in 0..self.tail_count {
            let mut r = k;
            for jj in (0..si).rev() {
                idx[jj] = r % self.shape[im + jj];
                r /= self.shape[im + jj];
            }
            for jj in 0..s {
                let j = m + jj;
                let v = idx[self.src[j] - im];
                frames[jj + 1] = chain.step_trig(j, &frames[jj], self.trig[j][v]);
            }
            let p = frames[s].apply(&tool);
            self.tail_pos.push(p);
            for (c, v) in self.tail_xyz.iter_mut().enumerate() {
                v.push(p[c]);
            }
            let mut gram = manipulability::Gram::default();
            for jj in 0..s {
                // Frame n's origin is the tool point.
                let o = if jj + 1 == s {
                    p
                } else {
                    frames[jj + 1].translation
                };
                self.tail_org.push(o);
                let f = &frames[chain.jac_frame(m + jj) - m];
                let col = chain.eval_column(m + jj, f, &p).0;
                match chain.coupling() {
                    None => gram.add(&col),
                    // an independent joint's column: its joints' columns, each times
                    // its multiplier
                    Some(c) => {
                        let (i, w) = (self.src[m + jj] - im, c[m + jj].multiplier);
                        for e in 0..3 {
                            cols[i][e] += w * col[e];
                        }
                    }
                }
            }
            if chain.has_coupling() {
                for c in cols.iter_mut() {
                    gram.add(c);
                    *c = [0.0; 3];
                }
            }
            for (e, v) in self.tail_gram.iter_mut().enumerate() {
                v.push(gram.g[e]);
            }
        }
    }

    /// The chain the grid enumerates.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The values of every joint.
    pub fn axes(&self) -> &[Vec<f64>] {
        &self.axes
    }

    /// Number of values per joint.
    pub fn shape(&self) -> &[usize] {
        &self.shape
    }

    /// Number of configurations (the product of [`Grid::shape`]).
    pub fn count(&self) -> usize {
        self.count
    }

    /// Number of tail combinations tabulated (a multiple of every work range).
    pub fn tail_count(&self) -> usize {
        self.tail_count
    }

    /// Configuration `index` (C order) into `q` (length `n`).
    ///
    /// # Panics
    /// If `index >= count()` or `q.len() != n` (caller bugs).
    pub fn config_into(&self, index: usize, q: &mut [f64]) {
        assert!(index < self.count, "grid index out of range");
        let mut r = index;
        for j in (0..self.shape.len()).rev() {
            q[j] = self.axes[j][r % self.shape[j]];
            r /= self.shape[j];
        }
    }

    /// The evaluation frames `F_0 … F_m` of prefix combination `p` into `frames`
    /// (`m + 1`), starting from the base.
    #[inline]
    fn prefix_frames(&self, p: usize, frames: &mut [Pose]) {
        frames[0] = self.chain.base();
        for j in 0..self.split {
            let i = self.src[j];
            let idx = (p / self.pstride[i]) % self.shape[i];
            frames[j + 1] = self.chain.step_trig(j, &frames[j], self.trig[j][idx]);
        }
    }

    /// The work items of `[start, end)`: ranges aligned to whole prefixes.
    pub(crate) fn items(&self, start: usize, end: usize) -> Items {
        let t = self.tail_count;
        Items {
            start,
            end,
            len: t * ITEM_CONFIGS.div_ceil(t),
        }
    }

    /// Runs `f(prefix_frames, prefix index, tail range, out)` over `[start, end)`,
    /// with `width` output values per configuration, in parallel.
    fn for_each_prefix<F>(&self, start: usize, out: &mut [f64], width: usize, f: F)
    where
        F: Fn(&[Pose], usize, std::ops::Range<usize>, &mut [f64]) + Sync,
    {
        let end = start + out.len() / width;
        assert!(end <= self.count, "grid range out of bounds");
        let items = self.items(start, end);
        // One slice per item: as many as the output holds items of ITEM_CONFIGS.
        let mut slices = Vec::with_capacity(items.count());
        let mut rest = out;
        for i in 0..items.count() {
            let (a, b) = items.get(i);
            let (head, tail) = rest.split_at_mut((b - a) * width);
            slices.push((a, b, head));
            rest = tail;
        }
        let t = self.tail_count;
        let m = self.split;
        crate::par::for_each(slices, |(a, b, o)| {
            crate::fault::panic_if_injected("grid worker");
            let mut frames = vec![Pose::IDENTITY; m + 1];
            self.walk_prefixes(a, b, &mut frames, |frames, p, ks| {
                let off = (p * t + ks.start - a) * width;
                let len = ks.len() * width;
                f(frames, p, ks, &mut o[off..off + len]);
            });
        });
    }

    /// Calls `f(frames, prefix, tail range)` for every prefix that configurations
    /// `a .. b` meet, in order, with the prefix frames `T_0 … T_m` in `frames`
    /// (`m + 1` of them).
    pub(crate) fn walk_prefixes<F>(&self, a: usize, b: usize, frames: &mut [Pose], mut f: F)
    where
        F: FnMut(&[Pose], usize, std::ops::Range<usize>),
    {
        let t = self.tail_count;
        let mut i = a;
        while i < b {
            let p = i / t;
            let k0 = i % t;
            let k1 = (b - p * t).min(t);
            self.prefix_frames(p, frames);
            f(frames, p, k0..k1);
            i = p * t + k1;
        }
    }

    /// Tool positions of configurations `start .. start + out.len() / 3` into
    /// `out`, row-major `(K, 3)`. Parallel.
    ///
    /// # Panics
    /// If the range exceeds the grid (a caller bug).
    ///
    /// # Examples
    /// ```
    /// use arm5dof::{workspace::Grid, Chain};
    /// let arm = Chain::paper_arm();
    /// let grid = Grid::new(&arm, &[0.5, 50.0, 0.5, 0.5, 0.5], false).unwrap();
    /// let mut out = vec![0.0; 3 * grid.count()];
    /// grid.positions_into(0, &mut out);
    /// let mut q = [0.0; 5];
    /// grid.config_into(7, &mut q);
    /// let p = arm.position(&q).unwrap();
    /// assert!((out[21] - p[0]).abs() < 1e-9 && (out[23] - p[2]).abs() < 1e-9);
    /// ```
    pub fn positions_into(&self, start: usize, out: &mut [f64]) {
        let m = self.split;
        self.for_each_prefix(start, out, 3, |frames, _p, ks, o| {
            let f = &frames[m];
            for (v, w) in self.tail_pos[ks].iter().zip(o.chunks_exact_mut(3)) {
                w.copy_from_slice(&f.apply(v));
            }
        });
    }

    /// Origins of every frame `0 ..= n` of configurations `start ..` into `out`,
    /// row-major `(K, n + 1, 3)` (the points the paper's Figure 2 draws; `n` the
    /// joints of the full vector, mimic joints included). Parallel.
    ///
    /// # Panics
    /// If the range exceeds the grid (a caller bug).
    pub fn frame_origins_into(&self, start: usize, out: &mut [f64]) {
        let n = self.chain.joint_count();
        let m = self.split;
        let s = n - m;
        let width = 3 * (n + 1);
        self.for_each_prefix(start, out, width, |frames, _p, ks, o| {
            let f = &frames[m];
            for (k, w) in ks.zip(o.chunks_exact_mut(width)) {
                for (j, fr) in frames.iter().enumerate() {
                    w[3 * j..3 * j + 3].copy_from_slice(&fr.translation);
                }
                if s == 0 {
                    // No tail: frame n's origin is the tool point, not F_n's.
                    w[3 * n..3 * n + 3].copy_from_slice(&f.apply(&self.tail_pos[k]));
                }
                for (jj, v) in self.tail_org[k * s..(k + 1) * s].iter().enumerate() {
                    let c = 3 * (m + 1 + jj);
                    w[c..c + 3].copy_from_slice(&f.apply(v));
                }
            }
        });
    }

    /// A box that contains every tool position of the grid, from a pass over the
    /// prefixes only: for each prefix transform `(R, t)`, the exact range of
    /// `R v + t` over the bounding box of the tabulated tail points. Conservative
    /// (never smaller than the true bounds), usually a few percent larger.
    pub fn bounds_estimate(&self) -> Bounds {
        let (vlo, vhi) = self.tail_pos.iter().fold(EMPTY_BOX, box_include);
        let prefixes = self.count / self.tail_count;
        let m = self.split;
        let chunk = 4096;
        let nchunks = prefixes.div_ceil(chunk);
        crate::par::reduce(
            nchunks,
            || vec![Pose::IDENTITY; m + 1],
            |frames, c| {
                let (mut lo, mut hi) = EMPTY_BOX;
                for p in c * chunk..((c + 1) * chunk).min(prefixes) {
                    self.prefix_frames(p, frames);
                    let f = &frames[m];
                    for r in 0..3 {
                        let row = [f.x[r], f.y[r], f.z[r]];
                        let (mut a, mut b) = (f.translation[r], f.translation[r]);
                        for col in 0..3 {
                            let (u, w) = (row[col] * vlo[col], row[col] * vhi[col]);
                            a += u.min(w);
                            b += u.max(w);
                        }
                        lo[r] = lo[r].min(a);
                        hi[r] = hi[r].max(b);
                    }
                }
                (lo, hi)
            },
            || EMPTY_BOX,
            box_union,
        )
    }
}

/// The split of a grid of `shape` into prefix and tail: `(s, m, T)` with `s` the
/// independent tail joints (the longest tail of at most [`TAIL_MAX`] combinations
/// `T`) and `m` the prefix joints of the full vector, whose sources `src` must
/// all be prefix joints while the joints after them follow tail joints only (a
/// mimic joint of an outer joint near the tip shortens the tail, down to none).
fn tail_split(shape: &[usize], src: &[usize]) -> (usize, usize, usize) {
    let n = shape.len();
    let mut s = 0;
    let mut tail_count = 1;
    while s < n && tail_count * shape[n - 1 - s] <= TAIL_MAX {
        tail_count *= shape[n - 1 - s];
        s += 1;
    }
    loop {
        let m = src.iter().take_while(|&&i| i < n - s).count();
        if s == 0 || src[m..].iter().all(|&i| i >= n - s) {
            return (s, m, tail_count);
        }
        s -= 1;
        tail_count /= shape[n - 1 - s];
    }
}

/// The work items of a grid range `[start, end)`, computed on demand: item `i`
/// is the part of the range in block `start / len + i` of `len` configurations
/// (a whole number of prefixes).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Items {
    start: usize,
    end: usize,
    len: usize,
}

impl Items {
    /// Number of items.
    pub(crate) fn count(&self) -> usize {
        if self.start >= self.end {
            0
        } else {
            (self.end - 1) / self.len - self.start / self.len + 1
        }
    }

    /// Item `i` (`< count()`) as a range `(a, b)` of configurations.
    pub(crate) fn get(&self, i: usize) -> (usize, usize) {
        let block = self.start / self.len + i;
        let a = if i == 0 { self.start } else { block * self.len };
        (a, ((block + 1) * self.len).min(self.end))
    }
}

/// Bytes of the per-value tables a grid of `shape` allocates: every axis value and
/// its `(sin, cos, d)`. (The tabulated tail adds at most [`TAIL_MAX`] combinations
/// of a point, frame origins and Jacobian columns, a few MiB at most, whatever
/// the step.)
pub fn table_bytes(shape: &[usize]) -> u64 {
    shape.iter().map(|&l| l as u64).sum::<u64>() * TABLE_BYTES_PER_VALUE
}

/// Bytes per axis value in a grid's tables: the value and its `(sin, cos, d)`.
pub const TABLE_BYTES_PER_VALUE: u64 = 32;

/// Number of values of every joint's axis for `steps` (see [`Grid::new`]),
/// without allocating anything.
///
/// # Errors
/// As [`Grid::new`].
pub fn grid_shape(chain: &Chain, steps: &[f64], include_upper: bool) -> Result<Vec<usize>> {
    let n = chain.dof();
    if steps.len() != n {
        return Err(Error::ConfigLength {
            name: "step",
            expected: n,
            got: steps.len(),
        });
    }
    let mut shape = Vec::with_capacity(n);
    let mut count: usize = 1;
    for (i, &st) in steps.iter().enumerate() {
        if !(st.is_finite() && st > 0.0) {
            return Err(Error::OutOfRange {
                name: "step",
                message: format!(
                    "expected a finite number > 0 for every joint, got {st:?} for joint {i}"
                ),
            });
        }
        let axis = axis_spec(chain, i, st, include_upper)?;
        let len = axis.k + usize::from(axis.push_upper);
        count = count.checked_mul(len).ok_or_else(|| Error::OutOfRange {
            name: "step",
            message: "the grid has more configurations than fit in a 64-bit index".into(),
        })?;
        shape.push(len);
    }
    Ok(shape)
}

/// One grid axis: `k` values `lo, lo + step, …` (clamped to `hi`), then `hi` when
/// `push_upper`.
struct AxisSpec {
    lo: f64,
    hi: f64,
    step: f64,
    k: usize,
    push_upper: bool,
}

/// The axis of joint `i` for `step`: its finite range ([`Chain::joint_range`]; a
/// revolute joint with an infinite limit spans one turn whose upper end, the lower
/// one again, is left out), or an error for a prismatic joint without finite limits.
fn axis_spec(chain: &Chain, i: usize, step: f64, include_upper: bool) -> Result<AxisSpec> {
    let Some((lo, hi)) = chain.joint_range(i) else {
        let (lo, hi) = (chain.lower()[i], chain.upper()[i]);
        return Err(Error::OutOfRange {
            name: "arm",
            message: format!(
                "joint {i} is prismatic with limits [{lo}, {hi}]; enumerating it needs \
                 finite limits (build the arm with finite lower/upper)"
            ),
        });
    };
    if chain.is_full_turn(i) {
        let (mut k, _) = axis_len(lo, hi, step, false, i)?;
        let last = (lo + (k - 1) as f64 * step).min(hi);
        if k > 1 && hi - last <= REACH_TOL * step {
            k -= 1;
        }
        return Ok(AxisSpec {
            lo,
            hi,
            step,
            k,
            push_upper: false,
        });
    }
    let (k, push_upper) = axis_len(lo, hi, step, include_upper, i)?;
    Ok(AxisSpec {
        lo,
        hi,
        step,
        k,
        push_upper,
    })
}

/// Number `k` of the values `lo, lo + step, …` up to `hi`, and whether `hi` is
/// added after them (`include_upper` and the steps miss it).
fn axis_len(
    lo: f64,
    hi: f64,
    step: f64,
    include_upper: bool,
    joint: usize,
) -> Result<(usize, bool)> {
    let span = hi - lo;
    let ratio = span / step;
    if ratio.is_nan() || ratio >= AXIS_MAX as f64 {
        return Err(Error::OutOfRange {
            name: "step",
            message: format!(
                "{step:?} for joint {joint} gives {ratio:.3e} values over [{lo:?}, {hi:?}]; \
                 expected at most {AXIS_MAX} per joint"
            ),
        });
    }
    let k = (ratio * (1.0 + REACH_TOL) + REACH_TOL).floor() as usize + 1;
    let last = (lo + (k - 1) as f64 * step).min(hi);
    Ok((k, include_upper && hi - last > REACH_TOL * step))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Convention, JointKind};

    const DEG: f64 = std::f64::consts::PI / 180.0;

    fn paper_steps(d: f64) -> Vec<f64> {
        vec![d * DEG, d, d * DEG, d * DEG, d * DEG]
    }

    #[test]
    fn paper_counts() {
        let arm = Chain::paper_arm();
        let g = Grid::new(&arm, &paper_steps(10.0), false).unwrap();
        assert_eq!(g.count(), 20_580);
        let g = Grid::new(&arm, &paper_steps(10.0), true).unwrap();
        assert_eq!(g.shape(), &[7, 21, 7, 6, 4]);
        assert_eq!(g.count(), 24_696);
        assert_eq!(g.axes()[3][5], 45.0 * DEG);
        let g = Grid::new(&arm, &paper_steps(1.0), false).unwrap();
        assert_eq!(g.shape(), &[61, 201, 61, 46, 31]);
    }

    fn check_against_fk(arm: &Chain, steps: &[f64]) {
        let g = Grid::new(arm, steps, true).unwrap();
        let n = arm.dof();
        let mut pos = vec![0.0; 3 * g.count()];
        g.positions_into(0, &mut pos);
        let mut org = vec![0.0; 3 * (n + 1) * g.count()];
        g.frame_origins_into(0, &mut org);
        let mut q = vec![0.0; n];
        let mut frames = vec![Pose::IDENTITY; n + 1];
        for i in 0..g.count() {
            g.config_into(i, &mut q);
            arm.frames_into(&q, &mut frames);
            for c in 0..3 {
                assert!((pos[3 * i + c] - frames[n].translation[c]).abs() < 1e-9);
                for (j, f) in frames.iter().enumerate() {
                    let got = org[3 * (n + 1) * i + 3 * j + c];
                    assert!((got - f.translation[c]).abs() < 1e-9, "{i} {j} {c}");
                }
            }
        }
        // A range that starts and ends inside prefixes.
        let (a, b) = (g.count() / 3 + 1, g.count() / 2 + 7);
        let mut part = vec![0.0; 3 * (b - a)];
        g.positions_into(a, &mut part);
        assert_eq!(&part[..], &pos[3 * a..3 * b]);
        // The bound estimate contains every point.
        let (lo, hi) = g.bounds_estimate();
        for p in pos.chunks_exact(3) {
            for c in 0..3 {
                assert!(lo[c] <= p[c] && p[c] <= hi[c]);
            }
        }
    }

    #[test]
    fn positions_match_fk() {
        let arm = Chain::paper_arm();
        check_against_fk(&arm, &paper_steps(10.0));
        check_against_fk(&arm, &paper_steps(7.0));
        let row = crate::DhRow::new;
        use JointKind::{Prismatic as P, Revolute as R};
        let rows = vec![
            row(R, 0.1, 0.3, 0.2, 0.5),
            row(P, -0.4, 0.1, 0.7, -1.1),
            row(R, 0.9, -0.2, 0.3, 1.3),
        ];
        for conv in [Convention::Standard, Convention::Modified] {
            let arm = Chain::new(
                rows.clone(),
                vec![-1.0, 0.0, -2.0],
                vec![1.0, 0.5, 2.0],
                conv,
            )
            .unwrap();
            check_against_fk(&arm, &[0.3, 0.2, 0.25]);
            // A single-valued axis (lower == upper) and a one-joint tail.
            check_against_fk(&arm, &[3.0, 1.0, 0.01]);
        }
    }

    #[test]
    fn bad_steps() {
        let arm = Chain::paper_arm();
        assert!(Grid::new(&arm, &[0.1; 4], false).is_err());
        assert!(Grid::new(&arm, &[0.1, 0.0, 0.1, 0.1, 0.1], false).is_err());
        assert!(Grid::new(&arm, &[0.1, f64::NAN, 0.1, 0.1, 0.1], false).is_err());
        assert!(Grid::new(&arm, &[1e-12; 5], false).is_err());
        let row = crate::DhRow {
            kind: JointKind::Revolute,
            theta: 0.0,
            d: 0.0,
            a: 1.0,
            alpha: 0.0,
        };
        let prismatic = crate::DhRow {
            kind: JointKind::Prismatic,
            ..row
        };
        let arm = Chain::new(
            vec![prismatic],
            vec![f64::NEG_INFINITY],
            vec![1.0],
            Convention::Standard,
        )
        .unwrap();
        assert!(Grid::new(&arm, &[0.1], false).is_err());
    }

    #[test]
    fn full_turn_joints_enumerate_one_turn() {
        use std::f64::consts::{FRAC_PI_2, PI};
        let row = crate::DhRow::new(JointKind::Revolute, 0.0, 0.0, 1.0, 0.0);
        let inf = f64::INFINITY;
        let arm = Chain::new(
            vec![row; 2],
            vec![-inf, 0.5],
            vec![inf, inf],
            Convention::Standard,
        )
        .unwrap();
        for upper in [false, true] {
            let g = Grid::new(&arm, &[FRAC_PI_2, FRAC_PI_2], upper).unwrap();
            assert_eq!(g.axes()[0], vec![-PI, -FRAC_PI_2, 0.0, FRAC_PI_2]);
            assert_eq!(
                g.axes()[1],
                vec![0.5, 0.5 + FRAC_PI_2, 0.5 + PI, 0.5 + 3.0 * FRAC_PI_2]
            );
        }
        check_against_fk(&arm, &[0.3, 0.7]);
    }

    #[test]
    fn general_chain_with_base_and_tool_matches_fk() {
        use crate::{Joint, Pose};
        let joint = |kind, xyz, rpy, axis| Joint {
            kind,
            origin: Pose::from_xyz_rpy(xyz, rpy),
            axis,
        };
        let joints = vec![
            joint(
                JointKind::Revolute,
                [0.1, 0.2, 0.3],
                [0.3, -0.2, 0.5],
                [0.0, 0.0, 1.0],
            ),
            joint(
                JointKind::Prismatic,
                [0.0, 0.4, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
            ),
            joint(
                JointKind::Revolute,
                [0.5, 0.0, 0.1],
                [0.0, 1.5, 0.0],
                [0.6, 0.0, 0.8],
            ),
            joint(
                JointKind::Revolute,
                [0.2, 0.1, 0.0],
                [0.1, 0.2, 0.3],
                [-1.0, 0.0, 0.0],
            ),
        ];
        let tip = Pose::from_xyz_rpy([0.3, 0.0, 0.1], [0.2, 0.0, 0.0]);
        let arm = Chain::general(
            joints,
            tip,
            vec![-1.0, 0.0, -2.0, -1.0],
            vec![1.0, 0.5, 2.0, 1.0],
        )
        .unwrap()
        .with_base(Pose::from_xyz_rpy([1.0, -2.0, 0.5], [0.0, 0.0, 1.0]))
        .unwrap()
        .with_tool(Pose::from_xyz_rpy([0.0, 0.0, 0.2], [0.0, 0.5, 0.0]))
        .unwrap();
        check_against_fk(&arm, &[0.5, 0.2, 0.7, 0.6]);
        check_against_fk(&arm, &[3.0, 0.1, 0.7, 0.01]);
    }

    #[test]
    fn tables_are_checked_against_the_budget_first() {
        let arm = Chain::paper_arm();
        let steps = paper_steps(1.0);
        let shape = grid_shape(&arm, &steps, true).unwrap();
        let grid = Grid::new(&arm, &steps, true).unwrap();
        assert_eq!(shape, grid.shape());
        let need = table_bytes(&shape);
        assert!(Grid::with_budget(&arm, &steps, true, need).is_ok());
        let e = Grid::with_budget(&arm, &steps, true, need - 1).unwrap_err();
        assert!(matches!(e, Error::MemoryLimit { .. }), "{e}");
        // The axes are those of the unchecked constructor.
        assert_eq!(
            Grid::with_budget(&arm, &steps, true, need).unwrap().axes(),
            grid.axes()
        );
    }
}
