//! Voxel reachability maps: how many configurations put the tool in each voxel, and
//! optionally the best Yoshikawa manipulability reached there.
//!
//! Manipulability is Yoshikawa's measure of the position Jacobian,
//! `w = sqrt(det(J_v J_vᵀ))` (T. Yoshikawa, "Manipulability of robotic mechanisms",
//! *Int. J. Robotics Research* 4(2), 1985), with `J_v` the 3 × n linear-velocity
//! rows of the geometric Jacobian (Siciliano et al. 2009, eq. 3.30). It is zero for
//! chains with fewer than three joints and at singular configurations.
//!
//! Memory is constant in the number of configurations: every worker thread owns a
//! counter array over the voxel box (`u32`, flushed into a `u64` total before it
//! could overflow), merged at the end. The voxel box must be known before counting:
//! for a grid it comes from [`Grid::bounds_estimate`] (a pass over the outer joints
//! only), for random samples from the conservative bound of [`joint_box_bounds`]
//! or, when its counters do not fit the budget, an exact pass over the same samples
//! ([`sample_map`] decides). The finished map is cropped to the occupied voxels.
//!
//! Random samples are a product design ([`SampleStream`], [`sample_config`]): tails
//! of [`SAMPLE_ARC`] consecutive samples share joints 2 … n and take stratified
//! values of joint 1. Joint 1 moves the rest of the chain rigidly, so a sample's
//! tool point is one of [`SAMPLE_ARC`] tabulated poses applied to its tail's point
//! (computed once per tail by [`Chain::position_batch`]), and its manipulability is
//! its tail's (computed once per tail): a sample costs one rigid transform and a
//! bin. A tail only loses voxels where its points come closer than one voxel, near
//! joint 1's axis (docs/performance.md compares the occupancy with independent
//! uniform samples). Voxel indices and manipulabilities come from lane kernels run at the
//! vector width the CPU offers, bit-equal at every width.

use crate::collide::Checker;
use crate::error::{Error, Result};
use crate::kin::Pose;
use crate::math::{box_union, sub, Bounds, EMPTY_BOX};
use crate::model::Chain;
use crate::workspace::free::{Filter, GridFilter};
use crate::workspace::manipulability::TailManip;
use crate::workspace::sampling::{
    joint_box_bounds, sample_bounds, Keep, TailPoints, SAMPLE_ARC, SAMPLE_BLOCK, SAMPLE_CHUNK,
};
use crate::workspace::voxel::{crop, floor_i64, occupied_range, VoxelBox, VoxelIndex};
use crate::workspace::Grid;
use std::sync::Arc;

/// Voxel counts, `u32` unless more than `u32::MAX` configurations were counted.
#[derive(Debug, Clone, PartialEq)]
pub enum Counts {
    U32(Vec<u32>),
    U64(Vec<u64>),
}

/// A finished reachability map, cropped to its occupied voxels.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachMap {
    /// The voxel box (origin = lower corner of voxel (0, 0, 0)).
    pub frame: VoxelBox,
    /// Configurations per voxel, C order over `frame.dims`.
    pub counts: Counts,
    /// Best manipulability per voxel (NaN where no configuration landed).
    pub best: Option<Vec<f64>>,
    /// Number of configurations counted.
    pub total: u64,
    /// Number of configurations left out because the arm collides there (0
    /// without a collision filter, [`Accumulator::set_filter`]).
    pub removed: u64,
}

/// The counter and best value of one voxel of a map with manipulability, side
/// by side: 16 bytes, so a voxel's pair lies in one cache line and a sample costs
/// one miss where separate count and best arrays cost two (paper arm, 1 mm
/// voxels: 1.1 M voxels a thread, beyond L2).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(16))]
pub(crate) struct Cell {
    /// The largest [`Gram::det`] (the square of the manipulability; 0 where no
    /// point landed, which [`Accumulator::finish`] reports as NaN).
    best: f64,
    count: u32,
}

// SAFETY: `Cell` is plain data (an `f64` and a `u32`, padding bytes never read)
// whose all-zero bytes are the value `{ best: 0.0, count: 0 }`.
unsafe impl crate::alloc::Zeroable for Cell {}

pub(crate) struct Local {
    /// Counts per voxel of a map without manipulability (empty with it).
    counts: Vec<u32>,
    /// Counts and best values per voxel of a map with manipulability (empty
    /// without it).
    cells: Vec<Cell>,
    /// Samples that fell outside the box (clamped into it); see
    /// [`Accumulator::outside`].
    pub(crate) outside: u64,
}

impl Local {
    /// Counts a point in voxel `idx` (`inside`: whether the point lay in the box
    /// before clamping), with squared manipulability `w` when the map keeps the
    /// best ([`Gram::det`]; [`Accumulator::finish`] takes the root).
    #[inline(always)]
    fn add(&mut self, idx: usize, inside: bool, w: Option<f64>) {
        self.outside += u64::from(!inside);
        self.add_inside(idx, w);
    }

    /// [`Local::add`] of a point whose insideness is accounted for elsewhere.
    #[inline(always)]
    pub(crate) fn add_inside(&mut self, idx: usize, w: Option<f64>) {
        match w {
            Some(w) => {
                let c = &mut self.cells[idx];
                c.count += 1;
                // Branch-free (`w` and the best values are never NaN): a branch on
                // the loaded value mispredicts after a cache miss and stalls until
                // the miss resolves.
                c.best = c.best.max(w);
            }
            None => self.counts[idx] += 1,
        }
    }

    /// The count of voxel `i`.
    #[inline(always)]
    fn count(&self, i: usize) -> u32 {
        if self.cells.is_empty() {
            self.counts[i]
        } else {
            self.cells[i].count
        }
    }
}

/// Accumulates voxel counts over ranges of configurations, in constant memory.
pub struct Accumulator {
    frame: VoxelBox,
    manip: bool,
    locals: Vec<Local>,
    totals: Option<Vec<u64>>,
    since_flush: u64,
    total: u64,
    filter: Filter,
}

/// Peak bytes an [`Accumulator`] over `frame` with `threads` workers holds, from
/// [`Accumulator::new`] to the map [`Accumulator::finish`] returns: the larger of
/// the counting phase (one `u32` counter per voxel and thread, or with `manip` a
/// 16-byte [`Cell`] of counter and best value, plus the `u64` totals when more than `u32::MAX`
/// configurations are counted) and the cropping phase (the merged counters of one
/// thread, the totals, and the cropped map, at most the whole box).
pub fn needed_bytes(frame: &VoxelBox, manip: bool, threads: usize, total: u64) -> u64 {
    let len = frame.len() as u64;
    let big = total > u32::MAX as u64;
    let per = if manip {
        std::mem::size_of::<Cell>() as u64
    } else {
        4
    };
    let totals = if big { len * 8 } else { 0 };
    let counting = len * per * threads as u64 + totals;
    let cropped = len * (if big { 8 } else { 4 } + if manip { 8 } else { 0 });
    let cropping = len * per + totals + cropped;
    counting.max(cropping)
}

impl Accumulator {
    /// An empty accumulator over `frame` with one counter array per worker thread
    /// ([`crate::par::threads`]).
    ///
    /// `total` is the number of configurations that will be counted (for the
    /// memory estimate); `memory_limit` is the caller's budget in bytes.
    ///
    /// # Errors
    /// [`Error::MemoryLimit`] when the counters would exceed `memory_limit` (see
    /// [`needed_bytes`]); [`Error::OutOfMemory`] when their allocation fails.
    ///
    /// # Examples
    /// A map of the paper's grid at 10 mm voxels, counted in two chunks.
    /// ```
    /// use arm5dof::workspace::{reach::{Accumulator, Counts}, voxel::VoxelBox, Grid};
    /// let arm = arm5dof::Chain::paper_arm();
    /// let deg = std::f64::consts::PI / 180.0;
    /// let grid = Grid::new(&arm, &[10.0 * deg, 10.0, 10.0 * deg, 10.0 * deg, 10.0 * deg], false).unwrap();
    /// let (lo, hi) = grid.bounds_estimate();
    /// let frame = VoxelBox::covering(lo, hi, 10.0).unwrap();
    /// let mut acc = Accumulator::new(frame, false, grid.count() as u64, u64::MAX).unwrap();
    /// acc.add_grid(&grid, 0, 10_000);
    /// acc.add_grid(&grid, 10_000, grid.count());
    /// let map = acc.finish().unwrap();
    /// let Counts::U32(c) = &map.counts else { unreachable!() };
    /// assert_eq!(c.iter().map(|&x| x as usize).sum::<usize>(), 20_580);
    /// ```
    pub fn new(frame: VoxelBox, manip: bool, total: u64, memory_limit: u64) -> Result<Self> {
        let threads = crate::par::threads().max(1);
        let needed = needed_bytes(&frame, manip, threads, total);
        if needed > memory_limit {
            return Err(Error::MemoryLimit {
                what: format!(
                    "a reachability map of {}x{}x{} voxels with {threads} worker thread(s)",
                    frame.dims[0], frame.dims[1], frame.dims[2]
                ),
                needed,
                limit: memory_limit,
                advice: "use a larger voxel (memory grows with 1/voxel^3), or raise memory_limit",
            });
        }
        let len = frame.len();
        let mut locals = crate::alloc::try_with_capacity(threads, "reachability map counters")?;
        for _ in 0..threads {
            locals.push(Local {
                counts: if manip {
                    Vec::new()
                } else {
                    crate::alloc::try_zeroed_or(len, "reachability map counters")?
                },
                // Zero is below every determinant ([`Gram::det`] is >= 0) and
                // lazily faulted zero pages cost nothing where no point lands.
                cells: if manip {
                    let mut cells = crate::alloc::try_zeroed_or(len, "reachability map counters")?;
                    crate::alloc::advise_huge_pages(&mut cells);
                    cells
                } else {
                    Vec::new()
                },
                outside: 0,
            });
        }
        let totals = if total > u32::MAX as u64 {
            Some(crate::alloc::try_zeroed_or(len, "reachability map totals")?)
        } else {
            None
        };
        Ok(Accumulator {
            frame,
            manip,
            locals,
            totals,
            since_flush: 0,
            total: 0,
            filter: Filter::default(),
        })
    }

    /// Counts from now on only the configurations at which `checker` finds no
    /// contact (`None`: every configuration); the others are counted in
    /// [`ReachMap::removed`].
    pub fn set_filter(&mut self, checker: Option<Arc<Checker>>) {
        self.filter = Filter::new(checker);
    }

    /// Adds the whole `u32` counters into the `u64` totals (allocated by
    /// [`Accumulator::new`] when more than `u32::MAX` configurations are
    /// announced) and zeroes them.
    fn flush(&mut self) {
        let Some(totals) = self.totals.as_mut() else {
            return;
        };
        let locals = &self.locals;
        crate::par::for_each_chunk_mut(totals, 1 << 16, |a, t| {
            for l in locals.iter() {
                for (j, x) in t.iter_mut().enumerate() {
                    *x += l.count(a + j) as u64;
                }
            }
        });
        for l in self.locals.iter_mut() {
            l.counts.iter_mut().for_each(|c| *c = 0);
            l.cells.iter_mut().for_each(|c| c.count = 0);
        }
        self.since_flush = 0;
    }

    /// Accounts for `k` more configurations, flushing the `u32` counters first
    /// if they could overflow.
    ///
    /// # Panics
    /// If more than `u32::MAX` configurations are counted by an accumulator
    /// announced for at most that many (a caller bug: its counters would wrap).
    fn before(&mut self, k: u64) {
        self.total += k;
        assert!(
            self.totals.is_some() || self.total <= u32::MAX as u64,
            "more configurations counted than announced to Accumulator::new"
        );
        if self.since_flush + k > u32::MAX as u64 {
            self.flush();
        }
        self.since_flush += k;
    }

    /// Runs `work(item, local)` for every item on every worker (one of
    /// `locals` each), items taken dynamically from a shared counter.
    fn run<F>(locals: &mut [Local], items: usize, work: F)
    where
        F: Fn(usize, &mut Local) + Sync,
    {
        crate::par::for_each_local(locals, items, |i, local| {
            crate::fault::panic_if_injected("map worker");
            work(i, local)
        });
    }

    /// Counts the grid configurations `start .. end`.
    ///
    /// # Panics
    /// If `end > grid.count()` (a caller bug).
    pub fn add_grid(&mut self, grid: &Grid, start: usize, end: usize) {
        assert!(
            start <= end && end <= grid.count(),
            "grid range out of bounds"
        );
        const SUB: usize = 1 << 31;
        let mut a = start;
        while a < end {
            let b = end.min(a + SUB);
            self.before((b - a) as u64);
            self.add_grid_part(grid, a, b);
            a = b;
        }
    }

    fn add_grid_part(&mut self, grid: &Grid, start: usize, end: usize) {
        let items = grid.items(start, end);
        let frame = self.frame;
        let inv = 1.0 / frame.voxel;
        let manip = self.manip;
        let m = grid.split;
        let t = grid.tail_count;
        let chain = &grid.chain;
        let filter = self
            .filter
            .checker()
            .map(|c| GridFilter::new(grid, Arc::clone(c)));
        let filter = filter.as_ref();
        Self::run(&mut self.locals, items.count(), |it, local| {
            let (a, b) = items.get(it);
            let mut free = filter.map(|f| f.scratch(grid));
            let mut frames = vec![Pose::IDENTITY; m + 1];
            // Prefix joint axes and points on them in frame m (for the Jacobian).
            let mut zp = vec![[0.0; 3]; m];
            let mut op = vec![[0.0; 3]; m];
            let mut w = vec![0.0; if manip { 2 * SAMPLE_CHUNK } else { 0 }];
            let mut i = a;
            while i < b {
                let p = i / t;
                let k0 = i % t;
                let k1 = (b - p * t).min(t);
                grid.prefix_frames(p, &mut frames);
                let f = frames[m];
                if let (Some(gf), Some(s)) = (filter, free.as_mut()) {
                    gf.mask(grid, p, k0..k1, s);
                }
                if let (false, Some(s)) = (manip, free.as_ref()) {
                    for (k, &keep) in (k0..k1).zip(&s.mask) {
                        if keep {
                            // The position and voxel as count_tail's.
                            let idx = frame.index(&f.apply(&grid.tail_pos[k]), inv);
                            local.add_inside(idx, None);
                        }
                    }
                } else if !manip {
                    count_tail(&grid.tail_pos[k0..k1], &f, &frame, inv, &mut local.counts);
                } else if chain.has_coupling() {
                    coupled_manip(grid, p * t, k0..k1, &f, VoxelIndex(&frame, inv), local);
                } else {
                    for j in 0..m {
                        let fj = &frames[chain.jac_frame(j)];
                        zp[j] = f.rotate_inv(&fj.z);
                        op[j] = f.rotate_inv(&sub(&fj.translation, &f.translation));
                    }
                    let mut k = k0;
                    while k < k1 {
                        let e = k1.min(k + SAMPLE_CHUNK);
                        let kernel = TailManip {
                            grid,
                            zp: &zp,
                            op: &op,
                            first: k,
                            f: &f,
                            index: VoxelIndex(&frame, inv),
                        };
                        let out = &mut w[..2 * (e - k)];
                        crate::simd::run(&kernel, &[], out);
                        let (ws, idx) = out.split_at(e - k);
                        for (c, (&wv, &i)) in ws.iter().zip(idx).enumerate() {
                            if free.as_ref().is_some_and(|s| !s.mask[k - k0 + c]) {
                                continue;
                            }
                            local.add(i as usize, true, Some(wv));
                        }
                        k = e;
                    }
                }
                i = p * t + k1;
            }
            if let (Some(gf), Some(s)) = (filter, free.as_mut()) {
                gf.flush(s);
            }
        });
        if let Some(gf) = filter {
            self.filter.add_removed(gf.removed());
        }
    }

    /// Counts the random samples `start .. end` of `chain`'s joint box (stream
    /// `seed`); see [`sample_config`].
    ///
    /// # Panics
    /// If the chain has an infinite limit (checked by [`check_sampling`]).
    pub fn add_samples(&mut self, chain: &Chain, seed: u64, start: usize, end: usize) {
        const SUB: usize = 1 << 31;
        let mut a = start;
        while a < end {
            let b = end.min(a + SUB);
            self.before((b - a) as u64);
            self.add_samples_part(chain, seed, a, b);
            a = b;
        }
    }

    fn add_samples_part(&mut self, chain: &Chain, seed: u64, start: usize, end: usize) {
        let frame = self.frame;
        let inv = 1.0 / frame.voxel;
        let manip = self.manip;
        let points = TailPoints::new(chain, seed);
        let b0 = start / SAMPLE_BLOCK;
        let b1 = end.div_ceil(SAMPLE_BLOCK);
        // Work items of several blocks, so that their buffers are set up rarely.
        const ITEM: usize = 16;
        let filter = &self.filter;
        Self::run(&mut self.locals, (b1 - b0).div_ceil(ITEM), |it, local| {
            let mut s = points.scratch(manip);
            let mut buf = vec![0.0; SAMPLE_ARC + 1];
            let mut free = filter.local();
            let mut q = vec![0.0; chain.dof()];
            for b in b0 + it * ITEM..b1.min(b0 + (it + 1) * ITEM) {
                points.for_block(b, (start, end), &mut s, |ks, v, det, tail| {
                    let index = VoxelIndex(&frame, inv);
                    let w = manip.then_some(det);
                    match free.as_mut() {
                        None => points.count(ks, v, w, index, local, &mut buf),
                        Some(free) => {
                            let keep = Keep {
                                tail,
                                q: &mut q,
                                free,
                            };
                            points.count_free(ks, v, w, index, local, &mut buf, keep);
                        }
                    }
                });
            }
        });
    }

    /// Number of points counted so far that lay outside the box (and were clamped
    /// into its border voxels). Only the sample path counts them; zero whenever
    /// the box came from an exact or a conservative bound.
    pub fn outside(&self) -> u64 {
        self.locals.iter().map(|l| l.outside).sum()
    }

    /// Merges the per-thread counters and crops the map to its occupied voxels.
    ///
    /// The other threads' counters are freed before the cropped map is allocated,
    /// so the peak stays within [`needed_bytes`].
    ///
    /// # Errors
    /// [`Error::OutOfMemory`] when the cropped map cannot be allocated.
    pub fn finish(mut self) -> Result<ReachMap> {
        let first = self.merge_locals()?;
        let totals = self.totals.take();
        let occupied = |i: usize| match &totals {
            Some(t) => t[i] > 0,
            None => first.count(i) > 0,
        };
        let d = self.frame.dims;
        let (lo, hi) = occupied_range(d, &occupied);
        let nd = [hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1];
        // The occupied box, one run of the last axis at a time.
        let rows = || {
            (lo[0]..=hi[0])
                .flat_map(move |i| (lo[1]..=hi[1]).map(move |j| (i * d[1] + j) * d[2]))
                .map(move |a| a + lo[2]..a + hi[2] + 1)
        };
        let crop_len = nd[0] * nd[1] * nd[2];
        let counts = match &totals {
            Some(t) => Counts::U64(crop(rows(), crop_len, |i| t[i])?),
            None if self.manip => Counts::U32(crop(rows(), crop_len, |i| first.cells[i].count)?),
            None => Counts::U32(crop(rows(), crop_len, |i| first.counts[i])?),
        };
        let best = if self.manip {
            let best = |i| {
                if occupied(i) {
                    first.cells[i].best.sqrt()
                } else {
                    f64::NAN
                }
            };
            Some(crop(rows(), crop_len, best)?)
        } else {
            None
        };
        let f = self.frame;
        let base = std::array::from_fn(|c| f.base[c] + lo[c] as i64);
        let removed = self.filter.removed();
        Ok(ReachMap {
            frame: VoxelBox::from_base(base, f.voxel, nd),
            counts,
            best,
            total: self.total - removed,
            removed,
        })
    }

    /// The per-thread counters merged into one (their counts, unless the `u64`
    /// totals hold them, and their best values), the others freed.
    fn merge_locals(&mut self) -> Result<Local> {
        let big = self.totals.is_some();
        if big {
            self.flush();
        }
        let mut locals = std::mem::take(&mut self.locals);
        let Some((first, rest)) = locals.split_first_mut() else {
            return Err(Error::OutOfRange {
                name: "accumulator",
                message: "internal error: no worker counters".into(),
            });
        };
        if self.manip {
            // With the totals the counts are there (and zero here).
            let cells = rest.iter().map(|l| &l.cells[..]);
            merge(&mut first.cells, cells, |x, y| {
                x.count += y.count;
                x.best = x.best.max(y.best);
            });
        } else if !big {
            let counts = rest.iter().map(|l| &l.counts[..]);
            merge(&mut first.counts, counts, |x, y| *x += y);
        }
        locals.truncate(1);
        Ok(locals.swap_remove(0))
    }
}

/// Configurations per chunk of the map drivers ([`grid_map`], [`sample_map`]):
/// about 0.1 s of work, between which the caller's `between` runs.
pub const MAP_CHUNK: usize = 1 << 24;

/// The grid configurations `first + k`, `k` in `ks`, of a chain with coupled
/// (mimic) joints into `local` with their squared manipulability: the Gram
/// determinant of the position rows of [`Chain::jacobian_from_frames`] (a column
/// per independent joint, its joints' columns summed), one configuration at a
/// time; the voxel of the tabulated tool point as the other grid paths find it.
fn coupled_manip(
    grid: &Grid,
    first: usize,
    ks: std::ops::Range<usize>,
    f: &Pose,
    index: VoxelIndex<'_>,
    local: &mut Local,
) {
    let chain = &grid.chain;
    let n = chain.dof();
    let mut q = vec![0.0; n];
    let mut frames = vec![Pose::IDENTITY; chain.joint_count() + 1];
    let mut jac = vec![0.0; 6 * n];
    for k in ks {
        grid.config_into(first + k, &mut q);
        chain.frames_into(&q, &mut frames);
        chain.jacobian_from_frames(&frames, &mut jac);
        let mut gram = crate::workspace::manipulability::Gram::default();
        for i in 0..n {
            gram.add(&[jac[i], jac[n + i], jac[2 * n + i]]);
        }
        let (i, _) = index.one(f.apply(&grid.tail_pos[k]));
        local.add(i as usize, true, Some(gram.det()));
    }
}

/// Checks that `voxel` is a finite number > 0.
///
/// # Errors
/// [`Error::OutOfRange`] naming `voxel`.
pub fn check_voxel(voxel: f64) -> Result<()> {
    if voxel.is_finite() && voxel > 0.0 {
        Ok(())
    } else {
        Err(Error::OutOfRange {
            name: "voxel",
            message: format!("expected a finite number > 0, got {voxel}"),
        })
    }
}

/// Runs `work(a, b)` over `[0, len)` in chunks of `chunk`, calling
/// `between(offset + b, total)` after each; stops at the first error of `between`.
fn by_chunks<E>(
    len: usize,
    chunk: usize,
    (offset, total): (u64, u64),
    mut work: impl FnMut(usize, usize),
    between: &mut impl FnMut(u64, u64) -> std::result::Result<(), E>,
) -> std::result::Result<(), E> {
    let mut a = 0;
    while a < len {
        let b = len.min(a + chunk);
        work(a, b);
        between(offset + b as u64, total)?;
        a = b;
    }
    Ok(())
}

/// The reachability map of every configuration of `grid` at `voxel`, in the box of
/// [`Grid::bounds_estimate`], counted in chunks of [`MAP_CHUNK`]; after each chunk
/// `between(done, total)` runs (progress, interruption: its error stops the work
/// and is returned as the outer error). With `filter`, only the configurations
/// it finds collision-free count ([`Accumulator::set_filter`]).
///
/// # Errors
/// Inner: a bad `voxel`, [`Error::MemoryLimit`] / [`Error::OutOfMemory`] for the
/// counters (see [`Accumulator::new`]).
pub fn grid_map<E>(
    grid: &Grid,
    voxel: f64,
    manip: bool,
    memory_limit: u64,
    filter: Option<Arc<Checker>>,
    mut between: impl FnMut(u64, u64) -> std::result::Result<(), E>,
) -> std::result::Result<Result<ReachMap>, E> {
    let acc = check_voxel(voxel).and_then(|()| {
        let (lo, hi) = grid.bounds_estimate();
        let frame = VoxelBox::covering(lo, hi, voxel)?;
        let mut acc = Accumulator::new(frame, manip, grid.count() as u64, memory_limit)?;
        acc.set_filter(filter);
        Ok(acc)
    });
    let mut acc = match acc {
        Ok(acc) => acc,
        Err(e) => return Ok(Err(e)),
    };
    let total = grid.count() as u64;
    by_chunks(
        grid.count(),
        MAP_CHUNK,
        (0, total),
        |a, b| acc.add_grid(grid, a, b),
        &mut between,
    )?;
    Ok(acc.finish())
}

/// The reachability map of samples `0 .. samples` of stream `seed` ([`sample_config`])
/// at `voxel`, counted in chunks; after each chunk `between(done, total)` runs (as
/// for [`grid_map`]; `total` grows when a second pass turns out to be needed).
///
/// One pass inside the conservative box of [`joint_box_bounds`] (a grid of about
/// `samples` points, at least 2^20 and at most 2^28) when its counters
/// fit `memory_limit`; otherwise (or should a sample fall outside it, which the
/// bound rules out) an exact bound pass over the samples ([`sample_bounds`]) first,
/// then the count. The map is cropped to its occupied voxels either way, so it does
/// not depend on the path. With `filter`, only the samples it finds
/// collision-free count ([`Accumulator::set_filter`]).
///
/// # Errors
/// Inner: `samples < 1`, a bad `voxel`, an infinite limit, [`Error::MemoryLimit`] /
/// [`Error::OutOfMemory`] for the counters.
#[allow(clippy::too_many_arguments)] // the map's inputs, one each (as grid_map's)
pub fn sample_map<E>(
    chain: &Chain,
    samples: usize,
    voxel: f64,
    seed: u64,
    manip: bool,
    memory_limit: u64,
    filter: Option<Arc<Checker>>,
    mut between: impl FnMut(u64, u64) -> std::result::Result<(), E>,
) -> std::result::Result<Result<ReachMap>, E> {
    let (elo, ehi) = match check_sample_map(chain, samples, voxel) {
        Ok(b) => b,
        Err(e) => return Ok(Err(e)),
    };
    let chunk = MAP_CHUNK / 4 / SAMPLE_BLOCK * SAMPLE_BLOCK;
    let n = samples as u64;
    let new = |frame| {
        let mut acc = Accumulator::new(frame, manip, n, memory_limit)?;
        acc.set_filter(filter.clone());
        Ok(acc)
    };
    let quick = VoxelBox::covering(elo, ehi, voxel).and_then(new);
    let mut done = 0;
    if let Ok(mut acc) = quick {
        let count = |a, b| acc.add_samples(chain, seed, a, b);
        by_chunks(samples, chunk, (0, n), count, &mut between)?;
        if acc.outside() == 0 {
            return Ok(acc.finish());
        }
        done = n;
    }
    let (mut lo, mut hi) = EMPTY_BOX;
    let bound = |a, b| (lo, hi) = box_union((lo, hi), sample_bounds(chain, seed, a, b));
    by_chunks(samples, chunk, (done, done + 2 * n), bound, &mut between)?;
    let acc = VoxelBox::covering(lo, hi, voxel).and_then(new);
    let mut acc = match acc {
        Ok(acc) => acc,
        Err(e) => return Ok(Err(e)),
    };
    let count = |a, b| acc.add_samples(chain, seed, a, b);
    by_chunks(
        samples,
        chunk,
        (done + n, done + 2 * n),
        count,
        &mut between,
    )?;
    Ok(acc.finish())
}

/// The checks of [`sample_map`], then the conservative box of its first pass.
fn check_sample_map(chain: &Chain, samples: usize, voxel: f64) -> Result<Bounds> {
    if samples < 1 {
        return Err(Error::OutOfRange {
            name: "samples",
            message: format!("expected an integer >= 1, got {samples}"),
        });
    }
    check_voxel(voxel)?;
    // A finer bounding grid costs a pass over more prefixes only (10 ms at 2^28
    // here) and tightens the counters' box (the paper arm's at 1 mm: 2.5 M voxels
    // at 2^20 grid points, 1.1 M at 2^28), so fewer counters miss the cache.
    joint_box_bounds(chain, samples.clamp(1 << 20, 1 << 28))
}

/// `f(dst[i], src[i])` for every `src` array, in parallel over blocks of `dst`.
pub(crate) fn merge<'a, T: Copy + Send + Sync + 'a>(
    dst: &mut [T],
    srcs: impl Iterator<Item = &'a [T]> + Clone + Send + Sync,
    f: impl Fn(&mut T, T) + Sync + Send,
) {
    crate::par::for_each_chunk_mut(dst, 1 << 16, |a, c| {
        for src in srcs.clone() {
            for (x, &y) in c.iter_mut().zip(&src[a..]) {
                f(x, y);
            }
        }
    });
}

/// Counts the points `R v + t` of one prefix pose `f` over the tail points `tail`.
///
/// On x86-64 with AVX2 the same code is compiled with AVX2 enabled (chosen at run
/// time); there are no fused multiply-adds either way, so both give the same bits.
#[inline]
pub(crate) fn count_tail(
    tail: &[[f64; 3]],
    f: &Pose,
    frame: &VoxelBox,
    inv: f64,
    counts: &mut [u32],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { count_tail_avx2(tail, f, frame, inv, counts) };
            return;
        }
    }
    count_tail_generic(tail, f, frame, inv, counts);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn count_tail_avx2(
    tail: &[[f64; 3]],
    f: &Pose,
    frame: &VoxelBox,
    inv: f64,
    counts: &mut [u32],
) {
    // `f64::floor` is one instruction (vroundsd) here; both floors are exact.
    count_tail_with(tail, f, frame, inv, counts, |x| x.floor() as i64);
}

#[inline(always)]
pub(crate) fn count_tail_generic(
    tail: &[[f64; 3]],
    f: &Pose,
    frame: &VoxelBox,
    inv: f64,
    counts: &mut [u32],
) {
    count_tail_with(tail, f, frame, inv, counts, floor_i64);
}

#[inline(always)]
fn count_tail_with(
    tail: &[[f64; 3]],
    f: &Pose,
    frame: &VoxelBox,
    inv: f64,
    counts: &mut [u32],
    floor: impl Fn(f64) -> i64,
) {
    let d = [
        frame.dims[0] as i64 - 1,
        frame.dims[1] as i64 - 1,
        frame.dims[2] as i64 - 1,
    ];
    let b = frame.base;
    for v in tail {
        let w = f.apply(v);
        // As VoxelBox::index.
        let i = (floor(w[0] * inv) - b[0]).clamp(0, d[0]) as usize;
        let j = (floor(w[1] * inv) - b[1]).clamp(0, d[1]) as usize;
        let k = (floor(w[2] * inv) - b[2]).clamp(0, d[2]) as usize;
        counts[(i * frame.dims[1] + j) * frame.dims[2] + k] += 1;
    }
}

#[cfg(test)]
mod tests;
