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
//! bin. At equal budgets such maps occupy as many voxels as independent uniform
//! samples do, within 0.5 % (measured on the paper arm at 1 and 5 mm voxels, a
//! Panda-like 7-joint chain and a random 5-joint DH chain, 10^7 and 10^8 samples;
//! a tail only loses where its points come closer than one voxel, near joint 1's
//! axis). Voxel indices and manipulabilities come from lane kernels run at the
//! vector width the CPU offers, bit-equal at every width.

use super::Grid;
use crate::error::{Error, Result};
use crate::kin::{joint_trig, step_any, step_model, Pose, DH_MODIFIED, DH_STANDARD, GENERAL};
use crate::math::{box_include, box_union, sub, Bounds, Lanes, Real, SplitMix64, EMPTY_BOX};
use crate::model::{Chain, JointKind, Model};
use crate::simd::trig::sincos_lanes;
use crate::simd::LaneKernel;

/// Samples per parallel work item of the sample paths. Every sample comes from its
/// index alone ([`sample_config`]), so a map depends on neither this, the chunking
/// nor the thread count.
pub const SAMPLE_BLOCK: usize = 4096;

/// A regular box of voxels on the lattice of multiples of `voxel`: voxel
/// `(i, j, k)` holds the points `p` with `floor(p · (1/voxel)) = base + (i, j, k)`
/// (componentwise), i.e. it spans `origin + [i, i+1)·voxel`, `origin = base·voxel`.
///
/// The lattice index `floor(p · (1/voxel))` does not depend on the box, so a point
/// lands in the same voxel whatever the box and its cropping; Python's
/// `ReachabilityMap.voxel_index` computes the same expression bit for bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VoxelBox {
    pub origin: [f64; 3],
    pub voxel: f64,
    pub dims: [usize; 3],
    /// Lattice index of voxel (0, 0, 0).
    pub base: [i64; 3],
}

/// `floor(x)` for `|x| < 2^62`, without a libm call on baseline x86-64.
#[inline(always)]
fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    t - ((x < t as f64) as i64)
}

impl VoxelBox {
    /// The smallest box of lattice voxels that contains `[lo, hi]`.
    ///
    /// # Errors
    /// `voxel` not a finite number > 0, non-finite bounds, more than 2⁴⁰ voxels.
    ///
    /// # Examples
    /// ```
    /// use arm5dof::workspace::reach::VoxelBox;
    /// let b = VoxelBox::covering([-0.5, 0.0, 1.2], [1.0, 0.1, 1.3], 0.5).unwrap();
    /// assert_eq!(b.origin, [-0.5, 0.0, 1.0]);
    /// assert_eq!(b.dims, [4, 1, 1]);
    /// ```
    pub fn covering(lo: [f64; 3], hi: [f64; 3], voxel: f64) -> Result<VoxelBox> {
        if !(voxel.is_finite() && voxel > 0.0) {
            return Err(Error::OutOfRange {
                name: "voxel",
                message: format!("expected a finite number > 0, got {voxel}"),
            });
        }
        let inv = 1.0 / voxel;
        let mut base = [0i64; 3];
        let mut dims = [0usize; 3];
        let mut total = 1.0f64;
        for c in 0..3 {
            let (a, b) = (lo[c] * inv, hi[c] * inv);
            if !(a.is_finite() && b.is_finite() && a.abs() < 1e15 && b.abs() < 1e15) {
                return Err(Error::OutOfRange {
                    name: "voxel",
                    message: format!(
                        "the workspace box [{lo:?}, {hi:?}] is not finite or spans more than \
                         1e15 voxels of {voxel}"
                    ),
                });
            }
            base[c] = floor_i64(a);
            let d = floor_i64(b) - base[c] + 1;
            total *= d as f64;
            if total > (1u64 << 40) as f64 {
                return Err(Error::OutOfRange {
                    name: "voxel",
                    message: format!(
                        "a voxel of {voxel} over the workspace box [{lo:?}, {hi:?}] needs more \
                         than 2^40 voxels; use a larger voxel"
                    ),
                });
            }
            dims[c] = d as usize;
        }
        Ok(VoxelBox::from_base(base, voxel, dims))
    }

    /// The box of `dims` voxels whose voxel (0, 0, 0) is lattice voxel `base`:
    /// the integers a map carries (from [`VoxelBox::covering`] or a cropped
    /// map's `frame`), taken as they are, without going through coordinates.
    ///
    /// # Errors
    /// `voxel` not a finite number > 0, a dimension of 0, more than 2⁴⁰
    /// voxels, or a lattice index beyond ±10¹⁵ (as [`VoxelBox::covering`]
    /// allows).
    ///
    /// # Examples
    /// ```
    /// use arm5dof::workspace::reach::VoxelBox;
    /// let b = VoxelBox::covering([-1.4, -19.8, -1.0], [20.8, 22.6, 4.2], 0.2).unwrap();
    /// assert_eq!(VoxelBox::from_lattice(b.base, b.dims, 0.2).unwrap(), b);
    /// ```
    pub fn from_lattice(base: [i64; 3], dims: [usize; 3], voxel: f64) -> Result<VoxelBox> {
        check_voxel(voxel)?;
        if dims.contains(&0) {
            return Err(Error::OutOfRange {
                name: "dims",
                message: format!("expected at least one voxel along every axis, got {dims:?}"),
            });
        }
        let total = dims.iter().map(|&d| d as f64).product::<f64>();
        if total > (1u64 << 40) as f64 {
            return Err(Error::OutOfRange {
                name: "dims",
                message: format!("{dims:?} voxels are more than 2^40; use a larger voxel"),
            });
        }
        const MAX_INDEX: i64 = 1_000_000_000_000_000;
        let beyond = (0..3).any(|c| {
            base[c].unsigned_abs() > MAX_INDEX as u64
                || (base[c] + dims[c] as i64).unsigned_abs() > MAX_INDEX as u64
        });
        if beyond {
            return Err(Error::OutOfRange {
                name: "base",
                message: format!(
                    "lattice indices {base:?} + {dims:?} reach beyond 1e15 voxels from the origin"
                ),
            });
        }
        Ok(VoxelBox::from_base(base, voxel, dims))
    }

    pub(crate) fn from_base(base: [i64; 3], voxel: f64, dims: [usize; 3]) -> VoxelBox {
        VoxelBox {
            origin: [
                base[0] as f64 * voxel,
                base[1] as f64 * voxel,
                base[2] as f64 * voxel,
            ],
            voxel,
            dims,
            base,
        }
    }

    /// Centre of the voxel of flat (C order) index `idx`.
    pub fn center(&self, idx: usize) -> [f64; 3] {
        let (d1, d2) = (self.dims[1], self.dims[2]);
        let ijk = [idx / (d1 * d2), (idx / d2) % d1, idx % d2];
        std::array::from_fn(|k| self.origin[k] + (ijk[k] as f64 + 0.5) * self.voxel)
    }

    /// Number of voxels.
    pub fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Whether the box has no voxel (never, for a box from [`VoxelBox::covering`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Flat (C order) index of the voxel containing `p` (`inv = 1 / voxel`),
    /// clamped into the box (points are inside it up to rounding).
    #[inline(always)]
    pub(crate) fn index(&self, p: &[f64; 3], inv: f64) -> usize {
        self.index_checked(p, inv).0
    }

    /// [`VoxelBox::index`] and whether `p` lies in the box (unclamped).
    #[inline(always)]
    fn index_checked(&self, p: &[f64; 3], inv: f64) -> (usize, bool) {
        let mut ijk = [0usize; 3];
        let mut inside = true;
        for c in 0..3 {
            let i = floor_i64(p[c] * inv) - self.base[c];
            let top = self.dims[c] as i64 - 1;
            inside &= 0 <= i && i <= top;
            ijk[c] = i.clamp(0, top) as usize;
        }
        (
            (ijk[0] * self.dims[1] + ijk[1]) * self.dims[2] + ijk[2],
            inside,
        )
    }
}

/// [`VoxelBox::index_checked`] of points, `L` at a time in `f64` arithmetic (exact:
/// the floors are integers below 2^53 and so is every index of a box of at most
/// 2^40 voxels): input rows `(x, y, z)`, output rows `(index, inside)` with
/// `inside` 1.0 or 0.0.
struct VoxelIndex<'a>(&'a VoxelBox, f64);

impl VoxelIndex<'_> {
    /// Voxel index and insideness of point `p` as two `f64`.
    #[inline(always)]
    fn one(&self, p: [f64; 3]) -> (f64, f64) {
        let mut o = [0.0; 2];
        self.lanes::<1>(&p, &mut o);
        (o[0], o[1])
    }

    /// Points `pos` (`L` rows of 3) into `out` (`L` rows of 2).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn lanes<const L: usize>(&self, pos: &[f64], out: &mut [f64]) {
        let (pos, out) = (&pos[..3 * L], &mut out[..2 * L]);
        let mut p = [[0.0; L]; 3];
        for l in 0..L {
            for c in 0..3 {
                p[c][l] = pos[3 * l + c];
            }
        }
        let (idx, inside) = self.soa(&p);
        for l in 0..L {
            out[2 * l] = idx[l];
            out[2 * l + 1] = inside[l];
        }
    }

    /// Points `p` (one array per coordinate) to their indices and insideness.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn soa<const L: usize>(&self, p: &[[f64; L]; 3]) -> ([f64; L], [f64; L]) {
        let (b, inv) = (self.0, self.1);
        // Index loops, no closures or iterator adapters: see `trig::sincos_lanes`.
        let mut inside = [1.0; L];
        let mut ijk = [[0.0; L]; 3];
        for c in 0..3 {
            let (base, top) = (b.base[c] as f64, (b.dims[c] - 1) as f64);
            for l in 0..L {
                let i = (p[c][l] * inv).floor() - base;
                // Selects, not `max`/`min` with their NaN rule (`i` is finite):
                // one instruction each.
                let lo = if i < 0.0 { 0.0 } else { i };
                let cl = if lo > top { top } else { lo };
                inside[l] = if cl == i { inside[l] } else { 0.0 };
                ijk[c][l] = cl;
            }
        }
        let (d1, d2) = (b.dims[1] as f64, b.dims[2] as f64);
        let mut idx = [0.0; L];
        for l in 0..L {
            idx[l] = (ijk[0][l] * d1 + ijk[1][l]) * d2 + ijk[2][l];
        }
        (idx, inside)
    }
}

impl LaneKernel for VoxelIndex<'_> {
    #[inline(always)]
    fn run<const L: usize>(&self, pos: &[f64], out: &mut [f64]) {
        let rows = (pos.len() / 3).min(out.len() / 2);
        let full = rows / L * L;
        let mut r = 0;
        while r < full {
            self.lanes::<L>(&pos[3 * r..], &mut out[2 * r..]);
            r += L;
        }
        while r < rows {
            self.lanes::<1>(&pos[3 * r..], &mut out[2 * r..]);
            r += 1;
        }
    }
}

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
}

/// The counter and best value of one voxel of a map with manipulability, side
/// by side: 16 bytes, so a voxel's pair lies in one cache line and a sample costs
/// one miss where separate count and best arrays cost two (paper arm, 1 mm
/// voxels: 1.1 M voxels a thread, beyond L2).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(16))]
struct Cell {
    /// The largest [`Gram::det`] (the square of the manipulability; 0 where no
    /// point landed, which [`Accumulator::finish`] reports as NaN).
    best: f64,
    count: u32,
}

// SAFETY: `Cell` is plain data (an `f64` and a `u32`, padding bytes never read)
// whose all-zero bytes are the value `{ best: 0.0, count: 0 }`.
unsafe impl crate::alloc::Zeroable for Cell {}

struct Local {
    /// Counts per voxel of a map without manipulability (empty with it).
    counts: Vec<u32>,
    /// Counts and best values per voxel of a map with manipulability (empty
    /// without it).
    cells: Vec<Cell>,
    /// Samples that fell outside the box (clamped into it); see
    /// [`Accumulator::outside`].
    outside: u64,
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
    fn add_inside(&mut self, idx: usize, w: Option<f64>) {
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
    /// use arm5dof::workspace::{reach::{Accumulator, Counts, VoxelBox}, Grid};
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
        })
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

    /// Runs `work(item, local)` for every item on every worker, items taken
    /// dynamically from a shared counter.
    fn run<F>(&mut self, items: usize, work: F)
    where
        F: Fn(usize, &mut Local) + Sync,
    {
        crate::par::for_each_local(&mut self.locals, items, work);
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
        self.run(items.count(), |it, local| {
            let (a, b) = items.get(it);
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
                if !manip {
                    count_tail(&grid.tail_pos[k0..k1], &f, &frame, inv, &mut local.counts);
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
                        for (&wv, &i) in ws.iter().zip(idx) {
                            local.add(i as usize, true, Some(wv));
                        }
                        k = e;
                    }
                }
                i = p * t + k1;
            }
        });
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
        self.run((b1 - b0).div_ceil(ITEM), |it, local| {
            let mut s = points.scratch(manip);
            let mut buf = vec![0.0; SAMPLE_ARC + 1];
            for b in b0 + it * ITEM..b1.min(b0 + (it + 1) * ITEM) {
                points.for_block(b, (start, end), &mut s, |ks, v, det| {
                    let index = VoxelIndex(&frame, inv);
                    points.count(ks, v, manip.then_some(det), index, local, &mut buf);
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
        Ok(ReachMap {
            frame: VoxelBox::from_base(base, f.voxel, nd),
            counts,
            best,
            total: self.total,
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

/// `at(i)` for the indices `i` in the ranges `rows` (`len` in all).
fn crop<T>(
    rows: impl Iterator<Item = std::ops::Range<usize>>,
    len: usize,
    at: impl Fn(usize) -> T,
) -> Result<Vec<T>> {
    let mut v = crate::alloc::try_with_capacity(len, "reachability map")?;
    rows.for_each(|r| v.extend(r.map(&at)));
    Ok(v)
}

/// The range `(lo, hi)` (inclusive) of the voxels of a box of `d` voxels for which
/// `occupied(flat index)` holds, along each axis; `([0; 3], [0; 3])` when none is.
pub(crate) fn occupied_range(
    d: [usize; 3],
    occupied: &(impl Fn(usize) -> bool + Sync),
) -> ([usize; 3], [usize; 3]) {
    let (lo, hi) = crate::par::reduce(
        d[0],
        || (),
        |_, i| {
            let mut lo = [usize::MAX; 3];
            let mut hi = [0usize; 3];
            for j in 0..d[1] {
                for k in 0..d[2] {
                    if occupied((i * d[1] + j) * d[2] + k) {
                        for (c, v) in [i, j, k].into_iter().enumerate() {
                            lo[c] = lo[c].min(v);
                            hi[c] = hi[c].max(v);
                        }
                    }
                }
            }
            (lo, hi)
        },
        || ([usize::MAX; 3], [0; 3]),
        |(a, b), (c, e)| {
            (
                std::array::from_fn(|k| a[k].min(c[k])),
                std::array::from_fn(|k| b[k].max(e[k])),
            )
        },
    );
    if lo[0] == usize::MAX {
        ([0; 3], [0; 3])
    } else {
        (lo, hi)
    }
}

/// Configurations per chunk of the map drivers ([`grid_map`], [`sample_map`]):
/// about 0.1 s of work, between which the caller's `between` runs.
pub const MAP_CHUNK: usize = 1 << 24;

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
/// and is returned as the outer error).
///
/// # Errors
/// Inner: a bad `voxel`, [`Error::MemoryLimit`] / [`Error::OutOfMemory`] for the
/// counters (see [`Accumulator::new`]).
pub fn grid_map<E>(
    grid: &Grid,
    voxel: f64,
    manip: bool,
    memory_limit: u64,
    mut between: impl FnMut(u64, u64) -> std::result::Result<(), E>,
) -> std::result::Result<Result<ReachMap>, E> {
    let acc = check_voxel(voxel).and_then(|()| {
        let (lo, hi) = grid.bounds_estimate();
        let frame = VoxelBox::covering(lo, hi, voxel)?;
        Accumulator::new(frame, manip, grid.count() as u64, memory_limit)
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
/// not depend on the path.
///
/// # Errors
/// Inner: `samples < 1`, a bad `voxel`, an infinite limit, [`Error::MemoryLimit`] /
/// [`Error::OutOfMemory`] for the counters.
pub fn sample_map<E>(
    chain: &Chain,
    samples: usize,
    voxel: f64,
    seed: u64,
    manip: bool,
    memory_limit: u64,
    mut between: impl FnMut(u64, u64) -> std::result::Result<(), E>,
) -> std::result::Result<Result<ReachMap>, E> {
    let (elo, ehi) = match check_sample_map(chain, samples, voxel) {
        Ok(b) => b,
        Err(e) => return Ok(Err(e)),
    };
    let chunk = MAP_CHUNK / 4 / SAMPLE_BLOCK * SAMPLE_BLOCK;
    let n = samples as u64;
    let quick = VoxelBox::covering(elo, ehi, voxel)
        .and_then(|frame| Accumulator::new(frame, manip, n, memory_limit));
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
    let acc = VoxelBox::covering(lo, hi, voxel)
        .and_then(|frame| Accumulator::new(frame, manip, n, memory_limit));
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
fn merge<'a, T: Copy + Send + Sync + 'a>(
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
fn count_tail(tail: &[[f64; 3]], f: &Pose, frame: &VoxelBox, inv: f64, counts: &mut [u32]) {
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
fn count_tail_generic(tail: &[[f64; 3]], f: &Pose, frame: &VoxelBox, inv: f64, counts: &mut [u32]) {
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

/// Lower triangle of `J_v J_vᵀ`, accumulated one column at a time; on [`Lanes`],
/// `L` configurations at once with the scalar operations in every lane.
#[derive(Default, Clone, Copy)]
pub(crate) struct Gram<R = f64> {
    pub(crate) g: [R; 6],
}

impl<R: Real> Gram<R> {
    /// The zero matrix.
    #[inline(always)]
    fn zero() -> Self {
        Gram {
            g: [R::splat(0.0); 6],
        }
    }

    #[inline(always)]
    pub(crate) fn add(&mut self, c: &[R; 3]) {
        let g = &mut self.g;
        g[0] = g[0] + c[0] * c[0];
        g[1] = g[1] + c[0] * c[1];
        g[2] = g[2] + c[0] * c[2];
        g[3] = g[3] + c[1] * c[1];
        g[4] = g[4] + c[1] * c[2];
        g[5] = g[5] + c[2] * c[2];
    }

    /// The determinant, as rounded (negative at singularities).
    #[inline(always)]
    fn raw_det(&self) -> R {
        let [a, b, c, d, e, f] = self.g;
        a * (d * f - e * e) - b * (b * f - e * c) + c * (b * e - d * c)
    }
}

impl Gram {
    /// `det`, with a negative determinant (rounding at singularities) as 0: the
    /// square of [`Gram::yoshikawa`]. Maps keep the largest per voxel and take the
    /// root at the end (the root is monotonic and correctly rounded, so the result
    /// is the same, without a root per configuration).
    #[inline(always)]
    fn det(&self) -> f64 {
        self.raw_det().max(0.0)
    }

    /// `sqrt(det)`, with a negative determinant (rounding at singularities) as 0.
    #[inline(always)]
    fn yoshikawa(&self) -> f64 {
        self.det().sqrt()
    }
}

impl<const L: usize> Gram<Lanes<L>> {
    /// [`Gram::det`] of every lane into `out` (its first `L` values at most).
    #[inline(always)]
    fn det_into(&self, out: &mut [f64]) {
        let d = self.raw_det().0;
        // index loop: see `trig::sincos_lanes`
        for l in 0..L.min(out.len()) {
            out[l] = d[l].max(0.0);
        }
    }
}

/// The linear part of [`crate::math::axis_column`] on any [`Real`]: `z × (p − o)` for a
/// revolute joint, `z` for a prismatic one (the same operations per lane).
#[inline(always)]
fn linear_column<R: Real>(kind: JointKind, z: &[R; 3], o: &[R; 3], p: &[R; 3]) -> [R; 3] {
    match kind {
        JointKind::Revolute => {
            let d = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
            [
                z[1] * d[2] - z[2] * d[1],
                z[2] * d[0] - z[0] * d[2],
                z[0] * d[1] - z[1] * d[0],
            ]
        }
        JointKind::Prismatic => *z,
    }
}

/// Squared manipulability ([`Gram::det`]) and voxel of the grid's tail points
/// `first ..` of one prefix
/// pose `f`: the tabulated Gram matrix of the tail joints' columns plus the
/// prefix joints' columns (axes `zp` through the points `op`), all in frame `m`
/// (the Gram determinant does not depend on the frame). Output: the `K` values
/// of `w`, then the `K` voxel indices.
struct TailManip<'a> {
    grid: &'a Grid,
    zp: &'a [[f64; 3]],
    op: &'a [[f64; 3]],
    first: usize,
    f: &'a Pose,
    index: VoxelIndex<'a>,
}

impl TailManip<'_> {
    /// Tail points `k .. k + L` into `w` and `idx` (`L` each).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn lanes<const L: usize>(&self, k: usize, w: &mut [f64], idx: &mut [f64]) {
        let g = self.grid;
        let kinds = g.chain.joint_kinds();
        // Index loops, no closures: see `trig::sincos_lanes`.
        let mut v = [Lanes([0.0; L]); 3];
        for c in 0..3 {
            v[c] = Lanes(lanes_at(&g.tail_xyz[c], k));
        }
        let mut gram = Gram::<Lanes<L>>::zero();
        for e in 0..6 {
            gram.g[e] = Lanes(lanes_at(&g.tail_gram[e], k));
        }
        for j in 0..self.zp.len() {
            let (z, o) = (splat3(&self.zp[j]), splat3(&self.op[j]));
            gram.add(&linear_column(kinds[j], &z, &o, &v));
        }
        gram.det_into(w);
        let p = self.f.splat::<Lanes<L>>().apply(&v);
        for l in 0..L {
            idx[l] = self.index.one([p[0].0[l], p[1].0[l], p[2].0[l]]).0;
        }
    }
}

/// `xs[k .. k + L]` as an array.
#[inline(always)]
fn lanes_at<const L: usize>(xs: &[f64], k: usize) -> [f64; L] {
    let mut r = [0.0; L];
    r.copy_from_slice(&xs[k..k + L]);
    r
}

/// `v` in every lane.
#[inline(always)]
fn splat3<const L: usize>(v: &[f64; 3]) -> [Lanes<L>; 3] {
    [Lanes::splat(v[0]), Lanes::splat(v[1]), Lanes::splat(v[2])]
}

impl LaneKernel for TailManip<'_> {
    #[inline(always)]
    fn run<const L: usize>(&self, _: &[f64], out: &mut [f64]) {
        let len = out.len() / 2;
        let (w, idx) = out.split_at_mut(len);
        let full = len / L * L;
        for c in (0..full).step_by(L) {
            self.lanes::<L>(self.first + c, &mut w[c..c + L], &mut idx[c..c + L]);
        }
        for c in full..len {
            self.lanes::<1>(self.first + c, &mut w[c..=c], &mut idx[c..=c]);
        }
    }
}

/// The squared manipulability ([`Gram::det`]) of rows `q` (row-major, `n` each)
/// whose tool positions are `pos` into `w`, through `rows` (scratch of at least `(n + 3)` per row).
fn manipulability_rows(chain: &Chain, q: &[f64], pos: &[f64], rows: &mut [f64], w: &mut [f64]) {
    let n = chain.dof();
    let rows = &mut rows[..w.len() * (n + 3)];
    for ((r, q), p) in rows
        .chunks_exact_mut(n + 3)
        .zip(q.chunks_exact(n))
        .zip(pos.chunks_exact(3))
    {
        r[..n].copy_from_slice(q);
        r[n..].copy_from_slice(p);
    }
    crate::simd::run(&ManipRows(chain), rows, w);
}

/// The squared Yoshikawa manipulability ([`Gram::det`]) of rows `(q, p)` (`n + 3`
/// values: a configuration and its tool position) into one value per row: the evaluation frames of the chain
/// one joint at a time, each joint's column `axis × (p − point)` (or the axis)
/// added to the Gram matrix as soon as its frame is known, `L` rows at a time as
/// whole-lane arithmetic on [`Pose<Lanes<L>>`] (the scalar operations in every lane).
struct ManipRows<'a>(&'a Chain);

impl ManipRows<'_> {
    /// `(sin θ, cos θ, d)` of joint `i` in every lane, from `L` rows of `w` values.
    #[inline(always)]
    fn trig<const L: usize>(
        &self,
        i: usize,
        rows: &[f64],
        w: usize,
    ) -> (Lanes<L>, Lanes<L>, Lanes<L>) {
        let j = &self.0.consts[i];
        // Index loops, no closures: see `trig::sincos_lanes`.
        let mut v = [0.0; L];
        for l in 0..L {
            v[l] = rows[l * w + i];
        }
        match j.kind {
            JointKind::Revolute => {
                let (s, c) = sincos_lanes(&(Lanes::splat(j.theta) + Lanes(v)).0);
                (Lanes(s), Lanes(c), Lanes::splat(j.d))
            }
            JointKind::Prismatic => (
                Lanes::splat(j.st),
                Lanes::splat(j.ct),
                Lanes::splat(j.d) + Lanes(v),
            ),
        }
    }

    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn lanes<const L: usize, const M: u8>(&self, rows: &[f64], out: &mut [f64]) {
        let chain = self.0;
        let n = chain.dof();
        let w = n + 3;
        let kinds = chain.joint_kinds();
        let mut p = [Lanes([0.0; L]); 3];
        for l in 0..L {
            for k in 0..3 {
                p[k].0[l] = rows[l * w + n + k];
            }
        }
        let mut f: Pose<Lanes<L>> = chain.base().splat();
        let mut gram = Gram::<Lanes<L>>::zero();
        let standard = M == DH_STANDARD;
        for i in 0..n {
            if standard {
                gram.add(&linear_column(kinds[i], &f.z, &f.translation, &p));
            }
            f = step_any::<M, Lanes<L>>(&f, &chain.consts[i], self.trig(i, rows, w));
            if !standard {
                gram.add(&linear_column(kinds[i], &f.z, &f.translation, &p));
            }
        }
        gram.det_into(out);
    }

    #[inline(always)]
    fn groups<const L: usize, const M: u8>(&self, rows: &[f64], out: &mut [f64]) {
        let w = self.0.dof() + 3;
        let full = out.len() / L * L;
        let (head, rest) = out.split_at_mut(full);
        for (r, o) in rows.chunks_exact(L * w).zip(head.chunks_exact_mut(L)) {
            self.lanes::<L, M>(r, o);
        }
        for (r, o) in rows[full * w..]
            .chunks_exact(w)
            .zip(rest.chunks_exact_mut(1))
        {
            self.lanes::<1, M>(r, o);
        }
    }
}

impl LaneKernel for ManipRows<'_> {
    #[inline(always)]
    fn run<const L: usize>(&self, rows: &[f64], out: &mut [f64]) {
        match self.0.model {
            Model::DhStandard => self.groups::<L, DH_STANDARD>(rows, out),
            Model::DhModified => self.groups::<L, DH_MODIFIED>(rows, out),
            Model::General => self.groups::<L, GENERAL>(rows, out),
        }
    }
}

/// Yoshikawa manipulability `sqrt(det(J_v J_vᵀ))` of the position Jacobian, from
/// the frames of one configuration (see [`Chain::frames_into`]).
///
/// # Examples
/// ```
/// use arm5dof::{workspace::reach::manipulability_from_frames, Chain, Pose};
/// let arm = Chain::paper_arm();
/// let mut frames = vec![Pose::IDENTITY; 6];
/// arm.frames_into(&[0.3, 50.0, 0.4, 0.2, 0.1], &mut frames);
/// assert!(manipulability_from_frames(&arm, &frames) > 0.0);
/// ```
pub fn manipulability_from_frames(chain: &Chain, frames: &[Pose]) -> f64 {
    let p = frames[chain.dof()].translation;
    let mut g = Gram::default();
    for i in 0..chain.dof() {
        g.add(&chain.jacobian_column(i, frames, &p).0);
    }
    g.yoshikawa()
}

/// Checks that every joint of `chain` has a finite range to sample
/// ([`Chain::joint_range`]: revolute joints with an infinite limit take one turn).
///
/// # Errors
/// The first prismatic joint with an infinite limit.
pub fn check_sampling(chain: &Chain) -> Result<()> {
    for (i, (lo, hi)) in chain.lower().iter().zip(chain.upper()).enumerate() {
        if chain.joint_range(i).is_none() {
            return Err(Error::OutOfRange {
                name: "arm",
                message: format!(
                    "joint {i} is prismatic with limits [{lo}, {hi}]; sampling the joint box \
                     needs finite limits"
                ),
            });
        }
    }
    Ok(())
}

/// The ranges of [`Chain::joint_range`] as `(lower, upper)` vectors; every joint
/// must have one ([`check_sampling`]).
fn sample_ranges(chain: &Chain) -> (Vec<f64>, Vec<f64>) {
    (0..chain.dof())
        .map(|i| chain.joint_range(i).unwrap_or((f64::NAN, f64::NAN)))
        .unzip()
}

/// SplitMix64's increment (Steele, Lea & Flood 2014; [`SplitMix64`]).
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;
/// The bits of 1.0: `from_bits(ONE_BITS | m) - 1` is `m · 2^-52` for 52-bit `m`.
const ONE_BITS: u64 = 0x3FF0_0000_0000_0000;
/// Rows generated and evaluated together: buffers of a few KiB, in L1 cache.
pub(crate) const SAMPLE_CHUNK: usize = 256;
// The buffers are evaluated by `Chain::position_batch` on the calling thread.
const _: () = assert!(SAMPLE_CHUNK < crate::par::MIN_PARALLEL_ROWS);

/// Samples per tail ([`SampleStream`]) when joint 1 has a range to spread them
/// over: a power of two that divides [`SAMPLE_BLOCK`].
pub const SAMPLE_ARC: usize = 32;
const _: () = assert!(SAMPLE_ARC.is_power_of_two() && SAMPLE_BLOCK.is_multiple_of(SAMPLE_ARC));

/// The random joint-box samples of a seed ([`sample_config`]): a product of
/// stratified values of joint 1 and independent draws of the other joints.
///
/// The samples come in *tails* of `P` consecutive indices ([`SampleStream::arc`]:
/// [`SAMPLE_ARC`], or 1 when joint 1's range is a single value): sample `i` is
/// value `k = i mod P` of joint 1 in tail `t = ⌊i / P⌋`. Tail `t` draws `n` values
/// `u_0 … u_{n−1}`, each uniform in `[0, 1)` (52 random bits) from draw `t·n + j` of
/// one SplitMix64 sequence (the mix of the state `key + (t·n + j + 1)·γ`, `key` the
/// first output of SplitMix64 seeded with `seed`). Joint `j ≥ 2` (1-based) of every
/// sample of the tail is `lo_j + (hi_j − lo_j)·u_{j−1}` (at most `hi_j`); joint 1 of
/// sample `k` is `lo_1 + (k + u_0)·h` (at most `hi_1`) with `h = (hi_1 − lo_1) / P`:
/// one uniform value in each of `P` equal strata of its range, in increasing order,
/// jittered by the same `u_0` (different in every tail). Every sample is thus
/// uniform over the joint box, any `P` aligned consecutive samples share joints
/// `2 … n`, and their joint-1 values are stratified.
///
/// Why: joint 1 moves the rest of the chain rigidly, so the tool point of the
/// whole tail, expressed after joint 1, is computed once and the `P` samples cost
/// one rigid transform each ([`TailPoints`]); the position Jacobian only rotates
/// with joint 1, so the manipulability too is computed once per tail. Every sample
/// comes from its index alone, so any range of samples is generated directly, in
/// parallel, and vectorised (the draws are a counter hashed; no state runs from one
/// tail to the next).
pub(crate) struct SampleStream {
    key: u64,
    n: usize,
    arc: usize,
    /// Joint 1's lower and upper value and stratum width `h`.
    lo1: f64,
    hi1: f64,
    h1: f64,
    /// Per tail row `(u_0, q_2 … q_n)`: `lo`, `hi − lo` and `hi` of every value
    /// (`0, 1, 1` for `u_0`), repeated for [`SAMPLE_CHUNK`] rows.
    lo: Vec<f64>,
    span: Vec<f64>,
    hi: Vec<f64>,
}

impl SampleStream {
    /// The stream of `seed` over the joint box of `chain`; every joint must have a
    /// finite range ([`check_sampling`]).
    pub(crate) fn new(chain: &Chain, seed: u64) -> SampleStream {
        Self::with_arc(chain, seed, SAMPLE_ARC)
    }

    /// [`SampleStream::new`] with `arc` samples per tail (a power of two dividing
    /// [`SAMPLE_BLOCK`]) when joint 1 has a range; `arc = 1` is independent
    /// uniform samples.
    fn with_arc(chain: &Chain, seed: u64, arc: usize) -> SampleStream {
        let (mut lo, mut hi) = sample_ranges(chain);
        let n = chain.dof();
        let (lo1, hi1) = (lo[0], hi[0]);
        let arc = if hi1 > lo1 { arc } else { 1 };
        (lo[0], hi[0]) = (0.0, 1.0);
        let rep =
            |v: &[f64]| -> Vec<f64> { v.iter().copied().cycle().take(SAMPLE_CHUNK * n).collect() };
        let span: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| b - a).collect();
        SampleStream {
            key: SplitMix64(seed).next_u64(),
            n,
            arc,
            lo1,
            hi1,
            h1: (hi1 - lo1) / arc as f64,
            lo: rep(&lo),
            span: rep(&span),
            hi: rep(&hi),
        }
    }

    /// Tail rows `(u_0, q_2 … q_n)` of tails `first .. first + out.len() / n`.
    fn fill_tails(&self, first: usize, out: &mut [f64]) {
        let n = self.n;
        for (c, rows) in out.chunks_mut(SAMPLE_CHUNK * n).enumerate() {
            let first = first.wrapping_add(c * SAMPLE_CHUNK);
            crate::simd::run(&FillDraws(self, first), &[], rows);
        }
    }

    /// Joint 1 of sample `k` of a tail with jitter `u`: `lo_1 + (k + u)·h`, at
    /// most `hi_1`.
    #[inline(always)]
    fn q1(&self, k: usize, u: f64) -> f64 {
        let v = self.lo1 + (k as f64 + u) * self.h1;
        if v > self.hi1 {
            self.hi1
        } else {
            v
        }
    }

    /// Samples `first .. first + out.len() / n` into `out`, row-major.
    pub(crate) fn fill(&self, first: usize, out: &mut [f64]) {
        let (n, p) = (self.n, self.arc);
        let rows = out.len() / n;
        if rows == 0 {
            return;
        }
        let t0 = first / p;
        let tails = (first + rows - 1) / p + 1 - t0;
        let mut tail = vec![0.0; tails.min(SAMPLE_CHUNK) * n];
        for (r, q) in out.chunks_exact_mut(n).enumerate() {
            let (t, k) = ((first + r) / p, (first + r) % p);
            let c = (t - t0) % SAMPLE_CHUNK;
            if r == 0 || (k == 0 && c == 0) {
                let m = (t0 + tails - t).min(SAMPLE_CHUNK);
                self.fill_tails(t, &mut tail[..m * n]);
            }
            let row = &tail[c * n..(c + 1) * n];
            q.copy_from_slice(row);
            q[0] = self.q1(k, row[0]);
        }
    }
}

/// [`SampleStream::fill_tails`] of at most [`SAMPLE_CHUNK`] rows from tail `.1` on:
/// one flat loop over the draws, vectorised at the width [`crate::simd::run`] picks.
struct FillDraws<'a>(&'a SampleStream, usize);

impl LaneKernel for FillDraws<'_> {
    #[inline(always)]
    fn run<const L: usize>(&self, _: &[f64], out: &mut [f64]) {
        let s = self.0;
        let k0 = (self.1 as u64).wrapping_mul(s.n as u64);
        let mut g = SplitMix64(s.key.wrapping_add(k0.wrapping_mul(GAMMA)));
        // Index loop over equal-length slices, no iterator adapters: see
        // `trig::sincos_lanes`.
        let len = out.len().min(s.lo.len());
        let (out, lo, span, hi) = (&mut out[..len], &s.lo[..len], &s.span[..len], &s.hi[..len]);
        for k in 0..len {
            let u = f64::from_bits(ONE_BITS | (g.next_u64() >> 12)) - 1.0;
            let v = lo[k] + span[k] * u;
            // `min` without its NaN rule (`v` is finite): one instruction.
            out[k] = if v > hi[k] { hi[k] } else { v };
        }
    }
}

/// The tool points of the samples of a [`SampleStream`] as `M_k · v_t`: a table of
/// the `P` poses `M_k` (the base and joint 1 at `lo_1 + k·h`, before joint 1's
/// constant part that follows its motion) and, per tail, the point `v_t` (joint 1's
/// motion by `u_0·h`, its constant part and joints `2 … n`), computed by `tail`, the
/// chain with the base and the part of joint 1 before its motion removed, at
/// `(u_0·h, q_2 … q_n)`.
///
/// Joint `i`'s motion (about or along z of its evaluation basis: `Rz(θ+q)` or
/// `Tz(d+q)`) composes, `Rz(θ+a+b) = Rz(θ+a)·Rz(b)` and `Tz(d+a+b) = Tz(d+a)·Tz(b)`,
/// and commutes with `Rz(θ)`/`Tz(d)`, so `M_k · v_t` is the tool point of the
/// sample up to rounding. The Jacobian of the chain at the sample is that of `tail`
/// mapped by the rigid `M_k`, so its Gram determinant (the squared manipulability)
/// is `tail`'s, the same for every `k`.
pub(crate) struct TailPoints {
    stream: SampleStream,
    tail: Chain,
    poses: Vec<Pose>,
    /// `poses` as 12 arrays (the columns `x`, `y`, `z` and the translation, 3
    /// components each) for [`ArcIndex`].
    soa: [Vec<f64>; 12],
}

/// Per-thread buffers of [`TailPoints::for_block`] (a few KiB).
pub(crate) struct TailScratch {
    q: Vec<f64>,
    v: Vec<f64>,
    det: Vec<f64>,
    rows: Vec<f64>,
}

impl TailPoints {
    /// The tail points of the stream `seed` of `chain` (finite ranges, see
    /// [`check_sampling`]).
    pub(crate) fn new(chain: &Chain, seed: u64) -> TailPoints {
        Self::with_stream(chain, SampleStream::new(chain, seed))
    }

    fn with_stream(chain: &Chain, stream: SampleStream) -> TailPoints {
        let mut tail = chain
            .with_base(Pose::IDENTITY)
            .expect("the identity is a rigid transform");
        let j1 = chain.consts[0];
        let mut pre = j1;
        let t = &mut tail.consts[0];
        (t.theta, t.d, t.st, t.ct) = (0.0, 0.0, 0.0, 1.0);
        match chain.model {
            Model::DhStandard => (pre.a, pre.ca, pre.sa) = (0.0, 1.0, 0.0),
            Model::DhModified => (t.a, t.ca, t.sa) = (0.0, 1.0, 0.0),
            Model::General => t.k = Pose::IDENTITY,
        }
        let base = chain.base();
        let poses = (0..stream.arc)
            .map(|k| {
                let trig = joint_trig(&j1, stream.lo1 + k as f64 * stream.h1);
                match chain.model {
                    Model::DhStandard => step_model::<DH_STANDARD>(&base, &pre, trig),
                    Model::DhModified => step_model::<DH_MODIFIED>(&base, &pre, trig),
                    Model::General => step_model::<GENERAL>(&base, &pre, trig),
                }
            })
            .collect::<Vec<Pose>>();
        let soa = std::array::from_fn(|e| {
            let (col, c) = (e / 3, e % 3);
            poses
                .iter()
                .map(|f| [f.x, f.y, f.z, f.translation][col][c])
                .collect()
        });
        TailPoints {
            stream,
            tail,
            poses,
            soa,
        }
    }

    /// Empty buffers for [`TailPoints::for_block`] (`manip`: with the Gram
    /// determinants).
    pub(crate) fn scratch(&self, manip: bool) -> TailScratch {
        let n = self.stream.n;
        let m = if manip { SAMPLE_CHUNK } else { 0 };
        TailScratch {
            q: vec![0.0; SAMPLE_CHUNK * n],
            v: vec![0.0; 3 * SAMPLE_CHUNK],
            det: vec![0.0; m],
            rows: vec![0.0; m * (n + 3)],
        }
    }

    /// Calls `f(ks, v, det)` for the samples of block `block` (indices `block ·
    /// SAMPLE_BLOCK ..`) that fall in `[start, end)`, one tail at a time: its point
    /// `v` and the range `ks` of the values `k` of its samples in the range (the
    /// sample is `M_k · v`), with the squared manipulability `det` ([`Gram::det`])
    /// when `s` has room for it (else 0).
    pub(crate) fn for_block<F>(
        &self,
        block: usize,
        (start, end): (usize, usize),
        s: &mut TailScratch,
        mut f: F,
    ) where
        F: FnMut(std::ops::Range<usize>, &[f64; 3], f64),
    {
        let (n, p) = (self.stream.n, self.stream.arc);
        let a = (block * SAMPLE_BLOCK).max(start);
        let b = ((block + 1) * SAMPLE_BLOCK).min(end);
        if a >= b {
            return;
        }
        let (t0, t1) = (a / p, (b - 1) / p + 1);
        let manip = !s.det.is_empty();
        let mut t = t0;
        while t < t1 {
            let m = (t1 - t).min(SAMPLE_CHUNK);
            let (q, v) = (&mut s.q[..m * n], &mut s.v[..3 * m]);
            self.stream.fill_tails(t, q);
            for row in q.chunks_exact_mut(n) {
                row[0] *= self.stream.h1;
            }
            self.tail.position_batch(q, v);
            if manip {
                manipulability_rows(&self.tail, q, v, &mut s.rows, &mut s.det[..m]);
            }
            for r in 0..m {
                let first = (t + r) * p;
                let (ka, kb) = (a.max(first) - first, b.min(first + p) - first);
                let det = if manip { s.det[r] } else { 0.0 };
                f(ka..kb, &[v[3 * r], v[3 * r + 1], v[3 * r + 2]], det);
            }
            t += m;
        }
    }
}

impl TailPoints {
    /// Counts the samples `M_k · v`, `k` in `ks`, of one tail into `local`, with
    /// squared manipulability `w` if any, through `buf` (one more than the samples).
    fn count(
        &self,
        ks: std::ops::Range<usize>,
        v: &[f64; 3],
        w: Option<f64>,
        index: VoxelIndex<'_>,
        local: &mut Local,
        buf: &mut [f64],
    ) {
        let len = ks.len();
        let out = &mut buf[..len + 1];
        let kernel = ArcIndex {
            soa: &self.soa,
            first: ks.start,
            v: *v,
            index,
        };
        crate::simd::run(&kernel, &[], out);
        let (idx, outside) = out.split_at(len);
        local.outside += outside[0] as u64;
        match w {
            Some(w) => idx
                .iter()
                .for_each(|&i| local.add_inside(small_uint(i), Some(w))),
            None => idx
                .iter()
                .for_each(|&i| local.add_inside(small_uint(i), None)),
        }
    }
}

/// `x as usize` for an integer `0 <= x < 2^52`: the bits of `x + 2^52` minus those
/// of `2^52` (an add and a subtract, where `as` also handles the cases it rules
/// out).
#[inline(always)]
fn small_uint(x: f64) -> usize {
    const TWO52: f64 = (1u64 << 52) as f64;
    ((x + TWO52).to_bits() - TWO52.to_bits()) as usize
}

/// Voxel indices ([`VoxelIndex`]) of the samples `M_k · v`, `k = first ..`, of one
/// tail ([`TailPoints`]): `len` indices, then the number of points outside the
/// box. The point is [`Pose::apply`]'s expression, so the same bits at every width.
struct ArcIndex<'a> {
    soa: &'a [Vec<f64>; 12],
    first: usize,
    v: [f64; 3],
    index: VoxelIndex<'a>,
}

impl ArcIndex<'_> {
    /// Samples `k .. k + L` into `idx` (`L`), their points outside added to `out`.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn lanes<const L: usize>(&self, k: usize, idx: &mut [f64], out: &mut [f64; L]) {
        let (t, v) = (self.soa, self.v);
        // Index loops, no closures: see `trig::sincos_lanes`.
        let mut p = [[0.0; L]; 3];
        for c in 0..3 {
            let x = lanes_at::<L>(&t[c], k);
            let y = lanes_at::<L>(&t[3 + c], k);
            let z = lanes_at::<L>(&t[6 + c], k);
            let o = lanes_at::<L>(&t[9 + c], k);
            for l in 0..L {
                p[c][l] = x[l] * v[0] + y[l] * v[1] + z[l] * v[2] + o[l];
            }
        }
        let (i, inside) = self.index.soa(&p);
        idx[..L].copy_from_slice(&i);
        for l in 0..L {
            out[l] += 1.0 - inside[l];
        }
    }
}

impl LaneKernel for ArcIndex<'_> {
    #[inline(always)]
    fn run<const L: usize>(&self, _: &[f64], out: &mut [f64]) {
        let len = out.len() - 1;
        let full = len / L * L;
        let (mut wide, mut one) = ([0.0; L], [0.0; 1]);
        for c in (0..full).step_by(L) {
            self.lanes::<L>(self.first + c, &mut out[c..c + L], &mut wide);
        }
        for c in full..len {
            self.lanes::<1>(self.first + c, &mut out[c..=c], &mut one);
        }
        out[len] = one[0] + wide.iter().sum::<f64>();
    }
}

/// Calls `f(first, rows)` for the samples of block `block` (indices `block ·
/// SAMPLE_BLOCK ..`) that fall in `[start, end)`, in row-major buffers of at most
/// [`SAMPLE_CHUNK`] rows starting at sample `first`.
pub(crate) fn for_block_chunks<F: FnMut(usize, &[f64])>(
    stream: &SampleStream,
    block: usize,
    start: usize,
    end: usize,
    mut f: F,
) {
    let n = stream.n;
    let a = (block * SAMPLE_BLOCK).max(start);
    let b = ((block + 1) * SAMPLE_BLOCK).min(end);
    let mut q = vec![0.0; SAMPLE_CHUNK * n];
    let mut i = a;
    while i < b {
        let k = (b - i).min(SAMPLE_CHUNK);
        stream.fill(i, &mut q[..k * n]);
        f(i, &q[..k * n]);
        i += k;
    }
}

/// Calls `f(q)` for the samples of block `block` that fall in `[start, end)`.
pub(crate) fn for_block_samples<F: FnMut(&[f64])>(
    chain: &Chain,
    seed: u64,
    block: usize,
    start: usize,
    end: usize,
    q: &mut [f64],
    mut f: F,
) {
    let stream = SampleStream::new(chain, seed);
    let n = chain.dof();
    for_block_chunks(&stream, block, start, end, |_, rows| {
        for r in rows.chunks_exact(n) {
            q.copy_from_slice(r);
            f(q);
        }
    });
}

/// Random sample `index` of the joint box of `chain` (stream `seed`): each joint
/// uniform in `[lower, upper]`, joint 1 stratified and joints 2 … n shared within
/// each tail of [`SAMPLE_ARC`] consecutive samples (see [`SampleStream`] for the
/// exact scheme). Deterministic: the same for any chunking, computed from the
/// index alone in O(1) (see [`sample_configs_into`]).
///
/// # Examples
/// ```
/// use arm5dof::{workspace::reach::{sample_config, SAMPLE_ARC}, Chain};
/// let arm = Chain::paper_arm();
/// let q = sample_config(&arm, 0, 5000);
/// assert!(arm.within_limits(&q, 0.0));
/// // The next sample of the same tail: joint 1 one stratum on, the others equal.
/// let r = sample_config(&arm, 0, 5001);
/// assert_eq!(5000 / SAMPLE_ARC, 5001 / SAMPLE_ARC);
/// assert!(r[0] > q[0] && r[1..] == q[1..]);
/// ```
pub fn sample_config(chain: &Chain, seed: u64, index: usize) -> Vec<f64> {
    let mut q = vec![0.0; chain.dof()];
    SampleStream::new(chain, seed).fill(index, &mut q);
    q
}

/// Random samples `start .. start + out.len() / n` of stream `seed` into `out`
/// (row-major), the samples [`sample_config`] gives one at a time. Parallel.
///
/// # Panics
/// If the chain has an infinite limit (checked by [`check_sampling`]).
pub fn sample_configs_into(chain: &Chain, seed: u64, start: usize, out: &mut [f64]) {
    let stream = SampleStream::new(chain, seed);
    let n = chain.dof();
    if n == 0 {
        return;
    }
    crate::par::for_each_chunk_mut(out, SAMPLE_BLOCK * n, |at, rows| {
        stream.fill(start + at / n, rows)
    });
}

/// A box that contains the tool position of every configuration in the joint box
/// of `chain` (all limits finite), without sampling: the bound of a grid of about
/// `grid_configs` configurations over the joint box ([`Grid::bounds_estimate`],
/// upper limits included), widened by how far the tool can move between a
/// configuration and its nearest grid point.
///
/// Changing revolute joint `j` by `δ` moves the tool along an arc of radius at
/// most its distance to the joint axis, itself at most [`Chain::reach_from`]`(j)`
/// (the translations from joint `j` to the tool) wherever the other joints are;
/// changing a prismatic joint by `δ` moves it by `|δ|`. Going from the nearest
/// grid point (`|δ_j| <= h_j / 2`) to any configuration one joint at a time stays
/// in the joint box, so the tool stays within `Σ_j (h_j / 2)·(reach_from(j) or 1)`
/// of the grid point's position.
///
/// A chain with more joints than a grid of two values per joint allows
/// (`2^n > grid_configs`) gets the cube of half-side `reach_from(0)` about the
/// base origin instead: the tool is within the chain's translations of the base.
/// Either way the cost is at most about `grid_configs` evaluations.
///
/// # Errors
/// An infinite limit.
pub fn joint_box_bounds(chain: &Chain, grid_configs: usize) -> Result<([f64; 3], [f64; 3])> {
    check_sampling(chain)?;
    let n = chain.dof();
    let (lo, hi) = sample_ranges(chain);
    let reach = chain.reach_from(0);
    if n >= usize::BITS as usize || (1usize << n) > grid_configs.max(2) {
        let r = reach * (1.0 + 1e-9) + 1e-9;
        let o = chain.base().translation;
        return Ok((
            [o[0] - r, o[1] - r, o[2] - r],
            [o[0] + r, o[1] + r, o[2] + r],
        ));
    }
    let per = ((grid_configs.max(2) as f64).powf(1.0 / n as f64).floor() as usize).max(2);
    let mut steps = Vec::with_capacity(n);
    let mut margin = 0.0;
    for k in 0..n {
        let span = hi[k] - lo[k];
        let h = if span > 0.0 {
            span / (per - 1) as f64
        } else {
            1.0
        };
        steps.push(h);
        if span > 0.0 {
            let lever = match chain.joint_kinds()[k] {
                JointKind::Revolute => chain.reach_from(k),
                JointKind::Prismatic => 1.0,
            };
            margin += 0.5 * h * lever;
        }
    }
    let grid = Grid::new(chain, &steps, true)?;
    let (mut a, mut b) = grid.bounds_estimate();
    // A little extra for the rounding of the grid's own points.
    let pad = margin * (1.0 + 1e-9) + 1e-9 * (1.0 + reach);
    for c in 0..3 {
        a[c] -= pad;
        b[c] += pad;
    }
    Ok((a, b))
}

/// Exact bounds of the tool positions of samples `start .. end` (a pass that
/// evaluates them without storing them).
pub fn sample_bounds(chain: &Chain, seed: u64, start: usize, end: usize) -> Bounds {
    let points = TailPoints::new(chain, seed);
    let b0 = start / SAMPLE_BLOCK;
    let b1 = end.div_ceil(SAMPLE_BLOCK);
    crate::par::reduce(
        b1.saturating_sub(b0),
        || points.scratch(false),
        |s, i| {
            let mut bounds = EMPTY_BOX;
            points.for_block(b0 + i, (start, end), s, |ks, v, _| {
                for f in &points.poses[ks] {
                    bounds = box_include(bounds, &f.apply(v));
                }
            });
            bounds
        },
        || EMPTY_BOX,
        box_union,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Convention;

    const DEG: f64 = std::f64::consts::PI / 180.0;

    fn total(m: &ReachMap) -> u64 {
        match &m.counts {
            Counts::U32(c) => c.iter().map(|&x| x as u64).sum(),
            Counts::U64(c) => c.iter().sum(),
        }
    }

    #[test]
    fn grid_map_counts_every_configuration() {
        let arm = Chain::paper_arm();
        let g = Grid::new(
            &arm,
            &[5.0 * DEG, 5.0, 5.0 * DEG, 5.0 * DEG, 5.0 * DEG],
            true,
        )
        .unwrap();
        let (lo, hi) = g.bounds_estimate();
        let frame = VoxelBox::covering(lo, hi, 7.0).unwrap();
        let mut acc = Accumulator::new(frame, true, g.count() as u64, u64::MAX).unwrap();
        let half = g.count() / 2 + 3;
        acc.add_grid(&g, 0, half);
        acc.add_grid(&g, half, g.count());
        let map = acc.finish().unwrap();
        assert_eq!(total(&map), g.count() as u64);
        assert_eq!(map.total, g.count() as u64);
        // Every grid point lies in a voxel with a count, and the best manipulability
        // there is at least that of the point.
        let mut pos = vec![0.0; 3 * g.count()];
        g.positions_into(0, &mut pos);
        let mut q = vec![0.0; 5];
        let mut frames = vec![Pose::IDENTITY; 6];
        let Counts::U32(c) = &map.counts else {
            panic!("u32 expected")
        };
        let best = map.best.as_ref().unwrap();
        let inv = 1.0 / map.frame.voxel;
        for i in (0..g.count()).step_by(97) {
            let p = [pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]];
            let idx = map.frame.index(&p, inv);
            assert!(c[idx] > 0);
            g.config_into(i, &mut q);
            arm.frames_into(&q, &mut frames);
            let w = manipulability_from_frames(&arm, &frames);
            assert!(best[idx] >= w - 1e-9 * (1.0 + w));
        }
    }

    #[test]
    fn grid_manipulability_matches_frames_any_convention() {
        // Standard and modified DH, and a general chain with tilted axes, a base
        // and a tool (the paper arm's rail would make this grid large).
        let arms = test_arms().into_iter().take(3);
        for arm in arms {
            // 0.13 rad / 0.1 over these limits: the tail is the last 3 joints.
            let g = Grid::new(&arm, &[0.25, 0.1, 0.13, 0.13, 0.13], true).unwrap();
            assert!(g.split < 4 && g.split > 0);
            let (lo, hi) = g.bounds_estimate();
            let frame = VoxelBox::covering(lo, hi, 0.25).unwrap();
            let mut acc = Accumulator::new(frame, true, g.count() as u64, u64::MAX).unwrap();
            acc.add_grid(&g, 0, g.count());
            let map = acc.finish().unwrap();
            let best = map.best.as_ref().unwrap();
            let mut want = vec![f64::NEG_INFINITY; best.len()];
            let mut q = vec![0.0; 5];
            let mut frames = vec![Pose::IDENTITY; 6];
            let inv = 1.0 / map.frame.voxel;
            for i in 0..g.count() {
                g.config_into(i, &mut q);
                arm.frames_into(&q, &mut frames);
                // Same point expression as the kernel, so the same voxel.
                let mut p = [0.0; 3];
                g.positions_into(i, &mut p);
                let idx = map.frame.index(&p, inv);
                want[idx] = want[idx].max(manipulability_from_frames(&arm, &frames));
            }
            for (b, w) in best.iter().zip(&want) {
                if w.is_finite() {
                    assert!((b - w).abs() <= 1e-9 * (1.0 + w.abs()), "{b} vs {w}");
                } else {
                    assert!(b.is_nan());
                }
            }
        }
    }

    #[test]
    fn dispatched_kernel_equals_generic() {
        let arm = Chain::paper_arm();
        let g = Grid::new(
            &arm,
            &[3.0 * DEG, 3.0, 3.0 * DEG, 3.0 * DEG, 3.0 * DEG],
            true,
        )
        .unwrap();
        let (lo, hi) = g.bounds_estimate();
        // A non-power-of-two voxel, so that floors are sensitive to rounding.
        let frame = VoxelBox::covering(lo, hi, 0.7).unwrap();
        let inv = 1.0 / frame.voxel;
        let mut a = vec![0u32; frame.len()];
        let mut b = vec![0u32; frame.len()];
        let mut frames = vec![Pose::IDENTITY; g.split + 1];
        for p in (0..g.count() / g.tail_count).step_by(7) {
            g.prefix_frames(p, &mut frames);
            count_tail(&g.tail_pos, &frames[g.split], &frame, inv, &mut a);
            count_tail_generic(&g.tail_pos, &frames[g.split], &frame, inv, &mut b);
        }
        assert_eq!(a, b);
        assert!(a.iter().any(|&c| c > 0));
    }

    #[test]
    fn flush_to_u64_keeps_totals() {
        let arm = Chain::paper_arm();
        let g = Grid::new(
            &arm,
            &[20.0 * DEG, 50.0, 20.0 * DEG, 20.0 * DEG, 20.0 * DEG],
            true,
        )
        .unwrap();
        let (lo, hi) = g.bounds_estimate();
        let frame = VoxelBox::covering(lo, hi, 20.0).unwrap();
        let map_of = |manip: bool, flush: bool| {
            // Announcing more than u32::MAX configurations allocates the totals.
            let announced = if flush { u32::MAX as u64 + 1 } else { 0 };
            let mut acc = Accumulator::new(frame, manip, announced, u64::MAX).unwrap();
            acc.add_grid(&g, 0, 10);
            if flush {
                acc.flush();
            }
            acc.add_grid(&g, 10, g.count());
            acc.finish().unwrap()
        };
        let Counts::U32(plain) = map_of(false, false).counts else {
            panic!("u32 counts expected")
        };
        let wide: Vec<u64> = plain.iter().map(|&c| c as u64).collect();
        // The counts of every layout (u32 array, counter-and-best cells, u64
        // totals) agree, and the flush keeps the best values.
        for manip in [false, true] {
            let map = map_of(manip, true);
            assert_eq!(map.counts, Counts::U64(wide.clone()));
            assert_eq!(total(&map), g.count() as u64);
            let unflushed = map_of(manip, false);
            assert_eq!(unflushed.counts, Counts::U32(plain.clone()));
            let bits = |m: &ReachMap| {
                m.best
                    .as_ref()
                    .map(|b| b.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
            };
            assert_eq!(bits(&map), bits(&unflushed));
            assert_eq!(map.best.is_some(), manip);
        }
    }

    #[test]
    fn samples_are_deterministic_and_bounded() {
        let arm = Chain::paper_arm();
        let (lo, hi) = sample_bounds(&arm, 7, 0, 10_000);
        let (lo2, hi2) = sample_bounds(&arm, 7, 0, 5_000);
        let (lo3, hi3) = sample_bounds(&arm, 7, 5_000, 10_000);
        for c in 0..3 {
            assert_eq!(lo[c], lo2[c].min(lo3[c]));
            assert_eq!(hi[c], hi2[c].max(hi3[c]));
        }
        let frame = VoxelBox::covering(lo, hi, 10.0).unwrap();
        let mut acc = Accumulator::new(frame, false, 10_000, u64::MAX).unwrap();
        acc.add_samples(&arm, 7, 0, 10_000);
        let map = acc.finish().unwrap();
        assert_eq!(total(&map), 10_000);
        let q = sample_config(&arm, 7, 4097);
        assert!(arm.within_limits(&q, 0.0));
    }

    /// Standard and modified DH chains, a general chain with tilted axes, a base
    /// and a tool (5 joints each, a prismatic one among them), the paper's arm, and
    /// a modified DH and a general chain whose joint 1 is the prismatic one.
    fn test_arms() -> Vec<Chain> {
        use JointKind::{Prismatic as P, Revolute as R};
        let row = crate::DhRow::new;
        let rows = vec![
            row(R, 0.2, 0.1, 0.4, 0.7),
            row(P, -0.3, 0.2, 0.1, -1.2),
            row(R, 0.5, -0.1, 0.6, 1.1),
            row(R, -0.4, 0.3, 0.2, -0.6),
            row(R, 0.1, 0.0, 0.5, 0.9),
        ];
        let lo = vec![-1.0, 0.0, -1.5, -1.0, -2.0];
        let hi = vec![1.0, 0.8, 1.5, 1.0, 2.0];
        let mut arms: Vec<Chain> = [Convention::Standard, Convention::Modified]
            .iter()
            .map(|&conv| Chain::new(rows.clone(), lo.clone(), hi.clone(), conv).unwrap())
            .collect();
        let joints = rows
            .iter()
            .enumerate()
            .map(|(i, r)| crate::Joint {
                kind: r.kind,
                origin: Pose::from_xyz_rpy([r.a, r.d, 0.1 * i as f64], [r.alpha, r.theta, 0.2]),
                axis: [0.3, -0.2 * i as f64, 1.0],
            })
            .collect();
        let tip = Pose::from_xyz_rpy([0.2, 0.1, 0.0], [0.0, 0.4, 0.0]);
        arms.push(
            Chain::general(joints, tip, lo, hi)
                .unwrap()
                .with_base(Pose::from_xyz_rpy([0.5, 0.0, -0.3], [0.2, 0.1, 0.9]))
                .unwrap()
                .with_tool(Pose::from_xyz_rpy([0.0, 0.1, 0.3], [0.0, 0.0, 0.5]))
                .unwrap(),
        );
        arms.push(Chain::paper_arm());
        // Joint 1 prismatic, modified DH and general (tilted axis, base).
        let mut rows = rows;
        rows.swap(0, 1);
        let (lo, hi) = (
            vec![0.0, -1.0, -1.5, -1.0, -2.0],
            vec![0.8, 1.0, 1.5, 1.0, 2.0],
        );
        let joints: Vec<crate::Joint> = arms[2].joints().unwrap().to_vec();
        let mut joints2 = joints.clone();
        joints2.swap(0, 1);
        arms.push(Chain::new(rows, lo.clone(), hi.clone(), Convention::Modified).unwrap());
        arms.push(
            Chain::general(joints2, tip, lo, hi)
                .unwrap()
                .with_base(Pose::from_xyz_rpy([0.1, 0.2, 0.3], [0.4, -0.3, 0.2]))
                .unwrap(),
        );
        arms
    }

    /// The Panda's modified DH table (Franka's documentation; metres) with a
    /// 0.107 m flange, limits ±2.8 rad: a 7-joint arm.
    fn panda_like() -> Chain {
        use std::f64::consts::FRAC_PI_2 as H;
        let r = |d, a, alpha| crate::DhRow::new(JointKind::Revolute, 0.0, d, a, alpha);
        let rows = vec![
            r(0.333, 0.0, 0.0),
            r(0.0, 0.0, -H),
            r(0.316, 0.0, H),
            r(0.0, 0.0825, H),
            r(0.384, -0.0825, -H),
            r(0.0, 0.0, H),
            r(0.107, 0.088, H),
        ];
        Chain::new(rows, vec![-2.8; 7], vec![2.8; 7], Convention::Modified).unwrap()
    }

    fn occupied(arm: &Chain, arc: usize, samples: usize, voxel: f64, seed: u64) -> usize {
        let (a, b) = joint_box_bounds(arm, 1 << 20).unwrap();
        let frame = VoxelBox::covering(a, b, voxel).unwrap();
        let inv = 1.0 / voxel;
        let pts = TailPoints::with_stream(arm, SampleStream::with_arc(arm, seed, arc));
        let mut occ = vec![false; frame.len()];
        let mut s = pts.scratch(false);
        for blk in 0..samples.div_ceil(SAMPLE_BLOCK) {
            pts.for_block(blk, (0, samples), &mut s, |ks, v, _| {
                for f in &pts.poses[ks] {
                    occ[frame.index(&f.apply(v), inv)] = true;
                }
            });
        }
        occ.iter().filter(|&&x| x).count()
    }

    #[test]
    fn product_sampling_finds_as_many_voxels() {
        // Against independent samples (tails of one) at the same budget, where
        // coverage is still growing (1.4 to 13 samples per occupied voxel). The
        // full study (10^7 and 10^8 samples, two voxel sizes, tails of 8 to 256) is
        // in the commit that chose SAMPLE_ARC. Sparser still (4 samples per voxel)
        // the Panda loses 0.64 %.
        let cases = [
            (Chain::paper_arm(), 1.0, 1 << 19),
            (panda_like(), 0.02, 1 << 22),
            (test_arms()[0].clone(), 0.02, 1 << 19),
        ];
        for (arm, voxel, samples) in cases {
            let iid = occupied(&arm, 1, samples, voxel, 0);
            let ours = occupied(&arm, SAMPLE_ARC, samples, voxel, 0);
            assert!(ours as f64 >= 0.995 * iid as f64, "{ours} vs {iid}");
            assert!(samples / iid < 14, "{iid}");
        }
    }

    #[test]
    fn samples_come_from_their_index_alone() {
        for arm in test_arms() {
            let n = arm.dof();
            let (start, k) = (SAMPLE_BLOCK - 37, 64 * SAMPLE_BLOCK + 101);
            let mut all = vec![0.0; k * n];
            sample_configs_into(&arm, 9, start, &mut all);
            for i in (0..k).step_by(1013).chain([0, 1, 36, 37, k - 1]) {
                assert_eq!(sample_config(&arm, 9, start + i), &all[i * n..(i + 1) * n]);
            }
            // Every instruction set gives the same draws.
            let stream = SampleStream::new(&arm, 9);
            let t0 = start / SAMPLE_ARC + 3;
            let mut want = vec![0.0; 300 * n];
            stream.fill_tails(t0, &mut want);
            for isa in crate::simd::Isa::available() {
                let mut part = vec![0.0; 300 * n];
                let head = &mut part[..SAMPLE_CHUNK * n];
                crate::simd::run_with(isa, &FillDraws(&stream, t0), &[], head);
                stream.fill_tails(t0 + SAMPLE_CHUNK, &mut part[SAMPLE_CHUNK * n..]);
                assert_eq!(part, want, "{isa:?}");
            }
            // The scheme of `SampleStream`: tails of SAMPLE_ARC samples share joints
            // 2..n (tail row `(u_0, q_2, ...)`), joint 1 of sample k in stratum k.
            let (lo1, hi1) = (arm.lower()[0], arm.upper()[0]);
            let h = (hi1 - lo1) / SAMPLE_ARC as f64;
            for (r, q) in all.chunks_exact(n).enumerate() {
                let (t, kk) = ((start + r) / SAMPLE_ARC, (start + r) % SAMPLE_ARC);
                if (t0..t0 + 300).contains(&t) {
                    let row = &want[(t - t0) * n..(t - t0 + 1) * n];
                    assert_eq!(&q[1..], &row[1..]);
                    assert_eq!(q[0], (lo1 + (kk as f64 + row[0]) * h).min(hi1));
                }
                let s = (q[0] - lo1) / h;
                assert!(s >= kk as f64 - 1e-9 && s <= kk as f64 + 1.0 + 1e-9, "{r}");
            }
            // Within the limits, and uniform: the mean of each joint near the middle
            // (8 k tails: standard error 0.3 % of the range).
            for (j, (lo, hi)) in arm.lower().iter().zip(arm.upper()).enumerate() {
                let col = all.iter().skip(j).step_by(n);
                assert!(col.clone().all(|x| lo <= x && x <= hi));
                let mean = col.sum::<f64>() / k as f64;
                assert!(
                    (mean - 0.5 * (lo + hi)).abs() < 0.015 * (hi - lo),
                    "{j}: {mean}"
                );
            }
            assert_ne!(sample_config(&arm, 10, 0), sample_config(&arm, 9, 0));
        }
        // A joint 1 without a range: independent samples (tails of one).
        let mut rows = test_arms()[0].dh_rows().unwrap().to_vec();
        rows[0].kind = JointKind::Revolute;
        let arm = Chain::new(
            rows,
            vec![0.3; 5],
            vec![0.3, 1.0, 1.0, 1.0, 1.0],
            Convention::Standard,
        )
        .unwrap();
        let (a, b) = (sample_config(&arm, 1, 0), sample_config(&arm, 1, 1));
        assert_eq!(a[0], 0.3);
        assert!(a[1..].iter().zip(&b[1..]).all(|(x, y)| x != y));
    }

    #[test]
    fn lane_manipulability_matches_frames_at_every_width() {
        for arm in test_arms() {
            let n = arm.dof();
            let k = 77;
            let mut q = vec![0.0; k * n];
            sample_configs_into(&arm, 3, 0, &mut q);
            let mut pos = vec![0.0; 3 * k];
            arm.position_batch(&q, &mut pos);
            let mut rows = vec![0.0; k * (n + 3)];
            let mut want = vec![0.0; k];
            manipulability_rows(&arm, &q, &pos, &mut rows, &mut want);
            let mut frames = vec![Pose::IDENTITY; n + 1];
            for (i, qi) in q.chunks_exact(n).enumerate() {
                arm.frames_into(qi, &mut frames);
                let w = manipulability_from_frames(&arm, &frames);
                assert!(
                    (want[i].sqrt() - w).abs() <= 1e-9 * (1.0 + w),
                    "{} vs {w}",
                    want[i]
                );
            }
            for isa in crate::simd::Isa::available() {
                let mut w = vec![0.0; k];
                crate::simd::run_with(isa, &ManipRows(&arm), &rows, &mut w);
                assert_eq!(w, want, "{isa:?}");
            }
        }
    }

    #[test]
    fn small_uint_is_the_conversion() {
        for x in [0u64, 1, 2, 3, 1023, 1 << 40, (1 << 52) - 1] {
            assert_eq!(small_uint(x as f64), x as usize);
        }
    }

    #[test]
    fn lane_voxel_index_matches_the_integer_one() {
        let frame = VoxelBox::covering([-3.0, 0.5, -1.0], [2.0, 4.0, 1.5], 0.7).unwrap();
        let inv = 1.0 / frame.voxel;
        let pts: Vec<f64> = (0..3 * 999)
            .map(|i| ((i * 7919) % 1009) as f64 * 0.011 - 5.0)
            .collect();
        for isa in crate::simd::Isa::available() {
            let mut out = vec![0.0; 2 * 999];
            crate::simd::run_with(isa, &VoxelIndex(&frame, inv), &pts, &mut out);
            for (p, o) in pts.chunks_exact(3).zip(out.chunks_exact(2)) {
                let (idx, inside) = frame.index_checked(&[p[0], p[1], p[2]], inv);
                assert_eq!((o[0] as usize, o[1] != 0.0), (idx, inside), "{p:?}");
            }
            assert!(out.chunks_exact(2).any(|o| o[1] == 0.0));
            assert!(out.chunks_exact(2).any(|o| o[1] == 1.0));
        }
    }

    #[test]
    fn sample_map_equals_binning_of_the_samples() {
        for arm in test_arms() {
            let n = arm.dof();
            let k = 30_011;
            let mut q = vec![0.0; k * n];
            sample_configs_into(&arm, 5, 0, &mut q);
            let voxel = arm.reach_bound() / 20.0;
            for manip in [false, true] {
                let map = sample_map(&arm, k, voxel, 5, manip, u64::MAX, |_, _| Ok::<(), ()>(()))
                    .unwrap()
                    .unwrap();
                let f = map.frame;
                let inv = 1.0 / f.voxel;
                let mut want = vec![0u32; f.len()];
                let mut best = vec![f64::NEG_INFINITY; f.len()];
                let mut frames = vec![Pose::IDENTITY; n + 1];
                for qi in q.chunks_exact(n) {
                    let (idx, inside) = f.index_checked(&arm.position_unchecked(qi), inv);
                    assert!(inside);
                    want[idx] += 1;
                    arm.frames_into(qi, &mut frames);
                    best[idx] = best[idx].max(manipulability_from_frames(&arm, &frames));
                }
                assert_eq!(map.counts, Counts::U32(want));
                if let Some(b) = &map.best {
                    for (got, w) in b.iter().zip(&best) {
                        assert!(got.is_nan() == w.is_infinite());
                        if w.is_finite() {
                            assert!((got - w).abs() <= 1e-9 * (1.0 + w), "{got} vs {w}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn joint_box_bound_contains_every_sample() {
        use JointKind::{Prismatic as P, Revolute as R};
        let row = crate::DhRow::new;
        let rows = vec![
            row(R, 0.2, 0.1, 0.4, 0.7),
            row(P, -0.3, 0.2, 0.1, -1.2),
            row(R, 0.5, -0.1, 0.6, 1.1),
            row(R, -0.4, 0.3, 0.2, -0.6),
        ];
        let lo = vec![-3.0, -0.5, -3.0, 0.2];
        let hi = vec![3.0, 0.8, 3.0, 0.2];
        for conv in [Convention::Standard, Convention::Modified] {
            let arm = Chain::new(rows.clone(), lo.clone(), hi.clone(), conv).unwrap();
            for arm in [arm, Chain::paper_arm()] {
                // A deliberately coarse grid: the margin does the work.
                let (a, b) = joint_box_bounds(&arm, 50).unwrap();
                let (sa, sb) = sample_bounds(&arm, 11, 0, 200_000);
                for c in 0..3 {
                    assert!(a[c] <= sa[c] && sb[c] <= b[c], "{a:?} {b:?} {sa:?} {sb:?}");
                }
                let vox = (0..3).map(|c| b[c] - a[c]).fold(0.0, f64::max) / 100.0;
                let frame = VoxelBox::covering(a, b, vox).unwrap();
                let mut acc = Accumulator::new(frame, false, 200_000, u64::MAX).unwrap();
                acc.add_samples(&arm, 11, 0, 200_000);
                assert_eq!(acc.outside(), 0);
            }
        }
        // The paper arm's margin uses each joint's own lever (about 15 mm at 2^20
        // grid points; the whole chain's 218 mm as every lever gives 31 mm), against
        // the extremes of 2^22 samples (2^17 tails).
        let arm = Chain::paper_arm();
        let (a, b) = joint_box_bounds(&arm, 1 << 20).unwrap();
        let (sa, sb) = sample_bounds(&arm, 1, 0, 1 << 22);
        for c in 0..3 {
            assert!(a[c] <= sa[c] && sb[c] <= b[c]);
            assert!(
                sa[c] - a[c] < 20.0 && b[c] - sb[c] < 20.0,
                "{a:?} {b:?} {sa:?} {sb:?}"
            );
        }
        // An exact box that is too small is noticed.
        let arm = Chain::paper_arm();
        let frame = VoxelBox::covering([0.0; 3], [1.0; 3], 1.0).unwrap();
        let mut acc = Accumulator::new(frame, false, 1000, u64::MAX).unwrap();
        acc.add_samples(&arm, 0, 0, 1000);
        assert!(acc.outside() > 0);
    }

    #[test]
    fn many_joints_get_the_chain_length_cube() {
        // 2^30 grid points would be needed; the cube of the chain length is used.
        let rows = vec![crate::DhRow::new(JointKind::Revolute, 0.1, 0.2, 1.0, 0.7); 30];
        let arm = Chain::new(rows, vec![-1.0; 30], vec![1.0; 30], Convention::Standard).unwrap();
        let (a, b) = joint_box_bounds(&arm, 1 << 20).unwrap();
        // 30 links of reach |(a, d)| = hypot(1.0, 0.2) each
        let reach = 30.0 * 1.0f64.hypot(0.2);
        assert!(b[0] > reach && b[0] < reach * 1.001, "{b:?}");
        let (sa, sb) = sample_bounds(&arm, 3, 0, 20_000);
        for c in 0..3 {
            assert!(a[c] <= sa[c] && sb[c] <= b[c]);
        }
    }

    #[test]
    fn needed_bytes_covers_the_cropping_phase() {
        let frame = VoxelBox::covering([0.0; 3], [99.0; 3], 1.0).unwrap();
        let len = frame.len() as u64;
        // One thread: its counters plus a whole-box crop.
        assert_eq!(needed_bytes(&frame, true, 1, 10), (16 + 4 + 8) * len);
        assert_eq!(needed_bytes(&frame, false, 4, 10), 4 * 4 * len);
        let big = u32::MAX as u64 + 1;
        assert_eq!(needed_bytes(&frame, false, 1, big), (4 + 8 + 8) * len);
    }

    #[test]
    fn lattice_boxes_round_trip_at_every_voxel_size() {
        // Issue 20, item 1: the box of a map rebuilt from its integers (what the
        // capability pieces get) is the box itself, whatever the voxel size
        // (rebuilding it from coordinates refused 64 of these 380 sizes).
        let (lo, hi) = super::super::capability::tool_bounds(&Chain::paper_arm()).unwrap();
        for k in 1..=380 {
            let voxel = 0.05 * k as f64;
            let b = VoxelBox::covering(lo, hi, voxel).unwrap();
            assert_eq!(
                VoxelBox::from_lattice(b.base, b.dims, voxel).unwrap(),
                b,
                "{voxel}"
            );
        }
        let e = VoxelBox::from_lattice([0; 3], [0, 1, 1], 1.0).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("dims: expected at least one voxel"),
            "{e}"
        );
        assert!(VoxelBox::from_lattice([0; 3], [1 << 20, 1 << 20, 2], 1.0).is_err());
        assert!(VoxelBox::from_lattice([i64::MAX - 1, 0, 0], [4, 1, 1], 1.0).is_err());
        assert!(VoxelBox::from_lattice([0; 3], [1; 3], f64::NAN).is_err());
    }

    #[test]
    fn memory_limit_is_checked_first() {
        let frame = VoxelBox::covering([0.0; 3], [1000.0; 3], 0.1).unwrap();
        let e = Accumulator::new(frame, false, 1, 1 << 20).err().unwrap();
        assert!(matches!(e, Error::MemoryLimit { .. }));
        assert!(VoxelBox::covering([0.0; 3], [1.0; 3], 0.0).is_err());
        assert!(VoxelBox::covering([0.0; 3], [1.0; 3], f64::NAN).is_err());
    }
}
