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
//! Work is split into ranges of whole prefixes and run on rayon's pool. Every
//! routine takes a range of flat indices `[start, end)` so that callers can stream
//! a grid in chunks and check for interruption between chunks.
//!
//! [`reach`] builds voxel counts (and the best Yoshikawa manipulability per voxel)
//! from a grid or from uniform random samples of the joint box.

pub mod capability;
pub mod reach;

use crate::dh::{Chain, Convention, JointKind};
use crate::error::{Error, Result};
use crate::fk::{cross, joint_trig, step_trig, Pose};
use rayon::prelude::*;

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
    /// Number of prefix joints `m = n - s`.
    split: usize,
    /// Stride of each prefix joint in the prefix index (C order).
    pstride: Vec<usize>,
    /// `(sin θ, cos θ, d)` of every value of every axis.
    trig: Vec<Vec<(f64, f64, f64)>>,
    /// Number of tail combinations `T` (1 when `s = 0`).
    tail_count: usize,
    /// Tool origin in frame `m`, one per tail combination.
    tail_pos: Vec<[f64; 3]>,
    /// Origins of frames `m+1 ..= n` in frame `m`, `s` per tail combination.
    tail_org: Vec<[f64; 3]>,
    /// Linear-velocity Jacobian columns of the tail joints in frame `m`.
    tail_jac: Vec<[f64; 3]>,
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
        let n = chain.dof();
        if steps.len() != n {
            return Err(Error::ConfigLength {
                name: "step",
                expected: n,
                got: steps.len(),
            });
        }
        let mut axes = Vec::with_capacity(n);
        for (i, &st) in steps.iter().enumerate() {
            if !(st.is_finite() && st > 0.0) {
                return Err(Error::OutOfRange {
                    name: "step",
                    message: format!(
                        "expected a finite number > 0 for every joint, got {st} for joint {i}"
                    ),
                });
            }
            let (lo, hi) = (chain.lower()[i], chain.upper()[i]);
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(Error::OutOfRange {
                    name: "arm",
                    message: format!(
                        "joint {i} has limits [{lo}, {hi}]; enumerating a joint needs finite limits \
                         (build the arm with finite lower/upper)"
                    ),
                });
            }
            axes.push(axis_values(lo, hi, st, include_upper, i)?);
        }
        Grid::from_axes(chain, axes)
    }

    /// Builds a grid from explicit per-joint values (each axis non-empty, finite).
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
        let trig = chain
            .consts
            .iter()
            .zip(&axes)
            .map(|(j, ax)| ax.iter().map(|&q| joint_trig(j, q)).collect())
            .collect();
        // The longest tail whose table stays small.
        let mut s = 0;
        let mut tail_count = 1;
        while s < n && tail_count * shape[n - 1 - s] <= TAIL_MAX {
            tail_count *= shape[n - 1 - s];
            s += 1;
        }
        let pstride = (0..n - s)
            .map(|j| shape[j + 1..n - s].iter().product())
            .collect();
        let mut grid = Grid {
            chain: chain.clone(),
            axes,
            shape,
            count,
            split: n - s,
            pstride,
            trig,
            tail_count,
            tail_pos: Vec::new(),
            tail_org: Vec::new(),
            tail_jac: Vec::new(),
        };
        grid.build_tail();
        Ok(grid)
    }

    fn build_tail(&mut self) {
        let n = self.chain.dof();
        let m = self.split;
        let s = n - m;
        let conv = self.chain.convention();
        let modified = conv == Convention::Modified;
        let mut idx = vec![0usize; s];
        let mut frames = vec![Pose::IDENTITY; s + 1];
        self.tail_pos.reserve(self.tail_count);
        self.tail_org.reserve(self.tail_count * s);
        self.tail_jac.reserve(self.tail_count * s);
        for k in 0..self.tail_count {
            let mut r = k;
            for jj in (0..s).rev() {
                idx[jj] = r % self.shape[m + jj];
                r /= self.shape[m + jj];
            }
            for jj in 0..s {
                let j = m + jj;
                frames[jj + 1] = step_trig(
                    &frames[jj],
                    &self.chain.consts[j],
                    self.trig[j][idx[jj]],
                    conv,
                );
            }
            let p = frames[s].translation;
            self.tail_pos.push(p);
            for jj in 0..s {
                self.tail_org.push(frames[jj + 1].translation);
                let f = if modified {
                    &frames[jj + 1]
                } else {
                    &frames[jj]
                };
                self.tail_jac.push(match self.chain.consts[m + jj].kind {
                    JointKind::Revolute => {
                        let o = f.translation;
                        cross(&f.z, &[p[0] - o[0], p[1] - o[1], p[2] - o[2]])
                    }
                    JointKind::Prismatic => f.z,
                });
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

    /// Every frame `T_0 … T_m` of prefix combination `p` into `frames` (`m + 1`).
    #[inline]
    fn prefix_frames(&self, p: usize, frames: &mut [Pose]) {
        let conv = self.chain.convention();
        frames[0] = Pose::IDENTITY;
        for j in 0..self.split {
            let idx = (p / self.pstride[j]) % self.shape[j];
            frames[j + 1] = step_trig(&frames[j], &self.chain.consts[j], self.trig[j][idx], conv);
        }
    }

    /// Splits `[start, end)` into work items aligned to whole prefixes.
    fn items(&self, start: usize, end: usize) -> Vec<(usize, usize)> {
        let t = self.tail_count;
        let len = t * ITEM_CONFIGS.div_ceil(t);
        let mut out = Vec::with_capacity((end - start) / len + 2);
        let mut a = start;
        while a < end {
            let b = ((a / len + 1) * len).min(end);
            out.push((a, b));
            a = b;
        }
        out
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
        let mut slices = Vec::with_capacity(items.len());
        let mut rest = out;
        for &(a, b) in &items {
            let (head, tail) = rest.split_at_mut((b - a) * width);
            slices.push((a, b, head));
            rest = tail;
        }
        let t = self.tail_count;
        let m = self.split;
        slices.into_par_iter().for_each(|(a, b, o)| {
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
            let (x, y, z, t) = (f.x, f.y, f.z, f.translation);
            for (v, w) in self.tail_pos[ks].iter().zip(o.chunks_exact_mut(3)) {
                w[0] = x[0] * v[0] + y[0] * v[1] + z[0] * v[2] + t[0];
                w[1] = x[1] * v[0] + y[1] * v[1] + z[1] * v[2] + t[1];
                w[2] = x[2] * v[0] + y[2] * v[1] + z[2] * v[2] + t[2];
            }
        });
    }

    /// Origins of every frame `0 ..= n` of configurations `start ..` into `out`,
    /// row-major `(K, n + 1, 3)` (the points the paper's Figure 2 draws). Parallel.
    ///
    /// # Panics
    /// If the range exceeds the grid (a caller bug).
    pub fn frame_origins_into(&self, start: usize, out: &mut [f64]) {
        let n = self.chain.dof();
        let m = self.split;
        let s = n - m;
        let width = 3 * (n + 1);
        self.for_each_prefix(start, out, width, |frames, _p, ks, o| {
            let f = &frames[m];
            let (x, y, z, t) = (f.x, f.y, f.z, f.translation);
            for (k, w) in ks.zip(o.chunks_exact_mut(width)) {
                for (j, fr) in frames.iter().enumerate() {
                    w[3 * j..3 * j + 3].copy_from_slice(&fr.translation);
                }
                for (jj, v) in self.tail_org[k * s..(k + 1) * s].iter().enumerate() {
                    let c = 3 * (m + 1 + jj);
                    w[c] = x[0] * v[0] + y[0] * v[1] + z[0] * v[2] + t[0];
                    w[c + 1] = x[1] * v[0] + y[1] * v[1] + z[1] * v[2] + t[1];
                    w[c + 2] = x[2] * v[0] + y[2] * v[1] + z[2] * v[2] + t[2];
                }
            }
        });
    }

    /// A box that contains every tool position of the grid, from a pass over the
    /// prefixes only: for each prefix transform `(R, t)`, the exact range of
    /// `R v + t` over the bounding box of the tabulated tail points. Conservative
    /// (never smaller than the true bounds), usually a few percent larger.
    pub fn bounds_estimate(&self) -> ([f64; 3], [f64; 3]) {
        let mut vlo = [f64::INFINITY; 3];
        let mut vhi = [f64::NEG_INFINITY; 3];
        for v in &self.tail_pos {
            for c in 0..3 {
                vlo[c] = vlo[c].min(v[c]);
                vhi[c] = vhi[c].max(v[c]);
            }
        }
        let prefixes = self.count / self.tail_count;
        let m = self.split;
        let chunk = 4096;
        let nchunks = prefixes.div_ceil(chunk);
        let init = || ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        (0..nchunks)
            .into_par_iter()
            .map(|c| {
                let mut frames = vec![Pose::IDENTITY; m + 1];
                let (mut lo, mut hi) = init();
                for p in c * chunk..((c + 1) * chunk).min(prefixes) {
                    self.prefix_frames(p, &mut frames);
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
            })
            .reduce(init, |(a, b), (c, d)| {
                (
                    [a[0].min(c[0]), a[1].min(c[1]), a[2].min(c[2])],
                    [b[0].max(d[0]), b[1].max(d[1]), b[2].max(d[2])],
                )
            })
    }
}

/// The values `lo, lo + step, …` up to `hi` (and `hi` when `include_upper`).
fn axis_values(lo: f64, hi: f64, step: f64, include_upper: bool, joint: usize) -> Result<Vec<f64>> {
    let span = hi - lo;
    let ratio = span / step;
    if ratio.is_nan() || ratio >= AXIS_MAX as f64 {
        return Err(Error::OutOfRange {
            name: "step",
            message: format!(
                "{step} for joint {joint} gives {ratio:.3e} values over [{lo}, {hi}]; \
                 expected at most {AXIS_MAX} per joint"
            ),
        });
    }
    let k = (ratio * (1.0 + REACH_TOL) + REACH_TOL).floor() as usize + 1;
    let mut v: Vec<f64> = (0..k).map(|i| (lo + i as f64 * step).min(hi)).collect();
    let last = v[k - 1];
    if include_upper && hi - last > REACH_TOL * step {
        v.push(hi);
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let arm = Chain::new(
            vec![row],
            vec![f64::NEG_INFINITY],
            vec![1.0],
            Convention::Standard,
        )
        .unwrap();
        assert!(Grid::new(&arm, &[0.1], false).is_err());
    }
}
