//! The IK method of the capability maps, one row of voxels at a time.
//!
//! A row is the line of voxels along z at one `(i, j)` of the box (contiguous in
//! the flat C order). Its voxels are solved in a fixed walk: from the voxel whose
//! centre is nearest the base origin up to the top, then from it down to the
//! bottom; every voxel starts from the solutions of the voxel before it in the
//! walk (one voxel away, the same direction: a few iterations), and inside a
//! voxel every solved direction seeds its unsolved neighbours (flood fill over
//! [`Directions::neighbours`], as Reuleaux's flood fill does over voxels). Only
//! what the flood does not reach gets restarts, and how many depends on whether
//! the pair lies at the boundary of what was reached ([`Fill::budget`]). A final
//! sweep walks back inward, seeding every voxel from the one outside it.
//!
//! Everything depends on the row only (the box, the directions, the options and
//! the seed), so a map does not depend on how its voxels are split into ranges,
//! threads or Dask pieces.

use super::{ApproachAxis, Directions};
use crate::ik::{IkOptions, IkSolver, MaskFrame, Target};
use crate::math::SplitMix64;
use crate::model::{Chain, JointKind};
use crate::workspace::free::{Filter, FreeLocal};
use crate::workspace::voxel::VoxelBox;
use std::f64::consts::PI;

/// Directions whose solutions may seed one unsolved direction of a voxel (the
/// flood tries at most this many neighbours for it).
pub const WARM_STARTS: usize = 3;
/// Trial evaluations of a warm-started attempt (at most `max_iter`): from a
/// neighbour's solution a solve converges in a few, or not at all.
pub const WARM_ITER: usize = 40;
/// Restarts of a pair of a voxel with no neighbour information (see
/// [`Fill::budget`]); the attempt from the voxel's position solution comes first.
pub const INTERIOR_RESTARTS: usize = 1;
/// Restarts of a pair next to reached directions of its voxel but not reached
/// in the previous voxel (see [`Fill::budget`]).
pub const RIM_RESTARTS: usize = 1;

/// What every row of one map shares.
pub(super) struct Fill<'a> {
    chain: &'a Chain,
    frame: VoxelBox,
    dirs: &'a Directions,
    axis: ApproachAxis,
    nbrs: &'a [Vec<u32>],
    order: &'a [usize],
    /// Masked options: `restarts` is the boundary budget.
    opts: IkOptions,
    warm: IkOptions,
    position: IkOptions,
    /// Centres farther than this from the base origin are provably unreachable.
    reach: f64,
    mid: Vec<f64>,
    /// Revolute joints whose limits span at least a turn.
    turns: Vec<bool>,
    /// The closed form answers every pair completely (see [`Fill::closed_row`]):
    /// the options of its solves.
    closed: Option<IkOptions>,
}

/// Per-thread scratch of [`Fill::row`]: the solutions of a whole row.
pub(super) struct Work<'a> {
    solver: IkSolver<'a>,
    q: Vec<f64>,
    qp: Vec<f64>,
    /// A warm start.
    qs: Vec<f64>,
    /// Solutions, `(nz, D, n)`.
    sols: Vec<f64>,
    /// Whether a pair is solved, `(nz, D)`.
    solved: Vec<bool>,
    /// Whether voxel `k` was checked (in reach, and its position solved or seeded).
    known: Vec<bool>,
    tries: Vec<u8>,
    queue: Vec<usize>,
    /// The map's collision filter: a solution counts only when free.
    free: Option<FreeLocal<'a>>,
}

impl<'a> Fill<'a> {
    /// `nbrs`, `order`: [`Directions::neighbours`] and
    /// [`Directions::breadth_first`] of `dirs`; `opts`: the caller's valid
    /// options (the mask and its frame are set here).
    pub(super) fn new(
        chain: &'a Chain,
        frame: VoxelBox,
        dirs: &'a Directions,
        nbrs: &'a [Vec<u32>],
        order: &'a [usize],
        axis: ApproachAxis,
        opts: &IkOptions,
    ) -> Self {
        let mut opts = opts.clone();
        opts.mask = Some(axis.ik_mask());
        opts.mask_frame = MaskFrame::Target;
        let warm = IkOptions {
            restarts: 0,
            max_iter: opts.max_iter.min(WARM_ITER),
            ..opts.clone()
        };
        let position = IkOptions {
            mask: None,
            mask_frame: MaskFrame::Base,
            ..opts.clone()
        };
        let closed = crate::ik::analytic::complete_for_roll(chain, axis.axis, &opts);
        let reach = chain.reach_bound() + opts.tol;
        Fill {
            closed,
            chain,
            frame,
            dirs,
            axis,
            nbrs,
            order,
            opts,
            warm,
            position,
            reach,
            mid: chain.mid(),
            turns: (0..chain.dof())
                .map(|i| {
                    chain.joint_kinds()[i] == JointKind::Revolute
                        && chain.upper()[i] - chain.lower()[i] >= 2.0 * PI
                })
                .collect(),
        }
    }

    /// Fresh scratch for one thread ([`work_bytes`] of it scale with the row),
    /// its solutions checked by `filter`.
    ///
    /// # Errors
    /// [`Error::OutOfMemory`](crate::Error::OutOfMemory) when it cannot be
    /// allocated.
    pub(super) fn work(&self, filter: &'a Filter) -> crate::Result<Work<'a>> {
        let (nz, d, n) = (self.frame.dims[2], self.dirs.len(), self.chain.dof());
        let what = "capability map IK scratch";
        let pairs = nz.saturating_mul(d);
        Ok(Work {
            solver: IkSolver::new(self.chain),
            q: vec![0.0; n],
            qp: vec![0.0; n],
            qs: vec![0.0; n],
            sols: crate::alloc::try_zeroed_or(pairs.saturating_mul(n), what)?,
            solved: crate::alloc::try_filled(pairs, false, what)?,
            known: crate::alloc::try_filled(nz, false, what)?,
            tries: vec![0; d],
            queue: Vec::with_capacity(d),
            free: filter.local(),
        })
    }

    /// Number of voxels per row.
    pub(super) fn row_len(&self) -> usize {
        self.frame.dims[2]
    }

    /// Solves row `row`; afterwards `work.solved(k, j)` says whether voxel `k` of
    /// the row reaches direction `j`, with the configuration `work.solution(k, j)`.
    pub(super) fn row(&self, work: &mut Work<'a>, row: usize) {
        let nz = self.row_len();
        let first = row * nz;
        if let Some(opts) = &self.closed {
            return self.closed_row(work, first, opts);
        }
        let root = (0..nz)
            .min_by(|&a, &b| {
                let base = self.chain.base().translation;
                let dist = |k: usize| {
                    let c = self.frame.center(first + k);
                    (0..3).map(|i| (c[i] - base[i]).powi(2)).sum::<f64>()
                };
                dist(a).total_cmp(&dist(b))
            })
            .unwrap_or(0);
        work.solved.iter_mut().for_each(|s| *s = false);
        work.known.iter_mut().for_each(|s| *s = false);
        self.voxel(work, first, root, None);
        for k in root + 1..nz {
            self.voxel(work, first, k, Some(k - 1));
        }
        for k in (0..root).rev() {
            self.voxel(work, first, k, Some(k + 1));
        }
        // Back inward: every voxel from the one outside it.
        for k in (root..nz.saturating_sub(1)).rev() {
            self.reseed(work, first, k, k + 1);
        }
        for k in 1..=root {
            self.reseed(work, first, k, k - 1);
        }
    }

    /// The row starting at flat index `first` in closed form: every pair of every
    /// voxel in reach solved on its own (the closed form enumerates every branch,
    /// so a pair it does not reach is not reachable and no flood or restart is
    /// needed).
    fn closed_row(&self, w: &mut Work<'a>, first: usize, opts: &IkOptions) {
        w.solved.iter_mut().for_each(|s| *s = false);
        w.known.iter_mut().for_each(|s| *s = false);
        for k in 0..self.row_len() {
            let Some(c) = self.begin(w, first + k) else {
                continue;
            };
            w.known[k] = true;
            for j in 0..self.dirs.len() {
                let target = self.axis.target(c, &self.dirs.as_slice()[j]);
                if w.solver
                    .solve(&target, &self.mid, opts, None, &mut w.q)
                    .success
                {
                    self.set(w, k, j);
                }
            }
            w.queue.clear();
        }
    }

    /// Solves voxel `k` of the row starting at flat index `first`, seeded from
    /// voxel `prev` of the row when given.
    fn voxel(&self, w: &mut Work<'a>, first: usize, k: usize, prev: Option<usize>) {
        let Some(c) = self.begin(w, first + k) else {
            return;
        };
        let d = self.dirs.len();
        let prev = prev.filter(|&p| w.known[p]);
        if let Some(p) = prev {
            for j in 0..d {
                if w.solved[p * d + j] {
                    self.warm_from(w, c, k, j, p * d + j);
                }
            }
        }
        self.flood(w, c, k);
        if !self.position(w, c, k) {
            return;
        }
        w.known[k] = true;
        let like = self.chain.fk_unchecked(&w.qp);
        for oi in 0..d {
            let j = self.order[oi];
            if w.solved[k * d + j] {
                continue;
            }
            let Some(restarts) = self.budget(w, k, j, prev) else {
                continue;
            };
            let opts = IkOptions {
                restarts,
                seed: pair_seed(self.opts.seed, first + k, j),
                ..self.opts.clone()
            };
            let target = self.axis.target_like(c, &self.dirs.as_slice()[j], &like);
            if w.solver
                .solve(&target, &w.qp, &opts, None, &mut w.q)
                .success
            {
                self.set(w, k, j);
                self.flood(w, c, k);
            }
        }
    }

    /// The centre of voxel `voxel` (flat index), `None` beyond the reach bound
    /// (provably unreachable); clears the voxel's flood state.
    fn begin(&self, w: &mut Work<'a>, voxel: usize) -> Option<[f64; 3]> {
        let c = self.frame.center(voxel);
        if norm(&c) > self.reach {
            return None;
        }
        w.tries.iter_mut().for_each(|t| *t = 0);
        w.queue.clear();
        Some(c)
    }

    /// The position solution of voxel `k` into `w.qp`: a solved direction's
    /// configuration, or a position-only solve from mid-range. False when that
    /// solve fails: the voxel is then left empty.
    fn position(&self, w: &mut Work<'a>, c: [f64; 3], k: usize) -> bool {
        let (d, n) = (self.dirs.len(), self.chain.dof());
        if let Some(j) = (0..d).find(|&j| w.solved[k * d + j]) {
            let at = (k * d + j) * n;
            w.qp.copy_from_slice(&w.sols[at..at + n]);
        } else if !w
            .solver
            .solve(
                &Target::Position(c),
                &self.mid,
                &self.position,
                None,
                &mut w.qp,
            )
            .success
        {
            return false;
        }
        self.central(&mut w.qp);
        true
    }

    /// Restarts for the unsolved pair `(k, j)` after the flood, `None` for no
    /// solve; every solve starts at the voxel's position solution:
    /// * the caller's `restarts` when the previous voxel of the walk reached `j`,
    ///   or when there is none and a neighbour direction of `j` is reached here
    ///   (the boundary of what was reached);
    /// * [`INTERIOR_RESTARTS`] when there is no previous voxel, or it reached no
    ///   direction (discovery);
    /// * [`RIM_RESTARTS`] when a neighbour direction of `j` is reached here (the
    ///   rim of the reached directions);
    /// * no solve otherwise: the previous voxel reached directions, but neither
    ///   `j` nor (here) any neighbour of it.
    fn budget(&self, w: &Work<'a>, k: usize, j: usize, prev: Option<usize>) -> Option<usize> {
        let d = self.dirs.len();
        let r = self.opts.restarts;
        let near = self.nbrs[j].iter().any(|&m| w.solved[k * d + m as usize]);
        match prev {
            None if near => Some(r),
            None => Some(r.min(INTERIOR_RESTARTS)),
            Some(p) if w.solved[p * d + j] => Some(r),
            Some(p) if !w.solved[p * d..(p + 1) * d].contains(&true) => {
                Some(r.min(INTERIOR_RESTARTS))
            }
            Some(_) if near => Some(r.min(RIM_RESTARTS)),
            Some(_) => None,
        }
    }

    /// Seeds the unsolved pairs of voxel `k` from the solved ones of voxel `from`.
    fn reseed(&self, w: &mut Work<'a>, first: usize, k: usize, from: usize) {
        let Some(c) = self.begin(w, first + k) else {
            return;
        };
        let d = self.dirs.len();
        for j in 0..d {
            if w.solved[from * d + j] && !w.solved[k * d + j] {
                self.warm_from(w, c, k, j, from * d + j);
            }
        }
        if !w.queue.is_empty() {
            w.known[k] = true;
            self.flood(w, c, k);
        }
    }

    /// One warm attempt of pair `(k, j)` from the solution of pair `seed` (flat
    /// `(voxel, direction)` index); on success the pair is set and queued.
    fn warm_from(&self, w: &mut Work<'a>, c: [f64; 3], k: usize, j: usize, seed: usize) {
        let n = self.chain.dof();
        w.qs.copy_from_slice(&w.sols[seed * n..(seed + 1) * n]);
        self.warm_at(w, c, k, j);
    }

    /// One warm attempt of pair `(k, j)` from `w.qs`.
    fn warm_at(&self, w: &mut Work<'a>, c: [f64; 3], k: usize, j: usize) {
        self.central(&mut w.qs);
        let like = self.chain.fk_unchecked(&w.qs);
        let target = self.axis.target_like(c, &self.dirs.as_slice()[j], &like);
        if w.solver
            .solve(&target, &w.qs, &self.warm, None, &mut w.q)
            .success
        {
            self.set(w, k, j);
        }
    }

    /// Moves every revolute joint whose range spans a turn or more by whole
    /// turns into the turn centred on its mid-range (the same pose): a seed next
    /// to a limit of a ±360° joint would otherwise stall against it.
    fn central(&self, q: &mut [f64]) {
        for (i, x) in q.iter_mut().enumerate() {
            if self.turns[i] {
                let m = self.mid[i];
                *x = m + (*x - m + PI).rem_euclid(2.0 * PI) - PI;
            }
        }
    }

    /// Marks `(k, j)` solved with the configuration in `w.q`, and queues it,
    /// unless the map's filter finds the arm in collision there (the pair then
    /// stays unsolved: the one place a solution is accepted).
    fn set(&self, w: &mut Work<'a>, k: usize, j: usize) {
        if w.free.as_mut().is_some_and(|f| !f.free(&w.q)) {
            return;
        }
        let (d, n) = (self.dirs.len(), self.chain.dof());
        let at = k * d + j;
        w.solved[at] = true;
        w.sols[at * n..(at + 1) * n].copy_from_slice(&w.q);
        w.queue.push(j);
    }

    /// Flood fill inside voxel `k`: every queued direction seeds its unsolved
    /// neighbours (each tried from at most [`WARM_STARTS`] neighbours).
    fn flood(&self, w: &mut Work<'a>, c: [f64; 3], k: usize) {
        let d = self.dirs.len();
        while let Some(j) = w.queue.pop() {
            for &m in &self.nbrs[j] {
                let m = m as usize;
                if w.solved[k * d + m] || w.tries[m] as usize >= WARM_STARTS {
                    continue;
                }
                w.tries[m] += 1;
                self.warm_from(w, c, k, m, k * d + j);
            }
        }
    }
}

impl Work<'_> {
    /// Whether voxel `k` of the last row reaches direction `j` (of `d`).
    pub(super) fn solved(&self, k: usize, j: usize, d: usize) -> bool {
        self.solved[k * d + j]
    }

    /// The configuration of a solved pair `(k, j)` (of `d` directions).
    pub(super) fn solution(&self, k: usize, j: usize, d: usize) -> &[f64] {
        let n = self.q.len();
        let at = k * d + j;
        &self.sols[at * n..(at + 1) * n]
    }
}

fn norm(c: &[f64; 3]) -> f64 {
    (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt()
}

/// The restart seed of pair `(voxel, j)`: restarts of neighbouring pairs draw
/// different configurations, so one unlucky sequence does not repeat across a
/// region.
fn pair_seed(seed: u64, voxel: usize, j: usize) -> u64 {
    let mut r = SplitMix64(seed ^ (voxel as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    r.next_u64() ^ (j as u64).wrapping_mul(0xbf58_476d_1ce4_e5b9)
}

/// Bytes of the row scratch of one IK thread ([`Fill::work`]) for rows of `nz`
/// voxels, `d` directions and `n` joints: a configuration and a flag per pair,
/// a flag per voxel (the output bits of the row come on top: see
/// `CapAccumulator::add_ik_until`).
pub fn work_bytes(nz: usize, d: usize, n: usize) -> u64 {
    let pairs = nz as u64 * d as u64;
    pairs * (8 * n as u64 + 1) + nz as u64
}
